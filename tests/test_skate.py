"""Feet that stay planted under edits (issue 10, item 7): where the source has a foot on the floor
and the instruction does not move or lift it, the edit's foot slides no faster than the
source's did. Real clips (the shared Bandai samples), the real decoder, the offline interpreter
as `como edit` runs it; the instructions are our own phrasings, in several voices, judged with
the edit benchmark's own contact and speed rule (benchmarks/edits/physics.py)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from benchmarks.edits import physics as judge
from benchmarks.edits.checks import Pair
from como_core.codebook import codebook_named
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.footing import per_swing, released_feet
from como_core.editing.motion.physics import contacts, floor_heights, foot_joints
from como_core.editing.motion.splice import splice
from como_core.editing.plan import JointGoal
from como_core.formats import load_motion
from como_core.models.decoder import load_decoder
from como_core.paths import MODELS
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

CB = codebook_named("trajectory")           # the default decoder's codebook
pytestmark = pytest.mark.usefixtures("one_thread")


@functools.lru_cache(maxsize=1)
def _decoder():
    return load_decoder(MODELS / "decoder")


@pytest.fixture(scope="module")
def clips(shared_data):
    from como_core.canonical import resample_positions
    from como_core.motion import CANONICAL_FPS

    def clip(name):
        motion = load_motion(shared_data / "samples" / f"{name}.bvh")
        return resample_positions(motion.joints, motion.fps, CANONICAL_FPS)
    return {"walk": clip("dataset-1_walk_normal_001"), "raise": clip("dataset-2_raise-up-both-hands_active_001")}


def edit(joints: np.ndarray, instruction: str) -> np.ndarray:
    grid = encode(joints, codebook=CB)
    plan = interpret(instruction, grid, codebook=CB)
    edited = apply_plan(grid, plan, CB)
    return np.asarray(splice("refine", _decoder(), joints[:4 * len(grid)], grid, edited, plan=plan))


def planted_slide(source: np.ndarray, out: np.ndarray) -> float:
    """The edit's foot speed at the source's contacts (mapped onto the edit as the benchmark
    maps them) over the source's: the benchmark's skate ratio on one motion."""
    source = source[:4 * (len(source) // 4)]                 # the edit's whole code steps
    t, k = np.nonzero(judge.contacts(source))
    at = Pair(source, out).frame_map[t]
    return float(judge.foot_speed(out)[at, k].sum() / judge.foot_speed(source)[t, k].sum())


@pytest.mark.parametrize("instruction", [
    "raise the left arm up over the head",                   # plain
    "both arms out sideways pls, wide like a plane",          # chatty
    "right hand down by the hip",                             # terse
])
def test_an_arm_edit_leaves_the_planted_feet_where_they_stand(clips, instruction):
    src = clips["walk"]
    assert planted_slide(src, edit(src, instruction)) <= 1.05


@pytest.mark.parametrize("instruction", [
    "walk crouched low with the knees bent the whole time",
    "he walk with the knees bent, staying low",                 # a non-native speaker
    "crouch walk",                                              # terse
])
def test_a_crouched_walk_keeps_its_stance_feet(clips, instruction):
    src = clips["walk"]
    out = edit(src, instruction)
    assert out[:, 0, 1].mean() < src[:len(out), 0, 1].mean() - 0.05     # the hips went down
    # a crouch puts the swinging foot down where the source lifted it; that goal used to free
    # the stance around it, and the feet slid 3-7x as fast as the source's
    assert planted_slide(src, out) <= 1.5                     # 3.0 before


def test_a_foot_held_on_the_floor_is_not_lifted_nor_freed(clips):
    floor = floor_heights(clips["walk"])                               # an ankle stands ~8 cm up
    ankle = list(foot_joints()).index(SMPL22.index("R_ankle"))
    down = JointGoal("R_ankle", "floor", (2, 3), 0.04, (0.0, floor[ankle] + 0.01, 0.0))
    up = JointGoal("R_ankle", "floor", (2, 3), 0.04, (0.0, 0.3, 0.0))
    moving, placed, lifted = released_feet([down], 24, floor=floor)
    assert not (moving.any() or placed.any() or lifted.any())
    moving, placed, lifted = released_feet([up], 24, floor=floor)
    assert lifted[4:16, 1].all() and placed[8:12, ankle].all() and moving[4:8, ankle].all()


@pytest.mark.parametrize("instruction, knee", [
    ("high-knee march, right leg", "R_knee"),                            # terse
    ("he lift the left knee high each step when he walk", "L_knee"),     # a non-native speaker
    ("knees up high with every step", None),                            # both
])
def test_a_march_lifts_each_swing_and_keeps_each_stance(clips, instruction, knee):
    src = clips["walk"]
    out = edit(src, instruction)
    for k in (knee,) if knee else ("L_knee", "R_knee"):
        j = SMPL22.index(k)
        assert (out[:, j, 1] - src[:len(out), j, 1]).max() >= 0.15, k     # the knee comes up high
    # held up through the whole walk, the foot was carried along at walking speed: 8-21x
    assert planted_slide(src, out) <= 1.1


def test_a_foot_lifted_without_steps_stays_up_through_its_window(clips):
    src = clips["walk"]
    out = edit(src, "get the right foot up off the floor for the last bit")
    end = out[2 * len(out) // 3:, SMPL22.index("R_foot"), 1]
    assert (end > 0.15).mean() >= 0.6                                     # not only on its swings


def test_a_lift_on_each_step_is_one_goal_per_swing(clips):
    src = clips["walk"][:128]
    goal = JointGoal("R_ankle", "floor", (0, 32), 0.08, (0.0, 0.3, 0.0), swings=True)
    pieces = per_swing((goal,), src)
    assert len(pieces) >= 4 and all(g.swings and g.joint == "R_ankle" for g in pieces)
    on = contacts(src, floor=floor_heights(src))[:, list(foot_joints()).index(SMPL22.index("R_ankle"))]
    for g in pieces:                                                       # inside a swing
        assert not on[4 * g.steps[0]:4 * g.steps[1]].any(), g.steps
    assert per_swing((goal,), np.repeat(src[:1], 128, axis=0))[0].steps == (0, 32)   # standing: whole
