"""The three trainers under torchrun: 2 CPU processes (gloo) end with identical weights, having
sampled different batches; the logged losses are the mean of the ranks' own; rank 0 alone logs
and saves; a resumed run goes on from rank 0's checkpoint with each rank's own batch stream."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from como_core.models.checkpoint import read_checkpoint
from como_core.models.decoder import load_decoder
from como_core.models.evaluator import load_evaluator
from como_core.models.generator import load_generator
from como_core.training.dataset import load_split, load_stats

from ddp_worker import configs, digest, weights_digest
from support import WAIT_S

ROOT = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).with_name("ddp_worker.py")


def torchrun(*args: str, env: dict | None = None) -> str:
    """Run ddp_worker.py on 2 CPU processes (gloo); its whole output, or the test fails showing it."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "CUDA_VISIBLE_DEVICES": "", **(env or {}),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
           str(WORKER), *args]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        output, _ = proc.communicate(timeout=WAIT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)     # torchrun and its workers: their own session
        output, _ = proc.communicate()
        pytest.fail(f"torchrun did not finish in {WAIT_S} s:\n{output}")
    if proc.returncode != 0:
        pytest.fail(f"torchrun exited with {proc.returncode}:\n{output}")
    return output


def ranks_agree(out: Path, steps: int) -> dict:
    """Rank 0's record, after checking that both ranks reached ``steps`` with the same weights
    from different batches."""
    r0, r1 = (json.loads((out / f"rank{r}.json").read_text()) for r in (0, 1))
    assert (r0["rank"], r1["rank"]) == (0, 1) and r0["world_size"] == r1["world_size"] == 2
    assert r0["step"] == r1["step"] == steps
    assert r0["best_step"] == r1["best_step"] is not None     # rank 0's best, shared
    assert r0["weights"] == r1["weights"]                      # DDP kept the replicas identical
    assert r0["first_batch"] != r1["first_batch"]              # each rank sampled its own batches
    assert r0["threads"] == 1
    assert r0["logged"] == r1["logged"] and set(r0["logged"]) == set(r0["own"])
    for k, logged in r0["logged"].items():              # fit's log: the mean over the ranks
        assert r0["own"][k] != r1["own"][k] or k == "length"   # (0 on both: no length head)
        assert logged == pytest.approx((r0["own"][k] + r1["own"][k]) / 2, rel=1e-6, abs=1e-9)
    return r0


def saved_once(out: Path, steps: int) -> None:
    """Rank 0 alone wrote the log and the checkpoints (no other rank's lines or files)."""
    log = (out / "train.log").read_text()
    assert log.count(f" val step {steps} ") == 1
    assert "torchrun: 2 processes on cpu, global batch 8" in log
    assert sorted(p.name for p in out.iterdir()) == [
        "best.json", "best.safetensors", "last.json", "last.safetensors",
        "rank0.json", "rank1.json", "train.log"]
    meta = read_checkpoint(out / "last")[0]
    assert meta["step"] == steps
    assert len(meta["rng_ranks"]) == 2 and meta["rng_ranks"][0] != meta["rng_ranks"][1]
    assert meta["rng"] == meta["rng_ranks"][0]


def test_decoder_data_parallel_with_resume(tiny_dataset, tmp_path):
    out = tmp_path / "dec"
    torchrun("decoder", str(tiny_dataset), str(out), "--steps", "2")
    first = ranks_agree(out, 2)
    saved_once(out, 2)
    assert weights_digest(load_decoder(out / "last")) == first["weights"]
    saved = read_checkpoint(out / "last")[0]

    # every rank loads rank 0's checkpoint, and continues its own batch stream
    torchrun("decoder", str(tiny_dataset), str(out), "--steps", "4", "--resume")
    ranks_agree(out, 4)
    saved_once(out, 4)
    assert "resumed from" in (out / "train.log").read_text()
    module, cfg, _ = configs("decoder", 4)
    train, (mean, std) = load_split(tiny_dataset, "train"), load_stats(tiny_dataset)
    for rank in (0, 1):
        rng = np.random.default_rng()
        rng.bit_generator.state = saved["rng_ranks"][rank]
        resumed = json.loads((out / f"rank{rank}.json").read_text())
        assert digest(*module.make_batch(train, rng, cfg, mean, std)) == resumed["first_batch"]


@pytest.mark.parametrize("trainer, load", [("generator", load_generator), ("evaluator", load_evaluator)])
def test_text_conditioned_trainers_data_parallel(trainer, load, tiny_dataset, tmp_path):
    out, cache = tmp_path / trainer, tmp_path / "cache"
    torchrun(trainer, str(tiny_dataset), str(out), "--steps", "2", env={"COMO_CACHE": str(cache)})
    record = ranks_agree(out, 2)
    saved_once(out, 2)
    assert weights_digest(load(out / "last")) == record["weights"]
    assert len(list(cache.glob("text-embeddings-*.npz"))) == 1    # rank 0 embedded, rank 1 read it
