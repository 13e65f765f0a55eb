"""The metrics, pure functions: over joints and code grids (reconstruction), and over
embeddings from a text-motion evaluator (the text-to-motion metrics of Guo et al., CVPR 2022,
used in the paper's Table 1).

Over joints (T, J, 3) and grids (L, K):

- ``frame_errors`` / ``mpjpe``: mean per-joint position error, each frame's mean joint distance
  averaged over the frames; the one definition every evaluation uses (global positions as given;
  ``root_relative`` first for the pose alone).
- ``cell_agreement`` / ``fidelity``: which (step, category) cells re-parsing the joints gives
  back, and their share.

Over embeddings (rows are samples, Euclidean distances throughout):

- ``fid``: Fréchet distance between Gaussians fitted (mean, covariance) to two sets of motion
  embeddings; 0 for identical statistics.
- ``r_precision``: motions in batches of 32; each motion's text is ranked among the 32 texts of its
  batch (its own and 31 mismatched) by distance; top-k = share whose own text is among the k
  nearest, k = 1, 2, 3. Chance is k / 32.
- ``mm_dist``: mean distance between each motion and its own text.
- ``diversity``: mean distance between the two members of ``pairs`` (300) random motion pairs.
- ``mmodality``: per text, the mean distance between the pairs among its generations (10),
  averaged over the texts.
- ``confidence_interval``: mean and the 95 % half-width 1.96 · std / √n over repeated runs (std
  over the runs as Guo et al.'s scripts compute it, ``np.std``).
"""

from __future__ import annotations

import numpy as np

from ..codebook import Codebook
from ..posecodes import encode

R_PRECISION_BATCH = 32
TOP_K = 3
DIVERSITY_PAIRS = 300


def frame_errors(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """(T,) each frame's mean joint distance between joints pred and true (T, J, 3)."""
    return np.linalg.norm(np.asarray(pred, np.float64) - np.asarray(true, np.float64),
                          axis=-1).mean(-1)


def mpjpe(pred: np.ndarray, true: np.ndarray) -> float:
    """Mean per-joint position error of pred against true (T, J, 3), in their unit."""
    return float(frame_errors(pred, true).mean())


def root_relative(joints: np.ndarray) -> np.ndarray:
    """Joints (T, J, 3) with each frame's root (joint 0) moved to the origin: the pose alone."""
    joints = np.asarray(joints)
    return joints - joints[:, :1]


def cell_agreement(joints: np.ndarray, levels: np.ndarray, codebook: Codebook) -> np.ndarray:
    """(L, K) bool: the cells of grid ``levels`` that parsing ``joints`` (4L, J, 3) gives back."""
    return encode(joints, codebook) == levels


def fidelity(joints: np.ndarray, levels: np.ndarray, codebook: Codebook) -> float:
    """The share of a grid's cells that parsing the joints decoded from it gives back."""
    return float(cell_agreement(joints, levels, codebook).mean())


def _pairwise(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, E), (M, E) → (N, M) Euclidean distances."""
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None] - 2.0 * a @ b.T
    return np.sqrt(np.maximum(sq, 0.0))


def gaussian_stats(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (E,) and covariance (E, E) of embeddings (N, E), N ≥ 2."""
    x = np.asarray(x, np.float64)
    if len(x) < 2:
        raise ValueError(f"a covariance needs at least 2 samples, got {len(x)}")
    return x.mean(0), np.cov(x, rowvar=False)


def frechet_distance(mu1, sigma1, mu2, sigma2, eps: float = 1e-6) -> float:
    """||mu1 - mu2||² + tr(S1 + S2 - 2 (S1 S2)^½) for two Gaussians."""
    from scipy import linalg

    mu1, mu2 = np.atleast_1d(mu1).astype(np.float64), np.atleast_1d(mu2).astype(np.float64)
    s1, s2 = np.atleast_2d(sigma1).astype(np.float64), np.atleast_2d(sigma2).astype(np.float64)
    covmean = linalg.sqrtm(s1 @ s2)
    if not np.isfinite(covmean).all():   # singular product (fewer samples than dimensions)
        offset = np.eye(len(s1)) * eps
        covmean = linalg.sqrtm((s1 + offset) @ (s2 + offset))
    covmean = np.real(covmean)           # rounding leaves tiny imaginary parts
    diff = mu1 - mu2
    return float(max(diff @ diff + np.trace(s1) + np.trace(s2) - 2.0 * np.trace(covmean), 0.0))


def fid(a: np.ndarray, b: np.ndarray) -> float:
    """The Fréchet distance between the Gaussians fitted to embeddings a (N, E) and b (M, E)."""
    return frechet_distance(*gaussian_stats(a), *gaussian_stats(b))


def r_precision(motion: np.ndarray, text: np.ndarray, batch: int = R_PRECISION_BATCH,
                top_k: int = TOP_K, rng: np.random.Generator | None = None) -> np.ndarray:
    """(top_k,) shares: row i of motion (N, E) is matched with row i of text (N, E).

    Pairs are shuffled by ``rng`` (kept in order without one) and cut into batches of ``batch``;
    a last incomplete batch is dropped, as in Guo et al.'s loader (N ≥ batch is needed). Ties
    count against the motion (a mismatched text at the same distance ranks first).
    """
    n = len(motion)
    if n < batch:
        raise ValueError(f"R-precision needs at least {batch} pairs, got {n}")
    order = rng.permutation(n) if rng is not None else np.arange(n)
    hits = np.zeros(top_k)
    count = 0
    for s in range(0, n - batch + 1, batch):
        idx = order[s:s + batch]
        d = _pairwise(motion[idx], text[idx])                           # (b, b)
        own = np.diag(d)[:, None]
        rank = (d <= own).sum(1) - 1                                     # others at most as far
        hits += (rank[:, None] < np.arange(1, top_k + 1)[None]).sum(0)
        count += batch
    return hits / count


def mm_dist(motion: np.ndarray, text: np.ndarray) -> float:
    """Mean distance between row i of motion (N, E) and row i of text (N, E)."""
    return float(np.linalg.norm(np.asarray(motion) - np.asarray(text), axis=1).mean())


def diversity(motion: np.ndarray, pairs: int = DIVERSITY_PAIRS,
              rng: np.random.Generator | None = None) -> float:
    """Mean distance over ``pairs`` random pairs of rows (two independent draws without
    replacement, as in Guo et al.; needs N ≥ pairs)."""
    n = len(motion)
    if n < pairs:
        raise ValueError(f"diversity over {pairs} pairs needs at least {pairs} motions, got {n}")
    rng = rng or np.random.default_rng(0)
    a, b = rng.choice(n, pairs, replace=False), rng.choice(n, pairs, replace=False)
    return float(np.linalg.norm(motion[a] - motion[b], axis=1).mean())


def mmodality(groups: np.ndarray) -> float:
    """groups (M, G, E): G generations for each of M texts → the mean over texts of the mean
    distance over the G (G - 1) / 2 distinct pairs of a text's generations."""
    groups = np.asarray(groups, np.float64)
    m, g, _ = groups.shape
    if g < 2:
        raise ValueError("MModality needs at least 2 generations per text")
    iu = np.triu_indices(g, 1)
    return float(np.mean([_pairwise(x, x)[iu].mean() for x in groups]))


def confidence_interval(values):
    """(mean, 95 % half-width) of repeated measurements (runs along axis 0): 1.96 · std / √n,
    population std. Floats for scalar runs, arrays for vector runs (R-precision's top-k)."""
    v = np.asarray(values, np.float64)
    mean, half = v.mean(0), 1.96 * v.std(0) / np.sqrt(len(v))
    return (float(mean), float(half)) if v.ndim == 1 else (mean, half)
