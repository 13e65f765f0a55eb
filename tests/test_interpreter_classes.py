"""The interpreter on issue 10's failure classes: meaning-changing words (instead, only, the other
side, no longer), stopping, action-anchored windows, degrees past the last level, contact
targets, paraphrases through the meaning matcher, and plans that name their parts. The
phrasings are our own (none is a case of benchmarks/edits)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.codebook import TRAJECTORY_CODEBOOK as TB
from como_core.editing.grid.ops import apply_plan
from como_core.editing.interpret import interpreter
from como_core.editing.interpret.semantic import IntentMatcher
from como_core.editing.plan import EditNotUnderstood, JointGoal, MeasureGoal, PoseGoal, RootGoal
from como_core.paths import SAMPLES

interpret = functools.partial(interpreter.interpret, complete=False)


def cid(type_name: str, name: str, codebook=CB) -> int:
    return next(c.id for c in codebook.categories if c.type.name == type_name and c.name == name)


def level(type_name: str, word: str) -> int:
    return CB.types[type_name].words.index(word)


@functools.lru_cache(maxsize=2)
def _walk(codebook) -> np.ndarray:
    from como_core.formats import load_motion
    from como_core.posecodes import encode

    grid = encode(load_motion(SAMPLES / "deepmimic_walk.txt").joints,
                  codebook=codebook)
    return np.tile(grid, (7, 1))[:40]


@pytest.fixture
def walk() -> np.ndarray:
    return _walk(CB).copy()


def raised(grid: np.ndarray, side: str, start: int, end: int) -> np.ndarray:
    """The grid with one hand held up above the head over [start, end)."""
    g = grid.copy()
    s = side
    for name in (f"{s}-hand vs {s}-shoulder", f"{s}-wrist vs neck", f"{s}-hand vs {s}-hip"):
        g[start:end, cid("relpos_y", name)] = level("relpos_y", "above")
    g[start:end, cid("angle", f"{s}-elbow")] = level("angle", "bent to almost 150 degrees")
    return g


def raised_cells(plan_grid, side, start, end) -> np.ndarray:
    return plan_grid[start:end, cid("relpos_y", f"{side}-hand vs {side}-shoulder")]


# -- class 1: the words that change the meaning ------------------------------------------------

def test_a_word_no_table_explains_makes_it_refuse_and_says_which(walk):
    with pytest.raises(EditNotUnderstood, match=r"not understood: 'flamingo'") as info:
        interpret("raise the left hand like a flamingo", walk)
    assert "'raise' (direction: raise)" in str(info.value)     # and what it did understand


def test_instead_moves_the_action_to_the_named_hand(walk):
    grid = raised(walk, "R", 10, 25)
    plan = interpret("do it with the left hand instead", grid)
    out = apply_plan(grid, plan)
    # the arms swap what they do over the clip (the lift and the drop lie outside the raised
    # steps): the left raises where the right did, the right does what the left did
    assert plan.window == (0, len(grid))
    assert (raised_cells(out, "L", 10, 25) == level("relpos_y", "above")).all()
    assert (raised_cells(out, "R", 10, 25) != level("relpos_y", "above")).all()
    assert np.array_equal(raised_cells(out, "R", 0, 40), raised_cells(grid, "L", 0, 40))
    assert {"left arm", "left hand", "right arm", "right hand"} <= set(plan.parts)
    poses = {g.parts: g for g in plan.goals if isinstance(g, PoseGoal)}
    assert poses[("left arm", "left hand")].mirror and poses[("right arm", "right hand")].mirror


def test_instead_of_an_action_takes_it_away_first(walk):
    grid = raised(walk, "R", 10, 25)
    plan = interpret("rather than raising the arm, bend the knees", grid)
    out = apply_plan(grid, plan)
    assert plan.window == (10, 25)
    assert (raised_cells(out, "R", 10, 25) != level("relpos_y", "above")).all()
    assert (out[10:25, cid("angle", "L-knee")] <= walk[10:25, cid("angle", "L-knee")]).all()


def test_only_keeps_the_named_side_and_stops_the_other(walk):
    grid = raised(raised(walk, "R", 10, 25), "L", 10, 25)
    plan = interpret("lift solely the left arm", grid)
    out = apply_plan(grid, plan)
    left = [c.id for c in CB.categories if set(c.body_parts) <= {"left arm", "left hand", "torso"}]
    assert np.array_equal(out[:, left], grid[:, left])      # the named side as it was
    below = level("relpos_y", "below")                      # the hands' relation follows
    assert (out[10:25, cid("relpos_y", "R-hand vs R-shoulder")] == below).all()
    assert (out[10:25, cid("relpos_y", "L-hand vs R-hand")] == level("relpos_y", "above")).all()
    assert (raised_cells(out, "R", 10, 25) != level("relpos_y", "above")).all()


def test_the_other_hand_is_the_one_that_does_not_act(walk):
    grid = raised(walk, "R", 5, 35)
    plan = interpret("wave with the opposite hand at the end", grid)
    assert any("the left one" in line for line in plan.summary)
    out = apply_plan(grid, plan)                            # the left takes over from the right
    assert (raised_cells(out, "L", 27, 35) == level("relpos_y", "above")).all()
    assert (raised_cells(out, "R", 27, 35) != level("relpos_y", "above")).all()
    with pytest.raises(EditNotUnderstood, match="both sides act alike"):
        interpret("wave with the other hand", walk)         # nobody raises a hand in the walk


def test_no_longer_takes_the_action_away(walk):
    grid = raised(walk, "L", 0, 40)
    plan = interpret("the left hand no longer goes up after 4 seconds", grid)
    out = apply_plan(grid, plan)
    assert plan.window == (20, 40)
    assert (raised_cells(out, "L", 20, 40) != level("relpos_y", "above")).all()
    assert np.array_equal(out[:20], grid[:20])


# -- class 2: stopping -------------------------------------------------------------------------

def test_coming_to_a_standstill_stops_the_trajectory_and_plants_the_feet():
    grid = _walk(TB)
    plan = interpret("come to a standstill for the last two seconds", grid, codebook=TB)
    out = apply_plan(grid, plan, TB)
    assert plan.window == (30, 40)
    forward = cid("root_forward", "root", TB)
    assert (out[30:, forward] == TB.types["root_forward"].words.index("stands still")).all()
    assert (out[30:, cid("ground", "L-foot", TB)] == level("ground", "on the ground")).all()
    (goal,) = plan.goals
    assert isinstance(goal, RootGoal) and goal.steps == (30, 40) and goal.plant_feet
    assert goal.max_speed < 0.2
    assert "trajectory" in plan.parts and not {"left arm", "right hand"} & set(plan.parts)


def test_a_stop_without_a_time_stops_at_the_end(walk):
    plan = interpret("halt", walk)
    assert plan.window == (27, 40) and any("no time said" in line for line in plan.summary)


# -- class 3: actions as time anchors ----------------------------------------------------------

def test_while_an_action_the_window_is_where_the_source_shows_it(walk):
    grid = raised(walk, "R", 12, 22)
    plan = interpret("squat while he is raising his arm", grid)
    assert plan.window == (12, 22)
    assert {op.args["start"] for op in plan.operations} == {12}


def test_after_an_action_starts_where_it_ends(walk):
    grid = raised(walk, "L", 5, 15)
    assert interpret("straighten the legs after the hand goes up", grid).window == (15, 40)


def test_an_anchor_the_source_never_shows_is_refused(walk):
    with pytest.raises(EditNotUnderstood, match="never show"):
        interpret("bend the knees while waving", walk)
    with pytest.raises(EditNotUnderstood, match="cannot show turning"):
        interpret("lean back during the turn", walk)       # the paper's codes have no turns


# -- class 4: past the last level ---------------------------------------------------------------

def test_a_degree_past_the_last_level_becomes_a_measure_goal(walk):
    lean = cid("relpos_z", "neck vs pelvis")
    grid = walk.copy()
    grid[:, lean] = level("relpos_z", "in front of")
    plan = interpret("lean even more forward", grid)
    goals = [g for g in plan.goals if isinstance(g, MeasureGoal)]
    assert [(g.category, g.direction) for g in goals] == [(lean, 1)] and goals[0].margin > 0


def test_a_degree_that_cannot_go_further_is_refused(walk):
    grid = walk.copy()
    knees = [cid("angle", "L-knee"), cid("angle", "R-knee")]
    grid[:, knees] = level("angle", "straight")
    with pytest.raises(EditNotUnderstood, match="as far as it can go"):
        interpret("make the knees straighter", grid)


# -- class 5: targets the codebook cannot state ------------------------------------------------

def test_both_hands_resting_on_the_hips(walk):
    plan = interpret("rest both hands on the hips in the middle", walk)
    goals = {(g.joint, g.target) for g in plan.goals}
    # the hands on the hips, and their elbows out to the sides (akimbo, targets.CONTACTS)
    assert goals == {("L_wrist", "L_hip"), ("R_wrist", "R_hip"),
                     ("L_elbow", "L_shoulder"), ("R_elbow", "R_shoulder")}
    assert all(g.steps == plan.window == (13, 27) for g in plan.goals)
    assert set(plan.parts) == {"left arm", "left hand", "right arm", "right hand"}


def test_a_hand_on_the_head_and_a_tap_on_the_knee(walk):
    (goal,) = interpret("place the right hand on top of the head", walk).goals
    assert (goal.joint, goal.target) == ("R_wrist", "head") and goal.offset[1] > 0
    (goal,) = interpret("tap the left knee", walk).goals                # the hand of its side
    assert (goal.joint, goal.target) == ("L_wrist", "L_knee")
    (goal,) = interpret("tap the left knee with the right hand", walk).goals
    assert (goal.joint, goal.target) == ("R_wrist", "L_knee")


def test_feet_together_is_a_goal_beside_the_codes(walk):
    plan = interpret("bring the feet together", walk)
    assert JointGoal("L_ankle", "R_ankle", (0, 40), 0.12) in plan.goals
    c = cid("distance", "L-foot vs R-foot")
    assert (apply_plan(walk, plan)[:, c] <= level("distance", "slightly close")).all()


# -- class 6: paraphrases through the meaning matcher ------------------------------------------

@pytest.mark.parametrize("instruction, intent", [
    ("the walk comes to an end", "stop"),
    ("arms out wide at the end", "arms out"),
])
def test_paraphrases_land_on_the_intent(walk, instruction, intent):
    plan = interpret(instruction, walk)
    assert any(f"read as '{intent}'" in line for line in plan.summary), plan.summary


def test_until_the_matcher_is_loaded_the_tables_read_alone_and_say_so(walk):
    loading = IntentMatcher()
    loading.start = lambda: None                # as in the studio, while it loads in the background
    loading.state = "loading"
    unloaded = interpreter.Interpreter(CB, matcher=loading)
    plan = unloaded.interpret("raise the left hand at the end", walk, complete=False, wait=False)
    assert plan.operations and any("word tables only" in line for line in plan.summary)
    with pytest.raises(EditNotUnderstood, match=r"not understood: 'skid' \(the meaning matcher "
                                                r"is still loading\)"):
        unloaded.interpret("skid to a halt", walk, complete=False, wait=False)


# -- class 8: plans name their parts; completion fills in only those ---------------------------

def test_completion_fills_in_only_the_named_parts(walk):
    plan = interpreter.interpret("raise the right hand at the end", walk)
    (done,) = [op for op in plan.operations if op.name == "complete_pose"]
    assert done.args["parts"] == ["right arm", "right hand"]         # the hand's whole limb
    assert set(plan.parts) == {"right arm", "right hand"}
    out = apply_plan(walk, plan)
    # no code about the left hand alone (its height against the neck, its elbow) changes; codes
    # relating the two hands may (refinement moves the right one to realize them)
    others = [c.id for c in CB.categories if not {"right hand", "right arm"} & set(c.body_parts)]
    assert others and np.array_equal(out[:, others], walk[:, others])
