"""Do keywords steer the generator, and does every content come out recognizably?

    como eval keywords [--seeds 3] [--guidance S] [--sentences test|train] [--json OUT]

Two reports, both judged on the generated *joints* (decoded, then re-parsed into codes):

- **Keyword adherence** on the held-out content × state pairs (training/compose.py: no clip of
  the content shows the state and no composite was made of them): for each pair, the text of the
  content (test-split sentences, never trained on; ``sentences="train"`` takes the training
  templates' instead, to choose settings on) with and without the state's phrase as the
  part's keyword; the share of the re-parsed steps that show the state, and whether the text's
  action still happens (the content's joint-level check, content_checks.py: a walk still travels).
- **Recognizability per content**: each content label with a check, generated from a test-split
  sentence at the generator's own length, for each seed: whether it passes the content's check,
  and where our evaluator ranks the content's label among all the labels' sentences (retrieval:
  motion embedding vs one sentence per label, Euclidean distance, as R-precision measures).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..content_checks import CONTENT_CHECKS, measure, recognizable
from ..dataset_cache import load_split
from ..generation import DEFAULT_MODEL_DIR, generate_motions, load_models
from ..generation_options import DEFAULT_GUIDANCE, DEFAULT_PATH_EMPHASIS, DEFAULT_SIDE_CONTRAST
from ..keyword_states import STATE_BY_KEY, step_mask
from ..models.evaluator import load_evaluator
from ..posecodes import encode
from ..training.compose import held_out
from ..training.texts import bare_label, clip_texts
from ..units import CANONICAL_FPS, STEPS_PER_SECOND
from .table import DEFAULT_EVALUATOR, _provenance, decode_grids


@dataclass
class KeywordEvalConfig:
    seeds: int = 3                    # generations per pair / content (seeds 0 .. seeds - 1)
    guidance: float = DEFAULT_GUIDANCE
    temperature: float = 1.0
    seconds: float = 4.0              # length of the adherence generations (shares compare)
    realize: bool = True              # keyword states put into the joints (keyword_poses.py)
    side_contrast: float = DEFAULT_SIDE_CONTRAST
    path_emphasis: float = DEFAULT_PATH_EMPHASIS
    sentences: str = "test"           # "test": test-split templates; "train": the training ones,
                                      # for choosing settings without looking at the test texts


def _sentences(content: str, count: int, cfg: KeywordEvalConfig) -> list[str]:
    if cfg.sentences not in ("test", "train"):
        raise ValueError(f"sentences: {cfg.sentences!r} is not 'test' or 'train'")
    return clip_texts(content, None, key=f"eval/{content}", test=cfg.sentences == "test",
                      count=count)


def _generate(models, text, keywords, seconds, seed, cfg):
    motion = generate_motions(models, text, keywords, realize=cfg.realize, seconds=seconds,
                              seed=seed, temperature=cfg.temperature, guidance=cfg.guidance,
                              side_contrast=cfg.side_contrast,
                              path_emphasis=cfg.path_emphasis)[0]
    return motion.levels, motion.joints


def content_motions(models, content: str, cfg: KeywordEvalConfig):
    """(grid, joints) for each seed: a content's test-split sentences (the first is kept as the
    label's sentence for retrieval), at the generator's own length."""
    texts = _sentences(content, cfg.seeds + 1, cfg)[1:] or _sentences(content, 1, cfg)
    for seed in range(cfg.seeds):
        yield _generate(models, texts[seed % len(texts)], {}, None, seed, cfg)


def adherence(models, cfg: KeywordEvalConfig, pairs=None) -> list[dict]:
    """One row per held-out (content, state) pair; shares are means over the seeds."""
    book = models.generator.codebook
    rows = []
    for content, key in sorted(pairs or held_out()):
        state = STATE_BY_KEY[key]
        phrase = state.phrasings[0]
        texts = _sentences(content, cfg.seeds, cfg)
        row = {"content": content, "state": key, "parts": list(state.parts), "phrase": phrase}
        for name, kw in (("with", {p: phrase for p in state.parts}), ("without", {})):
            shares, actions = [], []
            for seed in range(cfg.seeds):
                _, joints = _generate(models, texts[seed % len(texts)], kw, cfg.seconds, seed, cfg)
                shares.append(float(step_mask(encode(joints, book), state, book).mean()))
                actions.append(bool(recognizable(content, joints)) if content in CONTENT_CHECKS
                               else None)
            row[name] = {"share": float(np.mean(shares)), "shares": shares, "action": actions}
        rows.append(row)
    return rows


def recognizability(models, evaluator, cfg: KeywordEvalConfig, contents=None,
                    real_seconds: dict[str, float] | None = None) -> dict[str, dict]:
    """Content → checks passed over the seeds, the check's values, retrieval ranks, seconds."""
    contents = sorted(contents or CONTENT_CHECKS)
    labels = [_sentences(c, 1, cfg)[0] for c in contents]
    label_emb = evaluator.encode_texts(models.text_encoder.encode(labels))           # (N, E)
    models.text_encoder.save()
    out = {}
    for c_index, content in enumerate(contents):
        passed, values, ranks, seconds = [], [], [], []
        for grid, joints in content_motions(models, content, cfg):
            passed.append(bool(recognizable(content, joints)))
            values.append(measure(joints, CONTENT_CHECKS[content]))
            emb = evaluator.encode_motions(decode_grids(models.decoder, [grid]))[0]
            dist = np.linalg.norm(label_emb - emb, axis=1)
            ranks.append(int((dist < dist[c_index]).sum()) + 1)
            seconds.append(len(joints) / CANONICAL_FPS)
        out[content] = {"passed": int(sum(passed)), "of": cfg.seeds, "values": values,
                        "checks": [c.describe() for c in CONTENT_CHECKS[content]],
                        "ranks": ranks, "top1": float(np.mean([r == 1 for r in ranks])),
                        "top3": float(np.mean([r <= 3 for r in ranks])),
                        "seconds": float(np.mean(seconds)),
                        "real_seconds": (real_seconds or {}).get(content)}
    return out


def real_lengths(split) -> dict[str, float]:
    """Content → median clip length in seconds over a dataset split."""
    by: dict[str, list[float]] = {}
    for record in split.clips:
        by.setdefault(bare_label(record["content"]), []).append(record["steps"] / STEPS_PER_SECOND)
    return {c: float(np.median(v)) for c, v in by.items()}


def evaluate_keywords(cfg: KeywordEvalConfig, model_dir=None, evaluator_path=None, data_dir=None,
                      encoder=None) -> dict:
    model_dir = Path(model_dir or DEFAULT_MODEL_DIR)
    models = load_models(model_dir, encoder)
    evaluator = load_evaluator(evaluator_path or DEFAULT_EVALUATOR)
    lengths = None
    if data_dir is not None and Path(data_dir, "manifest.json").is_file():
        lengths = real_lengths(load_split(data_dir, "train"))
    return {"config": asdict(cfg), "adherence": adherence(models, cfg),
            "recognizability": recognizability(models, evaluator, cfg, real_seconds=lengths),
            "generator": _provenance(model_dir / "generator", models.generator)}


def report_lines(report: dict) -> list[str]:
    cfg = report["config"]
    joint = "" if cfg.get("realize", True) else "; decoder alone, no joint pass"
    texts = cfg.get("sentences", "test")
    lines = [f"keyword adherence on held-out pairs (share of re-parsed steps showing the state; "
             f"{cfg['seeds']} seeds, guidance {cfg['guidance']:g}, side contrast "
             f"{cfg.get('side_contrast', 0):g}, path emphasis {cfg.get('path_emphasis', 1):g}, "
             f"{cfg['seconds']:g} s{joint}, {texts} sentences):"]
    for r in report["adherence"]:
        act = lambda a: f"{sum(bool(x) for x in a)}/{len(a)}" if a[0] is not None else "-"  # noqa: E731
        lines.append(f"  {r['content']:<20} {', '.join(r['parts']):<20} \"{r['phrase']}\": "
                     f"with {100 * r['with']['share']:5.1f} %  without {100 * r['without']['share']:5.1f} %"
                     f"  action with {act(r['with']['action'])}, without {act(r['without']['action'])}")
    rec = report["recognizability"]
    ok = sum(v["passed"] * 3 >= 2 * v["of"] for v in rec.values())
    lines.append(f"recognizability per content ({ok} of {len(rec)} pass their check on >= 2/3 of "
                 f"the seeds; rank of the label among {len(rec)}):")
    for content, v in rec.items():
        real = f" (real {v['real_seconds']:.1f} s)" if v.get("real_seconds") else ""
        lines.append(f"  {content:<20} check {v['passed']}/{v['of']}  top-1 {100 * v['top1']:3.0f} %  "
                     f"top-3 {100 * v['top3']:3.0f} %  ranks {v['ranks']}  {v['seconds']:.1f} s{real}"
                     f"  [{'; '.join(v['checks'])}: {[[round(x, 2) for x in s] for s in v['values']]}]")
    return lines
