"""Speed, stop, pause and mood instructions, read by the offline interpreter (word tables only)
and judged on the output joints: the root's speed, the feet's slide at their contacts, the path.
Real decoder, a real clip (the HumanML3D sample's walk)."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.grid import ops
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion import physics
from como_core.editing.motion.retime import retime
from como_core.editing.motion.splice import splice

CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")


def _edit(decoder, joints, grid, instruction):
    plan = interpret(instruction, grid, codebook=CB, wait=False)
    assert not any("meaning matcher" in line for line in plan.summary), plan.summary
    edited = ops.apply_plan(grid, plan, CB)
    return plan, edited, splice("refine", decoder, joints, grid, edited, plan=plan)


def _contact_slide(source, grid, edited, out):
    """Mean per-frame horizontal slide (m) of the foot joints at their contacts: the source's at
    its own contacts, the edit's at the same contacts played on the edit's clock."""
    feet = physics.foot_joints()
    floor = physics.floor_heights(source)
    src = physics.horizontal_speed(source[:, feet])[physics.contacts(source, floor=floor)]
    rt = retime(source, grid, edited, CB)
    on = physics.contacts(rt.joints, floor=floor, pace=rt.pace)
    return src.mean(), physics.horizontal_speed(out[:, feet])[on].mean()


def test_twice_as_fast_walks_the_same_path_at_twice_the_speed_without_skating(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid, "walk twice as fast")
    assert len(edited) == round(len(grid) / 2) and len(out) == 4 * len(edited)
    assert "trajectory" in plan.parts
    before, after = physics.root_speed(joints).mean(), physics.root_speed(out).mean()
    assert 1.7 * before <= after <= 2.3 * before, (before, after)
    path = np.linalg.norm((joints[-1, 0] - joints[0, 0])[[0, 2]])
    assert abs(np.linalg.norm((out[-1, 0] - out[0, 0])[[0, 2]]) - path) <= 0.1 * path
    # a contact's slide per frame is held to the source's, but a stance squeezed into half the
    # frames starts and ends with its foot already moving (docs/EDITING.md, limits)
    src, edit = _contact_slide(joints, grid, edited, out)
    assert edit <= 2.0 * src, (src, edit)
    assert physics.penetration(out) >= -0.01


def test_slower_at_the_end_keeps_the_start_and_slows_the_root_there(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid, "walk more slowly at the end")
    L, a = len(grid), len(grid) - round(len(grid) / 3)
    assert len(edited) > L
    np.testing.assert_allclose(out[:4 * a - 8], joints[:4 * a - 8], atol=1e-4)   # untouched
    before = physics.root_speed(joints)[4 * a:].mean()
    after = physics.root_speed(out)[4 * a:].mean()
    assert after <= 0.7 * before, (before, after)
    src, edit = _contact_slide(joints, grid, edited, out)
    assert edit <= 1.2 * src, (src, edit)


def test_halt_in_the_middle_stops_the_root_and_plants_the_feet(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    _, _, out = _edit(bundled_decoder, joints, grid, "halt in the middle")
    L = len(grid)
    stop = slice(4 * (L // 3) + 8, 4 * (L - L // 3) - 1)      # (the last frame sees the walk go on)
    assert physics.root_speed(joints)[stop].mean() > 0.4                  # it was walking there
    assert physics.root_speed(out)[stop].max() < 0.2
    feet = physics.horizontal_speed(out[stop][:, physics.foot_joints()])
    assert np.percentile(feet, 90) < 0.15


def test_a_pause_in_the_middle_stands_still_inside_the_middle(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid, "pause for one second in the middle")
    assert len(edited) == len(grid) + 5
    start = next(op.args["start"] for op in plan.operations if op.name == "insert_steps")
    L = len(grid)
    assert L // 3 < start < L - L // 3                     # halfway into the middle, not at its edge
    still = physics.root_speed(out)[4 * start + 4:4 * (start + 5) - 2]
    assert still.max() < 0.2, still.max()


def test_a_mood_keeps_the_path_and_names_no_trajectory(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid, "tired")
    assert "trajectory" not in plan.parts and len(edited) > len(grid)       # slower, same path
    np.testing.assert_allclose(out[-1, 0, [0, 2]] - out[0, 0, [0, 2]],
                               joints[-1, 0, [0, 2]] - joints[0, 0, [0, 2]], atol=0.05)
    assert physics.root_speed(out).mean() < 0.85 * physics.root_speed(joints).mean()
