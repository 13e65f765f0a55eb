"""Edited grid → motion, two ways with one signature (the edit benchmark measures which is better).

- ``decode_whole``: decode the whole edited grid (the paper's way); the source motion is unused.
- ``refine``: ``crossfade``, then the edited steps' joints moved (bone lengths kept) until the
  parser's measurements fall in the edited codes' intervals (refine.py).
- ``crossfade``: keep the source motion where the grid is unchanged and take the decoded motion
  over the edited steps. The decoded motion is moved (turned about Y and shifted on the floor) to
  meet the source where the edit begins, the source after the edit is moved to continue from the
  decoded motion where it ends, and each seam is blended over ``margin`` frames: root position
  linearly, heading by the shorter angle, and the root-relative pose in each motion's own heading
  frame (so that a blend of two slightly turned poses does not shrink the body).

The edited steps are found by comparing the grids (common first and last steps), so a time
stretch, an insert or a delete is handled: the source after the edit shifts by the change in
length. Both return (4 L', J, 3) joints for an edited grid of L' steps at 20 fps.

``decoder`` is anything with ``decode_levels(levels) -> (4L, J, 3) joints`` (models.decoder).
"""

from __future__ import annotations

import numpy as np

from ..canonical import facing_directions
from ..posecodes import STEP

DEFAULT_MARGIN = 6     # frames blended at each seam (0.3 s)


def changed_steps(source_grid: np.ndarray, edited_grid: np.ndarray) -> tuple[int, int]:
    """(p, q): the first p and the last q steps of both grids are equal (p + q <= either length)."""
    a, b = np.asarray(source_grid), np.asarray(edited_grid)
    n = min(len(a), len(b))
    same_head = (a[:n] == b[:n]).all(axis=1)
    p = n if same_head.all() else int(np.argmin(same_head))
    same_tail = (a[::-1][:n - p] == b[::-1][:n - p]).all(axis=1)
    q = len(same_tail) if same_tail.all() else int(np.argmin(same_tail))
    return p, q


def decode_whole(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
                 edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN) -> np.ndarray:
    """The decoder's motion for the whole edited grid."""
    return np.asarray(decoder.decode_levels(edited_grid), dtype=np.float32)


def _yaw(joints: np.ndarray) -> np.ndarray:
    """(T,) heading angle per frame, from +Z towards +X (canonical.heading_angles' convention)."""
    fwd = facing_directions(joints)
    return np.arctan2(fwd[:, 0], fwd[:, 2])


def _turn(points: np.ndarray, yaw) -> np.ndarray:
    """Turn points (..., 3) about Y by ``yaw`` (broadcast over leading axes), heading += yaw."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def _heading_near(joints: np.ndarray, frame: int, radius: int = 2) -> float:
    """Heading around one frame (a few frames' forward vectors averaged, for steadiness)."""
    lo, hi = max(0, frame - radius), min(len(joints), frame + radius + 1)
    fwd = facing_directions(joints[lo:hi]).mean(axis=0)
    return float(np.arctan2(fwd[0], fwd[2]))


def _place(motion: np.ndarray, frame: int, onto: np.ndarray, onto_frame: int) -> np.ndarray:
    """``motion`` turned and shifted on the floor so that at ``frame`` its root and heading are
    those of ``onto`` at ``onto_frame``."""
    yaw = _heading_near(onto, onto_frame) - _heading_near(motion, frame)
    pivot = motion[frame, 0] * np.array([1.0, 0.0, 1.0])
    target = onto[onto_frame, 0] * np.array([1.0, 0.0, 1.0])
    return _turn(motion - pivot, yaw) + target


def _blend(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Per-frame blend of two (T, J, 3) motions, w = 0 → a, 1 → b (see the module notes)."""
    ya, yb = _yaw(a), _yaw(b)
    dyaw = (yb - ya + np.pi) % (2 * np.pi) - np.pi
    ra, rb = a[:, :1] * [1.0, 0.0, 1.0], b[:, :1] * [1.0, 0.0, 1.0]    # (T, 1, 3) root on floor
    pose_a = _turn(a - ra, -ya[:, None])                                # (T, J, 3) heading frame
    pose_b = _turn(b - rb, -yb[:, None])
    w3 = w[:, None, None]
    pose = (1 - w3) * pose_a + w3 * pose_b
    yaw = ya + w * dyaw
    return _turn(pose, yaw[:, None]) + (1 - w3) * ra + w3 * rb


def _ramp(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)                                          # smoothstep


def crossfade(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
              edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN) -> np.ndarray:
    """The source outside the edited steps, the decoded motion inside, blended at the seams."""
    Ls, Le = len(source_grid), len(edited_grid)
    src = np.asarray(source_joints, dtype=np.float64)[:STEP * Ls]
    if len(src) < STEP * Ls:                       # a clip shorter than one step: hold its end
        src = np.concatenate([src, np.repeat(src[-1:], STEP * Ls - len(src), axis=0)])
    p, q = changed_steps(source_grid, edited_grid)
    if Ls == Le and p + q >= Ls:
        return src.astype(np.float32)              # nothing changed
    n = STEP * Le
    shift = STEP * (Le - Ls)                       # source frame of output frame t after the edit
    entry, exit_out = STEP * p, STEP * (Le - q)    # edited frames [entry, exit_out) of the output
    dec = np.asarray(decoder.decode_levels(edited_grid), dtype=np.float64)[:n]
    dec = _place(dec, min(entry, n - 1), src, min(entry, len(src) - 1))
    tail = _place(src, min(exit_out - shift, len(src) - 1), dec, min(exit_out, n - 1))

    t = np.arange(n, dtype=np.float64)
    m = max(float(margin), 1e-6)
    w_in = _ramp((t - entry) / m + 0.5) if p > 0 else np.ones(n)
    w_out = _ramp((exit_out - t) / m + 0.5) if q > 0 else np.ones(n)
    w = np.minimum(w_in, w_out)
    head = src[np.clip(t.astype(int), 0, len(src) - 1)]
    back = tail[np.clip(t.astype(int) - shift, 0, len(src) - 1)]
    ref = np.where((t < (entry + exit_out) / 2)[:, None, None], head, back)
    return _blend(ref, dec, w).astype(np.float32)


def crossfade_refined(decoder, source_joints: np.ndarray, source_grid: np.ndarray,
                      edited_grid: np.ndarray, margin: int = DEFAULT_MARGIN) -> np.ndarray:
    """crossfade, then the edited steps moved until the parser reads their codes (refine.py)."""
    from .protocol import codebook_for
    from .refine import refine

    out = crossfade(decoder, source_joints, source_grid, edited_grid, margin)
    p, q = changed_steps(source_grid, edited_grid)
    if len(source_grid) == len(edited_grid) and p + q >= len(edited_grid):
        return out                                 # nothing changed
    same = np.shape(source_grid) == np.shape(edited_grid)
    focus = np.asarray(edited_grid) != np.asarray(source_grid) if same else None   # the cells it asked for lead
    return refine(out, edited_grid, (p, len(edited_grid) - q), codebook_for(edited_grid), focus=focus)


SPLICES = {"decode": decode_whole, "crossfade": crossfade, "refine": crossfade_refined}


def splice(method: str, decoder, source_joints, source_grid, edited_grid,
           margin: int = DEFAULT_MARGIN) -> np.ndarray:
    if method not in SPLICES:
        raise ValueError(f"unknown splice {method!r} (known: {', '.join(SPLICES)})")
    return SPLICES[method](decoder, source_joints, source_grid, edited_grid, margin)
