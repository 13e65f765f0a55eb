"""Train the decoder: random step-aligned windows of the training split, a task of fit.py.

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

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..dataset_cache import DatasetSplit, load_stats
from ..eval.decoder import evaluate
from ..features import normalize
from ..mirroring import mirror_features
from ..models.checkpoint import load_weights, read_checkpoint
from ..models.decoder import Decoder, DecoderConfig, codebook_named, reconstruction_loss
from .body_augment import BodyAugment, augmented_window
from .fit import fit, start_run, train_and_val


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


@dataclass
class DecoderTask:
    """The decoder's training (fit.py's Task): windows of the training split, the reconstruction
    loss, validation by global MPJPE (eval/decoder.py)."""

    cfg: TrainConfig
    train: DatasetSplit
    val: DatasetSplit
    data_dir: Path
    init: str = ""
    kind: str = "decoder"
    metric: str = "mpjpe_mm"
    lower_is_better: bool = True
    logged: tuple[str, ...] = ("loss", "feature", "velocity")

    def batch(self, model: Decoder, rng: np.random.Generator):
        # targets in the model's own statistics: the data's, an --init checkpoint's, or (resumed)
        # those the run started with
        return make_batch(self.train, rng, self.cfg, model.mean.cpu().numpy(), model.std.cpu().numpy())

    def loss(self, net, model: Decoder, batch):
        levels, target, mask = batch
        pred = net(model.khot(levels))          # (B, 4W, D), = forward_levels through DDP
        return reconstruction_loss(pred, target, mask, self.cfg.velocity_weight)

    def evaluate(self, model: Decoder) -> dict:
        return evaluate(model, self.val)

    def describe(self, m: dict) -> str:
        return (f"mpjpe {m['mpjpe_mm']:.1f} mm root {m['root_mm']:.1f} mm "
                f"pose {m['mpjpe_local_mm']:.1f} mm loss {m['loss']:.4f}")

    def intro(self, model: Decoder) -> list[str]:
        return [f"decoder {model.num_parameters():,} parameters, config {model.config_dict()}",
                f"training {asdict(self.cfg)}" + (f", weights from {self.init}" if self.init else ""),
                f"data {self.data_dir}: train {len(self.train)} clips / {len(self.train.features)} "
                f"frames, val {len(self.val)} clips / {len(self.val.features)} frames"]


def train_decoder(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                  model_cfg: DecoderConfig | None = None, resume: bool = False,
                  progress: bool = True, echo=print) -> dict:
    """Train (or, with resume, continue) a decoder; returns fit's summary."""
    with start_run(data_dir, out_dir, cfg or TrainConfig(), resume, progress, echo) as (run, cfg):
        if run.saved_config is not None:
            model_cfg = DecoderConfig(**run.saved_config)
        model_cfg = model_cfg or DecoderConfig()
        # the grids of the config's codebook (the paper's, or extended by trajectory categories)
        train, val = train_and_val(run, codebook_named(model_cfg.codebook))
        torch.manual_seed(cfg.seed)             # the same initial weights on every rank
        model = Decoder(model_cfg)
        model.set_normalization(*load_stats(run.data_dir))
        init = cfg.init if run.resumed is None else ""
        if init:                                # its weights and the statistics they were fitted to
            load_weights(model, read_checkpoint(init)[1], init)
        return fit(DecoderTask(cfg, train, val, run.data_dir, init), model, cfg, run)
