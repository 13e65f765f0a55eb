"""The source motion played on an edited grid's clock: what a time stretch or a pause shows.

A grid whose length the edit changed (``time_stretch``, ``insert_steps``) says *when* the source's
poses happen, not new poses. Decoding such a window re-synthesizes it at the decoder's own pace
(a "faster" walk came out as fast as before, and its feet skated); playing the source's own
joints at the new rate is exact: the root covers the same path in the new time (so its speed
scales with the time), the feet step where they stepped, and every pose is a real one.

``retime`` finds the retimed window from the grids alone (their common first and last steps, as
the splices do), plays the source's frames there linearly at the new length (an inserted window
holds the frame before it), and says which codes that motion shows on the new clock: the
source's codes at each step, with the edited grid's rate codes (time_stretch rescaled them) and,
where an edited step is a copy of a source step nearby, that step's codes. What still differs
from the edited grid is a same-length edit on top of the retimed source (a mood's lean over a
slowed walk) and is spliced as any other.

``pace`` says how many source frames each output frame plays (1 outside the window, 0 in a
pause): a foot in contact may slide no faster than the source's did, so the foot passes scale
the source's slide by it where it is above 1 (footing.lock_feet, refine.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...codebook import Codebook, codebook_for
from ...posecodes import MEASURES, STEP

NEAR = 1                 # steps either side where an edited step may find the source step it copies


@dataclass(frozen=True)
class Retiming:
    joints: np.ndarray           # (4 Le, J, 3) the source's frames on the edit's clock
    grid: np.ndarray             # (Le, K) the codes those frames show (see the module notes)
    pace: np.ndarray             # (4 Le,) source frames per output frame
    window: tuple[int, int]      # the retimed steps [start, end) of the edited grid (empty: none)

    @property
    def retimed(self) -> np.ndarray:
        """(4 Le,) bool: the frames played at another rate than the source's."""
        return self.pace != 1.0


def fit_steps(source_joints: np.ndarray, steps: int) -> np.ndarray:
    """The first 4 * steps frames of a clip (a clip shorter than that holds its last frame)."""
    src = np.asarray(source_joints, dtype=np.float64)[:STEP * steps]
    if len(src) < STEP * steps:
        src = np.concatenate([src, np.repeat(src[-1:], STEP * steps - len(src), axis=0)])
    return src


def common_ends(source_grid: np.ndarray, edited_grid: np.ndarray) -> tuple[int, int]:
    """(p, q): the first p and the last q steps of both grids are equal (p + q <= either length)."""
    a, b = np.asarray(source_grid), np.asarray(edited_grid)
    n = min(len(a), len(b))
    same_head = (a[:n] == b[:n]).all(axis=1)
    p = n if same_head.all() else int(np.argmin(same_head))
    same_tail = (a[::-1][:n - p] == b[::-1][:n - p]).all(axis=1)
    q = len(same_tail) if same_tail.all() else int(np.argmin(same_tail))
    return p, q


def rate_columns(codebook: Codebook) -> np.ndarray:
    """The columns of the categories whose measure is a rate (speeds, turn rate)."""
    cols = [g.columns for g in codebook.groups if MEASURES[g.type.measure].temporal]
    return np.concatenate(cols).astype(np.int64) if cols else np.zeros(0, np.int64)


def _play(src: np.ndarray, a: int, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Source frames [a, a + n) played over m frames, linearly in time ((m, J, 3), and the pace
    (m,)); n = 0 holds the frame before a."""
    if n == 0:
        return np.repeat(src[max(a - 1, 0)][None], m, axis=0), np.zeros(m)
    t = np.clip(a + (np.arange(m) + 0.5) * n / m - 0.5, a, a + n - 1)
    lo = np.floor(t).astype(int)
    hi = np.minimum(lo + 1, a + n - 1)
    w = (t - lo)[:, None, None]
    return (1 - w) * src[lo] + w * src[hi], np.full(m, n / m)


def retime(source_joints: np.ndarray, source_grid: np.ndarray, edited_grid: np.ndarray,
           codebook: Codebook | None = None) -> Retiming:
    """The source played on ``edited_grid``'s clock (see the module notes). Grids of the same
    length: the source itself, pace 1. A window the edit removed (a cut) has no frames to play:
    the source's frames on either side meet there (the splices blend that seam)."""
    sg, eg = np.asarray(source_grid), np.asarray(edited_grid)
    Ls, Le = len(sg), len(eg)
    src = fit_steps(source_joints, Ls)
    if Ls == Le:
        return Retiming(src, sg.copy(), np.ones(len(src)), (0, 0))
    if codebook is None:
        codebook = codebook_for(eg)
    p, q = common_ends(sg, eg)
    n, m = Ls - q - p, Le - q - p                     # the window's steps in the source, in the edit
    joints = np.empty((STEP * Le,) + src.shape[1:])
    pace = np.ones(STEP * Le)
    joints[:STEP * p] = src[:STEP * p]
    if q:
        joints[STEP * (Le - q):] = src[STEP * (Ls - q):]
    grid = np.concatenate([sg[:p], np.zeros((m, sg.shape[1]), sg.dtype), sg[Ls - q:]])
    if m > 0:
        joints[STEP * p:STEP * (p + m)], pace[STEP * p:STEP * (p + m)] = _play(src, STEP * p, STEP * n, STEP * m)
        rates = rate_columns(codebook)
        static = np.setdiff1d(np.arange(sg.shape[1]), rates)
        for k in range(m):
            if n == 0:
                nearest = max(p - 1, 0)
            else:
                nearest = p + min(int((k + 0.5) * n / m), n - 1)
            # the grids' common ends may have cut into the stretched window (its first step
            # often repeats the step before): a copy may come from just outside it
            candidates = sg[max(0, nearest - NEAR):min(Ls, nearest + NEAR + 1)] if n else sg[nearest:nearest + 1]
            copies = (candidates[:, static] == eg[p + k, static]).all(axis=1).any()
            grid[p + k] = eg[p + k] if copies else sg[nearest]
            grid[p + k, rates] = eg[p + k, rates]
    return Retiming(joints, grid, pace, (p, p + m))
