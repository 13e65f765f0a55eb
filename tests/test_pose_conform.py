"""Decoded limbs held to the pose codes (pose_conform.py), on real clips the decoder has not
learned well (the bundled HumanML3D clip, DeepMimic's kick and spin) and the embedded decoder."""

import numpy as np
import pytest

from como_core.codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK
from como_core.editing.motion import physics
from como_core.formats import load_motion
from como_core.paths import REFERENCE_SAMPLE
from como_core.pose_conform import conform_poses, limbs
from como_core.posecodes import encode, sample_indices

PAPER = PAPER_CODEBOOK.num_categories
MOVING = sorted({k for limb in limbs(TRAJECTORY_CODEBOOK) for k in (limb.mid,) + limb.carried})


@pytest.fixture(scope="module")
def clips(deepmimic_clips):
    named = {p.stem.split("_", 1)[1]: p for p in deepmimic_clips}
    return {"humanml3d": np.load(REFERENCE_SAMPLE).astype(np.float32),
            **{k: load_motion(named[k]).joints for k in ("kick", "spin")}}


def _paper_fidelity(joints, levels):
    back = encode(joints, TRAJECTORY_CODEBOOK)[:len(levels)]
    return float((back[:, :PAPER] == levels[:len(back), :PAPER]).mean())


def test_the_limbs_are_the_angle_categories_chains():
    names = [tuple(TRAJECTORY_CODEBOOK.joint_names[k] for k in (x.root, x.mid, x.end))
             for x in limbs(TRAJECTORY_CODEBOOK)]
    assert names == [("L_hip", "L_knee", "L_ankle"), ("R_hip", "R_knee", "R_ankle"),
                     ("L_shoulder", "L_elbow", "L_wrist"), ("R_shoulder", "R_elbow", "R_wrist")]
    assert [TRAJECTORY_CODEBOOK.joint_names[k] for k in limbs(TRAJECTORY_CODEBOOK)[0].followers] == ["L_foot"]


@pytest.mark.parametrize("name", ["humanml3d", "kick", "spin"])
def test_decoded_foreign_clips_keep_more_of_their_codes_on_the_same_body(bundled_decoder, clips, name):
    levels = encode(clips[name], bundled_decoder.codebook)
    raw = bundled_decoder.decode_levels(levels, conform=False)
    held = conform_poses(raw, levels, bundled_decoder.codebook)
    before, after = _paper_fidelity(raw, levels), _paper_fidelity(held, levels)
    assert after >= before + 0.03, (before, after)           # measured: +5 to +8 points
    # the torso (hips, spine, shoulders, head) only moves up or down, all of it alike: the
    # heading, the path and the torso's pose stay; the limbs do the rest
    still = [k for k in range(22) if k not in MOVING]
    shift = held[:, still] - raw[:, still]
    np.testing.assert_allclose(shift[..., [0, 2]], 0.0, atol=1e-6)
    np.testing.assert_allclose(shift[..., 1], shift[:, :1, 1].repeat(len(still), 1), atol=1e-6)
    assert np.abs(shift[..., 1]).max() <= 0.3 + 1e-6
    parents = np.array(bundled_decoder.codebook.skeleton.parents[1:])
    bones = lambda j: np.linalg.norm(j[:, 1:] - j[:, parents], axis=-1)     # noqa: E731
    np.testing.assert_allclose(bones(held), bones(raw), atol=1e-5)
    assert (held[..., 1] >= np.minimum(raw[..., 1], 0.0) - 1e-5).all()     # nothing pushed under the floor


def test_planted_feet_stay_where_the_network_put_them(bundled_decoder, clips):
    levels = encode(clips["humanml3d"], bundled_decoder.codebook)
    raw = bundled_decoder.decode_levels(levels, conform=False)
    held = conform_poses(raw, levels, bundled_decoder.codebook)
    index = sample_indices(len(raw))[:len(levels)]
    feet = physics.foot_joints()
    planted = physics.contacts(raw)[index]                                  # (S, 4)
    assert planted.sum() > 20
    for f, joint in enumerate(feet):
        steps = index[planted[:, f]]
        np.testing.assert_array_equal(held[steps, joint], raw[steps, joint])
    floor = physics.floor_heights(raw)
    assert physics.skate(held, floor) <= 1.1 * physics.skate(raw, floor)


@pytest.mark.parametrize("name", ["humanml3d", "kick"])
def test_a_motion_that_keeps_its_codes_is_left_as_it_is(clips, name):
    clip = clips[name]
    levels = encode(clip, TRAJECTORY_CODEBOOK)
    np.testing.assert_array_equal(conform_poses(clip, levels, TRAJECTORY_CODEBOOK), clip)


def test_decode_levels_names_its_passes(bundled_decoder, clips):
    levels = encode(clips["kick"], bundled_decoder.codebook)
    raw = bundled_decoder.decode_levels(levels, conform=False)
    turns = bundled_decoder.decode_levels(levels, conform="turns")
    both = bundled_decoder.decode_levels(levels)
    assert _paper_fidelity(both, levels) > _paper_fidelity(turns, levels) == _paper_fidelity(raw, levels)
    np.testing.assert_array_equal(bundled_decoder.decode_levels(levels, conform=("poses", "turns")), both)
    with pytest.raises(ValueError, match="unknown conform pass 'pose'"):
        bundled_decoder.decode_levels(levels, conform=("pose",))


def test_standing_knees_bend_as_the_grid_says_by_lowering_the_body(bundled_decoder, clips):
    """Knees asked to bend to about 110 degrees where both feet stand: a planted foot cannot
    move, so the body comes down (the stance) and the knees bend over the feet."""
    book = bundled_decoder.codebook
    levels = encode(clips["humanml3d"], book)
    raw = bundled_decoder.decode_levels(levels, conform=False)
    index = sample_indices(len(raw))[:len(levels)]
    standing = np.flatnonzero(physics.contacts(raw)[index].all(axis=1))    # both feet planted
    assert len(standing) >= 10
    knees = [c.id for c in book.categories[:2]]                            # the L/R knee bends
    asked = levels.copy()
    asked[np.ix_(standing, knees)] = 10                                    # "bent to almost 110"
    held = conform_poses(raw, asked, book)
    got = encode(held, book)[standing][:, knees]
    # measured: 43 of 52 knee cells (the rest one level off: where the two legs need different
    # drops, the one needing less gets it); the network's motion has none
    assert (got == 10).mean() >= 0.75, got
    assert (encode(raw, book)[standing][:, knees] == 10).mean() < 0.1
    frames = index[standing]
    np.testing.assert_array_equal(held[frames][:, physics.foot_joints()], raw[frames][:, physics.foot_joints()])
    assert (held[frames, 0, 1] < raw[frames, 0, 1] - 0.05).all()          # the pelvis came down


def test_pchip_is_scipys_monotone_cubic():
    from scipy.interpolate import PchipInterpolator

    from como_core.pose_conform import pchip

    rng = np.random.default_rng(3)
    for knots in (2, 3, 7, 40):
        x = np.cumsum(rng.uniform(0.5, 4.0, knots))
        y = rng.normal(size=(knots, 5))
        y[knots // 2] = y[knots // 2 - 1]                 # a flat stretch: a zero slope there
        t = np.linspace(x[0], x[-1], 301)
        np.testing.assert_allclose(pchip(x, y, t), PchipInterpolator(x, y, axis=0)(t), atol=1e-10)


@pytest.mark.parametrize("name", ["humanml3d", "kick", "spin"])
def test_free_limbs_bend_as_the_grid_says(bundled_decoder, clips, name):
    """A limb whose end is not planted ends up bent as its code says on every step: the solve
    closes each limb exactly (both bones at their lengths, the bend the root-to-end distance
    gives). Putting the bones back one after the other undid the bend: DeepMimic's elbows
    held on a third of the steps."""
    book = bundled_decoder.codebook
    levels = encode(clips[name], book)
    raw = bundled_decoder.decode_levels(levels, conform=False)
    held = conform_poses(raw, levels, book)
    index = sample_indices(len(raw))[:len(levels)]
    planted = physics.contacts(raw)[index]                                  # (S, 4): L/R ankle, foot
    for k, limb in enumerate(limbs(book)):
        free = ~planted[:, [2 * k, 2 * k + 1]].any(axis=1) if k < 2 else np.ones(len(index), bool)
        got = encode(held, book)[:len(levels), limb.category]
        assert (got[free] == levels[free, limb.category]).mean() >= 0.95, (name, k)


def test_the_limb_closure_keeps_bones_and_reach():
    from como_core.pose_rules import Bounds, LimbSet, _keep_limbs

    parts = limbs(TRAJECTORY_CODEBOOK)
    ls = LimbSet.of(parts)
    rng = np.random.default_rng(5)
    s = 40
    p = rng.normal(scale=0.4, size=(3, 30, s))                             # component first
    upper, lower = rng.uniform(0.2, 0.45, (2, len(parts), s))
    lo = rng.uniform(np.abs(upper - lower), upper + lower)
    reach = Bounds(lo, np.minimum(lo + rng.uniform(0, 0.1, lo.shape), upper + lower))
    follower_offset = p[:, ls.follower] - p[:, ls.end][:, ls.carrier]
    _keep_limbs(p, ls, reach, (upper ** 2, lower ** 2))
    length = lambda a, b: np.linalg.norm(p[:, a] - p[:, b], axis=0)      # noqa: E731
    np.testing.assert_allclose(length(ls.mid, ls.root), upper, atol=1e-9)
    np.testing.assert_allclose(length(ls.end, ls.mid), lower, atol=1e-9)
    d = length(ls.end, ls.root)
    assert ((d >= reach.lo - 1e-9) & (d <= reach.hi + 1e-9)).all()
    np.testing.assert_allclose(p[:, ls.follower] - p[:, ls.end][:, ls.carrier], follower_offset, atol=1e-12)
