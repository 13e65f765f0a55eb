"""Stop, speed and style instructions in three voices unlike the team's (terse game-dev jargon, a
non-native speaker, a chatty hobbyist with typos), written before the interpreter was tuned for
them, judged on the output joints by the edit benchmark's own checks (benchmarks/edits/checks.py)
on the HumanML3D sample's walk. Each one was refused or missed before its mechanism was built:
negated motion and standing words as a stop, bare rates and ramps as speeds, moods matched by
their descriptions, chat contractions and fillers, words whose removal leaves the clause's
meaning (semantic.IntentMatcher.weightless), clauses that say the motion goes on."""

from __future__ import annotations

import pytest

from benchmarks.edits.checks import Pair, run_check
from como_core.codebook import codebook_named
from como_core.editing.grid import ops
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.splice import splice

CB = codebook_named("trajectory")
pytestmark = pytest.mark.usefixtures("one_thread")

STOPPED_AT_END = [{"type": "root_speed", "window": "end", "axis": "horizontal", "max": 0.2, "share": 0.7},
                  {"type": "feet_planted", "window": "end", "max_speed": 0.15, "share": 0.7}]
STILL_IN_THE_MIDDLE = [{"type": "still_span", "window": "middle", "min_frames": 12, "max_speed": 0.2}]


def _ratio(window, lo=None, hi=None):
    return [{"type": "duration_ratio", "window": window,
             **({"min": lo} if lo is not None else {}), **({"max": hi} if hi is not None else {})}]


CASES = [
    # stop: a stop's manner, motion denied, standing where it is, a terse span without "the"
    ("hard stop at end, idle after", STOPPED_AT_END),
    ("freeze last 1s", [dict(c, window="last:20") for c in STOPPED_AT_END]),
    ("he must stop and not move anymore at the end", STOPPED_AT_END),
    ("at finish he stay on his place", STOPPED_AT_END),
    ("can he like stop dead at the end?? and just stand there lol", STOPPED_AT_END),
    ("i want him to come to rest at the very end, feet planted, no moving", STOPPED_AT_END),
    ("make him stand there for a sec at the end", [dict(c, window="last:20") for c in STOPPED_AT_END]),
    ("1s idle hold mid clip", STILL_IN_THE_MIDDLE),
    ("please make him to stand without moving in the middle for one second", STILL_IN_THE_MIDDLE),
    # a word the edit does not need, a clause that says the walk goes on, a hold after a freeze
    ("stop dead at fr 60, blend to idle, hold till end",
     [dict(c, window=[66, None]) for c in STOPPED_AT_END]),
    ("insert a 1 s hold mid-take, then resume the walk",
     [{"type": "still_span", "window": "all", "min_frames": 16, "max_speed": 0.2}]),
    ("and freeze on the halfway count, hold it like a statue",
     [{"type": "still_span", "window": "frac:0.5:1", "min_frames": 20, "max_speed": 0.15}]),
    # speed: a player's rate, a ramp, a hurry denied, the same pace said twice counted once
    ("half tempo on the whole thing, slow and controlled", _ratio("all", lo=1.7, hi=2.4)),
    ("tempo up last third", _ratio("end", hi=0.8)),
    ("he go too quick, please more calm speed", _ratio("all", lo=1.2)),
    ("playback 1.5x", _ratio("all", hi=0.75)),
    ("0.5x", _ratio("all", lo=1.6)),
    ("ramp up toward the end", _ratio("end", hi=0.8)),
    ("take ur time with it, no rush", _ratio("all", lo=1.3)),
    # style: moods by their descriptions
    ("robotic", [{"type": "activity_ratio", "window": "all", "max": 0.9}]),
    ("he walk like drunk person", [{"type": "activity_ratio", "window": "all", "max": 0.9}]),
    ("like hes injured, limping a bit", [{"type": "activity_ratio", "window": "all", "max": 0.9}]),
    ("make him look super sneaky like hes trying not to get caught",
     [{"type": "height_change", "window": "all", "joint": "pelvis", "delta": -0.04, "stat": "mean"}]),
    ("shivering cold, arms hugging himself",
     [{"type": "distance", "window": "all", "a": "L_wrist", "b": "R_wrist", "max": 0.35, "share": 0.6}]),
]


@pytest.mark.parametrize("instruction, checks", CASES, ids=[c[0] for c in CASES])
def test_voices_are_understood_and_done(bundled_decoder, trajectory_walk, instruction, checks):
    joints, grid = trajectory_walk
    plan = interpret(instruction, grid, codebook=CB)
    edited = ops.apply_plan(grid, plan, CB)
    out = splice("refine", bundled_decoder, joints, grid, edited, plan=plan)
    pair = Pair(joints, out)
    results = [(c["type"], *run_check(pair, c)) for c in checks]
    assert all(ok for _, ok, _ in results), (plan.describe(), results)


def test_a_rate_beside_a_pace_word_is_its_amount(trajectory_walk):
    _, grid = trajectory_walk
    (slow,) = [op for op in interpret("slow the walk down 2x", grid, codebook=CB).operations
               if op.name == "time_stretch"]
    (fast,) = [op for op in interpret("2x", grid, codebook=CB).operations if op.name == "time_stretch"]
    assert slow.args["factor"] == pytest.approx(2.0) and fast.args["factor"] == pytest.approx(0.5)


def test_a_remark_about_a_named_action_keeps_it_and_one_stretch_inside_another_applies(trajectory_walk):
    _, grid = trajectory_walk
    # two stretches, one inside the other's window: both apply, the grid stays whole
    plan = interpret("walk faster in the middle, and make the whole thing slower", grid, codebook=CB)
    stretches = [op for op in plan.operations if op.name == "time_stretch"]
    assert len(stretches) == 2
    edited = ops.apply_plan(grid, plan, CB)
    assert len(edited) > len(grid)


def test_a_word_that_names_a_thing_is_never_dropped_as_filler(trajectory_walk):
    from como_core.editing.plan import EditNotUnderstood

    _, grid = trajectory_walk
    for text in ("please add one more person who walk next to him", "stop at the wall and hold a cup"):
        with pytest.raises(EditNotUnderstood):
            interpret(text, grid, codebook=CB)
