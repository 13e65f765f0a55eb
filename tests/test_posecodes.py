"""The parser on hand-built poses (one per threshold type), invariances, and the real sample."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from como_core import captions
from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.motion import Motion
from como_core.posecodes import encode, measure, sample_indices
from como_core.skeleton import BODY_PARTS, SMPL22, mirror_joints

ROOT = Path(__file__).resolve().parent
SAMPLE = ROOT / "fixtures" / "humanml3d" / "new_joints" / "012314.npy"

J = {n: i for i, n in enumerate(SMPL22.joints)}


def cid(type_name: str, name: str) -> int:
    (c,) = [c.id for c in CB.categories if c.type.name == type_name and c.name == name]
    return c


# -- a standing T-pose in SMPL22 order ------------------------------------------------------------

# Bone directions of a T-pose facing +Z (+X is the body's left); each joint hangs off its parent.
TPOSE_DIRS = {
    "L_hip": (1, -0.4, 0), "R_hip": (-1, -0.4, 0), "spine1": (0, 1, 0),
    "L_knee": (0, -1, 0), "R_knee": (0, -1, 0), "spine2": (0, 1, 0),
    "L_ankle": (0, -1, 0), "R_ankle": (0, -1, 0), "spine3": (0, 1, 0),
    "L_foot": (0, -0.4, 1), "R_foot": (0, -0.4, 1), "neck": (0, 1, 0),
    "L_collar": (1, 0.3, 0), "R_collar": (-1, 0.3, 0), "head": (0, 1, 0.2),
    "L_shoulder": (1, 0, 0), "R_shoulder": (-1, 0, 0), "L_elbow": (1, 0, 0),
    "R_elbow": (-1, 0, 0), "L_wrist": (1, 0, 0), "R_wrist": (-1, 0, 0),
}


def _bone_lengths() -> np.ndarray:
    """Per-joint bone length from the HumanML3D sample's first frame, left/right averaged."""
    first = np.load(SAMPLE)[0].astype(np.float64)
    lengths = np.zeros(22)
    for p, c in SMPL22.bones():
        lengths[c] = np.linalg.norm(first[c] - first[p])
    return (lengths + lengths[list(SMPL22.mirror)]) / 2


BONES = _bone_lengths()


def pose(**dirs) -> np.ndarray:
    """(22, 3) joints of the T-pose with some bone directions replaced; lowest foot at y = 0."""
    d = {**TPOSE_DIRS, **dirs}
    out = np.zeros((22, 3))
    for p, c in SMPL22.bones():          # topological order: parents first
        v = np.asarray(d[SMPL22.joints[c]], dtype=np.float64)
        out[c] = out[p] + BONES[c] * v / np.linalg.norm(v)
    feet = [J[n] for n in ("L_ankle", "R_ankle", "L_foot", "R_foot")]
    out[:, 1] -= out[feet, 1].min()
    return out


def levels_of(joints: np.ndarray, **kw) -> np.ndarray:
    """Levels of one pose (or a short clip), parsed every frame."""
    joints = np.asarray(joints)
    if joints.ndim == 2:
        joints = joints[None]
    return encode(joints, step=1, offset=0, **kw)


# -- sampling -------------------------------------------------------------------------------------

def test_sample_indices():
    assert sample_indices(170).tolist() == [4 * i + 2 for i in range(42)]
    assert sample_indices(8).tolist() == [2, 6]
    assert sample_indices(3).tolist() == [2]          # short clip: one step
    assert sample_indices(1).tolist() == [0]
    assert sample_indices(10, step=1, offset=0).tolist() == list(range(10))
    with pytest.raises(ValueError):
        sample_indices(10, step=4, offset=4)
    with pytest.raises(ValueError):
        sample_indices(0)


def test_encode_reads_the_sampled_frames():
    clip = np.stack([pose(L_ankle=(0, 0, -1)) if i % 4 == 2 else pose() for i in range(12)])
    lv = encode(clip)
    assert lv.shape == (3, 70)
    assert (lv[:, cid("angle", "L-knee")] == 8).all()      # only frames 2, 6, 10 are read


# -- one hand-built pose per threshold type -------------------------------------------------------

def test_tpose_baseline():
    lv = levels_of(pose())[0]
    knee, elbow = cid("angle", "L-knee"), cid("angle", "R-elbow")
    assert lv[knee] == 17 and lv[elbow] == 17                      # straight
    assert lv[cid("distance", "L-hand vs R-hand")] == 9            # arms spread: very wide
    assert lv[cid("relpos_x", "L-hand vs R-hand")] == 2            # L-hand at the left of R-hand
    assert lv[cid("relpos_x", "L-hand vs L-shoulder")] == 2
    assert lv[cid("relpos_x", "R-hand vs R-shoulder")] == 0        # at the right of
    assert lv[cid("orientation", "L-elbow vs L-wrist")] == 2       # horizontal forearm
    assert lv[cid("orientation", "L-knee vs L-ankle")] == 0        # vertical shin
    assert lv[cid("ground", "L-foot")] == 0 and lv[cid("ground", "R-foot")] == 0
    assert lv[cid("ground", "L-knee")] == 1
    assert lv[cid("relpos_z", "L-hand vs torso")] == 1             # ignored
    assert lv[cid("relpos_y", "L-hip vs L-knee")] == 2             # hip above knee


def test_angle_knee_bent_to_90_degrees():
    joints = pose(L_ankle=(0, 0, -1))          # thigh down, shin horizontal backwards
    m = measure(joints[None], step=1, offset=0)[0]
    assert m[cid("angle", "L-knee")] == pytest.approx(90.0, abs=1e-9)
    lv = levels_of(joints)[0]
    assert lv[cid("angle", "L-knee")] == 8                         # (80, 90]: exactly 90 -> 8
    assert CB.code_meaning(CB.code_id(0, lv[0])) == "L-knee bent to almost 90 degrees"
    assert lv[cid("angle", "R-knee")] == 17
    a = np.radians(95)                         # a bit further: next bin
    lv95 = levels_of(pose(L_ankle=(0, np.cos(a), -np.sin(a))))[0]
    assert lv95[cid("angle", "L-knee")] == 9
    a = np.radians(130)                        # elbow bent to 50 degrees, forearm forward-down
    lv_el = levels_of(pose(L_wrist=(np.cos(a), 0, np.sin(a))))[0]
    assert lv_el[cid("angle", "L-elbow")] == 4


def test_relpos_y_hand_above_head():
    up = pose(L_elbow=(0, 1, 0), L_wrist=(0, 1, 0))
    lv, base = levels_of(up)[0], levels_of(pose())[0]
    assert lv[cid("relpos_y", "L-wrist vs neck")] == 2             # above
    assert lv[cid("relpos_y", "L-hand vs L-shoulder")] == 2
    assert lv[cid("relpos_y", "L-hand vs R-hand")] == 2
    assert base[cid("relpos_y", "L-wrist vs neck")] != 2
    assert lv[cid("relpos_y", "R-hand vs R-shoulder")] == 1        # right arm unchanged
    assert lv[cid("orientation", "L-elbow vs L-wrist")] == 0       # vertical forearm


def test_ground_contact():
    # lift the left foot by exactly 0.3 m: bend the knee back so that shin * (1 - cos a) = 0.3
    a = np.arccos(1 - 0.3 / BONES[J["L_ankle"]])
    lifted = pose(L_ankle=(0, -np.cos(a), -np.sin(a)))
    m = measure(lifted[None], step=1, offset=0)[0]
    assert m[cid("ground", "L-foot")] == pytest.approx(0.3, abs=1e-9)
    assert m[cid("ground", "R-foot")] == pytest.approx(0.0, abs=1e-9)
    lv = levels_of(lifted)[0]
    assert lv[cid("ground", "L-foot")] == 1                        # ground-ignored
    assert lv[cid("ground", "R-foot")] == 0                        # on the ground
    # 0.1 m is still on the ground, 0.11 m is not
    for lift, want in ((0.1, 0), (0.11, 1)):
        a = np.arccos(1 - lift / BONES[J["L_ankle"]])
        got = levels_of(pose(L_ankle=(0, -np.cos(a), -np.sin(a))))[0, cid("ground", "L-foot")]
        assert got == want


def test_distance_arms_spread_and_together():
    assert levels_of(pose())[0, cid("distance", "L-hand vs R-hand")] == 9      # very wide
    fwd = pose(L_elbow=(0, 0, 1), L_wrist=(0, 0, 1), R_elbow=(0, 0, 1), R_wrist=(0, 0, 1))
    m = measure(fwd[None], step=1, offset=0)[0, cid("distance", "L-hand vs R-hand")]
    shoulders = pose()[[J["L_shoulder"], J["R_shoulder"]]]
    assert m == pytest.approx(np.linalg.norm(shoulders[0] - shoulders[1]))   # arms parallel
    assert levels_of(fwd)[0, cid("distance", "L-hand vs R-hand")] == int(np.ceil(m * 10) - 1)


def test_orientation_forearm():
    base = levels_of(pose())[0]
    assert base[cid("orientation", "L-elbow vs L-wrist")] == 2                # horizontal
    down = levels_of(pose(L_wrist=(0, -1, 0)))[0]
    assert down[cid("orientation", "L-elbow vs L-wrist")] == 0                # vertical
    a = np.radians(45)
    diag = levels_of(pose(L_wrist=(np.sin(a), -np.cos(a), 0)))[0]
    assert diag[cid("orientation", "L-elbow vs L-wrist")] == 1                # ignored


def test_relpos_z_hand_in_front_of_torso():
    fwd = pose(L_elbow=(0, 0, 1), L_wrist=(0, 0, 1))
    lv = levels_of(fwd)[0]
    assert lv[cid("relpos_z", "L-hand vs torso")] == 2                        # in front of
    assert lv[cid("relpos_z", "R-hand vs torso")] == 1
    assert lv[cid("relpos_z", "L-hand vs R-hand")] == 2
    back = levels_of(pose(L_elbow=(0, -1, -1), L_wrist=(0, -1, -1)))[0]
    assert back[cid("relpos_z", "L-hand vs torso")] == 0                      # behind


def test_relpos_x_crossed_hands():
    crossed = pose(L_elbow=(-0.5, 0, 1), L_wrist=(-1, 0, 0.3),
                   R_elbow=(0.5, 0, 1), R_wrist=(1, 0, 0.3))
    lv = levels_of(crossed)[0]
    assert lv[cid("relpos_x", "L-hand vs R-hand")] == 0                       # at the right of
    assert lv[cid("relpos_x", "L-hand vs L-shoulder")] == 0
    assert lv[cid("relpos_x", "R-hand vs R-shoulder")] == 2


# -- frames, invariances --------------------------------------------------------------------------

def _turn(joints: np.ndarray, degrees: float) -> np.ndarray:
    r = Rotation.from_euler("y", degrees, degrees=True)
    return r.apply(joints.reshape(-1, 3)).reshape(joints.shape)


def test_heading_frame_is_invariant_to_turning():
    clip = np.load(SAMPLE).astype(np.float64)
    xz = [g.columns for g in CB.groups if g.type.name in ("relpos_x", "relpos_z")]
    xz = np.concatenate(xz)
    rest = np.setdiff1d(np.arange(70), xz)
    turned = _turn(clip, 90.0)
    assert (encode(turned) == encode(clip)).all()
    mh, mt = measure(clip), measure(turned)
    assert np.allclose(mh, mt, atol=1e-9)
    world, world_turned = encode(clip, frame="world"), encode(turned, frame="world")
    assert (world_turned[:, rest] == world[:, rest]).all()        # turning moves only X/Z
    assert (world_turned[:, xz] != world[:, xz]).any()
    # the sample faces +Z at its first frame, so there the two frames nearly agree
    assert (encode(clip[:4])[0] == encode(clip[:4], frame="world")[0]).mean() > 0.95


def test_heading_frame_keeps_left_as_left_when_the_body_faces_plus_x():
    turned = _turn(pose(), 90.0)                   # now facing +X; its left is -Z
    head = levels_of(turned)[0]
    world = levels_of(turned, frame="world")[0]
    c = cid("relpos_x", "L-hand vs R-hand")
    assert head[c] == 2
    assert world[c] == 1                           # world X sees the hands side by side in Z
    assert world[cid("relpos_z", "L-hand vs R-hand")] == 0


def test_mirror_maps_levels_through_the_codebook():
    a = np.radians(95)
    joints = pose(L_elbow=(0, 1, 0), L_wrist=(0, 1, 0), R_ankle=(0, np.cos(a), -np.sin(a)),
                  R_elbow=(0.3, 0, 1), R_wrist=(1, 0, 0.2))
    lv = levels_of(joints)
    lv_m = levels_of(mirror_joints(joints[None]))
    assert (CB.mirror_levels(lv) == lv_m).all()
    assert (lv != lv_m).any()                                      # the pose is asymmetric
    assert lv_m[0, cid("relpos_y", "R-wrist vs neck")] == 2
    # the real clip too
    clip = np.load(SAMPLE).astype(np.float64)
    assert (CB.mirror_levels(encode(clip)) == encode(mirror_joints(clip))).all()


# -- the real sample, dtypes, errors --------------------------------------------------------------

def test_humanml3d_sample_parses():
    clip = np.load(SAMPLE)
    assert clip.shape == (170, 22, 3)
    lv = encode(clip)
    assert lv.shape == (42, 70) and lv.dtype == np.int64
    CB.validate_levels(lv)
    assert ((lv >= 0) & (lv < CB.sizes)).all()
    # the feet touch the floor most of the time, the knees never
    assert (lv[:, cid("ground", "L-foot")] == 0).mean() > 0.5
    assert (lv[:, cid("ground", "L-knee")] == 1).all()
    assert len(np.unique(lv[:, cid("angle", "L-knee")])) > 3      # the knees move
    m = measure(clip)
    assert m.shape == (42, 70) and m.dtype == np.float32
    assert (CB.quantize(m) == lv).all()
    # float64 input agrees with float32 input
    assert (encode(clip.astype(np.float64)) == lv).mean() > 0.99


def test_encode_accepts_a_motion():
    clip = np.load(SAMPLE)
    assert (encode(Motion(joints=clip, fps=20.0)) == encode(clip)).all()
    # 40 fps is resampled to 20 fps first
    fast = np.repeat(clip, 2, axis=0)
    assert encode(Motion(joints=fast, fps=40.0)).shape == (42, 70)


def test_errors():
    with pytest.raises(ValueError, match=r"\(T, 22, 3\)"):
        encode(np.zeros((10, 21, 3)))
    bad = np.repeat(pose()[None], 8, axis=0)
    bad[6, J["L_wrist"], 0] = np.nan
    with pytest.raises(ValueError, match=r"step 1 \(frame 6\)"):
        encode(bad)
    with pytest.raises(ValueError, match="frame must be"):
        encode(bad[:4], frame="body")


# -- captions -------------------------------------------------------------------------------------

def test_captions_runs_summary_keywords():
    bent = pose(L_ankle=(0, 0, -1))
    clip = np.stack([pose()] * 6 + [bent] * 4)
    lv = levels_of(clip)
    knee = cid("angle", "L-knee")
    assert captions.runs(lv, knee) == [(0, 6, 17), (6, 10, 8)]
    lines = captions.summarize(lv)
    assert "left leg: L-knee straight (0.0-1.2 s), bent to almost 90 degrees (1.2-2.0 s)" in lines
    assert "left leg: L-knee vs L-ankle: vertical (0.0-1.2 s), horizontal (1.2-2.0 s)" in lines
    assert len([ln for ln in lines if ln.startswith("left leg:")]) == 2   # max_per_part
    assert not any("ignored" in ln for ln in lines)
    kw = captions.keywords(lv)
    assert list(kw) == list(BODY_PARTS)
    assert kw["left leg"] == "L-knee straight"      # most frequent code of the most varying one
    assert all("ignored" not in v for v in kw.values())
