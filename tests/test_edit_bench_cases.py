"""The edit benchmark's case files, and one case end to end through the harness and the CLI."""

from __future__ import annotations

import json
from collections import Counter, defaultdict

import pytest

from app.cli import main
from benchmarks.edits.cases import case_file, clip_path, load_cases, validate_case
from como_core.paths import shared_data

TEST, DEV = load_cases("test"), load_cases("dev")
# the later tuning splits, each written blind to the interpreter after the ones before it
LATER = {"dev2": load_cases("dev2"), "dev3": load_cases("dev3")}
ALL = TEST + DEV
needs_shared = pytest.mark.skipif(shared_data() is None, reason="needs the shared data (Bandai archives)")


def test_case_files_size_kinds_and_phrasings():
    assert len(ALL) >= 300
    kinds = Counter(c["kind"] for c in ALL)
    assert len(set(kinds) - {"impossible"}) >= 14
    for split in (TEST, DEV):
        phrasings = defaultdict(set)
        for c in split:
            phrasings[c["kind"]].add(c["instruction"])
        assert all(len(p) >= 5 for p in phrasings.values()), {k: len(p) for k, p in phrasings.items()}
    assert len({c["id"] for c in ALL}) == len(ALL)


def test_no_phrasing_in_both_splits():
    assert not {c["instruction"] for c in TEST} & {c["instruction"] for c in DEV}
    assert not {c["phrasing"] for c in TEST} & {c["phrasing"] for c in DEV}
    assert 0.4 <= len(TEST) / len(ALL) <= 0.6


@pytest.mark.parametrize("split", list(LATER))
def test_later_splits_share_no_phrasing_with_the_earlier_ones(split):
    """dev2 and dev3 were written later, blind to the interpreter: none of a later split's
    phrasings is in an earlier split, its ids and phrasing groups are its own, each on 2 clips."""
    cases = LATER[split]
    earlier = ALL + [c for s in list(LATER)[:list(LATER).index(split)] for c in LATER[s]]
    assert len(cases) >= 200 and len({c["kind"] for c in cases}) == 15
    assert all(c["id"].startswith(f"{split}-") and c["phrasing"].startswith(f"{split}-") for c in cases)
    assert not {c["instruction"] for c in cases} & {c["instruction"] for c in earlier}
    assert not {c["phrasing"] for c in cases} & {c["phrasing"] for c in earlier}
    assert len({c["id"] for c in cases + earlier}) == len(cases + earlier)
    clips = defaultdict(set)
    for c in cases:
        clips[c["phrasing"]].add((c["clip"], tuple(c.get("frames", ()))))
    assert all(len(v) == 2 for v in clips.values()), {k: v for k, v in clips.items() if len(v) != 2}
    assert all((c["expect"] == "refuse") == (c["kind"] == "impossible") for c in cases)


def test_impossible_cases_expect_a_refusal_and_others_an_edit():
    assert all((c["expect"] == "refuse") == (c["kind"] == "impossible") for c in ALL)
    assert sum(c["expect"] == "refuse" for c in TEST) >= 5


def test_validation_names_the_line_and_the_field(tmp_path):
    good = dict(TEST[0])
    validate_case(good, "x:1")
    for bad, field in (({**good, "expect": "maybe"}, "expect"), ({**good, "parts": ["tail"]}, "tail"),
                       ({**good, "checks": [{"type": "teleport", "window": "all"}]}, "teleport"),
                       ({**good, "frames": [5, 2]}, "frames"),
                       ({k: v for k, v in good.items() if k != "clip"}, "clip")):
        with pytest.raises(ValueError, match=f"x:7.*{field}"):
            validate_case(bad, "x:7")


@needs_shared
def test_every_clip_resolves():
    for clip in sorted({c["clip"] for c in ALL + LATER["dev2"] + LATER["dev3"]}):
        assert clip_path(clip).is_file(), clip


@needs_shared
def test_one_case_end_to_end_through_the_harness():
    from benchmarks.edits.harness import BenchConfig, Editor, run_case

    editor = Editor(BenchConfig())
    raise_case = next(c for c in DEV if c["id"] == "dev-raise_lower-01-0")      # "lift the left arm over ..."
    rec = run_case(editor, raise_case)
    assert rec["outcome"] in ("pass", "fail") and isinstance(rec["passed"], bool)
    assert [c["type"] for c in rec["checks"]] == [c["type"] for c in raise_case["checks"]]
    assert rec["ms_draft"] > 0 and rec["ms_refined"] > 0
    phys = rec["physics"]
    assert phys["contacts"] > 0 and phys["penetration_cm"] <= 0 and phys["unnamed_cm"] >= 0
    assert rec["passes_on_source"] is False                    # the unedited walk does not raise the arm
    impossible = next(c for c in DEV if c["kind"] == "impossible")
    rec = run_case(editor, impossible)
    assert rec["passed"] == (rec["outcome"] == "refused")


@needs_shared
def test_cli_runs_a_kind_and_writes_json_and_markdown(tmp_path, capsys):
    out, md = tmp_path / "r.json", tmp_path / "EDIT_BENCHMARK.md"
    md.write_text("# Edit benchmark\n\nhand-written\n")
    assert main(["bench", "edits", "--split", "dev", "--kind", "impossible", "--no-progress",
                 "--json", str(out), "--markdown", str(md)]) == 0
    report = json.loads(out.read_text())
    assert {c["kind"] for c in report["cases"]} == {"impossible"}
    assert report["summary"]["rows"]["all"]["runs"] == sum(c["kind"] == "impossible" for c in DEV)
    text = md.read_text()
    assert "hand-written" in text and "<!-- bench:dev -->" in text and "como bench edits --split dev" in text
    assert "impossible" in capsys.readouterr().out
    # a rerun replaces its block and keeps the rest
    assert main(["bench", "edits", "--split", "dev", "--kind", "impossible", "--no-progress",
                 "--markdown", str(md)]) == 0
    assert md.read_text().count("<!-- bench:dev -->") == 1 and "hand-written" in md.read_text()


def test_cli_rejects_an_unknown_kind(capsys):
    assert main(["bench", "edits", "--kind", "juggling", "--no-progress"]) == 2
    assert "juggling" in capsys.readouterr().err


def test_case_files_live_in_the_checkout():
    assert case_file("test").name == "cases_test.jsonl" and case_file("test").is_file()
