"""Bends, degrees, restrictions and substitutions in voices unlike the benchmark's (terse
game-dev jargon, a non-native speaker, a chatty hobbyist with typos), judged on the output
joints by the edit benchmark's own harness and checks. The phrasings
(tests/fixtures/limb_practice.jsonl, case format of benchmarks/edits) were written before the
interpreter was tuned on them; none is a case of a benchmark split."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pytest

from benchmarks.edits.cases import load_cases, validate_case
from como_core.editing.interpret import respelling as spelling
from como_core.paths import shared_data

PRACTICE = Path(__file__).parent / "fixtures" / "limb_practice.jsonl"
CASES = [json.loads(line) for line in PRACTICE.read_text().splitlines() if line.strip()]
# measured misses, kept as strict xfails so that a fix shows
KNOWN_MISSES = {
    # "hes kinda hunching" (a clause of its own since the remark split) is read as a tired mood
    "practice-bend-13": "a remark on the source read as a mood",
    # "no waving on the left": a side after "on the" is not read as a part
    "practicec-only-06": "'on the left' is not read as a side",
}
pytestmark = [pytest.mark.usefixtures("one_thread"),
              pytest.mark.skipif(shared_data() is None, reason="needs the shared data (Bandai archives)")]


@functools.cache
def _editor():
    from benchmarks.edits.harness import BenchConfig, Editor

    return Editor(BenchConfig(split="dev"))


def test_the_practice_cases_are_valid_and_apart_from_the_splits():
    for n, case in enumerate(CASES, 1):
        validate_case(case, f"{PRACTICE.name}:{n}")
    said = {c["instruction"].lower() for split in ("dev", "dev2") for c in load_cases(split)}
    assert not said & {c["instruction"].lower() for c in CASES}
    assert {k: sum(c["kind"] == k for c in CASES) >= 10 for k in ("bend", "degree", "only", "instead")} \
        == dict.fromkeys(("bend", "degree", "only", "instead"), True)


@pytest.mark.parametrize("case", [pytest.param(c, id=c["id"], marks=[pytest.mark.xfail(
    reason=KNOWN_MISSES[c["id"]], strict=True)] if c["id"] in KNOWN_MISSES else []) for c in CASES])
def test_a_practice_phrasing_does_what_it_says(case):
    from benchmarks.edits.harness import run_case

    rec = run_case(_editor(), {**case, "split": "practice"})
    assert rec["passed"], (rec.get("reason"), rec.get("checks"), rec.get("plan"))
    assert rec["passes_on_source"] is False                  # the check needs the edit


@pytest.mark.parametrize("typo, word", [("kness", "knees"), ("shoud", "should"), ("waaay", "way"),
                                        ("reeeally", "really"), ("alot", "a lot"), ("sholder", "shoulder")])
def test_a_typo_is_respelled_as_a_table_word(typo, word):
    assert spelling.candidates(typo, spelling.lexicon())[0] == word


def test_respelling_is_said_and_never_explains_an_unknown_word(trajectory_walk):
    from como_core.codebook import codebook_named
    from como_core.editing.interpret.interpreter import interpret
    from como_core.editing.plan import EditNotUnderstood

    _, grid = trajectory_walk
    cb = codebook_named("trajectory")
    plan = interpret("bend the left elbwo a bit", grid, codebook=cb)
    assert any("'elbwo' (read as 'elbow')" in line for line in plan.summary)
    with pytest.raises(EditNotUnderstood, match="'windmil'"):
        interpret("raise the left hand like a windmil", grid, codebook=cb)


def test_an_amount_in_units_is_a_goal_that_far_past_the_source(trajectory_walk):
    from como_core.codebook import codebook_named
    from como_core.editing.interpret.interpreter import interpret
    from como_core.editing.plan import MeasureGoal

    _, grid = trajectory_walk
    cb = codebook_named("trajectory")
    plan = interpret("left hand 4 inches higher", grid, codebook=cb)
    assert not [op for op in plan.operations if op.name == "shift_levels"]
    assert plan.goals and all(isinstance(g, MeasureGoal) and abs(g.margin - 0.1016) < 1e-6 for g in plan.goals)
    plan = interpret("bend the knees 20 degrees more", grid, codebook=cb)
    knees = {g.category: (g.direction, g.margin) for g in plan.goals if isinstance(g, MeasureGoal)}
    assert knees == {0: (-1, 20.0), 1: (-1, 20.0)}
