"""Turning a motion about the vertical, and holding decoded turning to the grid's turn codes.

The decoder under-realizes turns it has rarely seen: a jump-turn of 155 degrees in half a second
decodes as a 90-degree turn that unwinds over the next second, and a spin's "turns left fast"
steps come out at half their rate. Each such step's heading error then stays for the rest of
the clip. The turn code does not say the true rate, but the training data say what it usually
is: each level's ``typical`` rate (codebook.TRAJECTORY_TYPES). ``conform_turns`` sets every
decoded step whose turn rate left its code's level, or fell short of the typical rate on an
open-ended "fast" level, to that typical rate, by turning the frames after it (body and path
together, as the features' root rotation would). Poses and heights are untouched, and so is
every code that is measured in the heading frame.
"""

from __future__ import annotations

import numpy as np

from .canonical import heading_angles
from .codebook import Codebook
from .posecodes import OFFSET, sample_indices, window_frames
from .units import CANONICAL_FPS, STEP


def turn_frames(joints: np.ndarray, yaw: np.ndarray, root: int = 0) -> np.ndarray:
    """(T, J, 3) -> (T, J, 3): frame t turned by yaw[t] radians about the vertical (from +Z
    towards +X), the body about its root and each root step along with it (heights kept)."""
    t = len(joints)
    c, s = np.cos(yaw), np.sin(yaw)

    def turn(v):  # (T, ..., 3) rotated by each frame's yaw
        shape = (t,) + (1,) * (v.ndim - 2)
        cc, ss = c.reshape(shape), s.reshape(shape)
        return np.stack([cc * v[..., 0] + ss * v[..., 2], v[..., 1],
                         -ss * v[..., 0] + cc * v[..., 2]], axis=-1)

    path = joints[:, root].astype(np.float64)
    steps = turn(np.diff(path, axis=0, prepend=path[:1]))                    # (T, 3)
    new_root = path[0] + np.cumsum(steps, axis=0)
    new_root[:, 1] = path[:, 1]
    body = turn(joints - path[:, None])                                      # (T, J, 3)
    return (body + new_root[:, None]).astype(joints.dtype)


def step_turn_rates(joints: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S,) degrees/s of the facing's turn over each code step's window, as the parser's
    yaw-rate measure reads it, with the windows' (S,) first and last frames."""
    index = sample_indices(len(joints), STEP, OFFSET)[:steps]
    start, end = window_frames(len(joints), index, STEP, OFFSET)
    h = np.unwrap(heading_angles(joints))
    turn = np.degrees((h[end] - h[start] + np.pi) % (2 * np.pi) - np.pi)
    seconds = (end - start) / CANONICAL_FPS
    return np.where(seconds > 0, turn / np.where(seconds > 0, seconds, 1.0), 0.0), start, end


def turn_corrections(rates: np.ndarray, levels: np.ndarray, cuts, typical) -> np.ndarray:
    """(S,) degrees/s to add to each step's decoded rate: to the level's typical rate where the
    rate is outside the level (level k covers cuts[k-1] < x <= cuts[k]) or short of the typical
    rate on an open-ended level, else 0. The typical rates lie well inside their levels."""
    cuts, typical = np.asarray(cuts, np.float64), np.asarray(typical, np.float64)
    lo = np.concatenate([[-np.inf], cuts])[levels]
    hi = np.concatenate([cuts, [np.inf]])[levels]
    want = typical[levels]
    short = np.where(np.isinf(lo), rates > want, np.where(np.isinf(hi), rates < want, False))
    off = (rates <= lo) | (rates > hi) | short
    return np.where(off, want - rates, 0.0)


def conform_turns(joints: np.ndarray, levels: np.ndarray, codebook: Codebook,
                  passes: int = 2) -> np.ndarray:
    """Decoded joints (T, J, 3) with each step's turn held to its turn code (module doc).

    levels (L, K) is the grid they were decoded from. A codebook without a yaw-rate category
    that carries typical rates returns the joints as they are. Two passes: the clip's last
    window overlaps the one before it by a frame, so one pass can leave a small remainder there.
    """
    turns = [c for c in codebook.categories if c.type.measure == "yaw_rate" and c.type.typical]
    if not turns or len(joints) < 2:
        return joints
    cat = turns[0]                            # every yaw-rate category reads the body's one heading
    grid = np.asarray(levels)[:, cat.id]
    out = joints
    for _ in range(passes):
        rates, start, end = step_turn_rates(out, len(grid))
        delta = np.radians(turn_corrections(rates, grid[:len(rates)], cat.type.cuts, cat.type.typical))
        if not delta.any():
            break
        per_frame = np.zeros(len(out))        # the step's extra turn spread over its window
        for d, a, b in zip(delta, start, end):
            if d:
                per_frame[a + 1:b + 1] += d / CANONICAL_FPS   # rad/s over each 1/fps interval
        out = turn_frames(out, np.cumsum(per_frame))
    return out
