"""Reading a built dataset cache (training/dataset.py builds it): its splits in memory, the
training statistics, the manifest. Light (numpy and safetensors), so inference-side code such as
the editor's pose bank and the evaluations reads the cache without importing the trainers.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import paths
from .codebook import PAPER_CODEBOOK, Codebook
from .features import load_mean_std
from .posecodes import STEP, encode
from .skeleton import SMPL22

SPLITS = ("train", "val", "test")


def default_data_dir() -> Path:
    """Where `como data build` writes the cache: ``<cache>/dataset``."""
    return paths.cache_dir() / "dataset"


def read_manifest(data_dir: str | Path) -> dict:
    path = Path(data_dir) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{data_dir}: no dataset here (run `como data build` first)")
    return json.loads(path.read_text())


@dataclass
class DatasetSplit:
    """One split in memory: concatenated arrays, per-clip index, clip records."""
    name: str
    features: np.ndarray       # (N, D) float32, not normalized
    joints: np.ndarray         # (N, J, 3) float32
    levels: np.ndarray         # (S, K) int8
    frame_start: np.ndarray    # (C,) first row of each clip in features / joints
    step_start: np.ndarray     # (C,) first row of each clip in levels
    steps: np.ndarray          # (C,) code steps of each clip (its rows: 4 per step)
    clips: list[dict]          # records (name, source, take, texts, keywords, ...)
    codebook: Codebook = PAPER_CODEBOOK   # the codebook the levels' columns belong to

    def __len__(self) -> int:
        return len(self.clips)

    def clip(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L, K) levels, (4L, D) features, (4L, J, 3) joints of clip i."""
        s, f, n = int(self.step_start[i]), int(self.frame_start[i]), int(self.steps[i])
        return (self.levels[s:s + n].astype(np.int64), self.features[f:f + STEP * n],
                self.joints[f:f + STEP * n])

    def sample_window_starts(self, rng: np.random.Generator, batch: int, window: int):
        """(B,) clip indices, drawn in proportion to their length, and (B,) start steps, uniform
        over the starts that keep a window of ``window`` steps inside the clip (0 if shorter)."""
        weights = self.steps / self.steps.sum()
        clip = rng.choice(len(self.steps), size=batch, p=weights)            # (B,)
        n = self.steps[clip]                                                  # (B,)
        start = (rng.random(batch) * np.maximum(n - window + 1, 1)).astype(np.int64)
        return clip, start

    def clip_joints(self, i: int) -> np.ndarray:
        """(4L, J, 3) stored joints of clip i."""
        f, n = int(self.frame_start[i]), int(self.steps[i])
        return self.joints[f:f + STEP * n]

    def sample_windows(self, rng: np.random.Generator, batch: int, window: int, starts=None):
        """A batch of windows of ``window`` code steps, aligned to the step.

        Clips are drawn in proportion to their length, the start step uniformly. A clip shorter
        than the window is padded by repeating its last step and rows; ``mask`` is False there.
        Returns levels (B, W, K) int64, features (B, 4W, D) float32, mask (B, 4W) bool; with
        ``starts`` ((clip, start) from sample_window_starts) those windows.
        """
        clip, start = starts if starts is not None else self.sample_window_starts(rng, batch, window)
        n = self.steps[clip]                                                  # (B,)
        k = start[:, None] + np.arange(window)                                # (B, W)
        levels = self.levels[self.step_start[clip, None] + np.minimum(k, n[:, None] - 1)]
        rows = STEP * start[:, None] + np.arange(STEP * window)               # (B, 4W)
        mask = rows < STEP * n[:, None]
        rows = self.frame_start[clip, None] + np.minimum(rows, STEP * n[:, None] - 1)
        return levels.astype(np.int64), self.features[rows], mask


def extended_levels(split: DatasetSplit, codebook: Codebook) -> np.ndarray:
    """(S, K') level grids of a codebook that extends the split's (its first categories are the
    split's, e.g. codebook.TRAJECTORY_CODEBOOK over the paper's): the stored columns as they are,
    the extra categories parsed clip by clip from the stored joints (a few seconds for the whole
    training split, so the paper cache needs no rebuild)."""
    base = split.codebook
    k = base.num_categories
    if codebook.rows[:k] != base.rows:
        raise ValueError(f"the codebook does not extend the split's: its first {k} categories "
                         f"differ from the {k} the dataset stores")
    if codebook.num_categories == k:
        return split.levels
    extra = Codebook(codebook.rows[k:], codebook.types, codebook.skeleton,
                     codebook.virtual_joints, codebook.body_parts)
    small = np.int8 if codebook.sizes.max() <= 127 else np.int64
    out = np.empty((len(split.levels), codebook.num_categories), dtype=small)
    out[:, :k] = split.levels
    for i in range(len(split)):
        s, f, n = int(split.step_start[i]), int(split.frame_start[i]), int(split.steps[i])
        out[s:s + n, k:] = encode(split.joints[f:f + STEP * n], extra)
    return out


def with_codebook(split: DatasetSplit, codebook: Codebook) -> DatasetSplit:
    """The split with level grids of another codebook that extends its own (see extended_levels)."""
    if codebook is split.codebook:
        return split
    return DatasetSplit(split.name, split.features, split.joints, extended_levels(split, codebook),
                        split.frame_start, split.step_start, split.steps, split.clips, codebook)


def load_split(data_dir: str | Path, split: str, codebook: Codebook | None = None) -> DatasetSplit:
    """One split of a dataset cache; with ``codebook`` (one that extends the paper's, such as
    codebook.TRAJECTORY_CODEBOOK) its levels hold that codebook's categories."""
    from safetensors.numpy import load_file

    data_dir = Path(data_dir)
    read_manifest(data_dir)
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r} (one of {', '.join(SPLITS)})")
    t = load_file(str(data_dir / f"{split}.safetensors"))
    clips = json.loads((data_dir / f"{split}.json").read_text())
    loaded = DatasetSplit(split, t["features"], t["joints"], t["levels"], t["clip_frame_start"],
                          t["clip_step_start"], t["clip_steps"], clips)
    return loaded if codebook is None else with_codebook(loaded, codebook)


def load_stats(data_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Mean and Std of the training features."""
    return load_mean_std(data_dir, SMPL22)
