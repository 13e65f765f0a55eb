"""Raise/lower, bend and degree edits in words of our own (terse, chatty, with filler and slang),
judged on the edited motion's joints: the real interpreter, the bundled decoder, the HumanML3D
sample's walk, the refine splice."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion import physics
from como_core.editing.plan import EditNotUnderstood, MeasureGoal
from como_core.skeleton import SMPL22

from support import refined_edit

CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")


def _edited(decoder, walk, instruction):
    return refined_edit(decoder, walk, instruction, CB)


def _angle(x, joint):
    m = SMPL22.index(joint)
    a, e = SMPL22.parents[m], next(c for c, p in enumerate(SMPL22.parents) if p == m)
    u, v = x[:, a] - x[:, m], x[:, e] - x[:, m]
    cos = (u * v).sum(-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def _lean(x):
    v = x[:, SMPL22.index("neck")] - x[:, 0]
    return np.degrees(np.arccos(v[:, 1] / np.linalg.norm(v, axis=-1)))


def _grounded(src, out):
    assert np.percentile(physics.foot_float(src, out), 95) <= 0.02
    assert physics.penetration(out) >= -0.01


def test_straightened_knees_stay_straight_on_their_feet(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "could ya straighten ur knees, pls")
    for knee in ("L_knee", "R_knee"):
        # the foot lock kept them (in double support the leg further from the hip stays bent)
        assert (_angle(src, knee) >= 160).mean() <= 0.2, knee
        assert (_angle(out, knee) >= 160).mean() >= 0.5, knee
        assert _angle(out, knee).mean() >= _angle(src, knee).mean() + 10, knee
    _grounded(src, out)


def test_dont_bend_the_knees_straightens_them(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "legs stiff, dont bend the knees")
    assert any("'dont bend' (direction: straighten)" in line for line in plan.summary)
    for knee in ("L_knee", "R_knee"):
        assert (_angle(out, knee) >= 155).mean() >= (_angle(src, knee) >= 155).mean() + 0.3


def test_a_crouch_lowers_the_pelvis_with_the_feet_on_the_floor(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "crouch down low for the first second")
    frames = slice(0, 20)
    assert out[frames, 0, 1].mean() - src[frames, 0, 1].mean() <= -0.15
    assert (_angle(out[frames], "L_knee") <= 120).mean() >= 0.6
    _grounded(src, out)


def test_bending_at_the_waist_leans_the_trunk(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "bend him forward at the waist")
    assert plan.parts == ("head", "torso")
    assert _lean(out).mean() >= _lean(src).mean() + 15
    _grounded(src, out)


def test_a_hand_to_shoulder_height_in_slang(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk, "put the left mitt up to shoulder height")
    rise = out[:, SMPL22.index("L_wrist"), 1] - out[:, SMPL22.index("L_shoulder"), 1]
    assert (np.abs(rise) <= 0.15).mean() >= 0.7
    right = SMPL22.index("R_wrist")
    assert np.abs(out[:, right, 1] - src[:, right, 1]).max() <= 0.02      # the other hand stays


def test_an_elbow_at_a_right_angle(bundled_decoder, trajectory_walk):
    plan, src, out = _edited(bundled_decoder, trajectory_walk,
                             "keep the right elbow bent at a right angle")
    angle = _angle(out, "R_elbow")
    assert ((angle >= 75) & (angle <= 105)).mean() >= 0.7


def test_a_bit_higher_is_a_small_lift_not_a_level(trajectory_walk):
    joints, grid = trajectory_walk
    plan = interpret("left hand a tad higher", grid, codebook=CB)
    assert not [op for op in plan.operations if op.name == "shift_levels"]       # no 30 cm band
    assert all(isinstance(g, MeasureGoal) and g.direction == 1 and g.margin <= 0.15
               for g in plan.goals)


@pytest.mark.parametrize("instruction", ["a shallower bow", "the bow is too deep", "don't bow so deep"])
def test_less_of_a_bow_leans_back_from_the_source(trajectory_walk, instruction):
    joints, grid = trajectory_walk
    (goal,) = interpret(instruction, grid, codebook=CB).goals
    assert isinstance(goal, MeasureGoal) and goal.direction == -1


def test_too_at_the_end_is_also_not_less(trajectory_walk):
    joints, grid = trajectory_walk
    plan = interpret("raise the left hand too", grid, codebook=CB)
    assert not any("less" in line for line in plan.summary)


@pytest.mark.parametrize("instruction, word", [
    ("bend the left elbow at a right angle like a windmill", "windmill"),
    ("raise the left knee to shoulder height", "where a hand goes"),
])
def test_what_it_cannot_use_it_names(trajectory_walk, instruction, word):
    joints, grid = trajectory_walk
    with pytest.raises(EditNotUnderstood, match=word):
        interpret(instruction, grid, codebook=CB)


def _arm_activity(x):
    """Mean speed of both wrists relative to the pelvis (m per frame)."""
    w = x[:, [SMPL22.index("L_wrist"), SMPL22.index("R_wrist")]] - x[:, :1]
    return np.linalg.norm(np.diff(w, axis=0), axis=-1).mean()


def test_a_bigger_sweeping_swing_aimed_at_something_far(bundled_decoder, trajectory_walk):
    # "sweeping" is the swing; a cab hailed is where the gesture goes, not a thing held
    plan, src, out = _edited(bundled_decoder, trajectory_walk,
                             "bigger arm swings pls, big sweeping arms like she's hailing a cab")
    assert any("(a reason or a mood" in line for line in plan.summary)
    assert _arm_activity(out) >= 1.25 * _arm_activity(src)
    _grounded(src, out)


def test_a_remark_that_the_source_overdoes_it_agrees_with_the_edit(bundled_decoder, trajectory_walk):
    # "..., she's swinging them far too much": less swing, read beside "arms down", not against it
    plan, src, out = _edited(bundled_decoder, trajectory_walk,
                             "arms down at the sides, she's swinging them far too much")
    assert _arm_activity(out) <= 0.7 * _arm_activity(src)
    wrists = [SMPL22.index("L_wrist"), SMPL22.index("R_wrist")]
    shoulders = [SMPL22.index("L_shoulder"), SMPL22.index("R_shoulder")]
    assert ((out[:, wrists, 1] - out[:, shoulders, 1]) <= -0.35).mean() >= 0.9
    _grounded(src, out)


def test_strength_words_speed_up_at_most_twice(bundled_decoder, trajectory_walk):
    # "way faster, really hurry" is at most twice the pace; a stated "3 times" is taken as said
    joints, _ = trajectory_walk
    for instruction, ratio in (("walk way faster, really hurry", 0.5), ("walk 3 times faster", 1 / 3)):
        plan, src, out = _edited(bundled_decoder, trajectory_walk, instruction)
        assert abs(len(out) / len(joints) - ratio) <= 0.05, instruction
        path = np.linalg.norm(np.diff(out[:, 0, [0, 2]], axis=0), axis=-1).sum()
        source_path = np.linalg.norm(np.diff(joints[:, 0, [0, 2]], axis=0), axis=-1).sum()
        assert path >= 0.85 * source_path, instruction          # the same walk, in less time


def test_swapped_arms_play_the_source_mirrored(bundled_decoder, trajectory_walk):
    # the arms are placed on the mirror before refinement (reach.place_mirrored), not left to
    # its few steps: each wrist and elbow, from the pelvis in the heading frame, is the mirror's
    from como_core.editing.motion.reach import heading_basis
    from como_core.skeleton import mirror_joints

    plan, src, out = _edited(bundled_decoder, trajectory_walk, "mirror the whole clip left to right, pls")
    assert any(getattr(g, "mirror", False) for g in plan.goals)
    arms = [SMPL22.index(n) for n in ("L_elbow", "R_elbow", "L_wrist", "R_wrist")]

    def local(x):
        return np.einsum("tkd,tjd->tjk", heading_basis(x, SMPL22), x[:, arms] - x[:, :1])

    gap = np.linalg.norm(local(out) - local(mirror_joints(src)), axis=-1)[8:-8]   # past the eases
    assert gap.mean() <= 0.03 and np.percentile(gap, 95) <= 0.06
    assert physics.penetration(out) >= -0.01
