"""One training loop for every network: ``fit(task, model, cfg, run)``.

What differs between the decoder, the generator and the evaluator is a *task* (``Task``): how a
batch is drawn, the loss and its named parts, the validation and the metric that picks the best
checkpoint (and which way is better), the lines that introduce a fresh run. Everything else is
here, once, top to bottom: the learning-rate schedule (linear warm-up, cosine decay), AdamW,
gradient clipping, a log line every ``log_every`` steps with the loss parts averaged over the
window and over the processes, a validation every ``val_every`` steps (and at the end) that keeps
``<out>/best`` by the task's metric and writes ``<out>/last`` (weights, optimizer, every
process's batch-sampler state and torch's CPU generator, which draws dropout), ``--resume`` from
``last`` (on the CPU, to the weights an uninterrupted run reaches), and Ctrl-C: ``last`` is saved
and the trainer returns normally, to be resumed.

A run (``start_run``) is the output folder, its ``train.log``, this process's place in a torchrun
job (distributed.py: rank 0 alone validates, saves and logs) and what ``--resume`` found. Entry
points read like this::

    with start_run(data_dir, out_dir, cfg, resume, progress, echo) as (run, cfg):
        model = build(run.saved_config or default)
        return fit(MyTask(...), model, cfg, run)
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np
import torch

from ..codebook import Codebook
from ..dataset_cache import DatasetSplit, load_split, read_manifest
from ..models.checkpoint import load_optimizer, load_weights, read_checkpoint, save_checkpoint
from .distributed import Distributed, to_device


class LoopConfig(Protocol):
    """The fields of a trainer's TrainConfig (a dataclass) that the loop reads."""

    steps: int                # total optimizer steps (a resumed run continues to this)
    batch_size: int           # examples per step and process
    lr: float                 # peak learning rate
    weight_decay: float       # AdamW weight decay
    warmup_steps: int         # linear warm-up, then cosine decay
    min_lr_ratio: float       # the cosine ends at lr × this
    grad_clip: float          # max gradient norm
    val_every: int            # steps between validations (and "last" checkpoints)
    log_every: int            # steps between log lines
    seed: int                 # model init; batch sampling uses seed + rank
    threads: int              # torch CPU threads (0: torch's default)


C = TypeVar("C", bound=LoopConfig)


class Task(Protocol):
    """What one network's training is: data, loss, validation. ``model`` is the network itself;
    ``net`` the module to call for a training forward pass (under torchrun its DDP wrapper,
    whose backward averages the gradients over the processes)."""

    kind: str                       # "decoder": names the checkpoints' kind, the log, the bar
    metric: str                     # the validation metric that picks <out>/best
    lower_is_better: bool
    logged: tuple[str, ...]         # the loss parts a log line shows, in order

    def batch(self, model: Any, rng: np.random.Generator) -> Any:
        """One training batch (tensors, or tuples of them, on the CPU)."""
        ...

    def loss(self, net: torch.nn.Module, model: Any, batch: Any) -> tuple[torch.Tensor, dict[str, float]]:
        """The loss to minimize and its named parts (floats, every name of ``logged``)."""
        ...

    def evaluate(self, model: Any) -> dict:
        """Validation metrics (``metric`` among them) of the model as it is now."""
        ...

    def describe(self, metrics: dict) -> str:
        """A validation's metrics for the log line."""
        ...

    def intro(self, model: Any) -> list[str]:
        """Log lines for a fresh (not resumed) run: the model, the training config, the data."""
        ...


def learning_rate(step: int, cfg: LoopConfig) -> float:
    """Linear warm-up to cfg.lr, then cosine decay to cfg.lr × cfg.min_lr_ratio at cfg.steps."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    t = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
    return cfg.lr * (cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * min(t, 1.0))))


class TrainLog:
    """Timestamped lines to a log file, echoed (above the progress bar); silent when not enabled
    (the ranks other than 0 of a distributed run)."""

    def __init__(self, path: Path, echo: Callable[[str], object], enabled: bool = True):
        self.path, self.echo, self.enabled = path, echo, enabled

    def __call__(self, line: str) -> None:
        if not self.enabled:
            return
        stamped = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}"
        with open(self.path, "a") as fh:
            fh.write(stamped + "\n")
        self.echo(line)


@dataclass
class Run:
    """Where a training run writes and what it continues from."""

    out: Path
    data_dir: Path
    ctx: Distributed
    log: TrainLog
    progress: bool
    resumed: tuple[dict, dict[str, torch.Tensor]] | None = None   # (meta, tensors) of last

    @property
    def last(self) -> Path:
        return self.out / "last"

    @property
    def saved_config(self) -> dict | None:
        """The model config of the checkpoint resumed from (None on a fresh run)."""
        return self.resumed[0]["config"] if self.resumed else None


@contextmanager
def start_run(data_dir: str | Path, out_dir: str | Path, cfg: C, resume: bool, progress: bool,
              echo: Callable[[str], object]) -> Iterator[tuple[Run, C]]:
    """Open a run: join the torchrun job if any, make the output folder and its log (lines go
    above the progress bar when there is one), set the thread count, and with ``resume`` read
    ``<out>/last``. Yields (run, cfg): cfg is the saved training config, with this call's steps,
    val_every, log_every and threads, when resuming. Leaves the process group on exit."""
    from tqdm import tqdm

    ctx = Distributed.start()                   # rank 0 of 1 unless started by torchrun
    try:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        log = TrainLog(out / "train.log", tqdm.write if progress and echo is print else echo,
                       enabled=ctx.is_main)
        if cfg.threads > 0:
            torch.set_num_threads(cfg.threads)
        run = Run(out, Path(data_dir), ctx, log, progress)
        if resume and run.last.with_suffix(".json").is_file():
            run.resumed = read_checkpoint(run.last)
            cfg = type(cfg)(**{**run.resumed[0]["train"], "steps": cfg.steps,
                                "val_every": cfg.val_every, "log_every": cfg.log_every,
                                "threads": cfg.threads})
        elif resume:
            log(f"no checkpoint at {run.last} to resume: starting afresh")
        yield run, cfg
    finally:
        ctx.close()


def train_and_val(run: Run, codebook: Codebook | None = None) -> tuple[DatasetSplit, DatasetSplit]:
    """The training and validation splits (the training split again when there is no
    validation clip, as in a tiny test set)."""
    train, val = load_split(run.data_dir, "train", codebook), load_split(run.data_dir, "val", codebook)
    if len(val) == 0:
        run.log("the validation split is empty: validating on the training split")
        val = train
    return train, val


def run_meta(kind: str, model: Any, cfg: LoopConfig, step: int, best: dict | None, data_dir: Path,
             rng_states: list[Any] | None = None, metrics: dict | None = None) -> dict:
    """The JSON half of a checkpoint: model config, training config, step, data provenance, and
    for resuming, the batch sampler's state (one per rank in a distributed run)."""
    manifest = read_manifest(data_dir)
    meta = {"kind": kind, "config": model.config_dict(), "train": asdict(cfg),  # type: ignore[call-overload]
            "step": step, "best": best, "metrics": metrics,
            "data": {"dir": str(data_dir), "built_at": manifest.get("built_at"),
                     "splits": {k: {"clips": v["clips"], "frames": v["frames"]}
                                for k, v in manifest["splits"].items()}}}
    if rng_states:
        meta["rng"] = rng_states[0]
        if len(rng_states) > 1:
            meta["rng_ranks"] = rng_states
    return meta


def restore_sampler(rng: np.random.Generator, meta: dict, rank: int = 0) -> bool:
    """Put this rank's saved batch-sampler state into ``rng``. False when the checkpoint holds
    none for the rank (it was saved by fewer processes): rng keeps its fresh seed + rank stream."""
    states = meta.get("rng_ranks") or [meta["rng"]]
    if rank >= len(states):
        return False
    rng.bit_generator.state = states[rank]
    return True


def _progress_bar(desc: str, total: int, initial: int, enabled: bool):
    """Live in a terminal, a line a minute in a log file."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=" steps", disable=not enabled,
                dynamic_ncols=True, mininterval=1.0 if sys.stderr.isatty() else 60.0)


def _improves(metrics: dict, best: dict | None, task: Task) -> bool:
    if best is None:
        return True
    new, old = metrics[task.metric], best[task.metric]
    return bool(new < old if task.lower_is_better else new > old)


def fit(task: Task, model: Any, cfg: LoopConfig, run: Run) -> dict:
    """Train ``model`` on ``task`` to ``cfg.steps`` (from ``run``'s checkpoint when resuming).

    Returns the summary: the step reached, the best validation (its metrics and step), the last
    logged loss parts (averaged over the processes), every validation's (step, metrics), the
    output folder, the model. Every process returns the same best and losses."""
    ctx, log = run.ctx, run.log
    model.to(ctx.device)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, betas=(0.9, 0.99),
                            weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed + ctx.rank)    # each rank its own batches
    step, best = 0, None
    if run.resumed is not None:
        meta, tensors = run.resumed
        load_weights(model, tensors, run.last)
        load_optimizer(opt, meta, tensors)
        restore_sampler(rng, meta, ctx.rank)
        if "state.torch_rng" in tensors:        # dropout goes on with the masks it would have drawn
            torch.set_rng_state(tensors["state.torch_rng"])
        step, best = int(meta["step"]), meta.get("best")
        log(f"resumed from {run.last} at step {step}")
    else:
        for line in task.intro(model):
            log(line)
    if ctx.world_size > 1:
        log(f"torchrun: {ctx.world_size} processes on {ctx.device.type}, "
            f"global batch {ctx.world_size * cfg.batch_size}")
    net = ctx.wrap(model)

    def save_last(rng_states: list[Any]) -> None:
        if ctx.is_main:
            save_checkpoint(run.last, model, run_meta(f"{task.kind}-train", model, cfg, step, best,
                                                      run.data_dir, rng_states), opt,
                            {"torch_rng": torch.get_rng_state()})

    model.train()
    bar = _progress_bar(f"train {task.kind}", cfg.steps, step, run.progress and ctx.is_main)
    window: list[dict[str, float]] = []
    losses: dict[str, float] = {}
    history: list[tuple[int, dict]] = []
    tic = time.perf_counter()
    try:
        while step < cfg.steps:
            lr = learning_rate(step, cfg)
            for group in opt.param_groups:
                group["lr"] = lr
            batch = to_device(task.batch(model, rng), ctx.device)
            loss, parts = task.loss(net, model, batch)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            step += 1
            window.append(parts)
            bar.update()
            bar.set_postfix(loss=f"{float(loss.detach()):.4f}", lr=f"{lr:.1e}", refresh=False)

            if step % cfg.log_every == 0 or step == cfg.steps:
                rate = len(window) / max(time.perf_counter() - tic, 1e-9)
                losses = ctx.mean({k: float(np.mean([p[k] for p in window])) for k in task.logged})
                log(f"step {step} " + " ".join(f"{k} {losses[k]:.4f}" for k in task.logged)
                    + f" lr {lr:.2e} {rate:.2f} steps/s")
                window, tic = [], time.perf_counter()

            if step % cfg.val_every == 0 or step == cfg.steps:
                t0 = time.perf_counter()
                rng_states = ctx.gather(rng.bit_generator.state)    # every rank's, for resume
                metrics = None
                if ctx.is_main:
                    metrics = task.evaluate(model)
                    model.train()                       # evaluate leaves it in eval mode
                    better = _improves(metrics, best, task)
                    if better:
                        best = {**metrics, "step": step}
                        save_checkpoint(run.out / "best", model, run_meta(
                            task.kind, model, cfg, step, best, run.data_dir, metrics=metrics))
                    save_last(rng_states)
                    assert best is not None
                    kept = " best" if better else f" (best {best[task.metric]:.4g} at {best['step']})"
                    log(f"val step {step} {task.describe(metrics)} "
                        f"({time.perf_counter() - t0:.1f} s){kept}")
                best, metrics = ctx.from_main((best, metrics))      # the others wait for rank 0
                history.append((step, metrics))
                tic += time.perf_counter() - t0
    except KeyboardInterrupt:
        save_last([rng.bit_generator.state])    # no collective: the other ranks may be gone
        log(f"interrupted at step {step}: saved {run.last} (continue with --resume)")
    finally:
        bar.close()
    return {"step": step, "best": best, "losses": losses, "history": history, "out": str(run.out),
            "parameters": model.num_parameters(), "rank": ctx.rank, "model": model}
