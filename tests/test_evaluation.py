"""Sanity checks of the Table-1 evaluation with the shipped evaluator, and `como eval --quick`.

The clips are Bandai-Namco dataset 1 (174 clips, built here from the shared archive in ~10 s).
Its training split (140 clips) was also in the evaluator's training data, so the checks on it
test that the metrics and the evaluator behave (matched texts are found, shuffled ones are not,
random codes are told apart from real motion); the held-out check uses the set's val + test
clips (34), which the evaluator never trained on.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from app.cli import main
from como_core.eval import metrics
from como_core.eval.decoder import scoring_codebook
from como_core.eval.table import (
    DEFAULT_EVALUATOR,
    ROWS,
    decode_grids,
    ground_truth_grids,
    make_eval_set,
    random_grids,
    real_motions,
)
from como_core.generation import load_models
from como_core.models.evaluator import load_evaluator
from como_core.models.text_encoder import CachedEncoder
from como_core.training.dataset import BuildInputs, DatasetSplit, build_dataset, load_split

CHANCE = np.array([1, 2, 3]) / metrics.R_PRECISION_BATCH


@pytest.fixture(scope="session")
def bandai1(shared_data, tmp_path_factory):
    root = tmp_path_factory.mktemp("bandai1")
    build_dataset(root / "ds", BuildInputs(bandai=[shared_data / "bandai" / "bandai-1.tar.xz"],
                                           cache_dir=root / "extract"), progress=False)
    return root / "ds"


@pytest.fixture(scope="session")
def models(minilm):
    return load_models(text_encoder=CachedEncoder(minilm))


@pytest.fixture(scope="session")
def evaluator():
    return load_evaluator(DEFAULT_EVALUATOR)


def _eval_set(data_dir, split_names, models, evaluator):
    codebook = scoring_codebook(models.decoder.codebook)
    parts = [load_split(data_dir, s, codebook) for s in split_names]
    joined = parts[0]
    for p in parts[1:]:     # concatenate the index; the arrays of each part are offset
        joined = DatasetSplit(
            "+".join(split_names), np.concatenate([joined.features, p.features]),
            np.concatenate([joined.joints, p.joints]), np.concatenate([joined.levels, p.levels]),
            np.concatenate([joined.frame_start, p.frame_start + len(joined.features)]),
            np.concatenate([joined.step_start, p.step_start + len(joined.levels)]),
            np.concatenate([joined.steps, p.steps]), joined.clips + p.clips, codebook)
    return make_eval_set(joined, models.text_encoder, evaluator.config.max_frames)


@pytest.fixture(scope="session")
def train_set(bandai1, models, evaluator):
    return _eval_set(bandai1, ["train"], models, evaluator)


@pytest.fixture(scope="session")
def embedded(train_set, models, evaluator):
    """Embeddings of the training clips: reference, re-cut, reconstructed, random codes, texts."""
    es = train_set
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        encode, codebook = evaluator.encode_motions, models.decoder.codebook
        out = {"reference": encode(real_motions(es)),
               "recut": encode(real_motions(es, np.random.default_rng(0))),
               "reconstruction": encode(decode_grids(models.decoder, ground_truth_grids(es))),
               "random": encode(decode_grids(models.decoder, random_grids(
                   codebook, es.steps, np.random.default_rng(0)))),
               "text": evaluator.encode_texts(np.stack([v[0] for v in es.text_vectors]))}
    finally:
        torch.set_num_threads(threads)
    return out


def test_real_against_real_gives_near_zero_fid_and_r_precision_well_above_chance(embedded):
    e = embedded
    assert metrics.fid(e["reference"], e["reference"]) == pytest.approx(0, abs=1e-6)
    fid_recut, fid_random = metrics.fid(e["recut"], e["reference"]), metrics.fid(e["random"], e["reference"])
    assert fid_recut < 0.05 * fid_random, (fid_recut, fid_random)
    top = metrics.r_precision(e["reference"], e["text"], rng=np.random.default_rng(0))
    assert top[0] > 8 * CHANCE[0] and top[2] > 5 * CHANCE[2], top


def test_shuffled_texts_drop_r_precision_to_chance(embedded):
    e = embedded
    rng = np.random.default_rng(1)
    shuffled = np.mean([metrics.r_precision(e["reference"], e["text"][rng.permutation(len(e["text"]))],
                                            rng=rng) for _ in range(30)], axis=0)
    np.testing.assert_allclose(shuffled, CHANCE, atol=0.03)
    matched = metrics.r_precision(e["reference"], e["text"], rng=rng)
    assert (matched > shuffled + 0.25).all(), (matched, shuffled)


def test_random_codes_score_clearly_worse_than_ground_truth_codes(embedded):
    e = embedded
    fid = {k: metrics.fid(e[k], e["reference"]) for k in ("reconstruction", "random")}
    assert fid["random"] > 5 * fid["reconstruction"], fid
    top = {k: metrics.r_precision(e[k], e["text"], rng=np.random.default_rng(2)) for k in fid}
    assert top["random"][2] < top["reconstruction"][2] - 0.3, top
    assert metrics.mm_dist(e["random"], e["text"]) > metrics.mm_dist(e["reconstruction"], e["text"])


def test_held_out_clips_are_matched_with_their_texts(bandai1, models, evaluator, one_thread):
    es = _eval_set(bandai1, ["val", "test"], models, evaluator)
    assert len(es) >= metrics.R_PRECISION_BATCH
    motion = evaluator.encode_motions(real_motions(es))
    text = evaluator.encode_texts(np.stack([v[0] for v in es.text_vectors]))   # test templates
    tops = np.mean([metrics.r_precision(motion, text, rng=np.random.default_rng(s)) for s in range(10)],
                   axis=0)
    assert tops[0] > 5 * CHANCE[0] and tops[2] > 4 * CHANCE[2], tops


def test_cli_quick_run_writes_the_table_and_json(bandai1, tmp_path, capsys):
    out = tmp_path / "table.json"
    assert main(["eval", "--data", str(bandai1), "--split", "train", "--quick", "--clips", "64",
                 "--runs", "2", "--mm-texts", "4", "--threads", "1", "--no-progress",
                 "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    for name in ROWS.values():
        assert name in printed
    assert "MPJPE" in printed and "fidelity" in printed
    report = json.loads(out.read_text())
    assert set(report["rows"]) == {"real", "reconstruction", "generation", "generation_no_keywords"}
    assert report["clips"] == 64 and report["config"]["runs"] == 2
    for key, row in report["rows"].items():
        assert len(row["r_precision"]) == 3 and len(row["runs"]["fid"]) == 2
        assert (row["mmodality"] is None) == (key in ("real", "reconstruction"))
        assert row["diversity"] > 0 and row["mm_dist"] > 0
    rows = report["rows"]
    assert rows["real"]["fid"] < rows["generation"]["fid"]
    assert rows["real"]["r_precision"][2] > 3 * CHANCE[2]
    assert rows["generation"]["mmodality"] > 0
    assert report["decoder_metrics"]["fidelity"] > 0.5


def test_eval_refuses_too_few_clips(bandai1, capsys):
    assert main(["eval", "--data", str(bandai1), "--split", "val", "--no-progress"]) == 2
    assert "needs at least 32" in capsys.readouterr().err
