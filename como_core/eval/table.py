"""The paper's Table 1 with our own text-motion evaluator: four rows, five metrics, repeated runs.

    como eval --split test --runs 20 --json report.json

Rows (each scored against the split's real motions and texts; metrics.py has the definitions):

- ``real``: the real motions themselves, re-cut each run as Guo et al.'s loader does (a random
  window of clips longer than ``max_frames``, one code step shorter a third of the time), so
  FID is near but not exactly 0: the floor every other row is read against.
- ``reconstruction``: each clip's ground-truth code grid decoded (the decoder's upper bound).
- ``generation``: the generator from one of the clip's texts and the clip's keywords (the
  body-part states its own codes show, keyword_states.py, in their first phrasing, and its mood),
  for the clip's length; categories sampled, with classifier-free guidance ``guidance``; with
  ``profile_strength`` above 0 the states also set their limbs' codes (their profiles'
  likeliest), as in `como generate` (by default the network alone reads the keywords).
- ``generation_no_keywords``: the same with every keyword masked (text only).

Per run (seed ``seed + run``) each clip gets one of its texts at random, the same for all rows.
FID compares a row's motion embeddings with those of the real clips (whole, from frame 0);
R-precision ranks each motion's text among 31 mismatched ones of its batch of 32; MM-Dist is the
motion-text distance; Diversity averages 300 random pairs; MModality (generation rows) generates
``mm_generations`` (10) motions for each of ``mm_texts`` (100) random texts. Every metric is
reported as the mean over the runs and its 95 % confidence half-width. The reconstruction scores
of ``como eval decoder`` (MPJPE, code fidelity) are added for the same clips.

Motions longer than the evaluator's ``max_frames`` (196, 49 code steps) are scored on their first
196 frames and generated at that length.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..dataset_cache import DatasetSplit, load_split
from ..generation import DEFAULT_MODEL_DIR, generate_steered, guidance_scales, load_models
from ..generation_options import DEFAULT_GUIDANCE, DEFAULT_PATH_EMPHASIS, DEFAULT_SIDE_CONTRAST
from ..keyword_states import phrases_of, shares, slot_states
from ..mirroring import mirror_text
from ..models.checkpoint import read_checkpoint
from ..models.evaluator import FRAMES_PER_STEP, Evaluator, load_evaluator
from ..models.generator import KEYWORD_PARTS
from ..paths import EVALUATOR
from . import metrics
from .decoder import evaluate_split, scoring_codebook

DEFAULT_EVALUATOR = EVALUATOR
ROWS = {"real": "Real motion",
        "reconstruction": "Reconstruction (GT codes → decoder)",
        "generation": "Generation (text + keywords)",
        "generation_no_keywords": "Generation w/o keywords"}
GENERATED = ("generation", "generation_no_keywords")


@dataclass
class EvalConfig:
    split: str = "test"           # the dataset split scored
    runs: int = 20                # repetitions (the paper: 20), seeds seed .. seed + runs - 1
    clips: int = 0                # 0: every clip of the split; else a seeded subset of this many
    mm_texts: int = 100           # texts MModality generates for
    mm_generations: int = 10      # generations per MModality text
    diversity_pairs: int = 300    # random pairs of Diversity (fewer when there are fewer motions)
    temperature: float = 1.0      # generator sampling, as `como generate` does by default
    guidance: float = DEFAULT_GUIDANCE  # classifier-free guidance scale, as `como generate`
    side_contrast: float = DEFAULT_SIDE_CONTRAST  # away from the side-swapped text, as `como generate`
    path_emphasis: float = DEFAULT_PATH_EMPHASIS  # the path codes' guidance terms, as `como generate`
    # keyword states' code profiles in the keyword row (as `como generate` uses them; 0: the
    # network alone, the default: the row's keywords are the states the clip's own codes show,
    # and imposing their time-free profiles lowered R-precision, docs/RESULTS.md)
    profile_strength: float = 0.0
    top_k: int = 0
    batch: int = 128              # clips per generator call
    seed: int = 0


QUICK = {"runs": 3, "clips": 128, "mm_texts": 16}   # `--quick`: CI-sized, about a minute


@dataclass
class EvalSet:
    """The clips scored, with everything the rows need precomputed."""
    split: DatasetSplit                 # levels in the decoder's scoring codebook
    texts: list[list[str]]              # per clip, its texts
    text_vectors: list[np.ndarray]      # per clip (n_i, text_dim) sentence embeddings
    keyword_vectors: np.ndarray         # (C, 11, text_dim), zero where masked
    keyword_present: np.ndarray         # (C, 11) bool
    keyword_states: list[list[str]]     # per clip, the keyword states its phrases name
    steps: np.ndarray                   # (C,) code steps generated and scored (≤ max_frames / 4)
    mirror_vectors: list[np.ndarray]    # per clip (n_i, text_dim): its texts, left and right swapped

    def __len__(self) -> int:
        return len(self.split)


def subset(split: DatasetSplit, indices) -> DatasetSplit:
    """The clips ``indices`` of a split (the arrays are shared, the index is cut)."""
    idx = np.asarray(indices, dtype=np.int64)
    return DatasetSplit(split.name, split.features, split.joints, split.levels,
                        split.frame_start[idx], split.step_start[idx], split.steps[idx],
                        [split.clips[i] for i in idx], split.codebook)


def make_eval_set(split: DatasetSplit, encoder, max_frames: int) -> EvalSet:
    """Embed every text and keyword of the clips (through the encoder's cache)."""
    texts = [list(c["texts"]) for c in split.clips]
    states = [slot_states(shares(split.clip(i)[0], split.codebook)) for i in range(len(split))]
    said = [{**phrases_of(chosen), "mood": c["keywords"].get("mood", "")}
            for chosen, c in zip(states, split.clips)]
    phrases = [[kw.get(p, "") for p in KEYWORD_PARTS] for kw in said]
    strings = sorted({t for ts in texts for t in ts} | {mirror_text(t) for ts in texts for t in ts}
                     | {p for ps in phrases for p in ps if p})
    vectors = encoder.encode(strings)
    encoder.save()
    row = {s: i for i, s in enumerate(strings)}
    present = np.array([[bool(p) for p in ps] for ps in phrases], dtype=bool).reshape(len(texts), -1)
    kw = np.zeros((len(texts), len(KEYWORD_PARTS), vectors.shape[1]), np.float32)
    for c, ps in enumerate(phrases):
        for k, p in enumerate(ps):
            if p:
                kw[c, k] = vectors[row[p]]
    steps = np.minimum(split.steps, max_frames // FRAMES_PER_STEP).astype(np.int64)
    keys = [list(dict.fromkeys(chosen.values())) for chosen in states]
    return EvalSet(split, texts, [vectors[[row[t] for t in ts]] for ts in texts], kw, present,
                   keys, steps, [vectors[[row[mirror_text(t)] for t in ts]] for ts in texts])


# ---------------------------------------------------------------------------------- motions

def real_motions(es: EvalSet, rng: np.random.Generator | None = None) -> list[np.ndarray]:
    """(T, 263) raw features per clip: from frame 0, or with rng re-cut as Guo et al.'s loader
    does (one step shorter a third of the time, a random window of what is left)."""
    out = []
    for i in range(len(es)):
        _, feats, _ = es.split.clip(i)
        n = int(es.steps[i]) * FRAMES_PER_STEP
        start = 0
        if rng is not None:
            if n > 2 * FRAMES_PER_STEP and rng.random() < 1 / 3:
                n -= FRAMES_PER_STEP
            start = int(rng.integers(0, len(feats) - n + 1))
        out.append(feats[start:start + n])
    return out


@torch.inference_mode()
def decode_grids(decoder, grids: list[np.ndarray]) -> list[np.ndarray]:
    """Level grids (L_i, K) → raw features (4 L_i, 263), grids of one length decoded together."""
    out: dict[int, np.ndarray] = {}
    by_length: dict[int, list[int]] = {}
    for i, g in enumerate(grids):
        by_length.setdefault(len(g), []).append(i)
    k = decoder.config.num_categories
    for idx in by_length.values():
        levels = torch.from_numpy(np.stack([np.asarray(grids[i])[:, :k] for i in idx]).astype(np.int64))
        feats = decoder.features(decoder.forward_levels(levels)).float().numpy()     # (b, 4L, D)
        for j, i in enumerate(idx):
            out[i] = feats[j]
    return [out[i] for i in range(len(grids))]


def ground_truth_grids(es: EvalSet) -> list[np.ndarray]:
    return [es.split.clip(i)[0][:int(es.steps[i])] for i in range(len(es))]


def random_grids(codebook, steps, rng: np.random.Generator) -> list[np.ndarray]:
    """A deliberately degraded generator: every cell a uniformly random code of its category."""
    sizes = np.asarray(codebook.sizes)
    return [(rng.random((int(n), len(sizes))) * sizes).astype(np.int64) for n in steps]


def generate_grids(models, es: EvalSet, clips: np.ndarray, text_choice: np.ndarray,
                   keywords: bool, seed: int, cfg: EvalConfig) -> list[np.ndarray]:
    """One grid per entry of ``clips`` (repeats allowed), from text ``text_choice[j]`` of clip
    ``clips[j]``, ``es.steps`` long. Entries are batched by length; a batch is generated to its
    longest and cut (the generator is causal and ignores End when given a length)."""
    order = np.argsort(es.steps[clips], kind="stable")
    guidance, contrast = guidance_scales(models.generator.codebook, cfg.guidance, cfg.side_contrast,
                                         cfg.path_emphasis)
    out: dict[int, np.ndarray] = {}
    for b, s in enumerate(range(0, len(order), cfg.batch)):
        pos = order[s:s + cfg.batch]
        idx = clips[pos]
        text = torch.from_numpy(np.stack([es.text_vectors[c][t] for c, t in zip(idx, text_choice[pos])]))
        # a side-free text is its own mirror: its contrast term is exactly zero
        mirrored = torch.from_numpy(np.stack([es.mirror_vectors[c][t]
                                              for c, t in zip(idx, text_choice[pos])]))
        kw = torch.from_numpy(es.keyword_vectors[idx])
        present = torch.from_numpy(es.keyword_present[idx] & keywords)
        n = es.steps[idx]
        keys = [es.keyword_states[c] if keywords else [] for c in idx]
        grids = generate_steered(models.generator, models.keyword_profiles, keys, text, kw, present,
                                 cfg.profile_strength, num_steps=int(n.max()),
                                 temperature=cfg.temperature, top_k=cfg.top_k,
                                 seed=seed * 100_003 + b, guidance=guidance,
                                 contrast_text=mirrored, contrast=contrast)
        for p, g, k in zip(pos, grids, n):
            out[int(p)] = g[:int(k)]
    return [out[j] for j in range(len(clips))]


# ---------------------------------------------------------------------------------- scoring

def score(motion: np.ndarray, text: np.ndarray, reference: np.ndarray, rng: np.random.Generator,
          pairs: int) -> dict:
    """One run's FID, R-precision, MM-Dist and Diversity of motion embeddings (N, E) whose texts
    are text (N, E), against the real embeddings reference (M, E)."""
    return {"fid": metrics.fid(motion, reference),
            "r_precision": metrics.r_precision(motion, text, rng=rng).tolist(),
            "mm_dist": metrics.mm_dist(motion, text),
            "diversity": metrics.diversity(motion, min(pairs, len(motion)), rng)}


def summarize(runs: list[dict]) -> dict:
    """Per metric: the mean over the runs, its 95 % half-width (``ci``) and the runs' values."""
    out: dict = {"ci": {}, "runs": {}}
    for key in runs[0]:
        values = [r[key] for r in runs]
        mean, half = metrics.confidence_interval(values)
        out[key] = mean.tolist() if isinstance(mean, np.ndarray) else mean
        out["ci"][key] = half.tolist() if isinstance(half, np.ndarray) else half
        out["runs"][key] = values
    return out


def run_table(models, evaluator: Evaluator, es: EvalSet, cfg: EvalConfig,
              progress: bool = True) -> dict:
    """Every row of the table over ``cfg.runs`` runs; returns the rows and timings."""
    if len(es) < metrics.R_PRECISION_BATCH:
        raise ValueError(f"{len(es)} clips: R-precision needs at least {metrics.R_PRECISION_BATCH}")
    tic = time.perf_counter()
    reference = evaluator.encode_motions(real_motions(es))
    reconstructed = evaluator.encode_motions(decode_grids(models.decoder, ground_truth_grids(es)))
    mm_texts = min(cfg.mm_texts, len(es))
    per_row: dict[str, list[dict]] = {r: [] for r in ROWS}
    bar = tqdm(total=cfg.runs * len(ROWS), desc="eval runs", unit=" rows", disable=not progress,
               dynamic_ncols=True, mininterval=0.5)
    for run in range(cfg.runs):
        rng = np.random.default_rng(cfg.seed + run)
        choice = np.array([rng.integers(len(t)) for t in es.texts])
        text = evaluator.encode_texts(np.stack([v[c] for v, c in zip(es.text_vectors, choice)]))
        mm_clips = rng.choice(len(es), mm_texts, replace=False)
        rows = {"real": evaluator.encode_motions(real_motions(es, rng)),
                "reconstruction": reconstructed}
        for name in ROWS:
            bar.set_postfix(run=run + 1, row=name, refresh=False)
            if name in GENERATED:
                keywords = name == "generation"
                seed = (cfg.seed + run) * 2 + int(keywords)
                clips = np.arange(len(es))
                grids = generate_grids(models, es, clips, choice, keywords, seed, cfg)
                motion = evaluator.encode_motions(decode_grids(models.decoder, grids))
                repeated = np.repeat(mm_clips, cfg.mm_generations)
                mm_grids = generate_grids(models, es, repeated, choice[repeated], keywords,
                                          seed + 1_000_003, cfg)
                groups = evaluator.encode_motions(decode_grids(models.decoder, mm_grids))
                result = score(motion, text, reference, rng, cfg.diversity_pairs)
                result["mmodality"] = metrics.mmodality(groups.reshape(mm_texts, cfg.mm_generations, -1))
            else:
                result = score(rows[name], text, reference, rng, cfg.diversity_pairs)
            per_row[name].append(result)
            bar.update()
    bar.close()
    summaries = {name: {"mmodality": None, **summarize(r)} for name, r in per_row.items()}
    return {"rows": summaries,
            "seconds": time.perf_counter() - tic, "mm_texts": mm_texts,
            "diversity_pairs": min(cfg.diversity_pairs, len(es))}


def _provenance(path, model) -> dict:
    meta, _ = read_checkpoint(path)
    return {"path": str(path), "step": meta.get("step"), "config": meta.get("config"),
            "data": (meta.get("data") or {}).get("splits")}


def evaluate_table(data_dir: str | Path, cfg: EvalConfig, model_dir: str | Path | None = None,
                   evaluator_path: str | Path | None = None, encoder=None, progress: bool = True,
                   threads: int = 0) -> dict:
    """Load the models, the evaluator and the split; run the table and the decoder metrics."""
    if threads > 0:
        torch.set_num_threads(threads)
    tic = time.perf_counter()
    model_dir = Path(model_dir or DEFAULT_MODEL_DIR)
    evaluator_path = Path(evaluator_path or DEFAULT_EVALUATOR)
    models = load_models(model_dir, encoder)
    if models.generator.codebook.rows != models.decoder.codebook.rows:
        raise ValueError(f"{model_dir}: the generator and the decoder use different codebooks")
    evaluator = load_evaluator(evaluator_path)
    split = load_split(data_dir, cfg.split, scoring_codebook(models.decoder.codebook))
    if cfg.clips and cfg.clips < len(split):
        pick = np.sort(np.random.default_rng(cfg.seed).choice(len(split), cfg.clips, replace=False))
        split = subset(split, pick)
    if len(split) < metrics.R_PRECISION_BATCH:
        raise ValueError(f"{data_dir}: the {cfg.split} split has {len(split)} clips; R-precision "
                         f"needs at least {metrics.R_PRECISION_BATCH}")
    es = make_eval_set(split, models.text_encoder, evaluator.config.max_frames)
    loaded = time.perf_counter()
    table = run_table(models, evaluator, es, cfg, progress)
    decoder_report = evaluate_split(models.decoder, split, progress=False)
    return {"split": cfg.split, "data": str(data_dir), "clips": len(es),
            "config": asdict(cfg), **{k: v for k, v in table.items() if k != "seconds"},
            "decoder_metrics": decoder_report["sources"]["all"],
            "evaluator": _provenance(evaluator_path, evaluator),
            "decoder": _provenance(model_dir / "decoder", models.decoder),
            "generator": _provenance(model_dir / "generator", models.generator),
            "seconds": {"load": loaded - tic, "table": table["seconds"],
                        "total": time.perf_counter() - tic}}


def eval_config(quick: bool = False, **overrides) -> EvalConfig:
    """The full protocol, or with ``quick`` the CI-sized one; options given (not None) win."""
    return EvalConfig(**{**(QUICK if quick else {}),
                         **{k: v for k, v in overrides.items() if v is not None}})


# ---------------------------------------------------------------------------------- report

DIGITS = {"fid": 4}   # unit-length embeddings: FIDs are small numbers


def _cell(row: dict, key: str, k: int | None = None) -> str:
    if row.get(key) is None:
        return "-"
    digits = DIGITS.get(key, 3)
    mean, half = (row[key], row["ci"][key]) if k is None else (row[key][k], row["ci"][key][k])
    return f"{mean:.{digits}f} ±{half:.{digits}f}"


def table_rows(report: dict) -> list[list[str]]:
    """[name, top-1, top-2, top-3, FID, MM-Dist, Diversity, MModality] per row, as Table 1."""
    out = []
    for key, name in ROWS.items():
        row = report["rows"][key]
        out.append([name] + [_cell(row, "r_precision", k) for k in range(3)]
                   + [_cell(row, "fid"), _cell(row, "mm_dist"), _cell(row, "diversity"),
                      _cell(row, "mmodality")])
    return out


HEADER = ["", "R-prec. top-1 ↑", "top-2 ↑", "top-3 ↑", "FID ↓", "MM-Dist ↓", "Diversity →",
          "MModality ↑"]


def report_lines(report: dict) -> list[str]:
    rows = [HEADER] + table_rows(report)
    widths = [max(len(r[c]) for r in rows) for c in range(len(HEADER))]
    lines = [f"{report['split']} split, {report['clips']} clips, {report['config']['runs']} runs "
             f"(mean ±95 % CI); evaluator {report['evaluator']['path']} (step "
             f"{report['evaluator']['step']}), decoder step {report['decoder']['step']}, generator "
             f"step {report['generator']['step']}"]
    for r in rows:
        lines.append("  ".join(cell.ljust(w) if c == 0 else cell.rjust(w)
                               for c, (cell, w) in enumerate(zip(r, widths))))
    d = report["decoder_metrics"]
    lines.append(f"reconstruction: MPJPE {d['mpjpe_mm']:.1f} mm (pose {d['mpjpe_local_mm']:.1f} mm, "
                 f"root {d['root_mm']:.1f} mm), code fidelity {100 * d['fidelity']:.1f} % "
                 f"(paper categories {100 * d['fidelity_paper']:.1f} %)")
    strength = report["config"].get("profile_strength", 0.0)
    steer = f"the states' code profiles × {strength:g}" if strength else "the network alone"
    lines.append(f"Diversity of real motion is the target (→); MModality over {report['mm_texts']} "
                 f"texts × {report['config']['mm_generations']}; keywords read by {steer}; "
                 f"{report['seconds']['total']:.0f} s")
    return lines


def markdown_table(report: dict) -> str:
    rows = [HEADER, ["---"] * len(HEADER)] + table_rows(report)
    return "\n".join("| " + " | ".join(r) + " |" for r in rows)
