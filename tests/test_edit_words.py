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


# -- phrasings a user writes around the same edits (our own, in other styles than the cases) ----

def _sample(shared_data, name: str) -> np.ndarray:
    """A shared Bandai sample as `como edit` reads it: canonical joints at 20 fps."""
    from como_core.canonical import resample_positions
    from como_core.motion import CANONICAL_FPS

    motion = load_motion(shared_data / "samples" / f"{name}.bvh")
    return resample_positions(motion.joints, motion.fps, CANONICAL_FPS)


def _up(joints: np.ndarray, side: str) -> np.ndarray:
    """The frames where the side's hand is above its shoulder (a wave, a raise)."""
    return height_over_shoulder(joints, side) > 0.0


@pytest.mark.parametrize("instruction", ["get rid of the wave pls", "could you drop the waving",
                                         "he shouldn't wave"])
def test_a_wave_taken_away_in_other_words(shared_data, instruction):
    source = _sample(shared_data, "dataset-2_wave-left-hand_normal_001")
    plan, out = edit(source, instruction)
    assert not any(line.startswith("  - wave (") for line in plan.describe().splitlines())   # not added
    n = min(len(out), len(source))
    waving = _up(source[:n], "L")
    assert waving.mean() > 0.3                                          # the premise
    assert (height_over_shoulder(out[:n], "L")[waving] < -0.1).mean() > 0.8


def test_switching_to_the_named_hand_swaps_the_wave(shared_data):
    source = _sample(shared_data, "dataset-2_wave-left-hand_normal_001")
    plan, out = edit(source, "switch to the right hand")
    n = min(len(out), len(source))
    arm = [J[x] for x in ("R_shoulder", "R_elbow", "R_wrist")]
    assert np.linalg.norm(body(out[:n])[:, arm] - mirrored(source[:n])[:, arm], axis=-1).mean() < 0.12
    assert (height_over_shoulder(out[:n], "L")[_up(source[:n], "L")] < -0.1).mean() > 0.8


def test_i_only_want_the_right_arm_going_up(shared_data):
    source = _sample(shared_data, "dataset-2_raise-up-both-hands_active_001")
    plan, out = edit(source, "I only want the right arm going up")
    n = min(len(out), len(source))
    raised = _up(source[:n], "L") & _up(source[:n], "R")
    assert raised.mean() > 0.2                                          # the premise
    right = [J[x] for x in ("R_elbow", "R_wrist")]
    held = np.linalg.norm(body(out[:n])[:, right] - body(source[:n])[:, right], axis=-1)[raised]
    assert held.mean() < 0.03           # held (in the heading frame, which turns a little with the
    assert (height_over_shoulder(out[:n], "L")[raised] < -0.2).mean() > 0.8    # shoulders)


def _feet(joints: np.ndarray) -> np.ndarray:
    """(T, 2) the lowest of each foot's ankle and toe joints above the floor."""
    return np.stack([joints[:, [J[f"{s}_ankle"], J[f"{s}_foot"]], 1].min(axis=1) for s in "LR"], axis=1)


def test_a_quick_hop_leaves_the_floor_at_the_start(shared_data):
    source = _sample(shared_data, "dataset-1_walk_normal_001")
    plan, out = edit(source, "put in a quick hop at the start")
    assert "trajectory" not in plan.parts                               # a manner, not a speed
    first = out[:len(out) // 3]
    airborne = (_feet(first) >= 0.08).all(axis=1)
    assert max((len(r) for r in "".join("x" if a else " " for a in airborne).split()), default=0) >= 3


@pytest.mark.parametrize("instruction, side", [("take the kick out, leave the rest alone", None),
                                               ("use his other leg", "L")])
def test_a_kick_taken_out_or_given_to_the_other_leg(shared_data, instruction, side):
    source = _sample(shared_data, "dataset-1_kick_normal_001")
    kicking = np.argmax(_feet(source).max(axis=0))                     # the leg that kicks
    assert (_feet(source)[:, kicking] > 0.3).mean() > 0.05              # the premise: 3 kicks
    plan, out = edit(source, instruction)
    up = _feet(out) > 0.3                                               # (T, 2) a foot up high
    if side is None:
        assert up.mean(axis=0).max() < 0.02                             # no foot kicks any more
    else:
        assert "LR"[kicking] != side and up[:, "LR".index(side)].mean() > 0.05
        assert up[:, kicking].mean() < 0.02


@pytest.mark.parametrize("instruction, word", [("keep the rest", "missing what to change"),
                                               ("just make it better", "'better'"),
                                               ("undo", "not understood: .undo."),
                                               ("raise the left hand like a flamingo", "'flamingo'"),
                                               ("take off his hat", "'hat'")])
def test_words_that_ask_for_no_motion_edit_are_refused(instruction, word):
    from como_core.editing.plan import EditNotUnderstood

    grid = encode(load_motion(SAMPLES / "humanml3d_012314.npy").joints, codebook=CB)
    with pytest.raises(EditNotUnderstood, match=word):
        interpret(instruction, grid, codebook=CB)


def test_filler_words_read_around_the_edit():
    """"just" says "only" before a side, and nothing before a verb; "w/", "pls" and "keep the
    rest" carry no edit of their own."""
    grid = encode(load_motion(SAMPLES / "humanml3d_012314.npy").joints, codebook=CB)
    plan = interpret("add a wave w/ the right mitt at the end pls, keep the rest", grid, codebook=CB)
    assert set(plan.parts) == {"right arm", "right hand"}
    plan = interpret("could you just raise the left hand at the end", grid, codebook=CB)
    assert "(only)" not in plan.summary[0] and set(plan.parts) == {"left arm", "left hand"}
