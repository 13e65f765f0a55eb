"""The edit benchmark: step alignment, scores on cases whose answer we know, the report's shape."""

import json

import numpy as np
import pytest
import torch

from app.cli import main
from benchmarks.plans import cases as bench_cases
from benchmarks.plans import harness as B
from benchmarks.plans import report as report_text
from como_core.codebook import PAPER_CODEBOOK
from como_core.editing.grid.ops import apply_plan
from como_core.editing.motion.splice import SPLICES, splice
from como_core.editing.plan import EditPlan, Operation
from como_core.models.checkpoint import save_checkpoint
from como_core.models.decoder import Decoder, DecoderConfig
from como_core.posecodes import encode
from como_core.training.dataset import load_split, load_stats

pytestmark = pytest.mark.usefixtures("one_thread")


def _grid(rng, steps):
    return rng.integers(0, PAPER_CODEBOOK.sizes, size=(steps, PAPER_CODEBOOK.num_categories))


def _plan(*ops):
    return EditPlan("test", (0, 1), tuple(Operation(name, args) for name, args in ops))


@pytest.fixture(scope="module")
def decoder(tiny_dataset):
    torch.manual_seed(0)
    model = Decoder(DecoderConfig(code_dim=24, width=24, depth=1)).eval()
    model.set_normalization(*load_stats(tiny_dataset))
    return model


@pytest.fixture(scope="module")
def clip(tiny_dataset):
    split = load_split(tiny_dataset, "train")
    i = int(np.argmax(split.steps))
    grid, _, joints = split.clip(i)
    return grid, joints


def test_step_map_replays_stretches_inserts_and_cuts():
    grid = _grid(np.random.default_rng(0), 30)          # rows all different
    plan = _plan(("time_stretch", {"start": 20, "end": 26, "factor": 1.5}),
                 ("insert_steps", {"start": 12, "steps": 3}),
                 ("delete_steps", {"start": 2, "end": 5}))
    edited = apply_plan(grid, plan)
    idx, retimed = B.step_map(plan, len(grid))
    assert len(idx) == len(edited) == 30 + 3 + 3 - 3
    new = idx < 0
    assert new.sum() == 3 and (edited[~new] == grid[idx[~new]]).all()
    assert (edited[new] == grid[11]).all()              # a pause holds the step before
    assert retimed.sum() == 9 + 3 + 1                   # stretched, inserted, after the cut


def test_scores_on_a_known_answer():
    rng = np.random.default_rng(1)
    source = _grid(rng, 10)
    edited = source.copy()
    cells = [(6, 3), (7, 3), (8, 3), (9, 3)]
    for s, k in cells:
        edited[s, k] = (source[s, k] + 1) % PAPER_CODEBOOK.sizes[k]
    reparsed = edited.copy()
    reparsed[9, 3] = source[9, 3]                       # one edit not realized
    reparsed[0, 0] = (source[0, 0] + 1) % PAPER_CODEBOOK.sizes[0]   # one untouched cell changed
    joints = rng.normal(size=(40, 22, 3))
    counts = B.score_run(source, edited, B.step_map(_plan(), 10), reparsed, source, joints, joints)
    assert counts["edited"] == 4 and counts["realized"] == 3            # adherence 75 %
    arm = len(PAPER_CODEBOOK.categories_for_part("right arm"))         # category 3: R-elbow
    assert counts["companions"] == 4 * (arm - 1) and counts["completed"] == 0
    assert counts["untouched"] == 10 * 70 - 4 - 4 * (arm - 1)          # other body parts
    assert counts["kept_source"] == counts["kept_unedited"] == counts["untouched"] - 1
    assert counts["retimed"] == 0
    assert counts["outside_frames"] == 6 * 4 and counts["outside_m"] == 0.0   # steps 0-5


def test_pose_error_ignores_where_the_body_stands_and_faces(clip):
    grid, joints = clip
    c, s = np.cos(0.7), np.sin(0.7)                                   # turned 0.7 rad about Y
    x, z = joints[..., 0], joints[..., 2]
    moved = np.stack([c * x + s * z, joints[..., 1], -s * x + c * z], -1) + [1.0, 0.0, -2.0]
    counts = B.score_run(grid, grid, B.step_map(_plan(), len(grid)), grid, grid, joints, moved)
    assert counts["outside_m"] / counts["outside_frames"] > 1.0       # meters away
    assert counts["outside_pose_m"] / counts["outside_frames"] < 1e-4


def test_an_identity_plan_preserves_every_cell(clip, decoder):
    grid, joints = clip
    plan = _plan()                                      # changes nothing
    edited = apply_plan(grid, plan)
    for method in SPLICES:
        out = splice(method, decoder, joints, grid, edited)
        unedited = encode(splice(method, decoder, joints, grid, grid))
        counts = B.score_run(grid, edited, B.step_map(plan, len(grid)), encode(out), unedited,
                             joints, out)
        assert counts["edited"] == counts["retimed"] == 0
        assert counts["kept_unedited"] == counts["untouched"] == grid.size    # 100 %
        assert counts["outside_frames"] == 4 * len(grid)
    # crossfade keeps the source itself: also 100 % against the source grid, 0 mm
    assert counts["kept_source"] == grid.size and counts["outside_m"] == 0.0


def test_report_structure_and_refusals(tiny_dataset, decoder):
    split = load_split(tiny_dataset, "train")
    cases = (bench_cases.EditCase("raise the left hand at the end", "add/remove action", "any"),
             bench_cases.EditCase("keep both knees deeply bent", "body part", "any"),
             bench_cases.EditCase("twice as fast", "speed", "any"),
             bench_cases.EditCase("more energetic", "style/mood", "any"),
             bench_cases.EditCase("do a cartwheel", "add/remove action", "any"))
    report = B.run_benchmark(decoder, split, cases, clips_per_case=2)
    assert report["runs"] == 10 and report["refused"] == 2
    assert set(report["table"]) == {*bench_cases.KINDS, "all"}
    for kind, by in report["table"].items():
        assert set(by) == set(SPLICES)
        for s in by.values():
            assert s["runs"] == {"add/remove action": 2, "all": 8}.get(kind, 2)
            for key in B.RATES:
                assert s[key] is None or 0.0 <= s[key] <= 1.0
            assert s["time_ms_median"] <= s["time_ms_p95"]
    assert report["table"]["add/remove action"]["decode"]["refused"] == 2
    speed = report["table"]["speed"]["decode"]
    assert speed["edited"] == 0 and speed["retimed"] > 0 and speed["adherence"] == speed["timing"]
    assert report["verdict"]["default"] in (*SPLICES, None)
    assert len(report["refusals"]) == 2 and "cartwheel" in report["refusals"][0]["instruction"]
    json.dumps(report)
    lines = report_text.report_lines(report)
    assert lines[1].split()[:2] == ["edit", "type"] and len(lines) == 3 + 5 * len(SPLICES) + 2
    assert "| edit type | splice |" in report_text.markdown(report)


def test_completion_on_and_off_score_the_same_cells(tiny_dataset, decoder):
    split = load_split(tiny_dataset, "train")
    cases = (bench_cases.EditCase("raise the left hand at the end", "add/remove action", "any"),
             bench_cases.EditCase("keep both knees deeply bent", "body part", "any"))
    report = B.run_benchmark(decoder, split, cases, clips_per_case=1, methods=("crossfade",),
                             completion=(True, False))
    on, off = (report["table"]["all"][v] for v in ("crossfade", "crossfade, no completion"))
    assert on["completion"] is True and off["completion"] is False
    for key in ("edited", "untouched", "companions"):       # the user's edit decides the cells
        assert on[key] == off[key]
    assert on["completed"] > 0 and off["completed"] == 0
    run = report["per_run"][0]
    assert "complete_pose" in run["crossfade"]["operations"]
    assert "complete_pose" not in run["crossfade, no completion"]["operations"]
    lines = report_text.report_lines(report)
    assert any(line.startswith("pose completion (crossfade): adherence") for line in lines)
    assert "| edit type | splice | completion |" in report_text.markdown(report)


def test_the_cases_cover_the_four_types_and_every_clip_group():
    assert len(bench_cases.CASES) >= 40
    assert {c.kind for c in bench_cases.CASES} == set(bench_cases.KINDS)
    assert all(sum(c.kind == k for c in bench_cases.CASES) >= 10 for k in bench_cases.KINDS)
    assert {c.suits for c in bench_cases.CASES} <= set(bench_cases.CLIP_GROUPS)
    assert len({c.instruction for c in bench_cases.CASES}) == len(bench_cases.CASES)


def test_cli_writes_json_and_markdown(tiny_dataset, decoder, tmp_path, capsys):
    ckpt = tmp_path / "dec"
    save_checkpoint(ckpt, decoder, {"kind": "decoder", "config": decoder.config_dict()})
    out, md = tmp_path / "r.json", tmp_path / "r.md"
    assert main(["bench", "plans", "--decoder", str(ckpt), "--data", str(tiny_dataset),
                 "--split", "train", "--clips-per-case", "1", "--json", str(out),
                 "--markdown", str(md)]) == 0
    report = json.loads(out.read_text())
    assert report["checkpoint"] == str(ckpt) and report["cases"] == len(bench_cases.CASES)
    assert report["threads"] == 1 and "core CPU" in report["machine"]
    text = md.read_text()
    assert "como bench plans" in text and str(ckpt) in text
    assert "pres. vs source" in capsys.readouterr().out
    # a rerun rewrites the tables and keeps the hand-written notes
    md.write_text(text.replace("## What the numbers mean", "## Notes\n\nby hand\n\n"
                                                           "## What the numbers mean"))
    assert main(["bench", "plans", "--decoder", str(ckpt), "--data", str(tiny_dataset),
                 "--split", "train", "--clips-per-case", "1", "--markdown", str(md)]) == 0
    again = md.read_text()
    assert again.count("by hand") == 1 and again.index("## Notes") < again.index("## The cases")
