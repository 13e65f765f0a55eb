"""The refusal gate on words the tables lack: misspellings read as the table word meant, hedges
and fillers set aside by meaning, remarks and request frames that say nothing; while words that
name what no motion edit can do (a colour, a sound, the camera, clothes, a prop, a second person,
the face) still refuse, naming the word. Phrasings from the gate's practice set
(benchmarks/edits/practice_gate.jsonl), each judged on the output joints by its case's checks."""

from __future__ import annotations

import functools
import json

import pytest

from benchmarks.edits.cases import HERE, validate_case
from como_core.editing.interpret.semantic import shared_matcher
from como_core.editing.interpret.spelling import Speller
from como_core.paths import shared_data

pytestmark = pytest.mark.usefixtures("one_thread")
needs_shared = pytest.mark.skipif(shared_data() is None, reason="the shared data (Bandai takes) is not here")


@functools.cache
def practice() -> dict[str, dict]:
    rows = [json.loads(line) for line in (HERE / "practice_gate.jsonl").read_text().splitlines() if line]
    for n, case in enumerate(rows, 1):
        validate_case(case, f"practice_gate.jsonl:{n}")
    return {c["id"]: {**c, "split": "practice"} for c in rows}


@functools.cache
def editor():
    from benchmarks.edits.harness import BenchConfig, Editor

    return Editor(BenchConfig(split="dev"))


@functools.cache
def speller() -> Speller:
    return Speller().load()


@pytest.mark.parametrize("written, meant", [("straigten", "straighten"), ("hault", "halt"),
                                            ("rigth", "right"), ("spred", "spread"), ("furhter", "further"),
                                            ("teh", "the"), ("ovr", "over"), ("stablity", "stability")])
def test_a_misspelt_word_reads_as_the_table_word_meant(written, meant):
    assert speller().correct(written) == meant


@pytest.mark.parametrize("word", ["shirt", "dancer", "sword", "camera", "honestly", "knes", "lft"])
def test_words_of_their_own_and_unclear_ones_stay_as_written(word):
    # English words keep their meaning (a shirt is no "short"); "knes" is as near "knee" as "knees"
    assert speller().correct(word) is None


def test_hedges_read_as_harmless_and_things_outside_the_motion_do_not():
    matcher = shared_matcher().load()
    hedges = ["honestly", "totally", "tbh", "seriously", "genuinely"]
    assert set(matcher.harmless(hedges)) == set(hedges)
    assert matcher.harmless(["purple", "camera", "hat", "twice", "again", "sounds", "sing", "barely"]) == {}


# (id, the mechanism that lets it through); each refused before the gate's changes
PASSING = [
    ("gate-bend-60", "a misspelling: 'straigten the right arm'"),
    ("gate-stop-62", "a misspelling: 'hault at the end'"),
    ("gate-only-27", "a hedge: 'honestly raise nothing but the left arm'"),
    ("gate-spread_close-20", "a hedge frame: 'i think the feet should be wider apart'"),
    ("gate-instead-21", "a remark: '..., it reads better'"),
    ("gate-contact-51", "a simile with its own subject: 'like his stomach hurts'"),
    ("gate2-raise_lower-01", "a side letter: 'R hand above head'"),
    ("gate-add_remove-56", "a remark: '..., that would be cool'"),
]


@needs_shared
@pytest.mark.parametrize("case_id, why", PASSING)
def test_wrapped_phrasings_edit_and_pass_their_checks(case_id, why):
    from benchmarks.edits.harness import run_case

    rec = run_case(editor(), practice()[case_id])
    assert rec["outcome"] == "pass", (why, rec.get("reason"), rec.get("checks"))


@needs_shared
@pytest.mark.parametrize("case_id, said", [("gate-impossible-67", "'blue'"), ("gate-impossible-73", "'sounds'"),
                                           ("gate-impossible-72", "'camera'"), ("gate-impossible-70", "'dog'"),
                                           ("gate-impossible-74", "'pants'"), ("gate2-impossible-48", "'shout'"),
                                           ("gate2-impossible-39", "no codes for the face")])
def test_words_outside_the_motion_still_refuse_naming_the_word(case_id, said):
    from benchmarks.edits.harness import run_case

    rec = run_case(editor(), practice()[case_id])
    assert rec["outcome"] == "refused" and said in rec["reason"], rec.get("reason")


@functools.cache
def _raise_grid():
    from como_core.codebook import PAPER_CODEBOOK
    from como_core.formats import load_motion
    from como_core.paths import SAMPLES
    from como_core.posecodes import encode

    return encode(load_motion(SAMPLES / "deepmimic_walk.txt").joints, codebook=PAPER_CODEBOOK)


def _ops(instruction: str):
    from como_core.editing.interpret.interpreter import interpret

    return [(op.name, repr(op.args)) for op in interpret(instruction, _raise_grid(), complete=False).operations]


@pytest.mark.parametrize("said", ["raise the left hand. He's late for his own wedding.",
                                  "raise the left hand, it reads better",
                                  "raise the left hand? its for a scene im making",
                                  "raise the left hand, like hes passing a friend on the street"])
def test_a_sentence_or_simile_about_who_or_why_plans_the_same_edit(said):
    assert _ops(said) == _ops("raise the left hand")


@pytest.mark.parametrize("said, word", [("raise the left hand. it should be red", "red"),
                                        ("raise the left hand. He's wearing a hat.", "hat"),
                                        ("raise the left hand, he's holding a sword", "sword")])
def test_a_remark_that_asks_for_something_or_names_a_thing_still_refuses(said, word):
    from como_core.editing.interpret.interpreter import interpret
    from como_core.editing.plan import EditNotUnderstood

    with pytest.raises(EditNotUnderstood, match=f"'{word}'"):
        interpret(said, _raise_grid(), complete=False)
