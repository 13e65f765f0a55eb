"""The offline interpreter: instructions of the paper's four edit types → asserted plans."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret import interpreter
from como_core.editing.interpret import vocabulary as V
from como_core.editing.interpret.moods import MOODS
from como_core.editing.plan import EditNotUnderstood, MeasureGoal, RootGoal
from como_core.paths import SAMPLES

# The plans as read, without the pose completion appended after them (tests/test_complete.py)
interpret = functools.partial(interpreter.interpret, complete=False)

ROOT = Path(__file__).resolve().parents[1]


def cid(type_name: str, name: str) -> int:
    return next(c.id for c in CB.categories if c.type.name == type_name and c.name == name)


def level(type_name: str, word: str) -> int:
    return CB.types[type_name].words.index(word)


@pytest.fixture(scope="module")
def walk() -> np.ndarray:
    """The sample DeepMimic walk's grid repeated to 40 steps (8 s), so time phrases have room."""
    from como_core.formats import load_motion
    from como_core.posecodes import encode

    grid = encode(load_motion(SAMPLES / "deepmimic_walk.txt").joints)
    return np.tile(grid, (7, 1))[:40]


def touched(plan) -> set[int]:
    out = set()
    for op in plan.operations:
        if "category" in op.args:
            out.add(op.args["category"])
        out.update(op.args.get("categories", ()))
    return out


def names(ids) -> set[tuple[str, str]]:
    return {(CB.categories[i].type.name, CB.categories[i].name) for i in ids}


def ops_named(plan, name):
    return [op for op in plan.operations if op.name == name]


def run(instruction, grid, selection=None):
    before = grid.copy()
    plan = interpret(instruction, grid, selection)
    assert np.array_equal(grid, before), "the interpreter changed the grid"
    assert plan.summary and plan.summary[0].startswith("understood:")
    assert plan.backend == "offline"
    json.dumps([{"name": op.name, "args": op.args} for op in plan.operations])  # plain data
    return plan, apply_plan(grid, plan)


# -- body-part modification ----------------------------------------------------------------------

def test_keep_both_knees_deeply_bent(walk):
    plan, out = run("keep both knees deeply bent", walk)
    knees = {cid("angle", "L-knee"), cid("angle", "R-knee")}
    assert plan.window == (0, 40) and touched(plan) == knees
    bent90 = level("angle", "bent to almost 90 degrees")
    assert (out[:, list(knees)] <= bent90).all()
    assert np.array_equal(np.delete(out, list(knees), 1), np.delete(walk, list(knees), 1))


def test_raise_the_right_arm_higher_shifts_with_the_joint_order(walk):
    plan, out = run("raise the right arm higher", walk)
    shifts = {c: op.args["delta"] for op in ops_named(plan, "shift_levels")
              for c in op.args["categories"]}
    assert shifts
    # the right wrist above its references goes up; where it is the *second* joint, down
    assert shifts[cid("relpos_y", "R-hand vs R-shoulder")] == 1
    assert shifts[cid("relpos_y", "R-wrist vs neck")] == 1
    assert shifts[cid("relpos_y", "L-hand vs R-hand")] == -1
    assert all(CB.categories[c].type.name == "relpos_y" for c in shifts)
    assert not any(n.startswith("L-") and "R-" not in n for _, n in names(shifts))


def test_bend_the_left_elbow_more(walk):
    plan, out = run("bend the left elbow more", walk)
    (op,) = plan.operations
    assert op.name == "shift_levels" and op.args["categories"] == [cid("angle", "L-elbow")]
    assert op.args["delta"] == -V.SHIFT_AMOUNTS["angle"]["normal"]     # bent = lower levels
    c = cid("angle", "L-elbow")
    assert (out[:, c] <= walk[:, c]).all() and (out[:, c] < walk[:, c]).any()


def test_bend_less_and_a_lot_more(walk):
    (less,) = interpret("bend the knees less", walk).operations
    (much,) = interpret("bend the knees a lot more", walk).operations
    assert less.args["delta"] == V.SHIFT_AMOUNTS["angle"]["normal"]
    assert much.args["delta"] == -V.SHIFT_AMOUNTS["angle"]["strong"]
    assert set(less.args["categories"]) == {cid("angle", "L-knee"), cid("angle", "R-knee")}


def test_spread_the_feet_wider(walk):
    plan, out = run("spread the feet wider", walk)
    (op,) = plan.operations
    assert op.args["categories"] == [cid("distance", "L-foot vs R-foot")] and op.args["delta"] == 2


def test_keep_the_feet_together_for_the_first_two_seconds(walk):
    plan, out = run("for the first 2 seconds keep the feet together", walk)
    c = cid("distance", "L-foot vs R-foot")
    assert plan.window == (0, 10) and touched(plan) == {c}
    assert (out[:10, c] <= level("distance", "slightly close")).all()
    assert np.array_equal(out[10:], walk[10:])


def test_slightly_bend_the_left_knee_in_the_middle(walk):
    plan, out = run("slightly bend the left knee in the middle", walk)
    c = cid("angle", "L-knee")
    assert plan.window == (13, 27) and touched(plan) == {c}
    assert (out[13:27, c] <= level("angle", "bent to almost 150 degrees")).all()
    assert np.array_equal(out[:13], walk[:13]) and np.array_equal(out[27:], walk[27:])


def test_straighten_the_arms(walk):
    plan, out = run("straighten the arms", walk)
    elbows = [cid("angle", "L-elbow"), cid("angle", "R-elbow")]
    assert touched(plan) == set(elbows) and (out[:, elbows] == level("angle", "straight")).all()


def test_closer_to_a_reference_part(walk):
    plan, _ = run("move the left hand closer to the right shoulder", walk)
    (op,) = plan.operations
    assert op.args["categories"] == [cid("distance", "L-hand vs R-shoulder")]
    assert op.args["delta"] < 0


def test_above_the_head_uses_the_reference(walk):
    plan, out = run("put the right hand above the head", walk)
    c = cid("relpos_y", "R-wrist vs neck")
    # and the hands' height against each other follows (both are compared to the neck)
    assert touched(plan) - {cid("relpos_y", "L-hand vs R-hand")} == {c}
    assert (out[:, c] == level("relpos_y", "above")).all()


def test_lean_forward_from_two_to_four_seconds(walk):
    plan, out = run("from 2 to 4 seconds lean forward", walk)
    c = cid("relpos_z", "neck vs pelvis")
    assert plan.window == (10, 20) and touched(plan) == {c}
    assert (out[10:20, c] == level("relpos_z", "in front of")).all()


def test_lean_back_and_hand_forward(walk):
    plan, out = run("lean back", walk)
    assert (out[:, cid("relpos_z", "neck vs pelvis")] == level("relpos_z", "behind")).all()
    plan, out = run("move the right hand forward", walk)
    assert touched(plan) - {cid("relpos_z", "L-hand vs R-hand")} == {cid("relpos_z", "R-hand vs torso")}


def test_raise_the_left_knee_compares_it_with_the_other_knee_and_lifts_that_leg(walk):
    plan, out = run("raise the left knee", walk)
    assert cid("relpos_y", "L-knee vs R-knee") in touched(plan)
    assert not {cid("relpos_y", n) for n in ("L-wrist vs neck", "R-wrist vs neck")} & touched(plan)
    # the leg lifted (poses.py: on one leg, the named one up), not the other one
    assert {g.joint for g in plan.goals} == {"L_knee", "L_ankle"}


def test_spread_the_arms_sets_distances_between_both_sides(walk):
    plan, out = run("spread the arms", walk)
    spread = {("distance", n) for n in (
        "L-elbow vs R-elbow", "L-hand vs R-hand", "L-hand vs R-elbow", "R-hand vs L-elbow")}
    assert spread <= names(touched(plan))
    # the rest is the pose of arms out to the sides (poses.py): the arms' own codes, and goals
    assert {t for t, _ in names(touched(plan)) - spread} <= {"angle", "relpos_x", "orientation"}
    assert {(g.joint, g.offset[0] > 0) for g in plan.goals if g.joint.endswith("wrist")} == \
        {("L_wrist", True), ("R_wrist", False)}
    assert (out[:, cid("distance", "L-elbow vs R-elbow")] >= level("distance", "spread")).all()


# -- adding and removing actions -----------------------------------------------------------------

def test_raise_the_left_hand_at_the_end(walk):
    plan, out = run("raise the left hand at the end", walk)
    expect = {("relpos_y", n) for n in ("L-wrist vs neck", "L-hand vs L-shoulder",
                                        "L-hand vs L-hip", "L-hand vs R-hand")}
    assert plan.window == (27, 40) and names(touched(plan)) == expect
    assert all(op.name == "set_codes" and op.args["start"] == 27 for op in plan.operations)
    above = level("relpos_y", "above")
    assert all((out[27:, c] == above).all() for c in touched(plan))
    assert np.array_equal(out[:27], walk[:27])
    assert any("below → above" in line for line in plan.summary)       # the change in words


def test_selection_overrides_the_time_phrase(walk):
    plan, out = run("raise the left hand at the end", walk, selection=(5, 10))
    assert plan.window == (5, 10)
    assert np.array_equal(out[:5], walk[:5]) and np.array_equal(out[10:], walk[10:])


def test_raise_both_hands_after_seven_seconds_and_after_frames(walk):
    plan, _ = run("raise the left and right hands after 7 seconds", walk)
    assert plan.window == (35, 40)
    assert cid("relpos_y", "L-hand vs R-hand") not in touched(plan)     # both move: no change
    assert {cid("relpos_y", "L-wrist vs neck"), cid("relpos_y", "R-wrist vs neck")} <= touched(plan)
    plan, _ = run("after 40 frames raise the left hand", walk)
    assert plan.window == (10, 40)


def test_stop_waving_halfway_holds_the_arm_codes(walk):
    plan, out = run("stop waving halfway", walk)
    assert plan.window == (20, 40) and plan.operations
    for c in touched(plan):
        assert (out[20:, c] == walk[20, c]).all()
        assert set(CB.categories[c].body_parts) & {"left arm", "right arm", "left hand",
                                                   "right hand"}
    assert np.array_equal(out[:20], walk[:20])


def test_stop_walking_at_the_end_stands_still(walk):
    plan, out = run("stop walking at the end", walk)
    knee, foot = cid("angle", "L-knee"), cid("ground", "R-foot")
    assert plan.window == (27, 40) and knee in touched(plan)
    assert (out[27:, knee] == level("angle", "straight")).all()
    assert (out[27:, foot] == level("ground", "on the ground")).all()
    (goal,) = plan.goals
    assert isinstance(goal, RootGoal) and goal.steps == (27, 40) and goal.plant_feet
    assert goal.max_speed <= 0.2
    assert set(plan.parts) == {"left leg", "right leg", "left foot", "right foot", "trajectory"}


def test_stop_moving_a_named_part(walk):
    plan, out = run("stop moving the left arm after 3 seconds", walk)
    assert plan.window == (15, 40)
    assert cid("angle", "L-elbow") in touched(plan) and cid("angle", "R-elbow") not in touched(plan)


def test_wave_the_left_hand_is_the_mirrored_wave(walk):
    plan, out = run("wave the left hand for 2 seconds after 1 second", walk)
    assert plan.window == (5, 15)
    elbow = cid("angle", "L-elbow")
    assert elbow in touched(plan) and cid("angle", "R-elbow") not in touched(plan)
    assert len(set(out[5:15, elbow])) == 2                               # it swings
    x = cid("relpos_x", "L-hand vs L-shoulder")
    assert level("relpos_x", "at the left of") in out[5:15, x]           # outwards on the left


def test_wave_without_a_side_uses_the_right_and_says_so(walk):
    plan, _ = run("wave", walk)
    assert cid("angle", "R-elbow") in touched(plan)
    assert any("right one is used" in line for line in plan.summary)


def test_clap_jump_squat_and_kick(walk):
    plan, out = run("clap in the middle", walk)
    assert plan.window == (13, 27)
    assert {level("distance", "very close")} <= set(out[13:27, cid("distance", "L-hand vs R-hand")])
    plan, out = run("jump at the end", walk)
    feet = [cid("ground", "L-foot"), cid("ground", "R-foot")]
    assert (out[27:, feet] == level("ground", "ground-ignored")).any(axis=0).all()
    plan, out = run("squat halfway", walk)
    assert (out[20:, cid("angle", "L-knee")] <= level("angle", "bent to almost 130 degrees")).all()
    plan, out = run("kick with the left leg at the end", walk)
    assert cid("ground", "L-foot") in touched(plan) and cid("ground", "R-foot") not in touched(plan)


def test_two_clauses(walk):
    plan, out = run("Raise the left hand. Then bend the right knee slightly!", walk)
    assert cid("relpos_y", "L-wrist vs neck") in touched(plan)
    assert (out[:, cid("angle", "R-knee")] <= level("angle", "bent to almost 150 degrees")).all()


# -- speed ---------------------------------------------------------------------------------------

def test_bend_down_slower(walk):
    plan, out = run("bend down slower", walk)
    (op,) = plan.operations
    assert op.name == "time_stretch" and op.args["factor"] == pytest.approx(1.75)
    assert len(out) == 70


def test_walk_faster_at_the_start(walk):
    plan, out = run("walk faster at the start", walk)
    (op,) = plan.operations
    assert op.name == "time_stretch" and (op.args["start"], op.args["end"]) == (0, 13)
    assert op.args["factor"] == pytest.approx(1 / 1.75)
    assert len(out) == 40 - 13 + 7 and np.array_equal(out[7:], walk[13:])


@pytest.mark.parametrize("instruction, factor", [
    ("twice as fast", 0.5), ("walk 3 times slower", 3.0), ("much slower", 1.75 ** 2),
    ("slightly faster", (1 / 1.75) ** 0.5), ("speed up in the middle", 1 / 1.75)])
def test_speed_words(walk, instruction, factor):
    (op,) = interpret(instruction, walk).operations
    assert op.name == "time_stretch" and op.args["factor"] == pytest.approx(factor)


def test_speed_locates_the_action_when_no_time_is_said():
    grid = np.tile(np.zeros(CB.num_categories, dtype=np.int64), (30, 1))
    grid[:] = np.array([c.size - 1 for c in CB.categories])             # standing still
    lean = cid("relpos_z", "neck vs pelvis")
    grid[:, lean] = level("relpos_z", "ignored")
    grid[10:20, lean] = level("relpos_z", "in front of")                 # bends down 2-4 s
    (op,) = interpret("bend down slower", grid).operations
    assert (op.args["start"], op.args["end"]) == (9, 20)


# -- whole steps: mirror, pause, cut -------------------------------------------------------------

def test_mirror_a_window(walk):
    plan, out = run("mirror the motion at the end", walk)
    (op,) = plan.operations
    assert op.name == "mirror_window" and (op.args["start"], op.args["end"]) == (27, 40)
    assert np.array_equal(out[27:], CB.mirror_levels(walk[27:]))
    assert interpret("swap left and right", walk).operations[0].name == "mirror_window"


def test_pause_inserts_held_steps(walk):
    plan, out = run("pause for 2 seconds in the middle", walk)
    (op,) = plan.operations
    # halfway into the middle third (steps 13-27), not at its edge
    assert op.name == "insert_steps" and op.args["start"] == 20 and len(op.args["steps"]) == 10
    assert len(out) == 50 and np.array_equal(out[:20], walk[:20]) and np.array_equal(out[30:], walk[20:])
    # the held pose of the step before, standing: the arms as they were, the feet on the floor
    arm = cid("angle", "L-elbow")
    assert (out[20:30, arm] == walk[19, arm]).all()
    assert (out[20:30, cid("ground", "L-foot")] == level("ground", "on the ground")).all()
    assert plan.goals == (RootGoal((20, 30), max_speed=0.1, plant_feet=True),)
    (op,) = interpret("pause halfway", walk).operations
    assert op.args["start"] == 20 and len(op.args["steps"]) == 5         # one second by default


@pytest.mark.parametrize("instruction, window", [
    ("cut the last 2 seconds", (30, 40)), ("skip the first second", (0, 5)),
    ("remove the end", (27, 40))])
def test_cut_a_window(walk, instruction, window):
    plan, out = run(instruction, walk)
    (op,) = plan.operations
    assert op.name == "delete_steps" and (op.args["start"], op.args["end"]) == window
    assert len(out) == 40 - (window[1] - window[0])


@pytest.mark.parametrize("instruction, window", [
    ("raise the left hand from halfway to the end", (20, 40)),
    ("raise the left hand from the start until 2 seconds", (0, 10)),
    ("raise the left hand between 1 and 1.5 seconds", (5, 8)),
    ("raise the left hand at 2 seconds for half a second", (10, 13)),
    ("raise the left hand at the end for 1 second", (35, 40)),
    ("raise the left hand during the first half", (0, 20)),
    ("raise the left hand the whole time", (0, 40)),
])
def test_time_phrases(walk, instruction, window):
    assert interpret(instruction, walk).window == window


def test_length_changes_come_last_and_latest_first(walk):
    plan, out = run("walk faster at the start; raise the left hand at the end", walk)
    assert [op.name for op in plan.operations][-1] == "time_stretch"
    assert (out[-13:, cid("relpos_y", "L-wrist vs neck")] == level("relpos_y", "above")).all()


# -- style and mood ------------------------------------------------------------------------------

def test_more_energetic_widens_the_swings_and_speeds_up(walk):
    plan, out = run("more energetic", walk)
    scale = ops_named(plan, "scale_range")[0]
    assert scale.args["factor"] == 1.5
    # the arms swing wider; the legs' stride is the pace's (a faster clock), so the feet keep
    # their steps on the source's path
    assert cid("angle", "L-elbow") in scale.args["categories"]
    assert cid("angle", "L-knee") not in scale.args["categories"]
    assert ops_named(plan, "time_stretch")[0].args["factor"] == pytest.approx(0.8)
    elbow = cid("angle", "L-elbow")
    assert np.ptp(out[:, elbow]) >= np.ptp(walk[:, elbow])
    assert "trajectory" not in plan.parts and "left leg" not in plan.parts


def test_tired_stoops_and_slows_down(walk):
    plan, out = run("make the walk look tired", walk)
    # a stoop past the source's trunk, in joint space (a code shift leaned the walk 20-38 deg):
    # the neck further ahead of the pelvis, along the body's forward axis
    (stoop,) = [g for g in plan.goals if isinstance(g, MeasureGoal)]
    assert stoop.category == cid("relpos_z", "neck vs pelvis") and stoop.margin >= 0.1
    assert stoop.direction == 1
    assert not ops_named(plan, "shift_levels")                          # the steps are the source's
    assert ops_named(plan, "time_stretch")[0].args["factor"] > 1.4
    assert len(out) > len(walk)
    # the stoop covers the slowed clip, not only its first steps
    assert stoop.steps == (0, len(out))


def test_sneaking_crouches_on_every_frame(walk):
    plan, _ = run("sneak along quietly", walk)
    knees = [g for g in plan.goals if isinstance(g, MeasureGoal) and g.category in
             (cid("angle", "L-knee"), cid("angle", "R-knee"))]
    assert len(knees) == 2 and all(g.direction == -1 and g.margin >= 10 for g in knees)  # bent
    # and leaning into it: the neck ahead of the pelvis, over the same steps
    (lean,) = [g for g in plan.goals if isinstance(g, MeasureGoal) and g.category == cid("relpos_z", "neck vs pelvis")]
    assert lean.direction == 1 and lean.steps == knees[0].steps


def test_less_energetic_inverts_the_mood(walk):
    plan, _ = run("less energetic", walk)
    assert ops_named(plan, "scale_range")[0].args["factor"] == pytest.approx(1 / 1.5)


def test_swing_the_arms_more(walk):
    plan, _ = run("swing the arms more", walk)
    (op,) = plan.operations
    assert op.name == "scale_range" and op.args["factor"] == V.AMPLIFY
    assert cid("angle", "L-elbow") in op.args["categories"]
    assert cid("angle", "L-knee") not in op.args["categories"]


def test_speed_and_mood_stretches_merge(walk):
    plan, out = run("walk slower and more energetically", walk)
    (stretch,) = ops_named(plan, "time_stretch")
    assert stretch.args["factor"] == pytest.approx(1.75 * 0.8)


# -- not understood ------------------------------------------------------------------------------

@pytest.mark.parametrize("instruction, says", [
    ("", "empty"),
    ("do a backflip", "not understood: 'backflip'"),
    ("raise the hand", r"which hand\? say left, right or both"),
    ("bend more", "missing which body part to bend"),
    ("the left hand at the end", "missing what to do with it"),
    ("turn left", "which way the body faces"),
    ("spread the left hand", "without a second part or a reference"),
    ("spread the feet together", "opposite directions"),
    ("bend the head", "no codes to bend the head"),
    ("after 20 seconds raise the left hand", "past the end of the clip"),
    ("from 2 to 3 seconds after 1 second raise the left hand", "two different times"),
    ("point at the door", "no codes for fingers"),
])
def test_not_understood_says_what_and_changes_nothing(walk, instruction, says):
    before = walk.copy()
    with pytest.raises(EditNotUnderstood, match=says) as info:
        interpret(instruction, walk)
    assert "\n" not in str(info.value)
    assert np.array_equal(walk, before)


def test_not_understood_lists_what_it_did_understand(walk):
    with pytest.raises(EditNotUnderstood, match=r"understood 'at the end' \(time\), 'left hand'"):
        interpret("the left hand at the end", walk)


def test_a_selection_outside_the_clip_is_refused(walk):
    with pytest.raises(EditNotUnderstood, match="selection"):
        interpret("raise the left hand", walk, selection=(30, 50))


def test_a_word_it_cannot_use_makes_it_refuse(walk):
    with pytest.raises(EditNotUnderstood, match="not understood: 'gracefully'"):
        interpret("raise the left hand gracefully", walk)


# -- the tables against the codebook -------------------------------------------------------------

def test_every_code_word_in_the_vocabulary_exists_in_the_codebook():
    for d in V.DIRECTIONS:
        for type_name, word in d.moves:
            assert word in CB.types[type_name].words, (d.name, word)
    for (type_name, word), by_strength in V.TARGETS.items():
        assert {word, *by_strength.values()} <= set(CB.types[type_name].words)
    for a in V.ACTIONS:
        for (type_name, name), words in (a.codes or {}).items():
            cid(type_name, name)
            assert set(words) <= set(CB.types[type_name].words), (a.name, name)
    for mood in MOODS:
        for effect in mood.effects:
            if effect[0] == "shift":
                assert any(effect[3] in CB.types[t].words for t in effect[2])
            if effect[0] == "past":
                for type_name, name in effect[1]:
                    assert effect[2] in CB.types[type_name].words
                    cid(type_name, name)
    for part in V.PARTS:
        for j in part.joints:
            for s in ("L", "R"):
                assert j.format(s=s) in CB.joint_names
