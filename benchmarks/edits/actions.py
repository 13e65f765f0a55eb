"""Action detectors on joints: which frames show a wave, a raised hand, a kick, a punch, a jump,
a bow, a turn or a walk. Our own reading of the motion, independent of the interpreter: the
benchmark uses it to find anchored windows ("while waving") in the source and to judge whether an
edit added or removed an action.

Each row of ``ACTIONS``: a per-frame mask function of (joints, side) and the shortest run of
frames that counts as the action being there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .body import FPS, angle, heading_yaw, lean, point, relative, root_velocity, smooth

SIDES = {"left": "L", "right": "R"}


def _wave(joints: np.ndarray, s: str) -> np.ndarray:
    """The hand near or above shoulder height swinging side to side: within 1.5 s around the
    frame, the wrist's sideways position (heading frame, smoothed) spans >= 5 cm and turns back
    at least twice."""
    rel = relative(joints, f"{s}_wrist", f"{s}_shoulder")
    up = rel[:, 1] >= -0.05
    x = smooth(rel[:, 0], 3)
    dx = np.diff(x, prepend=x[:1])
    moving = np.abs(dx) > 0.002
    sign = np.where(moving, np.sign(dx), 0.0)
    mask = np.zeros(len(joints), bool)
    half = int(0.75 * FPS)
    for t in range(len(joints)):
        a, b = max(0, t - half), min(len(joints), t + half)
        seg = sign[a:b][sign[a:b] != 0]
        turns = int((np.diff(seg) != 0).sum()) if len(seg) > 1 else 0
        mask[t] = up[t] and np.ptp(x[a:b]) >= 0.05 and turns >= 2
    return mask


def _raise(joints: np.ndarray, s: str) -> np.ndarray:
    """The hand lifted: above its elbow by 10 cm and no lower than 15 cm under the shoulder."""
    wrist_y = point(joints, f"{s}_wrist")[:, 1]
    return (wrist_y - point(joints, f"{s}_elbow")[:, 1] >= 0.10) & \
        (wrist_y - point(joints, f"{s}_shoulder")[:, 1] >= -0.15)


def _kick(joints: np.ndarray, s: str) -> np.ndarray:
    """One foot 30 cm up while the other stands (a jump lifts both)."""
    o = "R" if s == "L" else "L"
    return (point(joints, f"{s}_foot")[:, 1] >= 0.30) & (point(joints, f"{o}_foot")[:, 1] <= 0.10)


def _punch(joints: np.ndarray, s: str) -> np.ndarray:
    """The arm thrown out straight at about shoulder height, the wrist 30 cm out from the shoulder
    and in front of it (a walk's back swing is straight too)."""
    rel = relative(joints, f"{s}_wrist", f"{s}_shoulder")
    reach = np.linalg.norm(rel[:, [0, 2]], axis=-1)
    return (angle(joints, f"{s}_elbow") >= 140) & (np.abs(rel[:, 1]) <= 0.25) & (reach >= 0.30) & (rel[:, 2] >= 0.10)


def _jump(joints: np.ndarray, s: str) -> np.ndarray:
    feet = [point(joints, n)[:, 1] for n in ("L_foot", "R_foot", "L_ankle", "R_ankle")]
    return (np.minimum(feet[0], feet[2]) >= 0.08) & (np.minimum(feet[1], feet[3]) >= 0.08)


def _bow(joints: np.ndarray, s: str) -> np.ndarray:
    return lean(joints) >= 15.0


def _turn(joints: np.ndarray, s: str) -> np.ndarray:
    rate = np.degrees(np.gradient(smooth(heading_yaw(joints), 5))) * FPS if len(joints) > 1 else np.zeros(len(joints))
    return np.abs(rate) >= 25.0


def _walk(joints: np.ndarray, s: str) -> np.ndarray:
    return np.linalg.norm(root_velocity(joints), axis=-1) >= 0.4


@dataclass(frozen=True)
class Action:
    mask: Callable[[np.ndarray, str], np.ndarray]
    min_frames: int          # the shortest run that counts
    sided: bool              # a hand or a foot does it (else the body)


ACTIONS = {
    "wave": Action(_wave, 8, True),
    "raise": Action(_raise, 4, True),
    "kick": Action(_kick, 2, True),
    "punch": Action(_punch, 2, True),
    "jump": Action(_jump, 3, False),
    "bow": Action(_bow, 6, False),
    "turn": Action(_turn, 6, False),
    "walk": Action(_walk, 10, False),
}


def action_mask(joints: np.ndarray, name: str, side: str = "any") -> np.ndarray:
    """(T,) frames showing the action, by the named side or (side "any") by either."""
    if name not in ACTIONS:
        raise KeyError(f"unknown action {name!r} (known: {', '.join(ACTIONS)})")
    act = ACTIONS[name]
    if not act.sided:
        return act.mask(joints, "")
    sides = [SIDES[side]] if side in SIDES else list(SIDES.values())
    return np.logical_or.reduce([act.mask(joints, s) for s in sides])


def runs(mask: np.ndarray, close_gaps: int = 0) -> list[tuple[int, int]]:
    """[start, end) runs of True, with gaps of up to ``close_gaps`` frames bridged."""
    m = np.asarray(mask, bool).copy()
    if close_gaps:
        idx = np.flatnonzero(m)
        for a, b in zip(idx[:-1], idx[1:]):
            if 1 < b - a <= close_gaps + 1:
                m[a:b] = True
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m.astype(int), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def present(joints: np.ndarray, name: str, side: str = "any") -> bool:
    """Whether the motion shows the action for at least its shortest run."""
    return any(b - a >= ACTIONS[name].min_frames for a, b in runs(action_mask(joints, name, side), 2))


def anchor(joints: np.ndarray, name: str, side: str = "any") -> tuple[int, int] | None:
    """The frames [start, end) of the longest run of the action (gaps of 3 frames bridged)."""
    found = [r for r in runs(action_mask(joints, name, side), 3) if r[1] - r[0] >= ACTIONS[name].min_frames]
    return max(found, key=lambda r: r[1] - r[0]) if found else None
