"""Train the text-motion evaluator contrastively on the training split (a task of fit.py).

    como train evaluator --steps 2500 --out artifacts/evaluator --package como_core/assets/evaluator

Each example is one clip, cut to ``max_frames`` (a random window of a longer clip; with
probability ``shorten_prob`` one code step shorter, at a random offset, as Guo et al.'s loader
varies lengths), one of its texts, and half the time its left/right mirror image (features by
their signed permutation, the text by swapping "left" and "right"). The loss is
models.evaluator.contrastive_loss; two clips of the same (content, style) label (after
mirroring: "wave-left-hand" mirrored is "wave-right-hand") describe the same thing and are not
used as each other's negatives.

Validation: every val clip whole, with its first text, in a fixed order: the contrastive loss
over batches of 32 (the best checkpoint by it is ``<out>/best``) and R-precision top-1/3.
``package_evaluator`` writes a checkpoint as float16 model-only files (como_core/assets/evaluator).

Sentence embeddings come from the frozen MiniLM encoder through its disk cache
(conditions.py), so a second run embeds nothing.

Under ``torchrun --nproc_per_node N`` the same command trains data-parallel (distributed.py):
each process draws its own ``batch_size`` pairs (its batch is its own contrastive negatives), the
logged loss is averaged over the processes, and process 0 validates, saves and logs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..dataset_cache import DatasetSplit, load_stats
from ..eval.metrics import r_precision
from ..mirroring import mirror_features, mirror_text
from ..models.checkpoint import read_checkpoint, save_half
from ..models.evaluator import (
    FRAMES_PER_STEP,
    Evaluator,
    EvaluatorConfig,
    contrastive_loss,
    load_evaluator,
)
from .conditions import Conditions
from .distributed import to_device
from .fit import fit, start_run, train_and_val

VAL_BATCH = 32


@dataclass
class TrainConfig:
    steps: int = 2500             # total optimizer steps (a resumed run continues to this)
    batch_size: int = 128         # clips per step and process (the contrastive negatives)
    lr: float = 1e-3              # peak learning rate
    weight_decay: float = 0.01    # AdamW weight decay
    warmup_steps: int = 100       # linear warm-up, then cosine decay
    min_lr_ratio: float = 0.05    # the cosine ends at lr × this
    grad_clip: float = 1.0        # max gradient norm
    mirror_prob: float = 0.5      # chance that an example is mirrored left/right
    shorten_prob: float = 0.3     # chance that an example is cut one code step shorter
    val_every: int = 250          # steps between validations (and "last" checkpoints)
    log_every: int = 50           # steps between log lines
    seed: int = 0                 # model init; batch sampling uses seed + rank
    threads: int = 0              # torch CPU threads (0: torch's default)


def label_key(record: dict, text: str, mirrored: bool) -> str:
    """What a clip shows, for telling false negatives apart: its (content, style) label, mirrored
    with the clip; clips without a label (HumanML3D) are only the same as an identical text."""
    if not record.get("content"):
        return "text:" + text
    content = mirror_text(record["content"]) if mirrored else record["content"]
    return f"{content}|{record.get('style') or ''}"


def clip_window(frames: int, max_frames: int, rng: np.random.Generator, shorten_prob: float):
    """(start, length) of a training window of a clip of ``frames`` rows, lengths in whole steps."""
    length = min(frames, max_frames) // FRAMES_PER_STEP * FRAMES_PER_STEP
    if length > 2 * FRAMES_PER_STEP and rng.random() < shorten_prob:
        length -= FRAMES_PER_STEP
    start = int(rng.integers(0, frames - length + 1))
    return start, length


def make_batch(split: DatasetSplit, conds: Conditions, rng: np.random.Generator, cfg: TrainConfig,
               max_frames: int, clips: np.ndarray | None = None, train: bool = True):
    """features (B, T, D) raw, zero-padded; lengths (B,); sentences (B, text_dim); same (B, B)."""
    if clips is None:
        clips = rng.integers(0, len(split), size=cfg.batch_size)
    feats, texts, keys = [], [], []
    for i in clips:
        record = split.clips[int(i)]
        _, x, _ = split.clip(int(i))                                          # (4L, D)
        if train:
            start, length = clip_window(len(x), max_frames, rng, cfg.shorten_prob)
            text = record["texts"][int(rng.integers(len(record["texts"])))]
            mirrored = rng.random() < cfg.mirror_prob
        else:
            start, length = 0, min(len(x), max_frames) // FRAMES_PER_STEP * FRAMES_PER_STEP
            text, mirrored = record["texts"][0], False
        x = x[start:start + length]
        if mirrored:
            x, text = mirror_features(x), mirror_text(text)
        feats.append(x)
        texts.append(text)
        keys.append(label_key(record, text, mirrored))
    lengths = torch.tensor([len(x) for x in feats])
    batch = torch.zeros(len(feats), int(lengths.max()), feats[0].shape[1])
    for j, x in enumerate(feats):
        batch[j, :len(x)] = torch.from_numpy(np.ascontiguousarray(x, np.float32))
    sentences = torch.stack([conds.of(t) for t in texts])
    same = torch.tensor([[a == b for b in keys] for a in keys])
    return batch, lengths, sentences, same


@torch.inference_mode()
def evaluate(model: Evaluator, split: DatasetSplit, conds: Conditions) -> dict:
    """Val loss (batches of 32 in clip order) and R-precision top-1/2/3 of the whole val split."""
    model.eval()
    cfg = TrainConfig()
    rng = np.random.default_rng(0)
    losses, motions, texts = [], [], []
    for s in range(0, len(split), VAL_BATCH):
        clips = np.arange(s, min(s + VAL_BATCH, len(split)))
        feats, lengths, sentences, same = to_device(
            make_batch(split, conds, rng, cfg, model.config.max_frames, clips, train=False),
            model.mean.device)
        m, t = model.embed_motion(feats, lengths), model.embed_text(sentences)
        losses.append(float(contrastive_loss(m, t, same, model.config.temperature)) * len(clips))
        motions.append(m.double().cpu().numpy())
        texts.append(t.double().cpu().numpy())
    motion, text = np.concatenate(motions), np.concatenate(texts)
    rp = r_precision(motion, text) if len(motion) >= VAL_BATCH else np.full(3, np.nan)
    return {"loss": sum(losses) / max(len(split), 1), "r_precision": [float(v) for v in rp],
            "clips": len(split)}


@dataclass
class EvaluatorTask:
    """The evaluator's training (fit.py's Task): random (motion, text) pairs, the contrastive
    loss, validation by the val loss (and R-precision)."""

    cfg: TrainConfig
    train: DatasetSplit
    val: DatasetSplit
    conds: Conditions
    data_dir: Path
    kind: str = "evaluator"
    metric: str = "loss"
    lower_is_better: bool = True
    logged: tuple[str, ...] = ("loss",)

    def batch(self, model: Evaluator, rng: np.random.Generator):
        return make_batch(self.train, self.conds, rng, self.cfg, model.config.max_frames)

    def loss(self, net, model: Evaluator, batch):
        feats, lengths, sentences, same = batch
        motion, text = net(feats, lengths, sentences)
        loss = contrastive_loss(motion, text, same, model.config.temperature)
        return loss, {"loss": float(loss.detach())}

    def evaluate(self, model: Evaluator) -> dict:
        return evaluate(model, self.val, self.conds)

    def describe(self, m: dict) -> str:
        return (f"loss {m['loss']:.4f} R-precision top-1 {100 * m['r_precision'][0]:.1f}% "
                f"top-3 {100 * m['r_precision'][2]:.1f}%")

    def intro(self, model: Evaluator) -> list[str]:
        return [f"evaluator {model.num_parameters():,} parameters, config {model.config_dict()}",
                f"training {asdict(self.cfg)}; data {self.data_dir}: train {len(self.train)} clips, "
                f"val {len(self.val)} clips"]


def train_evaluator(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                    model_cfg: EvaluatorConfig | None = None, resume: bool = False,
                    progress: bool = True, echo=print, encoder=None) -> dict:
    """Train (or, with resume, continue) an evaluator; returns fit's summary."""
    with start_run(data_dir, out_dir, cfg or TrainConfig(), resume, progress, echo) as (run, cfg):
        if run.saved_config is not None:
            model_cfg = EvaluatorConfig(**run.saved_config)
        model_cfg = model_cfg or EvaluatorConfig()
        train, val = train_and_val(run)
        with run.ctx.main_first():              # rank 0 fills the embedding cache, the rest read it
            conds = Conditions([train, val], encoder, run.log)
        if conds.vectors.shape[1] != model_cfg.text_dim:
            raise ValueError(f"the text encoder gives {conds.vectors.shape[1]}-dim sentences, the "
                             f"config expects {model_cfg.text_dim}")
        torch.manual_seed(cfg.seed)             # the same initial weights on every rank
        model = Evaluator(model_cfg)
        model.set_normalization(*load_stats(run.data_dir))
        return fit(EvaluatorTask(cfg, train, val, conds, run.data_dir), model, cfg, run)


def package_evaluator(checkpoint: str | Path, out_dir: str | Path) -> Path:
    """Write a trained evaluator as float16 model-only files ``<out_dir>/evaluator``."""
    meta, _ = read_checkpoint(checkpoint)
    return save_half(load_evaluator(checkpoint), meta, Path(out_dir) / "evaluator")
