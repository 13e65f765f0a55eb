"""Train the generator: text + keywords → code grids, teacher-forced, a plain loop.

    como train generator --steps 4000 --out artifacts/generator

Each example is one clip (a random crop when it is longer than ``max_steps``), one of its texts,
its keywords with some masked, and a left/right mirrored copy half the time (grid by the
codebook's mirror map, text and keywords by swapping the words "left" and "right", keyword parts
swapped). The inputs, not the targets, are corrupted: each code is replaced by a random code of
its own category with a probability drawn per example in [0, ``corrupt_max``] (the paper's
sequence corruption, so the model learns to recover from its own mistakes). The End target sits
after the last step of a clip, never after a crop that cuts the clip short.

Text and keyword embeddings come from the frozen text encoder, computed once for every distinct
string (and its mirror) and cached on disk. Validation: loss and teacher-forced per-cell accuracy
on the val split; the best checkpoint by val loss is ``<out>/best``.

Under ``torchrun --nproc_per_node N`` the same command trains data-parallel (distributed.py): each
process samples its own ``batch_size`` clips, process 0 embeds the texts first (the others then
read its disk cache), the logged losses are averaged over the processes, and process 0 validates,
saves and logs.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..codebook import codebook_named
from ..models.generator import KEYWORD_PARTS, Generator, GeneratorConfig, generator_loss
from ..models.text_encoder import make_text_encoder
from .augment import mirror_text
from .checkpoint import save_checkpoint
from .dataset import DatasetSplit, load_split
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

MIRRORED_PART = {p: mirror_text(p) for p in KEYWORD_PARTS}


@dataclass
class TrainConfig:
    steps: int = 4000             # total optimizer steps (a resumed run continues to this)
    batch_size: int = 32          # clips per step and process (global batch: × torchrun's N)
    lr: float = 3e-4              # peak learning rate
    weight_decay: float = 0.01    # AdamW weight decay
    warmup_steps: int = 200       # linear warm-up, then cosine decay
    min_lr_ratio: float = 0.05    # the cosine ends at lr × this
    grad_clip: float = 1.0        # max gradient norm
    mirror_prob: float = 0.5      # chance that an example is mirrored left/right
    keyword_drop: float = 0.5     # chance that one keyword is masked
    all_keywords_drop: float = 0.2  # chance that every keyword is masked (text-only generation)
    corrupt_max: float = 0.2      # per-example code replacement rate is drawn in [0, this]
    val_every: int = 500          # steps between validations (and "last" checkpoints)
    log_every: int = 50           # steps between log lines
    seed: int = 0                 # model init; batch sampling uses seed + rank
    threads: int = 0              # torch CPU threads (0: torch's default)


class Conditions:
    """Every text and keyword string of the splits (and their mirrors), embedded once."""

    def __init__(self, splits: list[DatasetSplit], encoder=None, log=print):
        strings = set()
        for split in splits:
            for clip in split.clips:
                for s in list(clip["texts"]) + [v for v in clip["keywords"].values() if v]:
                    strings |= {s, mirror_text(s)}
        self.strings = sorted(strings)
        self.index = {s: i for i, s in enumerate(self.strings)}
        encoder = encoder or make_text_encoder()
        tic = time.perf_counter()
        self.vectors = torch.from_numpy(encoder.encode(self.strings))        # (S, E)
        encoder.save()
        log(f"embedded {len(self.strings)} distinct texts and keywords in {time.perf_counter() - tic:.1f} s")

    def of(self, text: str) -> torch.Tensor:
        return self.vectors[self.index[text]]


def clip_example(split: DatasetSplit, i: int, rng: np.random.Generator, cfg: TrainConfig,
                 max_steps: int):
    """One example: (levels (L, 70), text, {part: phrase}, reaches_end)."""
    levels = split.levels[split.step_start[i]: split.step_start[i] + split.steps[i]].astype(np.int64)
    start = int(rng.integers(0, len(levels) - max_steps + 1)) if len(levels) > max_steps else 0
    levels = levels[start:start + max_steps]
    reaches_end = start + len(levels) == int(split.steps[i])
    record = split.clips[i]
    text = record["texts"][int(rng.integers(len(record["texts"])))]
    keywords = dict(record["keywords"])
    if rng.random() < cfg.mirror_prob:
        levels = split.codebook.mirror_levels(levels)
        text = mirror_text(text)
        keywords = {MIRRORED_PART[p]: mirror_text(v) for p, v in keywords.items()}
    return levels, text, keywords, reaches_end


def make_batch(split: DatasetSplit, conds: Conditions, rng: np.random.Generator, cfg: TrainConfig,
               model: Generator, train: bool = True, clips: np.ndarray | None = None):
    """Tensors for Generator.forward and generator_loss, padded to the longest example."""
    if clips is None:
        clips = rng.integers(0, len(split), size=cfg.batch_size)
    examples = [clip_example(split, int(i), rng, cfg if train else _NO_AUGMENT, model.cfg.max_steps)
                for i in clips]
    b, length = len(examples), max(len(e[0]) for e in examples)
    book = model.codebook
    levels = np.zeros((b, length, book.num_categories), dtype=np.int64)
    step_mask = torch.zeros(b, length + 1)
    end_mask = torch.zeros(b, length + 1)
    text = torch.stack([conds.of(e[1]) for e in examples])                   # (B, E)
    keywords = torch.zeros(b, len(KEYWORD_PARTS), conds.vectors.shape[1])    # (B, 11, E)
    present = torch.zeros(b, len(KEYWORD_PARTS), dtype=torch.bool)
    drop_all = rng.random(b) < (cfg.all_keywords_drop if train else 0.0)
    for j, (lv, _, kw, reaches_end) in enumerate(examples):
        levels[j, :len(lv)] = lv
        step_mask[j, :len(lv)] = 1
        end_mask[j, len(lv)] = float(reaches_end)
        for k, part in enumerate(KEYWORD_PARTS):
            phrase = kw.get(part, "")
            keep = phrase and not drop_all[j] and (not train or rng.random() >= cfg.keyword_drop)
            if keep:
                keywords[j, k] = conds.of(phrase)
                present[j, k] = True
    inputs = levels.copy()
    if train:   # sequence corruption: random codes of the same category, inputs only
        rate = rng.random((b, 1, 1)) * cfg.corrupt_max
        hit = rng.random(inputs.shape) < rate
        random_levels = (rng.random(inputs.shape) * book.sizes).astype(np.int64)
        inputs = np.where(hit, random_levels, inputs)
    inputs_t = torch.from_numpy(inputs)
    targets = model.khot_input(torch.from_numpy(levels))                     # (B, L, K+1)
    targets = torch.cat([targets, torch.zeros(b, 1, targets.shape[-1])], dim=1)
    targets[..., -1] = end_mask                                              # End bit
    return (text, keywords, present, model.khot_input(inputs_t)), targets, step_mask, end_mask


_NO_AUGMENT = TrainConfig(mirror_prob=0.0, keyword_drop=0.0, all_keywords_drop=0.0, corrupt_max=0.0)


@torch.inference_mode()
def evaluate(model: Generator, split: DatasetSplit, conds: Conditions, batch: int = 64) -> dict:
    """Val loss and teacher-forced cell accuracy (each category's argmax vs the true code)."""
    model.eval()
    rng = np.random.default_rng(0)
    device = model.head.weight.device
    loss, correct, cells, n = 0.0, 0.0, 0.0, 0
    for start in range(0, len(split), batch):
        clips = np.arange(start, min(start + batch, len(split)))
        inputs, targets, step_mask, end_mask = to_device(
            make_batch(split, conds, rng, _NO_AUGMENT, model, train=False, clips=clips), device)
        logits = model(*inputs)
        loss += float(generator_loss(logits, targets, step_mask, end_mask)[0]) * len(clips)
        b, l1, _ = logits.shape
        pred = model._category_choice(logits[..., :-1].reshape(b * l1, -1), 0, 0, None).view(b, l1, -1)
        true = model._category_choice(targets[..., :-1].reshape(b * l1, -1), 0, 0, None).view(b, l1, -1)
        correct += float(((pred == true).float().mean(-1) * step_mask).sum())
        cells += float(step_mask.sum())
        n += len(clips)
    model.train()
    return {"loss": loss / max(n, 1), "cell_accuracy": correct / max(cells, 1), "clips": n}


def train_generator(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                    model_cfg: GeneratorConfig | None = None, resume: bool = False,
                    progress: bool = True, echo=print, encoder=None) -> dict:
    """Train (or, with resume, continue) a generator; returns the final summary."""
    data_dir = Path(data_dir)
    ctx = Distributed.start()                   # rank 0 of 1 unless started by torchrun
    cfg = cfg or TrainConfig()
    out, log = open_run(out_dir, cfg, ctx, progress, echo)
    last = out / "last"
    cfg, saved_config, state = resume_state(last, resume, cfg, log)
    if saved_config is not None:
        model_cfg = GeneratorConfig(**saved_config)
    # the grids of the config's codebook (the paper's, or extended by trajectory categories)
    codebook = codebook_named(model_cfg.codebook if model_cfg else "paper")
    train, val = load_split(data_dir, "train", codebook), load_split(data_dir, "val", codebook)
    if len(val) == 0:
        log("the validation split is empty: validating on the training split")
        val = train
    with ctx.main_first():                      # rank 0 fills the embedding cache, the rest read it
        conds = Conditions([train, val], encoder, log)
    model_cfg = model_cfg or GeneratorConfig(text_dim=conds.vectors.shape[1])

    torch.manual_seed(cfg.seed)                 # the same initial weights on every rank
    model = Generator(model_cfg).to(ctx.device)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, betas=(0.9, 0.99), weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed + ctx.rank)   # but each rank its own batches
    step, best = 0, None
    if state is not None:
        step, best = resume_from(state, model, opt, rng, ctx.rank, last, log)
    else:
        log(f"generator {model.num_parameters():,} parameters, config {model.config_dict()}")
        log(f"training {asdict(cfg)}; data {data_dir}: train {len(train)} clips, val {len(val)} clips")
    log_world(ctx, cfg, log)
    train_model = ctx.wrap(model)               # under torchrun, DDP: backward averages the gradients

    def save_last(rng_states):
        if ctx.is_main:
            save_checkpoint(last, model, run_meta("generator-train", model, cfg, step, best, data_dir,
                                                  rng_states), opt)

    model.train()
    bar = progress_bar("train generator", cfg.steps, step, progress and ctx.is_main)
    window, tic = [], time.perf_counter()
    try:
        while step < cfg.steps:
            lr = learning_rate(step, cfg)
            for group in opt.param_groups:
                group["lr"] = lr
            inputs, targets, step_mask, end_mask = to_device(make_batch(train, conds, rng, cfg, model),
                                                             ctx.device)
            loss, parts = generator_loss(train_model(*inputs), targets, step_mask, end_mask)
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
                mean_of = ctx.mean({k: np.mean([p[k] for p in window]) for k in ("codes", "end")})
                log(f"step {step} codes {mean_of['codes']:.4f} end {mean_of['end']:.4f} lr {lr:.2e} "
                    f"{rate:.2f} steps/s")
                window, tic = [], time.perf_counter()
            if step % cfg.val_every == 0 or step == cfg.steps:
                best, seconds = validation_round(
                    ctx, step=step, best=best, key="loss", evaluate=lambda: evaluate(model, val, conds),
                    describe=lambda m: f"loss {m['loss']:.4f} cell accuracy {100 * m['cell_accuracy']:.1f}%",
                    kind="generator", model=model, cfg=cfg, data_dir=data_dir, out=out,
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
