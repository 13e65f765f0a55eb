"""Speed, stop, anchored and style instructions in wordings of our own that the interpreter's
exemplars do not hold (chatty, with filler, a reason tacked on), judged on the output joints:
the pace, the root's speed, the trunk's lean, the pelvis's height, the feet at their contacts.
Real decoder and clips (the HumanML3D sample's walk, a Bandai wave of the shared samples)."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.grid import ops
from como_core.editing.interpret import detectors as D
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion import physics
from como_core.editing.motion.splice import splice
from como_core.editing.plan import RootGoal
from como_core.formats import load_motion
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")
J = {name: i for i, name in enumerate(SMPL22.joints)}


def _edit(decoder, joints, grid, instruction):
    plan = interpret(instruction, grid, codebook=CB)
    edited = ops.apply_plan(grid, plan, CB)
    return plan, edited, splice("refine", decoder, joints, grid, edited, plan=plan)


def _posed(joints):
    """(T, 21, 3) the joints about the pelvis."""
    return joints[:, 1:] - joints[:, :1]


def _activity(joints) -> float:
    """Mean speed of the joints about the pelvis, m/s."""
    return float(np.linalg.norm(np.diff(_posed(joints), axis=0), axis=-1).mean() * 20)


def _lean(joints) -> np.ndarray:
    """(T,) degrees between the trunk (pelvis -> neck) and the vertical."""
    t = joints[:, J["neck"]] - joints[:, J["pelvis"]]
    return np.degrees(np.arccos(t[:, 1] / np.linalg.norm(t, axis=-1)))


def ops_named(plan, name):
    return [op for op in plan.operations if op.name == name]


def _path(joints) -> float:
    return float(np.linalg.norm((joints[-1, 0] - joints[0, 0])[[0, 2]]))


def test_pick_up_the_pace_walks_the_same_path_faster(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, _, out = _edit(bundled_decoder, joints, grid, "could you pick up the pace a bit")
    assert "trajectory" in plan.parts and len(out) < 0.85 * len(joints)
    assert physics.root_speed(out).mean() >= 1.15 * physics.root_speed(joints).mean()
    assert abs(_path(out) - _path(joints)) <= 0.1 * _path(joints)


def test_a_stop_after_a_speed_up_stops_the_shorter_clip_at_its_end(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid,
                              "walk twice as fast then come to a complete stop at the end")
    (stop,) = [g for g in plan.goals if isinstance(g, RootGoal)]
    assert len(edited) == round(len(grid) / 2) and stop.steps[1] == len(edited)  # not past it
    frames = slice(4 * stop.steps[0] + 6, 4 * stop.steps[1] - 1)
    assert physics.root_speed(out)[frames].max() < 0.2


def test_a_tired_old_man_stoops_and_moves_less(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    _, _, out = _edit(bundled_decoder, joints, grid, "make him walk like a tired old man pls")
    assert _activity(out) <= 0.85 * _activity(joints)
    assert _lean(out).mean() >= _lean(joints).mean() + 6


def test_sneaking_lowers_the_pelvis_without_lifting_the_feet(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    _, _, out = _edit(bundled_decoder, joints, grid, "sneak along quietly so nobody hears him")
    assert out[:, 0, 1].mean() <= joints[:, 0, 1].mean() - 0.03
    assert _activity(out) <= 0.9 * _activity(joints)
    assert physics.penetration(out) >= -0.01


def test_a_crouch_while_waving_keeps_the_feet_still(bundled_decoder, bandai_samples):
    path = next(p for p in bandai_samples if "wave" in p.name)
    joints = load_motion(path).joints
    grid = encode(joints, codebook=CB)
    joints = joints[:4 * len(grid)]
    plan, _, out = _edit(bundled_decoder, joints, grid, "crouch a little as he's waving")
    s, e = 4 * plan.window[0], 4 * plan.window[1]
    assert e - s >= 40 and (s, e) != (0, len(joints))           # the wave's steps, not the clip
    assert out[s + 8:e - 8, 0, 1].mean() <= joints[s + 8:e - 8, 0, 1].mean() - 0.05
    # the feet stand where they stood: no slide where the source's feet are on the floor
    feet = physics.foot_joints()
    on = physics.contacts(joints, floor=physics.floor_heights(joints))
    src = physics.horizontal_speed(joints[:, feet])[on].mean()
    edit = physics.horizontal_speed(out[:len(joints)][:, feet])[on].mean()
    assert edit <= 1.5 * src + 0.005, (src, edit)


def test_a_clause_that_names_the_walk_itself_adds_nothing(trajectory_walk):
    _, grid = trajectory_walk
    plan = interpret("he walks normally and then comes to a stop, keep the rest", grid, codebook=CB)
    assert [g for g in plan.goals if isinstance(g, RootGoal)]            # the stop, and only it
    assert "trajectory" in plan.parts and not {"left arm", "right arm"} & set(plan.parts)


def test_standing_tall_with_the_chin_up_lifts_the_head(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, _, out = _edit(bundled_decoder, joints, grid, "stand tall with the chin up")
    assert "head" in plan.parts and "left leg" not in plan.parts     # the legs keep their stride
    head = J["head"]
    assert out[:, head, 1].mean() >= joints[:, head, 1].mean() + 0.01
    assert _lean(out).mean() <= _lean(joints).mean()
    # the head sits straight over the neck, within 2 cm of the bone pointing up
    up = out[:, head] - out[:, J["neck"]]
    assert np.median(np.linalg.norm(up[:, [0, 2]], axis=-1)) <= 0.02


def test_a_mood_said_in_two_sentences_slows_the_walk_once(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, edited, out = _edit(bundled_decoder, joints, grid, "he looks sad. all slumped and weary")
    (stretch,) = ops_named(plan, "time_stretch")
    assert stretch.args["factor"] == pytest.approx(1.6) and len(edited) == round(1.6 * len(grid))
    assert 1.4 * len(joints) <= len(out) <= 1.8 * len(joints)      # not 2.6x
    head = J["head"]                                                 # the head hangs
    assert out[:, head, 1].mean() <= joints[:, head, 1].mean() - 0.02


def test_slowing_a_kick_slows_the_wind_up_too(bundled_decoder, bandai_samples):
    path = next(p for p in bandai_samples if "kick" in p.name)
    joints = load_motion(path).joints
    grid = encode(joints, codebook=CB)
    joints = joints[:4 * len(grid)]
    run = D.action_window(grid, D.SIGN_BY_NAME["kick"], CB)
    plan, _, out = _edit(bundled_decoder, joints, grid, "the kick's too rushed, do it slower")
    s, e = plan.window
    assert s < run[0] and e > run[1] and e - s < len(grid) / 2     # around the kick, not the clip
    # the lifted foot takes longer from the window's start to its highest point
    feet = [J["L_foot"], J["R_foot"]]
    f0 = 4 * s
    peak_src = f0 + int(joints[f0:4 * run[1], feet, 1].max(-1).argmax())
    stretched = round((e - s) * plan.operations[-1].args["factor"])
    peak_out = f0 + int(out[f0:4 * (s + stretched), feet, 1].max(-1).argmax())
    assert peak_out - f0 >= 1.5 * (peak_src - f0), (peak_src, peak_out)


def test_a_sleepwalker_holds_the_arms_out_in_front(bundled_decoder, trajectory_walk):
    joints, grid = trajectory_walk
    plan, _, out = _edit(bundled_decoder, joints, grid, "have him sleepwalk")
    assert {"left arm", "right arm"} <= set(plan.parts) and "trajectory" not in plan.parts
    assert len(out) >= 1.3 * len(joints)                            # slower
    torso = out[:, [J["spine1"], J["spine2"], J["spine3"]]].mean(axis=1)
    left = out[:, J["L_hip"]] - out[:, J["R_hip"]]
    forward = np.cross(left * [1, 0, 1], [0.0, 1.0, 0.0])         # the hips' facing, level
    forward /= np.linalg.norm(forward, axis=-1, keepdims=True)
    for wrist in ("L_wrist", "R_wrist"):
        ahead = ((out[:, J[wrist]] - torso) * forward).sum(-1)
        assert (ahead >= 0.3).mean() >= 0.7, (wrist, np.percentile(ahead, [10, 50]))
