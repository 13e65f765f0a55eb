"""Edits that stay physical: goals realized, feet on the floor, stops that stop, stretched runs
that do not skate, unnamed parts held. Real decoder, real clips (the HumanML3D sample's walk,
DeepMimic's run); plans written by hand as the interpreter would write them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from como_core.codebook import codebook_named
from como_core.editing.grid import ops
from como_core.editing.motion import physics
from como_core.editing.motion.splice import splice
from como_core.editing.parts import Hold, merge_parts, moved_parts
from como_core.editing.plan import EditPlan, JointGoal, MeasureGoal, Operation, RootGoal, goal_from_json, goal_to_json
from como_core.formats import load_motion
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

ROOT = Path(__file__).resolve().parents[1]
CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")
LEGS = ("left leg", "right leg", "left foot", "right foot")


@pytest.fixture(scope="module")
def decoder(bundled_decoder):
    return bundled_decoder


@pytest.fixture(scope="module")
def walk(trajectory_walk):
    return trajectory_walk


def _category(name: str) -> int:
    return next(i for i, c in enumerate(CB.categories) if c.meaning == name)


def _edit(decoder, joints, grid, plan, method="refine"):
    edited = ops.apply_plan(grid, plan, CB)
    return edited, splice(method, decoder, joints, grid, edited, goals=plan.goals, parts=plan.parts)


def test_parts_carry_their_limb_and_the_path_its_legs():
    assert moved_parts(["left hand"]) == {"left hand", "left arm"}
    assert moved_parts(["trajectory"]) >= set(LEGS)
    hold = Hold(["right arm"])
    assert hold.path and hold.height and hold.joints[SMPL22.index("R_wrist")]
    assert not hold.joints[SMPL22.index("L_wrist")] and not hold.joints[SMPL22.index("L_ankle")]
    assert not Hold([]).anything                                     # not stated: nothing held
    assert merge_parts(("left arm",), []) == merge_parts((), [])     # an unstated edit frees all
    with pytest.raises(ValueError, match="unknown body part 'tail'"):
        Hold(["tail"])


def test_goals_survive_json_and_bad_ones_name_the_field():
    goals = (JointGoal("L_wrist", "L_hip", (2, 6), 0.1, (0.0, 0.0, 0.05)),
             RootGoal((3, 9), max_speed=0.1, plant_feet=True), MeasureGoal(2, (0, 4), 1, 15.0))
    assert tuple(goal_from_json(goal_to_json(g)) for g in goals) == goals
    with pytest.raises(ValueError, match=r"goals\[0\]: field 'target': unknown joint 'nose'"):
        goal_from_json({"type": "joint", "joint": "L_wrist", "target": "nose", "steps": [0, 2]}, "goals[0]")
    with pytest.raises(ValueError, match="field 'steps'"):
        goal_from_json({"type": "root", "steps": [4, 2]})


def test_an_arm_edit_leaves_the_legs_and_the_walk_as_they_were(decoder, walk):
    joints, grid = walk
    L = len(grid)
    elbow = _category("R-elbow bend angle")
    plan = EditPlan("bend the right elbow", (4, L - 4),
                    (Operation("set_codes", {"category": elbow, "start": 4, "levels": [6] * (L - 8)}),),
                    parts=("right arm",))
    edited, out = _edit(decoder, joints, grid, plan)
    held = np.flatnonzero(~Hold(plan.parts).joints)
    assert physics.held_change(joints, out, held) <= 0.02              # legs, left arm, head, torso
    speed, before = physics.root_speed(out).mean(), physics.root_speed(joints).mean()
    assert abs(speed - before) <= 0.02 * before, (before, speed)     # the walk keeps its pace
    got = encode(out, codebook=CB)[4:L - 4, elbow]
    assert (got == 6).mean() >= 0.5 and (abs(got - 6) <= 1).all()    # and the elbow is bent
    # without parts (an older plan) the decoder's walk takes over the window
    free = splice("refine", decoder, joints, grid, edited)
    assert physics.held_change(joints, free, held) > 0.02


def test_a_wrist_goal_is_realized(decoder, walk):
    joints, grid = walk
    goal = JointGoal("L_wrist", "L_hip", (10, 20), within=0.10)
    plan = EditPlan("put the left hand on the hip", (10, 20), (), goals=(goal,), parts=("left arm",))
    _, out = _edit(decoder, joints, grid, plan)
    frames = slice(4 * 10, 4 * 20)
    before = np.linalg.norm(joints[frames, 20] - joints[frames, 1], axis=-1)
    after = np.linalg.norm(out[frames, 20] - out[frames, 1], axis=-1)
    assert before.min() > 0.15 and after.max() <= 0.10, (before.min(), after.max())
    assert physics.held_change(joints, out, np.flatnonzero(~Hold(plan.parts).joints)) <= 0.02


def test_a_leg_edit_keeps_the_feet_on_the_floor(decoder, walk):
    joints, grid = walk
    L = len(grid)
    knees = [_category("L-knee bend angle"), _category("R-knee bend angle")]
    plan = EditPlan("keep both knees more bent", (0, L),
                    (Operation("shift_levels", {"categories": knees, "start": 0, "end": L, "delta": -2}),),
                    parts=("left leg", "right leg"))
    _, out = _edit(decoder, joints, grid, plan)
    lifted = physics.foot_float(joints, out)
    assert np.percentile(lifted, 95) <= 0.02, np.percentile(lifted, 95)
    assert physics.penetration(out) >= -0.01
    floor = physics.floor_heights(joints)
    assert physics.skate(out, floor) <= 1.2 * physics.skate(joints, floor)


def test_stop_and_stand_still_at_the_end(decoder, walk):
    joints, grid = walk
    L = len(grid)
    a = L // 3                                        # the sample walks on, then slows in its last second
    still = {_category("root forward speed"): 1, _category("root sideways speed"): 1,
             _category("root turn rate"): 2, _category("root vertical speed"): 1,
             _category("L-knee bend angle"): 17, _category("R-knee bend angle"): 17}
    operations = [Operation("set_codes", {"category": c, "start": a, "levels": [v] * (L - a)})
                  for c, v in still.items()]
    plan = EditPlan("stop and stand still at the end", (a, L), tuple(operations),
                    goals=(RootGoal((a + 2, L), max_speed=0.1, plant_feet=True),), parts=("trajectory",) + LEGS)
    _, out = _edit(decoder, joints, grid, plan)
    stop = slice(4 * (a + 2) + 1, None)          # (the speed at the first frame still sees the last step)
    assert physics.root_speed(joints)[stop].mean() > 0.4               # it was walking there
    assert physics.root_speed(out)[stop].max() < 0.2
    assert physics.horizontal_speed(out[stop][:, physics.foot_joints()]).mean() < 0.2
    lifted = physics.foot_float(joints, out)
    assert np.percentile(lifted, 95) <= 0.02 and physics.penetration(out) >= -0.01


def test_a_slowed_run_travels_slower_and_does_not_skate(decoder, deepmimic_clips):
    run = next(p for p in deepmimic_clips if p.name == "humanoid3d_run.txt")
    joints = np.concatenate([load_motion(run).joints[:16]] * 3)          # a looped run, 2.4 s
    grid = encode(joints, codebook=CB)
    forward = _category("root forward speed")
    plan = EditPlan("run slower", (0, len(grid)),
                    (Operation("time_stretch", {"start": 0, "end": len(grid), "factor": 2.0}),),
                    parts=("trajectory",))
    edited, out = _edit(decoder, joints, grid, plan)
    assert len(out) == 2 * len(joints)
    assert edited[:, forward].mean() < grid[:, forward].mean()        # speed codes slowed with time
    floor = physics.floor_heights(joints)
    assert physics.skate(out, floor) <= 1.2 * physics.skate(joints, floor)
    assert physics.root_speed(out).mean() <= 0.7 * physics.root_speed(joints).mean()
    assert physics.penetration(out) >= -0.01


def test_the_draft_keeps_the_floor_too(decoder, walk):
    joints, grid = walk
    L = len(grid)
    knee = _category("L-knee bend angle")
    plan = EditPlan("straighten the left knee", (0, L),
                    (Operation("set_codes", {"category": knee, "start": 0, "levels": [17] * L}),),
                    parts=("left leg",))
    _, out = _edit(decoder, joints, grid, plan, method="crossfade")
    assert physics.penetration(out) >= -1e-6
    lifted = physics.foot_float(joints, out)
    assert np.percentile(lifted, 95) <= 0.02
    # the rest of the body keeps its pose about the pelvis (which rises with a straight knee)
    held = np.flatnonzero(~Hold(plan.parts).joints)
    assert physics.held_change(joints - joints[:, :1], out - out[:, :1], held) <= 0.02


def test_the_document_keeps_goals_and_parts(walk, tmp_path):
    from engine import commands
    from engine.project import VERSION, read_project, save_project
    from engine.state import DocState

    joints, grid = walk
    state = DocState(source=joints, base_grid=grid, grid=grid)
    goal = JointGoal("L_wrist", "L_hip", (20, 30))
    plan = EditPlan("left hand on the hip", (20, 30), (), goals=(goal,), parts=("left hand",))
    state = commands.ApplyEdit(plan).apply(state)
    assert state.goals == (goal,) and state.parts == ("left hand",)
    # a later stretch before the goal moves it with its steps; an unstated edit frees every part
    later = commands.TimeStretch(0, 10, 1.5).apply(state)
    assert later.goals[0].steps == (25, 35) and set(later.parts) >= {"trajectory", "left leg"}
    save_project(tmp_path / "p.como", state)
    back, meta = read_project(tmp_path / "p.como")
    assert back.goals == state.goals and back.parts == state.parts and meta["version"] == VERSION


def test_a_project_with_a_bad_goal_names_it(walk, tmp_path):
    import json
    import zipfile

    from como_core.errors import MotionFormatError
    from engine.project import read_project, save_project
    from engine.state import DocState

    joints, grid = walk
    path = tmp_path / "p.como"
    save_project(path, DocState(source=joints, base_grid=grid, grid=grid))
    with zipfile.ZipFile(path) as z:
        files = {n: z.read(n) for n in z.namelist()}
    meta = json.loads(files["project.json"])
    meta["goals"] = [{"type": "joint", "joint": "L_wrist", "target": "nose", "steps": [0, 2]}]
    with zipfile.ZipFile(path, "w") as z:
        for n, data in files.items():
            z.writestr(n, json.dumps(meta) if n == "project.json" else data)
    with pytest.raises(MotionFormatError, match=r"goals\[0\]: field 'target': unknown joint 'nose'"):
        read_project(path)


def test_a_landing_foot_eases_onto_its_contact(walk):
    """A decoded foot that swings in 8 cm off the source's footprint is pulled onto it over the
    ease frames before the heel strikes, not in the one frame where the contact begins (that
    jump was a skate at every landing)."""
    from como_core.editing.motion.footing import lock_feet

    joints, _ = walk
    ref = np.asarray(joints, np.float64)
    ankle, toe = SMPL22.feet[0][0], SMPL22.feet[0][-1]
    edited = ref.copy()
    edited[:, [ankle, toe], 2] += 0.08                           # the left foot lands 8 cm ahead
    out = lock_feet(edited, ref)
    on = physics.contacts(ref)[:, list(physics.foot_joints()).index(ankle)]
    onsets = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    assert len(onsets) >= 2                                      # the walk lands the foot
    step = lambda j: np.linalg.norm(np.diff(j[:, ankle, [0, 2]], axis=0), axis=-1)   # noqa: E731
    extra = (step(out) - step(ref))[onsets - 1]                  # the step into each contact frame
    assert extra.max() < 0.04, extra                             # 8 cm in one frame before
    assert np.abs(out[on, ankle][:, [0, 2]] - ref[on, ankle][:, [0, 2]]).max() < 1e-3   # on its print
