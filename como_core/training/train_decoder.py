"""Train the decoder: random step-aligned windows of the training split, AdamW, a plain loop.

    como train decoder --steps 6000 --out artifacts/decoder

Every ``val_every`` steps the whole validation split is decoded clip by clip from its ground-truth
grids and scored by MPJPE (mm, global positions after integrating the root) and root error; the
best checkpoint by validation MPJPE is ``<out>/best``, the latest (with optimizer and sampler
state, for ``--resume``) ``<out>/last``; both are safetensors + JSON pairs. ``<out>/train.log``
gets one line per log interval and per validation.

Under ``torchrun --nproc_per_node N`` the same command trains data-parallel (distributed.py): each
process samples its own ``batch_size`` windows, the logged losses are averaged over the processes,
and process 0 validates, saves and logs.

Augmentation: each window is mirrored left/right with probability ``mirror_prob`` (features by
their signed permutation, grids by the codebook's mirror map); with probability ``body_prob`` it
is first moved onto a random body (segments ±``bone_jitter``, statures ``stature_min`` to
``stature_max`` m) and, with probability ``turn_prob``, given an extra turn of ``min_turn`` to
``max_turn`` degrees/s, its features and grid recomputed from the new joints (body_augment.py).
``init`` starts from another checkpoint's weights (fine-tuning, e.g. the embedded default).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..features import normalize
from ..models.decoder import Decoder, DecoderConfig, codebook_named, reconstruction_loss
from .augment import mirror_features
from .body_augment import BodyAugment, augmented_window
from .checkpoint import load_weights, read_checkpoint, save_checkpoint
from .dataset import DatasetSplit, load_split, load_stats
from .distributed import Distributed, to_device
from .loop import (
    learning_rate,
    log_world,
    open_run,
    progress_bar,
    resume_from,
    resume_state,
    run_meta,
    validation_round,
)


@dataclass
class TrainConfig:
    steps: int = 6000             # total optimizer steps (a resumed run continues to this)
    batch_size: int = 32          # windows per step and process (global batch: × torchrun's N)
    window_steps: int = 16        # code steps per window (4 frames each: 16 → 64 frames)
    lr: float = 3e-4              # peak learning rate
    weight_decay: float = 1e-4    # AdamW weight decay
    warmup_steps: int = 300       # linear warm-up, then cosine decay
    min_lr_ratio: float = 0.05    # the cosine ends at lr × this
    grad_clip: float = 1.0        # max gradient norm
    velocity_weight: float = 0.5  # weight of the velocity term of the loss
    mirror_prob: float = 0.5      # chance that a window is mirrored left/right
    body_prob: float = 0.0        # chance that a window is moved onto a random body
    bone_jitter: float = 0.15     # per-segment length factor in 1 ± this (mirror pairs alike)
    stature_min: float = 1.4      # the random body's standing height range, metres
    stature_max: float = 2.0
    turn_prob: float = 0.3        # chance that a moved window also turns
    min_turn: float = 45.0        # its extra yaw rate, degrees/s either way, from this
    max_turn: float = 120.0       # ... to this (outside the "goes straight" band)
    init: str = ""                # checkpoint whose weights to start from ("": random init)
    val_every: int = 500          # steps between validations (and "last" checkpoints)
    log_every: int = 50           # steps between log lines
    seed: int = 0                 # model init; window sampling uses seed + rank
    threads: int = 0              # torch CPU threads (0: torch's default)


def make_batch(split: DatasetSplit, rng: np.random.Generator, cfg: TrainConfig, mean, std):
    """levels (B, W, K) long, normalized features (B, 4W, D), mask (B, 4W), some mirrored."""
    starts = split.sample_window_starts(rng, cfg.batch_size, cfg.window_steps)
    levels, feats, mask = split.sample_windows(rng, cfg.batch_size, cfg.window_steps, starts)
    if cfg.body_prob > 0:
        aug = BodyAugment(cfg.bone_jitter, (cfg.stature_min, cfg.stature_max), cfg.min_turn,
                          cfg.max_turn, cfg.turn_prob)
        for b in np.flatnonzero(rng.random(cfg.batch_size) < cfg.body_prob):
            clip, start = int(starts[0][b]), int(starts[1][b])
            levels[b], feats[b], mask[b] = augmented_window(
                split.clip_joints(clip), start, cfg.window_steps, rng, aug, split.codebook)
    flip = rng.random(cfg.batch_size) < cfg.mirror_prob                  # (B,)
    if flip.any():
        levels[flip] = split.codebook.mirror_levels(levels[flip])
        feats[flip] = mirror_features(feats[flip])
    feats = normalize(feats, mean, std)
    return (torch.from_numpy(levels), torch.from_numpy(np.ascontiguousarray(feats, np.float32)),
            torch.from_numpy(mask))


@torch.inference_mode()
def evaluate(model: Decoder, split: DatasetSplit) -> dict[str, float]:
    """Decode every clip from its own grid, frame-weighted over the split: MPJPE and root error
    in mm (global positions, the root integrated from the decoded velocities), root-relative
    MPJPE (each frame's pelvis put on the true one: the pose alone), feature loss."""
    model.eval()
    sq_joint, sq_root, sq_local, loss, frames = 0.0, 0.0, 0.0, 0.0, 0
    device = model.mean.device
    mean, std = model.mean.cpu().numpy(), model.std.cpu().numpy()
    for i in range(len(split)):
        levels, feats, joints = split.clip(i)
        pred = model.forward_levels(torch.from_numpy(levels)[None].to(device))   # (1, 4L, D)
        target = torch.from_numpy(normalize(feats, mean, std).astype(np.float32))[None].to(device)
        loss += reconstruction_loss(pred, target)[1]["loss"] * len(feats)
        diff = model.joints(pred)[0].cpu() - torch.from_numpy(joints)        # (4L, J, 3)
        err = diff.norm(dim=-1)                                               # (4L, J)
        sq_joint += float(err.mean(-1).sum())
        sq_root += float(err[:, 0].sum())
        sq_local += float((diff - diff[:, :1]).norm(dim=-1).mean(-1).sum())
        frames += len(feats)
    model.train()
    n = max(frames, 1)
    return {"mpjpe_mm": 1000 * sq_joint / n, "root_mm": 1000 * sq_root / n,
            "mpjpe_local_mm": 1000 * sq_local / n, "loss": loss / n,
            "clips": len(split), "frames": frames}


def train_decoder(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                  model_cfg: DecoderConfig | None = None, resume: bool = False,
                  progress: bool = True, echo=print) -> dict:
    """Train (or, with resume, continue) a decoder; returns the final summary."""
    data_dir = Path(data_dir)
    ctx = Distributed.start()                   # rank 0 of 1 unless started by torchrun
    cfg = cfg or TrainConfig()
    out, log = open_run(out_dir, cfg, ctx, progress, echo)
    last = out / "last"
    cfg, saved_config, state = resume_state(last, resume, cfg, log)
    if saved_config is not None:
        model_cfg = DecoderConfig(**saved_config)
    model_cfg = model_cfg or DecoderConfig()
    # the grids of the config's codebook (the paper's, or extended by trajectory categories)
    codebook = codebook_named(model_cfg.codebook)
    train = load_split(data_dir, "train", codebook)
    val = load_split(data_dir, "val", codebook)
    if len(val) == 0:
        log("the validation split is empty: validating on the training split")
        val = train
    mean, std = load_stats(data_dir)

    torch.manual_seed(cfg.seed)                 # the same initial weights on every rank
    model = Decoder(model_cfg)
    model.set_normalization(mean, std)
    if cfg.init and state is None:
        load_weights(model, read_checkpoint(cfg.init)[1], cfg.init)
        # its weights were fitted to its own statistics: targets are normalized with them
        mean, std = model.mean.numpy().copy(), model.std.numpy().copy()
    model.to(ctx.device)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, betas=(0.9, 0.99),
                            weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed + ctx.rank)   # but each rank its own windows
    step, best = 0, None
    if state is not None:
        step, best = resume_from(state, model, opt, rng, ctx.rank, last, log)
    else:
        log(f"decoder {model.num_parameters():,} parameters, config {model.config_dict()}")
        log(f"training {asdict(cfg)}" + (f", weights from {cfg.init}" if cfg.init else ""))
        log(f"data {data_dir}: train {len(train)} clips / {len(train.features)} frames, "
            f"val {len(val)} clips / {len(val.features)} frames")
    log_world(ctx, cfg, log)
    train_model = ctx.wrap(model)               # under torchrun, DDP: backward averages the gradients

    def save_last(rng_states):
        if ctx.is_main:
            save_checkpoint(last, model, run_meta("decoder-train", model, cfg, step, best, data_dir,
                                                  rng_states), opt)

    model.train()
    bar = progress_bar("train decoder", cfg.steps, step, progress and ctx.is_main)
    window = {"loss": 0.0, "feature": 0.0, "velocity": 0.0, "n": 0}
    tic = time.perf_counter()
    try:
        while step < cfg.steps:
            lr = learning_rate(step, cfg)
            for group in opt.param_groups:
                group["lr"] = lr
            levels, target, mask = to_device(make_batch(train, rng, cfg, mean, std), ctx.device)
            pred = train_model(model.khot(levels))     # (B, 4W, D), = forward_levels through DDP
            loss, parts = reconstruction_loss(pred, target, mask, cfg.velocity_weight)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            step += 1
            for k in ("loss", "feature", "velocity"):
                window[k] += parts[k]
            window["n"] += 1
            bar.update()
            bar.set_postfix(loss=f"{parts['loss']:.4f}", lr=f"{lr:.1e}", refresh=False)

            if step % cfg.log_every == 0 or step == cfg.steps:
                rate = window["n"] / max(time.perf_counter() - tic, 1e-9)
                mean_of = ctx.mean({k: window[k] / window["n"] for k in ("loss", "feature", "velocity")})
                log(f"step {step} loss {mean_of['loss']:.4f} feature {mean_of['feature']:.4f} "
                    f"velocity {mean_of['velocity']:.4f} lr {lr:.2e} {rate:.2f} steps/s")
                window = {"loss": 0.0, "feature": 0.0, "velocity": 0.0, "n": 0}
                tic = time.perf_counter()
            if step % cfg.val_every == 0 or step == cfg.steps:
                best, seconds = validation_round(
                    ctx, step=step, best=best, key="mpjpe_mm", evaluate=lambda: evaluate(model, val),
                    describe=lambda m: (f"mpjpe {m['mpjpe_mm']:.1f} mm root {m['root_mm']:.1f} mm "
                                        f"pose {m['mpjpe_local_mm']:.1f} mm loss {m['loss']:.4f}"),
                    kind="decoder", model=model, cfg=cfg, data_dir=data_dir, out=out,
                    save_last=save_last, rng=rng, log=log)
                tic += seconds
    except KeyboardInterrupt:
        save_last([rng.bit_generator.state])    # no collective: the other ranks may be gone
        log(f"interrupted at step {step}: saved {last} (continue with --resume)")
    finally:
        bar.close()
        ctx.close()
    return {"step": step, "best": best, "out": str(out), "parameters": model.num_parameters(),
            "rank": ctx.rank, "model": model}
