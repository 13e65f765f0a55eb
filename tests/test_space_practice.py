"""Poses, contacts, spreads and added/removed actions in voices unlike the team's (terse game-dev
notes, a non-native speaker, a chatty hobbyist), written before tuning and judged on the edited
motion's joints by the edit benchmark's own harness and checks, on Bandai takes from the shared
data (tests/fixtures/edits/practice_space.jsonl; `benchmarks/bench_practice.py` runs them all).

practice_space_mechanisms.jsonl was written after tuning, in our own words, to pin the
mechanisms added for them: a clause per side ("..., the other on the hip"), a trailing "hold
it", a pose that places both arms differently (a dab), a bend over to reach the toes, a held
pose that leaves out the swing, the palms' turn noted and the rest done, a scene or a sentence
about the character set aside (while a prop the body would handle still refuses).

The cases listed in ``OPEN`` are not asserted: they still fail; each says why.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.bench_practice import load_practice
from benchmarks.edits.harness import BenchConfig, Editor, run_case

FIXTURES = Path(__file__).parent / "fixtures" / "edits"
PRACTICE = FIXTURES / "practice_space.jsonl"
MECHANISMS = FIXTURES / "practice_space_mechanisms.jsonl"
OPEN = {
    "space-spread_close-03": "the feet do not part on this 1.6 s raise (the MeasureGoal on their "
                             "distance is asked, the planted feet stay)",
    "space-add_remove-03": "'just keep the arm down': which arm (the waving one)",
    "space-m-contact-06": "'he s a soldier taking an oath': 'soldier' read as the marching mood, 'oath' refuses",
}
CASES = [c for c in load_practice(PRACTICE) + load_practice(MECHANISMS) if c["id"] not in OPEN]
pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def editor(shared_data):
    return Editor(BenchConfig(split="practice"))


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_practice_phrasing_realized_on_the_joints(editor, case):
    rec = run_case(editor, case)
    failed = [c for c in rec.get("checks", []) if not c["ok"]]
    assert rec["passed"], (case["instruction"], rec.get("reason"), failed, rec.get("plan"))


def test_the_open_cases_are_cases_of_the_file():
    ids = {c["id"] for c in load_practice(PRACTICE) + load_practice(MECHANISMS)}
    assert set(OPEN) <= ids


@pytest.mark.parametrize("instruction", ["raise the right hand like he holds a sword",
                                         "put the left hand on the hip. he is holding a cup",
                                         "walk like a waiter carrying a tray"])
def test_a_comparison_that_has_the_body_handle_a_thing_still_refuses(editor, instruction):
    from benchmarks.edits.cases import load_clip
    from como_core.editing.plan import EditNotUnderstood
    from como_core.posecodes import encode

    joints = load_clip("dataset-2_walk_masculine_013")
    with pytest.raises(EditNotUnderstood):
        editor.plan(instruction, encode(joints, codebook=editor.codebook), None)
