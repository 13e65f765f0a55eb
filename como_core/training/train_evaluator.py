"""Train the text-motion evaluator contrastively on the training split, a plain loop.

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
(train_generator.Conditions), so a second run embeds nothing.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..metrics import r_precision
from ..models.evaluator import FRAMES_PER_STEP, Evaluator, EvaluatorConfig, contrastive_loss
from .augment import mirror_features, mirror_text
from .checkpoint import read_checkpoint, save_checkpoint
from .dataset import DatasetSplit, load_split, load_stats
from .distributed import Distributed
from .loop import learning_rate, open_run, progress_bar, resume_from, resume_state, run_meta, validation_round
from .train_generator import Conditions

VAL_BATCH = 32


@dataclass
class TrainConfig:
    steps: int = 2500             # total optimizer steps (a resumed run continues to this)
    batch_size: int = 128         # clips per step (the contrastive negatives)
    lr: float = 1e-3              # peak learning rate
    weight_decay: float = 0.01    # AdamW weight decay
    warmup_steps: int = 100       # linear warm-up, then cosine decay
    min_lr_ratio: float = 0.05    # the cosine ends at lr × this
    grad_clip: float = 1.0        # max gradient norm
    mirror_prob: float = 0.5      # chance that an example is mirrored left/right
    shorten_prob: float = 0.3     # chance that an example is cut one code step shorter
    val_every: int = 250          # steps between validations (and "last" checkpoints)
    log_every: int = 50           # steps between log lines
    seed: int = 0                 # model init and batch sampling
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
        feats, lengths, sentences, same = make_batch(split, conds, rng, cfg, model.config.max_frames,
                                                     clips, train=False)
        m, t = model.embed_motion(feats, lengths), model.embed_text(sentences)
        losses.append(float(contrastive_loss(m, t, same, model.config.temperature)) * len(clips))
        motions.append(m.double().numpy())
        texts.append(t.double().numpy())
    model.train()
    motion, text = np.concatenate(motions), np.concatenate(texts)
    rp = r_precision(motion, text) if len(motion) >= VAL_BATCH else np.full(3, np.nan)
    return {"loss": sum(losses) / max(len(split), 1), "r_precision": [float(v) for v in rp],
            "clips": len(split)}


def train_evaluator(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                    model_cfg: EvaluatorConfig | None = None, resume: bool = False,
                    progress: bool = True, echo=print, encoder=None) -> dict:
    """Train (or, with resume, continue) an evaluator; returns the final summary."""
    data_dir = Path(data_dir)
    ctx = Distributed.start()
    if ctx.world_size > 1:
        raise ValueError("the evaluator trains in one process (it is small): run it without torchrun")
    cfg = cfg or TrainConfig()
    out, log = open_run(out_dir, cfg, ctx, progress, echo)
    last = out / "last"
    cfg, saved_config, state = resume_state(last, resume, cfg, log)
    if saved_config is not None:
        model_cfg = EvaluatorConfig(**saved_config)
    model_cfg = model_cfg or EvaluatorConfig()
    train, val = load_split(data_dir, "train"), load_split(data_dir, "val")
    if len(val) == 0:
        log("the validation split is empty: validating on the training split")
        val = train
    conds = Conditions([train, val], encoder, log)
    if conds.vectors.shape[1] != model_cfg.text_dim:
        raise ValueError(f"the text encoder gives {conds.vectors.shape[1]}-dim sentences, the "
                         f"config expects {model_cfg.text_dim}")

    torch.manual_seed(cfg.seed)
    model = Evaluator(model_cfg)
    model.set_normalization(*load_stats(data_dir))
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, betas=(0.9, 0.99), weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed)
    step, best = 0, None
    if state is not None:
        step, best = resume_from(state, model, opt, rng, 0, last, log)
    else:
        log(f"evaluator {model.num_parameters():,} parameters, config {model.config_dict()}")
        log(f"training {asdict(cfg)}; data {data_dir}: train {len(train)} clips, val {len(val)} clips")

    def save_last(rng_states):
        save_checkpoint(last, model, run_meta("evaluator-train", model, cfg, step, best, data_dir,
                                              rng_states), opt)

    model.train()
    bar = progress_bar("train evaluator", cfg.steps, step, progress)
    window, tic = [], time.perf_counter()
    try:
        while step < cfg.steps:
            lr = learning_rate(step, cfg)
            for group in opt.param_groups:
                group["lr"] = lr
            feats, lengths, sentences, same = make_batch(train, conds, rng, cfg, model_cfg.max_frames)
            loss = contrastive_loss(model.embed_motion(feats, lengths), model.embed_text(sentences),
                                    same, model_cfg.temperature)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            step += 1
            window.append(float(loss.detach()))
            bar.update()
            bar.set_postfix(loss=f"{window[-1]:.4f}", lr=f"{lr:.1e}", refresh=False)
            if step % cfg.log_every == 0 or step == cfg.steps:
                rate = len(window) / max(time.perf_counter() - tic, 1e-9)
                log(f"step {step} loss {np.mean(window):.4f} lr {lr:.2e} {rate:.2f} steps/s")
                window, tic = [], time.perf_counter()
            if step % cfg.val_every == 0 or step == cfg.steps:
                best, seconds = validation_round(
                    ctx, step=step, best=best, key="loss", evaluate=lambda: evaluate(model, val, conds),
                    describe=lambda m: f"loss {m['loss']:.4f} R-precision top-1 "
                                       f"{100 * m['r_precision'][0]:.1f}% top-3 {100 * m['r_precision'][2]:.1f}%",
                    kind="evaluator", model=model, cfg=cfg, data_dir=data_dir, out=out,
                    save_last=save_last, rng=rng, log=log)
                tic += seconds
    except KeyboardInterrupt:
        save_last([rng.bit_generator.state])
        log(f"interrupted at step {step}: saved {last} (continue with --resume)")
    finally:
        bar.close()
        ctx.close()
    return {"step": step, "best": best, "out": str(out), "parameters": model.num_parameters(),
            "model": model}


def package_evaluator(checkpoint: str | Path, out_dir: str | Path) -> Path:
    """Write a trained evaluator as float16 model-only files ``<out_dir>/evaluator``."""
    from ..models.evaluator import load_evaluator
    from .package import _save_half

    meta, _ = read_checkpoint(checkpoint)
    out = Path(out_dir) / "evaluator"
    _save_half(load_evaluator(checkpoint), meta, out)
    return out
