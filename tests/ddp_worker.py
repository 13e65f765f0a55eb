"""One rank of test_distributed.py's torchrun job: a few steps of a trainer with a tiny model.

    torchrun --standalone --nproc_per_node 2 tests/ddp_worker.py decoder DATA OUT --steps 4

Afterwards each rank writes ``OUT/rank<r>.json``: a digest of its final weights and of the first
batch it sampled, its own mean loss parts over the last log window and the logged (rank-averaged)
ones, for the test to compare across ranks. ``configs`` are also test_fit.py's tiny runs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import torch


def digest(*tensors) -> str:
    """sha1 over tensors (nested tuples of them, too), bit for bit."""
    h = hashlib.sha1()
    for t in tensors:
        if isinstance(t, (tuple, list)):
            h.update(digest(*t).encode())
        else:
            h.update(np.ascontiguousarray(t.detach().cpu().numpy()).tobytes())
    return h.hexdigest()


def weights_digest(model: torch.nn.Module) -> str:
    state = model.state_dict()
    return digest(*(state[k] for k in sorted(state)))


TASKS = {"decoder": "DecoderTask", "generator": "GeneratorTask", "evaluator": "EvaluatorTask"}


def configs(trainer: str, steps: int, val_every: int = 2, log_every: int = 2):
    """(trainer module, TrainConfig, model config) of the tiny runs (a constant learning rate:
    a run resumed at any step can match an uninterrupted one)."""
    constant_lr = dict(warmup_steps=0, min_lr_ratio=1.0)   # the same schedule for any total
    common = dict(steps=steps, batch_size=4, val_every=val_every, log_every=log_every, threads=1,
                  **constant_lr)
    if trainer == "decoder":
        from como_core.models.decoder import DecoderConfig
        from como_core.training import train_decoder as module

        return module, module.TrainConfig(window_steps=8, **common), DecoderConfig(code_dim=16, width=16, depth=1)
    if trainer == "generator":
        from como_core.models.generator import GeneratorConfig
        from como_core.training import train_generator as module

        return module, module.TrainConfig(**common), GeneratorConfig(width=16, layers=1, heads=2, max_steps=12)
    from como_core.models.evaluator import EvaluatorConfig
    from como_core.training import train_evaluator as module

    return module, module.TrainConfig(**common), EvaluatorConfig(width=16, hidden=16, text_width=32,
                                                                 embed_dim=8)


def trainer_of(module, trainer: str):
    return getattr(module, f"train_{trainer}")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("trainer", choices=list(TASKS))
    p.add_argument("data")
    p.add_argument("out")
    p.add_argument("--steps", type=int, default=4)
    p.add_argument("--val-every", type=int, default=2)
    p.add_argument("--resume", action="store_true")
    args = p.parse_args()
    module, cfg, model_cfg = configs(args.trainer, args.steps, args.val_every)
    train = trainer_of(module, args.trainer)

    first_batch, parts = [], []
    make_batch = module.make_batch

    def recording_make_batch(*a, **kw):       # the trainer's first call is its first training batch
        batch = make_batch(*a, **kw)
        if not first_batch:
            first_batch.append(digest(*batch))
        return batch

    module.make_batch = recording_make_batch
    task = getattr(module, TASKS[args.trainer])
    task_loss = task.loss

    def recording_loss(self, net, model, batch):   # this rank's own loss parts, step by step
        loss, named = task_loss(self, net, model, batch)
        parts.append(named)
        return loss, named

    task.loss = recording_loss
    summary = train(args.data, args.out, cfg, model_cfg, resume=args.resume, progress=False)
    window = parts[-cfg.log_every:]
    rank = int(os.environ["RANK"])
    record = {"rank": summary["rank"], "world_size": int(os.environ["WORLD_SIZE"]),
              "step": summary["step"], "best_step": (summary["best"] or {}).get("step"),
              "weights": weights_digest(summary["model"]), "first_batch": first_batch[0],
              "threads": torch.get_num_threads(), "logged": summary["losses"],
              "own": {k: float(np.mean([p[k] for p in window])) for k in summary["losses"]}}
    (Path(args.out) / f"rank{rank}.json").write_text(json.dumps(record))


if __name__ == "__main__":
    main()
