"""Train the generator: text + keywords → code grids, teacher-forced, a task of fit.py.

    como train generator --steps 4000 --out artifacts/generator

Each example is one clip, drawn balanced over content labels (a clip's weight is its content's
clip count to the power -``balance``: 1 gives every content the same share, so 10 bows are seen as
often as 300 raises), a random crop when it is longer than ``max_steps``, one of its texts, its
keywords with some masked, and a left/right mirrored copy half the time (grid by the codebook's
mirror map, text and keywords by swapping the words "left" and "right", keyword parts swapped).

Keywords are the body-part states the grid shows (keyword_states.py), one random phrasing each,
plus the style's mood. ``compose_prob`` of the examples are composites (compose.py): one limb's
codes from a donor clip that shows a state, with that state's phrase as the part's keyword, never
dropped (else the text alone would be taught to produce the borrowed limb). Held-out content ×
state pairs are neither composed nor given as keywords. ``cond_drop`` of the examples lose every
condition (zero text, all keywords masked): the unconditional model of classifier-free guidance.
The length head learns log(steps) of the whole clip (capped at ``max_steps``) from the text.
The inputs, not the targets, are corrupted: each code is replaced by a random code of its own
category with a probability drawn per example in [0, ``corrupt_max``] (the paper's sequence
corruption, so the model learns to recover from its own mistakes). The End target sits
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

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..codebook import codebook_named
from ..dataset_cache import DatasetSplit
from ..keyword_states import STATE_BY_KEY, phrases_of, shares, slot_states
from ..mirroring import mirror_text
from ..models.checkpoint import load_weights, read_checkpoint, save_checkpoint
from ..models.generator import KEYWORD_PARTS, Generator, GeneratorConfig, generator_loss
from .compose import Composer
from .conditions import Conditions
from .distributed import to_device
from .fit import fit, start_run, train_and_val
from .texts import bare_label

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
    cond_drop: float = 0.1        # chance that text and keywords are all dropped (CFG's unconditional)
    compose_prob: float = 0.3     # chance that an example is a composite (one limb from a donor)
    balance: float = 1.0          # clip weight = content's clip count ** -balance (0: uniform clips)
    length_weight: float = 0.1    # weight of the length head's squared log-steps error
    init: str = ""                # warm start: weights of this checkpoint (new parameters stay fresh)
    val_every: int = 500          # steps between validations (and "last" checkpoints)
    log_every: int = 50           # steps between log lines
    seed: int = 0                 # model init; batch sampling uses seed + rank
    threads: int = 0              # torch CPU threads (0: torch's default)


def balanced_weights(split: DatasetSplit, balance: float) -> np.ndarray:
    """(C,) sampling probabilities: each clip ∝ (clips of its content) ** -balance."""
    contents = [bare_label(c["content"]) for c in split.clips]
    counts = {c: contents.count(c) for c in set(contents)}
    w = np.array([counts[c] ** -balance for c in contents], dtype=np.float64)
    return w / w.sum()


def clip_keywords_of(levels: np.ndarray, record: dict, rng: np.random.Generator | None,
                     codebook, excluded=frozenset()) -> dict[str, str]:
    """A grid's keyword phrases (its states, random phrasings with rng) and the clip's mood;
    a state held out for the clip's content is not said."""
    content = bare_label(record["content"])
    chosen = {part: key for part, key in slot_states(shares(levels, codebook)).items()
              if (content, key) not in excluded}
    out = phrases_of(chosen, rng)
    out["mood"] = record.get("keywords", {}).get("mood", "")
    return out


def clip_example(split: DatasetSplit, i: int, rng: np.random.Generator, cfg: TrainConfig,
                 max_steps: int, composer: Composer | None = None):
    """One example: (levels (L, 70), text, {part: phrase}, reaches_end, kept parts, log steps);
    kept parts are the keyword slots of a composed state (never dropped)."""
    levels = split.levels[split.step_start[i]: split.step_start[i] + split.steps[i]].astype(np.int64)
    start = int(rng.integers(0, len(levels) - max_steps + 1)) if len(levels) > max_steps else 0
    levels = levels[start:start + max_steps]
    reaches_end = start + len(levels) == int(split.steps[i])
    record = split.clips[i]
    text = record["texts"][int(rng.integers(len(record["texts"])))]
    kept: tuple[str, ...] = ()
    composed = None
    if composer is not None and rng.random() < cfg.compose_prob:
        levels, composed = composer.compose(i, levels, rng)
    excluded = composer.excluded if composer is not None else frozenset()
    keywords = clip_keywords_of(levels, record, rng, split.codebook, excluded)
    if composed is not None:
        state = STATE_BY_KEY[composed]
        phrase = state.phrasings[int(rng.integers(len(state.phrasings)))]
        keywords.update({p: phrase for p in state.parts})
        kept = state.parts
    if rng.random() < cfg.mirror_prob:
        levels = split.codebook.mirror_levels(levels)
        text = mirror_text(text)
        keywords = {MIRRORED_PART[p]: mirror_text(v) for p, v in keywords.items()}
        kept = tuple(MIRRORED_PART[p] for p in kept)
    log_steps = float(np.log(min(int(split.steps[i]), max_steps)))
    return levels, text, keywords, reaches_end, kept, log_steps


def make_batch(split: DatasetSplit, conds: Conditions, rng: np.random.Generator, cfg: TrainConfig,
               model: Generator, train: bool = True, clips: np.ndarray | None = None,
               composer: Composer | None = None, weights: np.ndarray | None = None):
    """Tensors for Generator.forward and generator_loss, padded to the longest example, and the
    length head's targets (B,) log steps."""
    if clips is None:
        clips = rng.choice(len(split), size=cfg.batch_size, p=weights)
    examples = [clip_example(split, int(i), rng, cfg if train else _NO_AUGMENT, model.cfg.max_steps,
                             composer if train else None)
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
    drop_cond = rng.random(b) < (cfg.cond_drop if train else 0.0)
    for j, (lv, _, kw, reaches_end, kept, _) in enumerate(examples):
        levels[j, :len(lv)] = lv
        step_mask[j, :len(lv)] = 1
        end_mask[j, len(lv)] = float(reaches_end)
        if drop_cond[j]:
            text[j] = 0.0
            continue
        for k, part in enumerate(KEYWORD_PARTS):
            phrase = kw.get(part, "")
            keep = phrase and (part in kept or not drop_all[j]
                               and (not train or rng.random() >= cfg.keyword_drop))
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
    log_steps = torch.tensor([e[5] for e in examples])
    return (text, keywords, present, model.khot_input(inputs_t)), targets, step_mask, end_mask, log_steps


_NO_AUGMENT = TrainConfig(mirror_prob=0.0, keyword_drop=0.0, all_keywords_drop=0.0, corrupt_max=0.0,
                          cond_drop=0.0, compose_prob=0.0)


@torch.inference_mode()
def evaluate(model: Generator, split: DatasetSplit, conds: Conditions, batch: int = 64) -> dict:
    """Val loss and teacher-forced cell accuracy (each category's argmax vs the true code)."""
    model.eval()
    rng = np.random.default_rng(0)
    device = model.head.weight.device
    loss, correct, cells, n, length_err = 0.0, 0.0, 0.0, 0, 0.0
    for start in range(0, len(split), batch):
        clips = np.arange(start, min(start + batch, len(split)))
        inputs, targets, step_mask, end_mask, log_steps = to_device(
            make_batch(split, conds, rng, _NO_AUGMENT, model, train=False, clips=clips), device)
        logits, log_pred = model(*inputs, with_length=True)
        loss += float(generator_loss(logits, targets, step_mask, end_mask)[0]) * len(clips)
        if log_pred is not None:
            length_err += float((log_pred - log_steps).abs().sum())
        b, l1, _ = logits.shape
        pred = model._category_choice(logits[..., :-1].reshape(b * l1, -1), 0, 0, None).view(b, l1, -1)
        true = model._category_choice(targets[..., :-1].reshape(b * l1, -1), 0, 0, None).view(b, l1, -1)
        correct += float(((pred == true).float().mean(-1) * step_mask).sum())
        cells += float(step_mask.sum())
        n += len(clips)
    # length error as a factor: exp(mean |log predicted - log true|), 1.25 = 25 % off on average
    return {"loss": loss / max(n, 1), "cell_accuracy": correct / max(cells, 1), "clips": n,
            "length_factor": float(np.exp(length_err / max(n, 1)))}


def length_pairs(split: DatasetSplit, conds: Conditions, max_steps: int):
    """Every text of every clip (and its mirror) with the clip's log steps: (N, E), (N,)."""
    rows, target = [], []
    for clip, steps in zip(split.clips, split.steps):
        for text in clip["texts"]:
            for t in (text, mirror_text(text)):
                rows.append(conds.index[t])
                target.append(np.log(min(int(steps), max_steps)))
    return conds.vectors[rows], torch.tensor(target, dtype=torch.float32)


def fit_length_head(model: Generator, split: DatasetSplit, conds: Conditions, iters: int = 400,
                    lr: float = 3e-3) -> float:
    """Fit the length head alone, full batch, on every training text: it reads only the text
    embedding, so it needs none of the sequence model's steps. Returns the final squared error."""
    x, y = length_pairs(split, conds, model.cfg.max_steps)
    head = model.length_head
    assert head is not None, "the model has no length head (length_hidden 0)"
    opt = torch.optim.Adam(head.parameters(), lr=lr, weight_decay=1e-4)
    for _ in range(iters):
        loss = ((head(x)[:, 0] - y) ** 2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return float(loss.detach())


def fit_into_checkpoints(model: Generator, train: DatasetSplit, val: DatasetSplit,
                         conds: Conditions, stems, log) -> None:
    """After training: fit the length head and write it into the given checkpoints (the trunk
    of each stays as saved)."""
    fit = fit_length_head(model, train, conds)
    assert model.length_head is not None                  # fit_length_head checked it
    x, y = length_pairs(val, conds, model.cfg.max_steps)
    with torch.no_grad():
        factor = float(torch.exp((model.length_head(x)[:, 0] - y).abs().mean()))
    head = {k: v for k, v in model.state_dict().items() if k.startswith("length_head.")}
    for stem in stems:
        meta, tensors = read_checkpoint(stem)
        copy = Generator(GeneratorConfig(**meta["config"]))
        load_weights(copy, tensors, stem)
        copy.load_state_dict({**copy.state_dict(), **head})
        meta = {k: v for k, v in meta.items() if k not in ("format", "version", "token", "optimizer")}
        meta["length_head"] = {"train_mse": fit, "val_length_factor": factor}
        save_checkpoint(stem, copy, meta)
    log(f"length head fitted: train squared log error {fit:.3f}, val length off by ×{factor:.2f} "
        f"on average; written into {', '.join(str(s) for s in stems)}")


def warm_start(model: Generator, path: str, log) -> None:
    """Load a checkpoint's weights where names and shapes match; the rest (new heads) stay as
    initialized."""
    _, tensors = read_checkpoint(path)
    own = model.state_dict()
    state = {k[len("model."):]: v.float() for k, v in tensors.items() if k.startswith("model.")}
    fits = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    if not fits:
        raise ValueError(f"{path}: no weights fit this generator (another codebook or size?)")
    model.load_state_dict({**own, **fits})
    fresh = sorted(k for k in own if k not in fits)
    log(f"warm start from {path}: {len(fits)} tensors loaded" + (f", fresh: {', '.join(fresh)}" if fresh else ""))


@dataclass
class GeneratorTask:
    """The generator's training (fit.py's Task): balanced clips, teacher-forced code and End
    losses plus the length head's, validation by the val loss."""

    cfg: TrainConfig
    train: DatasetSplit
    val: DatasetSplit
    conds: Conditions
    data_dir: Path
    composer: Composer | None = None
    weights: np.ndarray | None = None      # the clips' sampling probabilities
    kind: str = "generator"
    metric: str = "loss"
    lower_is_better: bool = True
    logged: tuple[str, ...] = ("codes", "end", "length")

    def batch(self, model: Generator, rng: np.random.Generator):
        return make_batch(self.train, self.conds, rng, self.cfg, model, composer=self.composer,
                          weights=self.weights)

    def loss(self, net, model: Generator, batch):
        inputs, targets, step_mask, end_mask, log_steps = batch
        logits, log_pred = net(*inputs, with_length=True)
        loss, parts = generator_loss(logits, targets, step_mask, end_mask)
        parts["length"] = 0.0
        if log_pred is not None:
            length_loss = ((log_pred - log_steps) ** 2).mean()
            parts["length"] = float(length_loss.detach())
            loss = loss + self.cfg.length_weight * length_loss
        return loss, parts

    def evaluate(self, model: Generator) -> dict:
        return evaluate(model, self.val, self.conds)

    def describe(self, m: dict) -> str:
        return (f"loss {m['loss']:.4f} cell accuracy {100 * m['cell_accuracy']:.1f}% "
                f"length ×{m['length_factor']:.2f}")

    def intro(self, model: Generator) -> list[str]:
        return [f"generator {model.num_parameters():,} parameters, config {model.config_dict()}",
                f"training {asdict(self.cfg)}; data {self.data_dir}: train {len(self.train)} clips, "
                f"val {len(self.val)} clips"]


def train_generator(data_dir: str | Path, out_dir: str | Path, cfg: TrainConfig | None = None,
                    model_cfg: GeneratorConfig | None = None, resume: bool = False,
                    progress: bool = True, echo=print, encoder=None) -> dict:
    """Train (or, with resume, continue) a generator; returns fit's summary. A run that reaches
    its last step then fits the length head into ``<out>/best``."""
    with start_run(data_dir, out_dir, cfg or TrainConfig(), resume, progress, echo) as (run, cfg):
        if run.saved_config is not None:
            model_cfg = GeneratorConfig(**run.saved_config)
        # the grids of the config's codebook (the paper's, or extended by trajectory categories)
        train, val = train_and_val(run, codebook_named(model_cfg.codebook if model_cfg else "paper"))
        with run.ctx.main_first():              # rank 0 fills the embedding cache, the rest read it
            conds = Conditions([train, val], encoder, run.log)
        model_cfg = model_cfg or GeneratorConfig(text_dim=conds.vectors.shape[1])
        torch.manual_seed(cfg.seed)             # the same initial weights on every rank
        model = Generator(model_cfg)
        if cfg.init and run.resumed is None:
            warm_start(model, cfg.init, run.log)
        task = GeneratorTask(cfg, train, val, conds, run.data_dir,
                             Composer(train) if cfg.compose_prob > 0 else None,
                             balanced_weights(train, cfg.balance))
        summary = fit(task, model, cfg, run)
        if summary["step"] >= cfg.steps and run.ctx.is_main and model.length_head is not None:
            fit_into_checkpoints(model, train, val, conds, [run.out / "best"], run.log)
        return summary
