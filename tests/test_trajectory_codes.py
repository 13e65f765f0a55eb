"""Trajectory categories (beyond the paper): hand-built root paths, mirroring, the extended
codebook leaving the paper's 70 categories alone, extended dataset grids, and training on them."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from como_core.canonical import heading_angles
from como_core.codebook import PAPER_CODEBOOK, TRAJECTORY_CATEGORIES, TRAJECTORY_CODEBOOK, TRAJECTORY_TYPES, Codebook
from como_core.posecodes import MEASURES, encode, has_temporal, measure, measure_frames, window_frames
from como_core.skeleton import mirror_joints

CB = TRAJECTORY_CODEBOOK
FIXTURE = Path(__file__).resolve().parent / "fixtures" / "humanml3d" / "new_joints" / "012314.npy"
FPS = 20.0
FWD, LAT, TURN, VERT = 70, 71, 72, 73


def _level(category: int, word: str) -> int:
    return CB.categories[category].type.words.index(word)


@pytest.fixture(scope="module")
def rest_pose() -> np.ndarray:
    """(22, 3) one real standing pose, pelvis above the origin, facing +Z."""
    pose = np.load(FIXTURE)[0].astype(np.float64)
    pose[:, [0, 2]] -= pose[0, [0, 2]]
    yaw = heading_angles(pose[None])[0]
    return Rotation.from_rotvec([0.0, -yaw, 0.0]).apply(pose)


def rigid(pose: np.ndarray, root: np.ndarray, yaw: np.ndarray | None = None) -> np.ndarray:
    """(T, 22, 3): the pose turned by yaw (T,) radians about its pelvis and carried along the
    pelvis path root (T, 3) (an offset from the pose's own pelvis)."""
    yaw = np.zeros(len(root)) if yaw is None else yaw
    turned = Rotation.from_rotvec(np.outer(yaw, [0.0, 1.0, 0.0]))
    centred = pose - pose[0]
    out = np.stack([r.apply(centred) for r in turned]) + pose[0]
    return (out + root[:, None, :]).astype(np.float32)


def _path(seconds: float, velocity) -> np.ndarray:
    t = np.arange(int(seconds * FPS)) / FPS
    return t[:, None] * np.asarray(velocity, dtype=np.float64)


# -- the codebook -------------------------------------------------------------------------------

def test_extended_codebook_keeps_the_paper_categories_unchanged():
    assert (CB.num_categories, CB.num_codes) == (74, 392 + 6 + 3 + 5 + 3)
    assert CB.rows[:70] == PAPER_CODEBOOK.rows and CB.rows[70:] == TRAJECTORY_CATEGORIES
    np.testing.assert_array_equal(CB.offsets[:70], PAPER_CODEBOOK.offsets)
    np.testing.assert_array_equal(CB.sizes[:70], PAPER_CODEBOOK.sizes)
    np.testing.assert_array_equal(CB.mirror_categories[:70], PAPER_CODEBOOK.mirror_categories)
    np.testing.assert_array_equal(CB.mirror_codes[:392], PAPER_CODEBOOK.mirror_codes)
    paper_codes = PAPER_CODEBOOK.code_table()
    assert {i: CB.code_meaning(i) for i in range(392)} == paper_codes
    assert PAPER_CODEBOOK.num_categories == 70 and PAPER_CODEBOOK.num_codes == 392
    assert not has_temporal(PAPER_CODEBOOK) and has_temporal(CB)
    # the trajectory rows go through the same tables as every other row
    for t in TRAJECTORY_TYPES.values():
        assert MEASURES[t.measure].temporal
    assert all(c.body_parts == ("torso",) for c in CB.categories[70:])
    assert set(CB.categories_for_part("torso")) >= {70, 71, 72, 73}


def test_readable_meanings():
    table = CB.code_table()
    assert table[CB.code_id(FWD, _level(FWD, "moves forward at walking speed"))] \
        == "moves forward at walking speed"
    assert "turns left" in table.values() and "turns right fast" in table.values()
    assert CB.categories[TURN].meaning == "root turn rate"
    assert CB.categories[LAT].meaning == "root sideways speed"
    assert [CB.categories[VERT].code_meaning(k) for k in range(3)] == \
        ["goes down", "stays level", "goes up"]


def test_mirror_map_flips_lateral_and_turn_only():
    assert list(CB.mirror_categories[70:]) == [FWD, LAT, TURN, VERT]
    levels = np.zeros((1, 74), np.int64)
    levels[0, 70:] = [_level(FWD, "moves forward fast"), _level(LAT, "moves to the left"),
                      _level(TURN, "turns right fast"), _level(VERT, "goes up")]
    mirrored = CB.mirror_levels(levels)[0, 70:]
    assert list(mirrored) == [_level(FWD, "moves forward fast"), _level(LAT, "moves to the right"),
                              _level(TURN, "turns left fast"), _level(VERT, "goes up")]


# -- hand-built trajectories --------------------------------------------------------------------

def test_walking_straight_at_1_3_m_s_is_walking(rest_pose):
    joints = rigid(rest_pose, _path(3.0, [0.0, 0.0, 1.3]))           # along its facing, +Z
    lv = encode(joints, CB)
    assert lv.shape == (15, 74)
    assert (lv[:, FWD] == _level(FWD, "moves forward at walking speed")).all()
    assert (lv[:, LAT] == _level(LAT, "no sideways motion")).all()
    assert (lv[:, TURN] == _level(TURN, "goes straight")).all()
    assert (lv[:, VERT] == _level(VERT, "stays level")).all()
    speeds = measure(joints, CB)[:, FWD]
    np.testing.assert_allclose(speeds, 1.3, atol=1e-4)
    # the paper's columns are what the paper codebook says
    np.testing.assert_array_equal(lv[:, :70], encode(joints, PAPER_CODEBOOK))


def test_speed_is_measured_in_the_heading_frame(rest_pose):
    # facing +X (a quarter turn to the left) and walking along +X: still forward
    yaw = np.full(60, np.pi / 2)
    joints = rigid(rest_pose, _path(3.0, [1.3, 0.0, 0.0]), yaw)
    lv = encode(joints, CB)
    assert (lv[:, FWD] == _level(FWD, "moves forward at walking speed")).all()
    assert (lv[:, LAT] == _level(LAT, "no sideways motion")).all()
    # the world-frame variant reads +X as sideways: the body's left at frame 0's axes
    world = encode(joints, CB, frame="world")
    assert (world[:, LAT] == _level(LAT, "moves to the left")).all()
    assert (world[:, FWD] == _level(FWD, "stands still")).all()


@pytest.mark.parametrize("speed, word", [(-0.8, "moves backward"), (0.0, "stands still"),
                                         (0.6, "moves forward slowly"),
                                         (2.0, "moves forward fast"),
                                         (3.0, "moves forward at running speed")])
def test_forward_speed_levels(rest_pose, speed, word):
    lv = encode(rigid(rest_pose, _path(2.0, [0.0, 0.0, speed])), CB)
    assert (lv[:, FWD] == _level(FWD, word)).all()


@pytest.mark.parametrize("rate, word", [(360.0, "turns left fast"), (90.0, "turns left"),
                                        (-90.0, "turns right"), (-360.0, "turns right fast"),
                                        (10.0, "goes straight")])
def test_spinning_in_place_is_turning(rest_pose, rate, word):
    t = np.arange(40) / FPS
    joints = rigid(rest_pose, np.zeros((40, 3)), np.radians(rate) * t)
    lv = encode(joints, CB)
    assert (lv[:, TURN] == _level(TURN, word)).all(), lv[:, TURN]
    assert (lv[:, FWD] == _level(FWD, "stands still")).all()
    np.testing.assert_allclose(measure(joints, CB)[:, TURN], rate, rtol=1e-3)


def test_a_jump_goes_up_then_down(rest_pose):
    # stand 0.5 s, fly 0.51 s (take-off at 2.5 m/s), stand 0.5 s
    t = np.arange(30) / FPS
    height = np.clip(2.5 * (t - 0.5) - 0.5 * 9.81 * (t - 0.5) ** 2, 0.0, None) * (t > 0.5)
    joints = rigid(rest_pose, np.stack([0 * t, height, 0 * t], axis=1))
    words = [CB.categories[VERT].type.words[k] for k in encode(joints, CB)[:, VERT]]
    assert words[0] == "stays level" and words[-1] == "stays level"
    assert "goes up" in words and "goes down" in words
    assert words.index("goes up") < words.index("goes down")
    assert "goes up" not in words[words.index("goes down"):]


def test_a_sidestep_is_lateral(rest_pose):
    left = encode(rigid(rest_pose, _path(2.0, [0.8, 0.0, 0.0])), CB)    # +X: the body's left
    right = encode(rigid(rest_pose, _path(2.0, [-0.8, 0.0, 0.0])), CB)
    assert (left[:, LAT] == _level(LAT, "moves to the left")).all()
    assert (right[:, LAT] == _level(LAT, "moves to the right")).all()
    assert (left[:, FWD] == _level(FWD, "stands still")).all()


def test_mirroring_the_motion_mirrors_the_codes(rest_pose):
    t = np.arange(80) / FPS
    root = np.stack([0.9 * np.sin(t), 0.3 * np.sin(3 * t), 1.2 * t], axis=1)
    clips = [rigid(rest_pose, root, 1.5 * np.sin(2 * t)), np.load(FIXTURE).astype(np.float32)]
    for joints in clips:
        lv = encode(joints, CB)
        assert len(np.unique(lv[:, LAT])) > 1 or joints is clips[1]
        np.testing.assert_array_equal(encode(mirror_joints(joints), CB), CB.mirror_levels(lv))
        m, mm = measure(joints, CB), measure(mirror_joints(joints), CB)
        np.testing.assert_allclose(mm[:, [FWD, VERT]], m[:, [FWD, VERT]], atol=1e-4)
        np.testing.assert_allclose(mm[:, [LAT, TURN]], -m[:, [LAT, TURN]], atol=1e-3)


# -- windows ------------------------------------------------------------------------------------

def test_windows_follow_the_steps_and_stay_inside_the_clip():
    index = 4 * np.arange(5) + 2                     # a 21-frame clip: 5 steps
    start, end = window_frames(21, index)
    np.testing.assert_array_equal(start, 4 * np.arange(5))
    np.testing.assert_array_equal(end, 4 * np.arange(5) + 4)
    start, end = window_frames(20, index)            # the last step's 16..20 ends at 19
    assert (start[-1], end[-1]) == (15, 19) and (end - start == 4).all()
    assert window_frames(3, np.array([2])) == (np.array([0]), np.array([2]))
    assert window_frames(1, np.array([0])) == (np.array([0]), np.array([0]))


def test_short_clips_and_clip_ends(rest_pose):
    walk = rigid(rest_pose, _path(1.0, [0.0, 0.0, 1.3]))
    one = encode(walk[:1], CB)                       # no time passes: still
    assert one.shape == (1, 74) and one[0, FWD] == _level(FWD, "stands still")
    three = measure(walk[:3], CB)                    # one step over the 3 frames there are
    np.testing.assert_allclose(three[0, FWD], 1.3, atol=1e-4)
    np.testing.assert_allclose(measure(walk[:18], CB)[:, FWD], 1.3, atol=1e-4)
    with pytest.raises(ValueError, match="over time"):
        measure_frames(walk[:4], CB)


# -- data and training ----------------------------------------------------------------------------

def test_dataset_splits_load_with_trajectory_levels(tiny_dataset):
    from como_core.training.dataset import load_split

    paper = load_split(tiny_dataset, "train")
    traj = load_split(tiny_dataset, "train", CB)
    assert paper.codebook is PAPER_CODEBOOK and traj.codebook is CB
    assert paper.levels.shape[1] == 70 and traj.levels.shape == (len(paper.levels), 74)
    np.testing.assert_array_equal(traj.levels[:, :70], paper.levels)
    for i in range(len(traj)):
        levels, _, joints = traj.clip(i)
        np.testing.assert_array_equal(levels, encode(joints, CB))
    assert load_split(tiny_dataset, "train", PAPER_CODEBOOK).levels.shape[1] == 70
    shuffled = Codebook(PAPER_CODEBOOK.rows[1:] + PAPER_CODEBOOK.rows[:1] + TRAJECTORY_CATEGORIES,
                        CB.types)
    with pytest.raises(ValueError, match="does not extend"):
        load_split(tiny_dataset, "train", shuffled)


@pytest.mark.usefixtures("one_thread")
def test_the_trajectory_decoder_trains_and_mirrors(tiny_dataset, tmp_path):
    from como_core.models.decoder import Decoder, DecoderConfig, load_decoder
    from como_core.training.dataset import load_split
    from como_core.training.train_decoder import TrainConfig, make_batch, train_decoder

    cfg = DecoderConfig.for_codebook("trajectory", code_dim=24, width=24, depth=1)
    assert (cfg.num_codes, cfg.num_categories) == (409, 74)
    train = load_split(tiny_dataset, "train", CB)
    mean, std = np.load(tiny_dataset / "Mean.npy"), np.load(tiny_dataset / "Std.npy")
    plain, flipped = (make_batch(train, np.random.default_rng(3),
                                 TrainConfig(batch_size=6, mirror_prob=p), mean, std)
                      for p in (0.0, 1.0))
    np.testing.assert_array_equal(flipped[0].numpy(), CB.mirror_levels(plain[0].numpy()))
    assert Decoder(cfg).forward_levels(plain[0]).shape == (6, 64, 263)

    summary = train_decoder(tiny_dataset, tmp_path, TrainConfig(steps=2, batch_size=4, val_every=2,
                                                                log_every=1), cfg,
                            progress=False, echo=lambda s: None)
    assert summary["step"] == 2
    model = load_decoder(tmp_path / "best")
    assert model.config.codebook == "trajectory" and model.codebook is CB
    assert model.decode_levels(np.zeros((3, 74), np.int64)).shape == (12, 22, 3)
    with pytest.raises(ValueError):
        Decoder(DecoderConfig(codebook="trajectory"))             # 392 codes: not this codebook
