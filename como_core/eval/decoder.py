"""Score a decoder on a dataset split: reconstruction from the clips' own code grids.

    como eval decoder artifacts/decoder/best --split test --json report.json

``evaluate`` is the trainer's validation (positions and the feature loss over the whole split);
``evaluate_split`` the full report, per source and with code fidelity. Both decode each clip from
its ground-truth grid the same way and measure positions with metrics.frame_errors.

Every clip of the split is decoded from its ground-truth grid (the columns of the decoder's
codebook) by the network alone (``decode_levels(conform=False)``: no pose or turn pass after it,
so the report scores what training changes; benchmarks/bench_rigs.py scores the passes too) and
the decoded joints are compared with the clip's joints:

- ``mpjpe_mm``: mean per-joint position error of the global positions (the root integrated from
  the decoded velocities, as the decoder's user sees them);
- ``root_mm``: the pelvis' position error alone, i.e. the trajectory;
- ``mpjpe_local_mm``: the error after putting each decoded frame's pelvis on the true one (the
  pose alone);
- ``fidelity``: the share of (step, category) cells where re-parsing the decoded joints gives
  back the input grid, over the decoder's categories; ``fidelity_paper`` over the paper's 70 and
  ``fidelity_trajectory`` over the 4 trajectory categories. The trajectory cells are scored for
  every decoder whose codebook the trajectory codebook extends, also the paper's, which never sees
  them: that is how much of the trajectory it gets right without being told
  (``trajectory_is_input`` says which case a report is). Most trajectory cells are "stands
  still", "goes straight" and the like, so ``fidelity_trajectory_moving`` scores only the cells
  whose true level is not the category's ignored one (moving, turning, sideways, up or down).

Errors are weighted by frames, fidelities by cells, within each source ("bandai-2",
"deepmimic", "humanml3d:<dir>", ...) and over the whole split ("all").
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..atomic import write_text_atomic
from ..codebook import PAPER_CODEBOOK, TRAJECTORY_CODEBOOK, Codebook
from ..dataset_cache import DatasetSplit, load_split
from ..features import normalize
from ..models.decoder import Decoder, load_decoder, reconstruction_loss
from .metrics import cell_agreement, frame_errors, root_relative

ALL = "all"


def scoring_codebook(codebook: Codebook) -> Codebook:
    """The codebook decoded motion is re-parsed with: the trajectory codebook when it extends the
    decoder's (so that the paper decoder's trajectory is scored too), else the decoder's own."""
    k = codebook.num_categories
    return TRAJECTORY_CODEBOOK if TRAJECTORY_CODEBOOK.rows[:k] == codebook.rows else codebook


@dataclass
class Tally:
    """Running sums for one source (or the whole split)."""
    num_categories: int
    clips: int = 0
    frames: int = 0
    joint_m: float = 0.0          # sum over frames of the frame's mean joint error, meters
    root_m: float = 0.0
    local_m: float = 0.0
    steps: int = 0
    agree: np.ndarray = field(init=False)       # (K,) cells that re-parse to the input
    said: np.ndarray = field(init=False)        # (K,) cells whose true level is not an ignored one
    agree_said: np.ndarray = field(init=False)  # (K,) of those, the ones that re-parse to it

    def __post_init__(self):
        for name in ("agree", "said", "agree_said"):
            setattr(self, name, np.zeros(self.num_categories, dtype=np.int64))

    def add_positions(self, decoded: np.ndarray, true: np.ndarray) -> None:
        """One clip's decoded and true joints (T, J, 3)."""
        self.clips += 1
        self.frames += len(decoded)
        self.joint_m += float(frame_errors(decoded, true).sum())
        self.root_m += float(frame_errors(decoded[:, :1], true[:, :1]).sum())
        self.local_m += float(frame_errors(root_relative(decoded), root_relative(true)).sum())

    def add_cells(self, agree: np.ndarray, said: np.ndarray) -> None:
        """agree, said (L, K) bool: cells that re-parse to the grid, cells said (not ignored)."""
        self.steps += len(agree)
        self.agree += agree.sum(0)
        self.said += said.sum(0)
        self.agree_said += (agree & said).sum(0)

    def positions(self) -> dict:
        n = max(self.frames, 1)
        return {"clips": self.clips, "frames": self.frames,
                "mpjpe_mm": 1000 * self.joint_m / n, "root_mm": 1000 * self.root_m / n,
                "mpjpe_local_mm": 1000 * self.local_m / n}

    def metrics(self, inputs: int, paper: int) -> dict:
        """inputs: the decoder's categories (the first ones); paper: how many are the paper's."""
        cells = max(self.steps, 1)
        out: dict[str, float | int | None] = {
            **self.positions(),
            "fidelity": float(self.agree[:inputs].sum() / (cells * inputs)),
            "fidelity_paper": float(self.agree[:paper].sum() / (cells * paper))}
        if self.num_categories > paper:
            extra = self.num_categories - paper
            out["fidelity_trajectory"] = float(self.agree[paper:].sum() / (cells * extra))
            moving = int(self.said[paper:].sum())
            out["fidelity_trajectory_moving"] = (float(self.agree_said[paper:].sum() / moving)
                                                 if moving else None)
            out["trajectory_moving_cells"] = moving
        return out


def _decoded(model: Decoder, levels: np.ndarray) -> torch.Tensor:
    """The decoder's (normalized) features (1, 4L, D) of one grid (L, >= K), its K columns."""
    k = model.config.num_categories
    return model.forward_levels(torch.from_numpy(levels[:, :k])[None].to(model.mean.device))


@torch.inference_mode()
def evaluate(model: Decoder, split: DatasetSplit) -> dict[str, float]:
    """Decode every clip from its own grid, frame-weighted over the split: MPJPE and root error
    in mm (global positions, the root integrated from the decoded velocities), root-relative
    MPJPE (each frame's pelvis put on the true one: the pose alone), feature loss."""
    model.eval()
    tally, loss = Tally(0), 0.0
    mean, std = model.mean.cpu().numpy(), model.std.cpu().numpy()
    for i in range(len(split)):
        levels, feats, joints = split.clip(i)
        pred = _decoded(model, levels)                                       # (1, 4L, D)
        target = torch.from_numpy(normalize(feats, mean, std).astype(np.float32))[None]
        loss += reconstruction_loss(pred, target.to(pred.device))[1]["loss"] * len(feats)
        tally.add_positions(model.joints(pred)[0].cpu().numpy(), joints)
    return {**tally.positions(), "loss": loss / max(tally.frames, 1)}


@torch.inference_mode()
def evaluate_split(model: Decoder, split: DatasetSplit, progress: bool = True) -> dict:
    """The report of one decoder on one split (loaded with ``scoring_codebook``'s levels)."""
    scoring = split.codebook
    inputs = model.config.num_categories
    if scoring.rows[:inputs] != model.codebook.rows:
        raise ValueError("the split's grids do not start with the decoder's categories")
    paper = PAPER_CODEBOOK.num_categories
    ignored = np.zeros((scoring.num_categories, int(scoring.sizes.max())), dtype=bool)  # (K, max)
    for c in scoring.categories:
        ignored[c.id, list(c.type.ignored)] = True
    columns = np.arange(scoring.num_categories)
    tallies: dict[str, Tally] = {ALL: Tally(scoring.num_categories)}
    model.eval()
    for i in tqdm(range(len(split)), desc=f"evaluate {split.name}", unit=" clips",
                  disable=not progress, mininterval=0.5):
        levels, _, joints = split.clip(i)                                   # (L, K'), (4L, J, 3)
        decoded = model.joints(_decoded(model, levels))[0].cpu().numpy()    # (4L, J, 3)
        agree = cell_agreement(decoded, levels, scoring)                    # (L, K')
        said = ~ignored[columns, levels]                                    # (L, K')
        source = split.clips[i]["source"]
        tally = tallies.get(source) or tallies.setdefault(source, Tally(scoring.num_categories))
        for t in (tally, tallies[ALL]):
            t.add_positions(decoded, joints)
            t.add_cells(agree, said)
    sources = {s: t.metrics(inputs, paper) for s, t in sorted(tallies.items()) if s != ALL}
    every = tallies[ALL]
    per_category = every.agree / max(every.steps, 1)
    said = np.where(every.said > 0, every.agree_said / np.maximum(every.said, 1), np.nan)
    return {"split": split.name, "codebook": model.config.codebook,
            "num_categories": inputs, "trajectory_is_input": inputs > paper,
            "sources": {**sources, ALL: every.metrics(inputs, paper)},
            "categories": [{"id": c.id, "meaning": c.meaning, "input": c.id < inputs,
                            "fidelity": float(per_category[c.id]),
                            "fidelity_said": None if np.isnan(said[c.id]) else float(said[c.id]),
                            "said_cells": int(every.said[c.id])}
                           for c in scoring.categories]}


def evaluate_decoder(checkpoint: str | Path, data_dir: str | Path, split: str = "test",
                     progress: bool = True, threads: int = 0) -> dict:
    """Load a decoder checkpoint and score it on a split of a dataset cache."""
    if threads > 0:
        torch.set_num_threads(threads)
    model = load_decoder(checkpoint)
    data = load_split(data_dir, split, scoring_codebook(model.codebook))
    if len(data) == 0:
        raise ValueError(f"{data_dir}: the {split} split has no clips")
    report = evaluate_split(model, data, progress)
    return {"checkpoint": str(checkpoint), "data": str(data_dir), **report}


def report_lines(report: dict) -> list[str]:
    """A fixed-width table of a report, one row per source and one for the whole split."""
    traj = "trajectory codes (input)" if report["trajectory_is_input"] else \
        "trajectory codes (not input)"
    lines = [f"{report['checkpoint']}: codebook {report['codebook']} "
             f"({report['num_categories']} categories), {report['split']} split",
             f"{'source':<18} {'clips':>5} {'frames':>7} {'MPJPE':>7} {'root':>7} {'pose':>7} "
             f"{'fidelity':>9} {'paper':>7} {'traj.':>7} {'moving':>7}",
             f"{'':<18} {'':>5} {'':>7} {'mm':>7} {'mm':>7} {'mm':>7} {'%':>9} {'%':>7} {'%':>7} "
             f"{'%':>7}"]
    pct = lambda v: f"{'-':>7}" if v is None else f"{100 * v:7.1f}"   # noqa: E731
    for source, m in report["sources"].items():
        lines.append(f"{source:<18} {m['clips']:>5} {m['frames']:>7} {m['mpjpe_mm']:7.1f} "
                     f"{m['root_mm']:7.1f} {m['mpjpe_local_mm']:7.1f} {100 * m['fidelity']:9.1f} "
                     f"{100 * m['fidelity_paper']:7.1f} {pct(m.get('fidelity_trajectory'))} "
                     f"{pct(m.get('fidelity_trajectory_moving'))}")
    worst = sorted((c for c in report["categories"]), key=lambda c: c["fidelity"])[:5]
    lines.append("least faithful categories: " + "; ".join(
        f"{c['meaning']} {100 * c['fidelity']:.1f} %" for c in worst))
    lines.append(f"traj. = {traj}; moving = trajectory cells whose true level is not the "
                 f"resting one; pose = root-relative MPJPE")
    return lines


def write_report(report: dict, path: str | Path) -> None:
    write_text_atomic(Path(path), json.dumps(report, indent=1))
