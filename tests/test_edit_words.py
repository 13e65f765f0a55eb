"""Modifier words on output joints: substitution ("instead", "the other hand", "switch hands")
swaps the limbs, restriction ("only", "but not") holds the named side and rests the other, "not
as much" turns a degree down, a bow bends at the hips. Real decoder and interpreter on the
bundled HumanML3D walk; a raised hand is made by a first edit, as a user stacks edits. The
phrasings are our own (none is a case of benchmarks/edits)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.splice import splice
from como_core.editing.plan import MeasureGoal, PoseGoal
from como_core.formats import load_motion
from como_core.models.decoder import load_decoder
from como_core.paths import MODELS, SAMPLES
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

CB = codebook_named("trajectory")           # the default decoder's codebook
pytestmark = pytest.mark.usefixtures("one_thread")
J = {n: i for i, n in enumerate(SMPL22.joints)}


@functools.lru_cache(maxsize=1)
def _decoder():
    return load_decoder(MODELS / "decoder")


def edit(joints: np.ndarray, instruction: str):
    """(plan, refined joints) of one instruction, as `como edit` runs it."""
    grid = encode(joints, codebook=CB)
    plan = interpret(instruction, grid, codebook=CB)
    edited = apply_plan(grid, plan, CB)
    out = splice("refine", _decoder(), joints[:4 * len(grid)], grid, edited, plan=plan)
    return plan, np.asarray(out)


def body(joints: np.ndarray) -> np.ndarray:
    """(T, J, 3) joints relative to the pelvis in each frame's heading frame (x left, z forward)."""
    from como_core.canonical import facing_directions

    fwd = facing_directions(joints)
    left = np.stack([fwd[:, 2], np.zeros(len(fwd)), -fwd[:, 0]], axis=-1)
    rel = joints - joints[:, :1]
    return np.stack([(rel * left[:, None]).sum(-1), rel[..., 1], (rel * fwd[:, None]).sum(-1)], -1)


def height_over_shoulder(joints: np.ndarray, side: str) -> np.ndarray:
    return joints[:, J[f"{side}_wrist"], 1] - joints[:, J[f"{side}_shoulder"], 1]


@functools.lru_cache(maxsize=1)
def _left_raised() -> np.ndarray:
    joints = load_motion(SAMPLES / "humanml3d_012314.npy").joints
    _, out = edit(joints, "keep the left hand above the head")
    assert (height_over_shoulder(out, "L") > 0.1).mean() > 0.7         # the premise
    return out


@functools.lru_cache(maxsize=1)
def _both_raised() -> np.ndarray:
    _, out = edit(_left_raised(), "keep the right hand above the head too")
    assert (height_over_shoulder(out, "R") > 0.1).mean() > 0.7
    return out


def mirrored(joints: np.ndarray) -> np.ndarray:
    return body(joints)[:, list(SMPL22.mirror)] * np.array([-1.0, 1.0, 1.0])


@pytest.mark.parametrize("instruction", ["use the right hand instead", "switch hands",
                                         "do it with the opposite arm"])
def test_a_substitution_swaps_the_arms(instruction):
    source = _left_raised()
    plan, out = edit(source, instruction)
    assert {"left arm", "right arm"} <= set(plan.parts)
    assert sum(isinstance(g, PoseGoal) and g.mirror for g in plan.goals) == 2
    arm = [J[n] for n in ("R_shoulder", "R_elbow", "R_wrist")]
    n = min(len(out), len(source))
    # the right arm plays the left arm's motion, mirrored, within 12 cm on average (the benchmark's
    # mirror_of bound)
    assert np.linalg.norm(body(out[:n])[:, arm] - mirrored(source[:n])[:, arm], axis=-1).mean() < 0.12
    assert (height_over_shoulder(out, "R") > 0.1).mean() > 0.7         # now the right is up
    assert (height_over_shoulder(out, "L") < -0.15).mean() > 0.7       # and the left rests


@pytest.mark.parametrize("instruction", ["only the left hand goes up",
                                         "raise the left arm but not the right"])
def test_a_restriction_keeps_the_named_side_and_rests_the_other(instruction):
    source = _both_raised()
    plan, out = edit(source, instruction)
    assert "left arm" not in plan.parts                                # held as it was
    left = [J[n] for n in ("L_elbow", "L_wrist")]
    n = min(len(out), len(source))
    moved = np.linalg.norm((out[:n, left] - out[:n, :1]) - (source[:n, left] - source[:n, :1]), axis=-1)
    assert moved.mean() < 0.01
    assert (height_over_shoulder(out, "R") < -0.15).mean() > 0.7       # the right hand came down


def angle(joints: np.ndarray, a: str, b: str, c: str) -> np.ndarray:
    u, v = joints[:, J[a]] - joints[:, J[b]], joints[:, J[c]] - joints[:, J[b]]
    cos = (u * v).sum(-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_not_as_much_is_a_degree_turned_down():
    joints = load_motion(SAMPLES / "humanml3d_012314.npy").joints
    plan = interpret("don't bend the knees so much", encode(joints, codebook=CB), codebook=CB)
    assert any("(less)" in line for line in plan.summary)              # a degree, not a removal
    assert not any(line.startswith("stop") for line in plan.summary)
    knees = {g.category: g.direction for g in plan.goals if isinstance(g, MeasureGoal)}
    assert knees == {CB.categories[i].id: 1 for i in range(2)}          # both knee angles open up


def test_a_comparative_bend_moves_the_angle_itself():
    joints = load_motion(SAMPLES / "humanml3d_012314.npy").joints
    plan, out = edit(joints, "bend the knees a bit further")
    n = min(len(out), len(joints))
    for side in "LR":
        knee = (f"{side}_hip", f"{side}_knee", f"{side}_ankle")
        assert angle(out[:n], *knee).mean() < angle(joints[:n], *knee).mean() - 5


def test_a_bow_bends_the_trunk_past_thirty_degrees():
    joints = load_motion(SAMPLES / "humanml3d_012314.npy").joints
    plan, out = edit(joints, "bend over at the end")
    s, e = (4 * plan.window[0], 4 * plan.window[1])
    trunk = out[s:e, J["neck"]] - out[s:e, J["pelvis"]]
    lean = np.degrees(np.arccos(trunk[:, 1] / np.linalg.norm(trunk, axis=-1)))
    assert np.median(lean) > 30
    feet = [J[n] for n in ("L_ankle", "R_ankle")]
    assert np.abs(out[s:e, feet, 1] - joints[s:e, feet, 1]).max() < 0.05   # the feet stay


def test_a_pose_goal_round_trips_and_bad_fields_are_named():
    from como_core.editing.plan import goal_from_json, goal_to_json

    goal = PoseGoal(("left arm", "left hand"), (2, 9), hold_step=1)
    assert goal_from_json(goal_to_json(goal)) == goal
    with pytest.raises(ValueError, match="field 'parts': unknown body part 'tail'"):
        goal_from_json({**goal_to_json(goal), "parts": ["tail"]})
    with pytest.raises(ValueError, match="field 'parts' must hold names"):
        goal_from_json({**goal_to_json(goal), "parts": [1]})


@pytest.mark.parametrize("instruction, thing", [("kick the ball", "ball"), ("sit on a chair", "chair"),
                                                ("carry a bag in the left hand", "bag")])
def test_a_thing_outside_the_motion_is_not_explained_away(instruction, thing):
    from como_core.editing.plan import EditNotUnderstood

    grid = encode(load_motion(SAMPLES / "humanml3d_012314.npy").joints, codebook=CB)
    with pytest.raises(EditNotUnderstood, match=rf"not understood: .*'{thing}'"):
        interpret(instruction, grid, codebook=CB)
    assert interpret("kick forward", grid, codebook=CB).parts        # the action alone is fine
