"""Foot contacts and the physics of an edited motion, measured on joints (numpy, no model).

A foot joint (ankle or toe, ``Skeleton.feet``) is **in contact** at a frame when it is within
``CONTACT_HEIGHT`` of its own floor height (the joint's low point over the clip: an ankle stands
about 8 cm up, a toe about 3 cm) and moves horizontally slower than ``CONTACT_SPEED``. The same
definition gives the refinement its targets (refine.py) and the metrics below:

- **float**: how far a foot rises above the source's height at the source's contacts (m);
- **skate**: the mean horizontal speed of foot joints while near the floor (m/s), compared with
  the source's;
- **penetration**: the lowest joint height of the motion (m; the floor is y = 0);
- **held change**: the mean distance of the joints of parts the edit did not name from the
  source's (m), and the root's horizontal speed.

Frames are at 20 fps (the canonical rate).
"""

from __future__ import annotations

import numpy as np

from ..motion import CANONICAL_FPS
from ..skeleton import SMPL22, Skeleton

CONTACT_HEIGHT = 0.05   # m above the joint's own floor height
CONTACT_SPEED = 1.0     # m/s: a foot swinging low past the floor moves faster than this
FLOOR_QUANTILE = 5      # percentile of a joint's height taken as its floor height


def foot_joints(skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(F,) the contact joints of both feet (left ankle, left toe, right ankle, right toe)."""
    return np.asarray([j for foot in skeleton.feet for j in foot])


def floor_heights(joints: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(F,) each foot joint's height when it stands on the floor (its low point in the clip)."""
    y = np.asarray(joints)[:, foot_joints(skeleton), 1]
    return np.percentile(y, FLOOR_QUANTILE, axis=0)


def horizontal_speed(points: np.ndarray, fps: float = CANONICAL_FPS) -> np.ndarray:
    """(T, ...) horizontal speed of (T, ..., 3) points, m/s (central differences)."""
    p = np.asarray(points, dtype=np.float64)[..., [0, 2]]
    if len(p) < 2:
        return np.zeros(p.shape[:-1])
    return np.linalg.norm(np.gradient(p, axis=0), axis=-1) * fps


def contacts(joints: np.ndarray, skeleton: Skeleton = SMPL22, floor: np.ndarray | None = None) -> np.ndarray:
    """(T, F) bool: each foot joint on the floor and (nearly) still; ``floor``: floor_heights of
    the reference clip (default: of this one)."""
    j = np.asarray(joints, dtype=np.float64)
    ref = floor_heights(j, skeleton) if floor is None else np.asarray(floor)
    feet = j[:, foot_joints(skeleton)]
    return (feet[..., 1] <= ref + CONTACT_HEIGHT) & (horizontal_speed(feet) <= CONTACT_SPEED)


def near_floor(joints: np.ndarray, floor: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(T, F) bool: each foot joint within CONTACT_HEIGHT of its floor height, however fast."""
    return np.asarray(joints)[:, foot_joints(skeleton), 1] <= np.asarray(floor) + CONTACT_HEIGHT


def skate(joints: np.ndarray, floor: np.ndarray, skeleton: Skeleton = SMPL22) -> float:
    """Mean horizontal speed (m/s) of the foot joints over the frames they are near the floor."""
    near = near_floor(joints, floor, skeleton)
    if not near.any():
        return 0.0
    return float(horizontal_speed(np.asarray(joints)[:, foot_joints(skeleton)])[near].mean())


def foot_float(source: np.ndarray, edited: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """Heights (m) the edited feet rose above the source's at the source's contacts (same length)."""
    src, out = np.asarray(source), np.asarray(edited)
    c = contacts(src, skeleton)
    f = foot_joints(skeleton)
    return np.clip(out[:, f, 1] - src[:, f, 1], 0, None)[c]


def penetration(joints: np.ndarray) -> float:
    """The lowest joint height of the motion (m); below 0 is under the floor."""
    return float(np.asarray(joints)[..., 1].min())


def held_change(source: np.ndarray, edited: np.ndarray, joints: np.ndarray) -> float:
    """Mean distance (m) of ``joints`` between two motions of the same length."""
    d = np.asarray(edited, np.float64)[:, joints] - np.asarray(source, np.float64)[:, joints]
    return float(np.linalg.norm(d, axis=-1).mean()) if d.size else 0.0


def root_speed(joints: np.ndarray) -> np.ndarray:
    """(T,) horizontal speed of the root (pelvis), m/s."""
    return horizontal_speed(np.asarray(joints)[:, 0])


def lift_above_floor(joints: np.ndarray, radius: int = 3) -> np.ndarray:
    """The motion raised where a joint went below the floor, by as much as it went under,
    eased over ``radius`` frames each side (a running max, then a moving mean, which stays at or
    above each frame's need). Frames that need no lift nearby are returned unchanged."""
    j = np.asarray(joints, dtype=np.float64)
    need = np.clip(-j[..., 1].min(axis=1), 0, None)                     # (T,)
    if not need.any():
        return np.asarray(joints, np.float32)
    k = 2 * radius + 1
    padded = np.pad(need, radius)
    peak = np.lib.stride_tricks.sliding_window_view(padded, k).max(axis=1)
    lift = np.convolve(np.pad(peak, radius, mode="edge"), np.ones(k) / k, mode="valid")
    out = j.copy()
    out[..., 1] += lift[:, None]
    return out.astype(np.float32)


def bound_root_speed(joints: np.ndarray, frames: tuple[int, int], low: float | None = None,
                     high: float | None = None, fps: float = CANONICAL_FPS) -> np.ndarray:
    """The motion moved on the floor so that over frames [a, b) the root's horizontal speed lies
    in [low, high] m/s: each frame's step is shortened (or lengthened, along its direction) to
    fit and the whole body follows; the frames after keep the offset the window ends with."""
    j = np.asarray(joints, dtype=np.float64)
    a, b = max(0, frames[0]), min(len(j), frames[1])
    if b - a < 2:
        return j.astype(np.float32)
    root = j[a:b, 0, [0, 2]]
    step = np.diff(root, axis=0)                                       # (n-1, 2)
    length = np.linalg.norm(step, axis=-1)
    lo = 0.0 if low is None else low / fps
    hi = np.inf if high is None else high / fps
    scale = np.where(length > 1e-9, np.clip(length, lo, hi) / np.maximum(length, 1e-9), 1.0)
    moved = root[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(step * scale[:, None], axis=0)])
    shift = np.zeros((len(j), 3))
    shift[a:b, [0, 2]] = moved - root
    shift[b:, [0, 2]] = moved[-1] - root[-1]
    return (j + shift[:, None]).astype(np.float32)


def plant_feet(joints: np.ndarray, frames: tuple[int, int], floor: np.ndarray,
               skeleton: Skeleton = SMPL22) -> np.ndarray:
    """Over frames [a, b): the body lowered until its lower ankle stands at its floor height,
    and each toe turned about its ankle (bone length kept) down to its own floor height, so a
    standing figure stands on flat feet instead of hovering on tiptoe. The refinement then
    holds the feet still."""
    j = np.asarray(joints, dtype=np.float64).copy()
    a, b = max(0, frames[0]), min(len(j), frames[1])
    if a >= b:
        return j.astype(np.float32)
    ankles = [foot[0] for foot in skeleton.feet]
    f = list(foot_joints(skeleton))
    lower = (j[a:b, ankles, 1] - np.asarray(floor)[[f.index(k) for k in ankles]]).min(axis=1)
    j[a:b, :, 1] -= np.clip(lower, 0, None)[:, None]
    for foot in skeleton.feet:
        ankle, toe = foot[0], foot[-1]
        if ankle == toe:
            continue
        bone = j[a:b, toe] - j[a:b, ankle]
        length = np.linalg.norm(bone, axis=-1)
        drop = np.clip(floor[f.index(toe)] - j[a:b, ankle, 1], -length, length)   # toe's new height - ankle's
        flat = np.linalg.norm(bone[:, [0, 2]], axis=-1).clip(1e-9)
        reach = np.sqrt(np.clip(length ** 2 - drop ** 2, 0, None)) / flat
        j[a:b, toe, 0] = j[a:b, ankle, 0] + bone[:, 0] * reach
        j[a:b, toe, 2] = j[a:b, ankle, 2] + bone[:, 2] * reach
        j[a:b, toe, 1] = j[a:b, ankle, 1] + drop
    return j.astype(np.float32)
