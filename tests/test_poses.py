"""Described poses, contacts and spread/close, judged on the output joints (issue 10).

Our own phrasings (not the edit benchmark's), each planned by the offline interpreter, applied,
and synthesized with the default splice (refine) and the bundled decoder on a bundled clip.
Offsets are in the body's heading frame (x: the body's left, y: up, z: forward).
"""

from __future__ import annotations

import numpy as np
import pytest

from como_core.canonical import facing_directions
from como_core.codebook import codebook_named
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.footing import released_feet
from como_core.editing.motion.physics import contacts, floor_heights, foot_float, foot_joints, horizontal_speed
from como_core.editing.motion.reach import goal_points, reach_goals
from como_core.editing.motion.splice import splice
from como_core.editing.plan import EditNotUnderstood, JointGoal
from como_core.formats import load_motion
from como_core.kinematics import bone_lengths
from como_core.models.decoder import load_decoder
from como_core.paths import MODELS, SAMPLES
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

CB = codebook_named("trajectory")
J = SMPL22.index


@pytest.fixture(scope="module")
def decoder():
    return load_decoder(MODELS / "decoder")


@pytest.fixture(scope="module")
def walk():
    return load_motion(SAMPLES / "deepmimic_walk.txt").joints


@pytest.fixture(scope="module")
def standing():
    """A person standing still for 4 s: the HumanML3D sample's first pose, held."""
    return np.repeat(load_motion(SAMPLES / "humanml3d_012314.npy").joints[:1], 80, axis=0)


@pytest.fixture(scope="module")
def sample():
    """The HumanML3D sample: walking a few steps, turning, raising the arms."""
    return load_motion(SAMPLES / "humanml3d_012314.npy").joints


def edit(joints, instruction, decoder):
    grid = encode(joints, codebook=CB)
    plan = interpret(instruction, grid, codebook=CB)
    edited = apply_plan(grid, plan, CB)
    out = splice("refine", decoder, joints, grid, edited, plan=plan)
    return plan, out, joints[:len(out)]


def offset(joints, joint, ref, axis):
    """(T,) joint − ref along a heading axis (0 left, 1 up, 2 forward)."""
    fwd = facing_directions(joints)
    left = np.stack([fwd[:, 2], np.zeros(len(fwd)), -fwd[:, 0]], axis=-1)
    basis = (left, np.broadcast_to([0.0, 1.0, 0.0], fwd.shape), fwd)[axis]
    d = joints[:, J(joint)] - (joints[:, [J(n) for n in ("spine1", "spine2", "spine3")]].mean(1)
                               if ref == "torso" else joints[:, J(ref)])
    return (d * basis).sum(-1)


def test_arms_out_in_front_at_shoulder_height(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "hold both arms straight out in front", decoder)
    assert "parts: left arm, right arm, left hand, right hand" in plan.describe()
    for side in "LR":
        assert (offset(out, f"{side}_wrist", "torso", 2) >= 0.35).mean() >= 0.8
        assert (np.abs(offset(out, f"{side}_wrist", f"{side}_shoulder", 1)) <= 0.2).mean() >= 0.8
    # the legs and the walk are the source's
    legs = [J(n) for n in ("L_knee", "R_knee", "L_ankle", "R_ankle")]
    assert np.abs(out[:, legs] - walk[:len(out), legs]).max() < 0.02


def test_hands_behind_the_back(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "clasp the hands behind the back", decoder)
    for side in "LR":
        assert (offset(out, f"{side}_wrist", "pelvis", 2) <= -0.05).mean() >= 0.8


def test_stand_on_the_left_leg_lifts_the_right_foot_and_keeps_the_left(standing, decoder, one_thread):
    plan, out, src = edit(standing, "stand on the left leg", decoder)
    floor = floor_heights(src)
    feet = list(foot_joints())
    lifted = out[:, J("R_ankle"), 1] - floor[feet.index(J("R_ankle"))]
    assert (lifted >= 0.15).mean() >= 0.7
    # the standing foot stays where the source has it on the floor
    at = contacts(src)[:, feet.index(J("L_ankle"))]
    rise = out[at, J("L_ankle"), 1] - src[at, J("L_ankle"), 1]
    assert at.any() and np.percentile(np.abs(rise), 95) <= 0.02


def test_feet_wide_apart_stay_on_the_floor(standing, decoder, one_thread):
    plan, out, src = edit(standing, "stand with the feet wide apart", decoder)
    apart = np.linalg.norm(out[:, J("L_ankle")] - out[:, J("R_ankle")], axis=-1)
    assert (apart >= 0.5).mean() >= 0.8
    # on the floor where the source stands (not lifted, not under it)
    assert np.percentile(foot_float(src, out), 95) <= 0.02 and out[..., 1].min() >= -0.01


def test_hands_closer_to_each_other(sample, decoder, one_thread):
    plan, out, src = edit(sample, "bring the hands closer to each other", decoder)
    gap = lambda j: np.linalg.norm(j[:, J("L_wrist")] - j[:, J("R_wrist")], axis=-1).mean()  # noqa: E731
    assert gap(out) <= gap(src) - 0.15


def test_hand_on_the_opposite_shoulder(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "rest the right hand on the left shoulder", decoder)
    near = np.linalg.norm(out[:, J("R_wrist")] - out[:, J("L_shoulder")], axis=-1)
    assert (near <= 0.12).mean() >= 0.8


@pytest.mark.parametrize("instruction", ["do a backflip", "raise the left hand like a flamingo"])
def test_what_is_no_pose_is_refused(walk, instruction):
    grid = encode(walk, codebook=CB)
    with pytest.raises(EditNotUnderstood):
        interpret(instruction, grid, codebook=CB)


def test_reach_puts_a_wrist_on_its_goal_and_keeps_the_bones(walk):
    goal = JointGoal("R_wrist", "R_shoulder", (2, 8), 0.1, (-0.6, 0.0, 0.0))
    out = reach_goals(walk, [goal], np.ones(22, bool), CB)
    frames = slice(8, 32)                                    # code steps 2-8, away from the ease
    target = goal_points(out, goal)[frames]
    reach = np.linalg.norm(out[frames, J("R_wrist")] - target, axis=-1)
    arm = np.linalg.norm(out[:, J("R_shoulder")] - out[:, J("R_wrist")], axis=-1)
    assert (reach <= 0.6 - arm[frames] + 1e-3).all()        # as far out as the arm reaches
    np.testing.assert_allclose(bone_lengths(out, SMPL22.parents), bone_lengths(walk, SMPL22.parents),
                               atol=1e-6)
    untouched = [J(n) for n in SMPL22.joints if n not in ("R_elbow", "R_wrist")]
    assert np.array_equal(out[:, untouched], walk[:, untouched].astype(np.float64))


def test_feet_a_goal_places_are_released_from_the_lock():
    goals = [JointGoal("L_ankle", "R_ankle", (1, 3), 0.1, (0.6, 0, 0)),
             JointGoal("R_ankle", "floor", (4, 5), 0.1, (0, 0.3, 0)),
             JointGoal("L_wrist", "head", (0, 5), 0.1)]
    moving, placed, lifted = released_feet(goals, 24)
    left = list(foot_joints()).index(J("L_ankle"))
    assert placed[4:12, left].all() and not placed[:4, left].any() and not placed[12:, left].any()
    assert moving[:4, left].all() and moving[12:16, left].all() and not moving[4:12, left].any()
    right = list(foot_joints()).index(J("R_ankle"))
    assert placed[4:12, right].all()                            # the target foot moves too
    assert lifted[12:, 1].all() and not lifted[:12].any() and not lifted[:, 0].any()


# -- said the way users say them (round 3): chat shorthand, filler, slang, a reason after the
# edit ("like he's shocked"), wordings of the thesaurus table (vocabulary.SYNONYMS), and the
# feet of a walk set apart. Our own phrasings, not the edit benchmark's.

def gap(j, a, b):
    return np.linalg.norm(j[:, J(a)] - j[:, J(b)], axis=-1)


def test_arms_out_front_with_filler(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "um, ok so could u stick both arms out front", decoder)
    assert "pose: arms out in front" in plan.describe()
    for side in "LR":
        assert (offset(out, f"{side}_wrist", f"{side}_shoulder", 2) >= 0.4).mean() >= 0.8


def test_hands_in_the_pockets(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "shove his hands in his pockets", decoder)
    for side in "LR":
        assert (gap(out, f"{side}_wrist", f"{side}_hip") <= 0.18).mean() >= 0.7


def test_a_reason_after_a_contact_is_set_aside(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "left hand over his mouth, as if he can't believe it", decoder)
    assert "a reason or a mood" in plan.describe()
    assert (gap(out, "L_wrist", "head") <= 0.2).mean() >= 0.7


def test_slang_for_the_head_and_the_ears(walk, decoder, one_thread):
    plan, out, _ = edit(walk, "cover ur ears w both hands", decoder)
    for side in "LR":
        assert (gap(out, f"{side}_wrist", "head") <= 0.18).mean() >= 0.7
        # beside the head, on the hand's own side (x: the body's left)
        sign = 1 if side == "L" else -1
        assert (sign * offset(out, f"{side}_wrist", "head", 0) >= 0.03).mean() >= 0.7


def test_a_wider_stance_from_a_narrow_one_is_a_wide_stance(standing, decoder, one_thread):
    plan, out, src = edit(standing, "give him a wider stance", decoder)
    assert (gap(out, "L_ankle", "R_ankle") >= 0.45).mean() >= 0.8


def test_feet_apart_keep_the_walks_stride_and_its_contacts(walk, decoder, one_thread):
    plan, out, src = edit(walk, "walk with the feet set wide apart", decoder)
    # sideways apart, the stride along the walk the source's
    side = np.abs(offset(out, "L_ankle", "R_ankle", 0))
    assert np.median(side) >= 0.45
    stride = np.abs(offset(out, "L_ankle", "R_ankle", 2)) - np.abs(offset(src, "L_ankle", "R_ankle", 2))
    assert np.abs(np.median(stride)) <= 0.08
    # the feet do not slide where the source's stand (speed at the source's contacts)
    c = contacts(src)
    f = foot_joints()
    assert c.any()
    assert horizontal_speed(out[:, f])[c].mean() <= 1.3 * horizontal_speed(src[:, f])[c].mean()


@pytest.mark.parametrize("instruction", ["raise the right arm gracefully",
                                         "hands on the hips like he's holding a sword"])
def test_what_it_cannot_use_still_refuses(walk, instruction):
    with pytest.raises(EditNotUnderstood):
        interpret(instruction, encode(walk, codebook=CB), codebook=CB)
