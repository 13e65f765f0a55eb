"""Decoder evaluation: per-source errors, code fidelity, and `como eval decoder`."""

import json

import numpy as np
import pytest
import torch

from app.cli import main
from como_core.codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK, Codebook
from como_core.eval.decoder import ALL, evaluate, evaluate_decoder, report_lines, scoring_codebook
from como_core.models.checkpoint import save_checkpoint
from como_core.models.decoder import Decoder, DecoderConfig, load_decoder
from como_core.posecodes import encode
from como_core.training.dataset import load_split, load_stats

pytestmark = pytest.mark.usefixtures("one_thread")

TINY = dict(code_dim=24, width=24, depth=1)


def _checkpoint(path, data_dir, codebook="paper", seed=0):
    torch.manual_seed(seed)
    model = Decoder(DecoderConfig.for_codebook(codebook, **TINY))
    model.set_normalization(*load_stats(data_dir))
    save_checkpoint(path, model, {"kind": "decoder", "config": model.config_dict()})
    return path


@pytest.fixture(scope="module")
def paper_ckpt(tiny_dataset, tmp_path_factory):
    return _checkpoint(tmp_path_factory.mktemp("eval") / "paper", tiny_dataset)


@pytest.fixture(scope="module")
def trajectory_ckpt(tiny_dataset, tmp_path_factory):
    return _checkpoint(tmp_path_factory.mktemp("eval") / "traj", tiny_dataset, "trajectory", 1)


def test_scoring_codebook_adds_trajectory_codes_to_the_paper_ones():
    assert scoring_codebook(PAPER_CODEBOOK) is TRAJECTORY_CODEBOOK
    assert scoring_codebook(TRAJECTORY_CODEBOOK) is TRAJECTORY_CODEBOOK
    rows = PAPER_CODEBOOK.rows
    own = Codebook((rows[1], rows[0], rows[3], rows[2]))   # not a prefix of the trajectory one
    assert scoring_codebook(own) is own


def test_report_per_source_adds_up_and_matches_the_trainer(paper_ckpt, tiny_dataset):
    report = evaluate_decoder(paper_ckpt, tiny_dataset, "train", progress=False)
    split = load_split(tiny_dataset, "train")
    sources = {c["source"] for c in split.clips}
    assert set(report["sources"]) == sources | {ALL}
    assert report["codebook"] == "paper" and not report["trajectory_is_input"]
    every = report["sources"][ALL]
    parts = [m for s, m in report["sources"].items() if s != ALL]
    assert every["clips"] == len(split) == sum(m["clips"] for m in parts)
    assert every["frames"] == len(split.features) == sum(m["frames"] for m in parts)
    for key in ("mpjpe_mm", "root_mm", "mpjpe_local_mm"):     # frame-weighted
        pooled = sum(m[key] * m["frames"] for m in parts) / every["frames"]
        assert every[key] == pytest.approx(pooled, rel=1e-9)
    trainer = evaluate(load_decoder(paper_ckpt), split)
    for key in ("mpjpe_mm", "root_mm", "mpjpe_local_mm"):
        assert every[key] == pytest.approx(trainer[key], rel=1e-5)
    assert every["fidelity"] == every["fidelity_paper"]       # the paper decoder's inputs
    assert 0 <= every["fidelity_trajectory"] <= 1
    assert len(report["categories"]) == 74
    assert [c["input"] for c in report["categories"]] == [True] * 70 + [False] * 4


def test_fidelity_is_the_share_of_cells_that_reparse_to_the_grid(paper_ckpt, tiny_dataset):
    report = evaluate_decoder(paper_ckpt, tiny_dataset, "train", progress=False)
    model = load_decoder(paper_ckpt)
    split = load_split(tiny_dataset, "train", TRAJECTORY_CODEBOOK)
    agree, cells = np.zeros(74), 0
    for i in range(len(split)):
        levels, _, _ = split.clip(i)
        # the report scores the network alone (no conformance pass after it)
        agree += (encode(model.decode_levels(levels[:, :70], conform=False), TRAJECTORY_CODEBOOK) == levels).sum(0)
        cells += len(levels)
    every = report["sources"][ALL]
    assert every["fidelity_paper"] == pytest.approx(agree[:70].sum() / (70 * cells), abs=1e-9)
    assert every["fidelity_trajectory"] == pytest.approx(agree[70:].sum() / (4 * cells), abs=1e-9)
    np.testing.assert_allclose([c["fidelity"] for c in report["categories"]], agree / cells,
                               atol=1e-9)
    moving = every["trajectory_moving_cells"]
    assert moving == sum(c["said_cells"] for c in report["categories"][70:])


def test_perfect_reconstruction_scores_zero_error_and_full_fidelity(tiny_dataset, monkeypatch):
    """A decoder that returns the true motion: errors 0, every cell re-parses to its input."""
    from como_core.eval import decoder as ev

    split = load_split(tiny_dataset, "train", TRAJECTORY_CODEBOOK)
    truth = iter([split.clip(i)[2] for i in range(len(split))])
    model = Decoder(DecoderConfig.for_codebook("trajectory", **TINY))
    monkeypatch.setattr(model, "joints", lambda pred: torch.from_numpy(next(truth))[None])
    report = ev.evaluate_split(model, split, progress=False)
    every = report["sources"][ALL]
    assert every["mpjpe_mm"] == 0 and every["root_mm"] == 0 and every["mpjpe_local_mm"] == 0
    assert every["fidelity"] == every["fidelity_paper"] == every["fidelity_trajectory"] == 1.0
    assert report["trajectory_is_input"] and report["num_categories"] == 74


def test_trajectory_decoder_report(trajectory_ckpt, tiny_dataset):
    report = evaluate_decoder(trajectory_ckpt, tiny_dataset, "train", progress=False)
    every = report["sources"][ALL]
    assert report["codebook"] == "trajectory" and report["trajectory_is_input"]
    cells_74 = (70 * every["fidelity_paper"] + 4 * every["fidelity_trajectory"]) / 74
    assert every["fidelity"] == pytest.approx(cells_74, rel=1e-9)
    lines = report_lines(report)
    assert "trajectory codes (input)" in lines[-1]
    assert any(line.startswith(ALL) for line in lines)


def test_cli_eval_decoder(paper_ckpt, tiny_dataset, tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["eval", "decoder", str(paper_ckpt), "--data", str(tiny_dataset), "--split",
                 "train", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "MPJPE" in printed and "fidelity" in printed and f"wrote {out}" in printed
    report = json.loads(out.read_text())
    assert report["split"] == "train" and ALL in report["sources"]
    assert main(["eval", "decoder", str(tmp_path / "missing"), "--data", str(tiny_dataset)]) == 2
    assert "como: error:" in capsys.readouterr().err
    assert main(["eval", "decoder", str(paper_ckpt), "--data", str(tmp_path / "nowhere")]) == 2
    assert "no dataset here" in capsys.readouterr().err
    assert main(["eval", "decoder", str(paper_ckpt), "--data", str(tiny_dataset)]) == 2
    assert "the test split has no clips" in capsys.readouterr().err   # the tiny set has none
