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

The passes that correct a motion with them (foot lock, planted feet, the floor) are footing.py.

Frames are at 20 fps (the canonical rate).
"""

from __future__ import annotations

import numpy as np

from ...motion import CANONICAL_FPS
from ...skeleton import SMPL22, Skeleton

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


def contacts(joints: np.ndarray, skeleton: Skeleton = SMPL22, floor: np.ndarray | None = None,
             pace: np.ndarray | None = None) -> np.ndarray:
    """(T, F) bool: each foot joint on the floor and (nearly) still; ``floor``: floor_heights of
    the reference clip (default: of this one); ``pace`` (T,): source frames per frame of a
    retimed motion (retime.py), whose speeds are then judged in the source's time."""
    j = np.asarray(joints, dtype=np.float64)
    ref = floor_heights(j, skeleton) if floor is None else np.asarray(floor)
    feet = j[:, foot_joints(skeleton)]
    speed = horizontal_speed(feet)
    if pace is not None:
        pace = np.asarray(pace, np.float64)[:, None]
        speed = np.where(pace > 0, speed / np.where(pace > 0, pace, 1.0), speed)
    return (feet[..., 1] <= ref + CONTACT_HEIGHT) & (speed <= CONTACT_SPEED)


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
