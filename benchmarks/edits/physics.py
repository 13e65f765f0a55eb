"""Physics of an edited motion against its source, on every case (issue 10, items 7 and 8).

- **contacts**: the source's frames where a foot joint (ankle or toe) is within 2 cm of its own
  floor level (its 5th-percentile height in the clip: about 0 for a toe, the heel's height for an
  ankle) and slower than 0.25 m/s horizontally;
- **float**: at those frames (mapped onto the edit), how far the edit's foot joint is above the
  source's, cm (sinking is penetration's business); the benchmark reports its p95;
- **skate**: the horizontal foot speed at those frames, edit and source (their ratio per kind);
- **penetration**: the lowest joint of the edit, cm (0 when nothing is below the floor);
- **unnamed parts**: mean displacement of the joints of the body parts the case does not name,
  in the heading frame with pelvis on pelvis, cm; **trajectory**: the root path's mean change,
  cm, when the case does not name "trajectory".
"""

from __future__ import annotations

import numpy as np

from . import body
from .checks import Pair, trajectory_change

FOOT_JOINTS = tuple(body.JOINT[n] for n in ("L_ankle", "R_ankle", "L_foot", "R_foot"))
CONTACT_HEIGHT = 0.02       # m above the joint's own floor level
CONTACT_SPEED = 0.25        # m/s, horizontal


def foot_speed(joints: np.ndarray) -> np.ndarray:
    """(T, 4) horizontal speed of the foot joints, m/s, smoothed over 3 frames."""
    v = body.velocity(body.smooth(joints[:, FOOT_JOINTS], 3))
    return np.linalg.norm(v[..., [0, 2]], axis=-1)


def contacts(joints: np.ndarray) -> np.ndarray:
    """(T, 4) bool: the foot joint stands on the floor in this frame."""
    h = joints[:, FOOT_JOINTS, 1]
    level = np.percentile(h, 5, axis=0)
    return (h <= level + CONTACT_HEIGHT) & (foot_speed(joints) <= CONTACT_SPEED)


def physics(pair: Pair, parts: list[str]) -> dict:
    """The metrics of one edit (see the module docstring); ``float_cm`` and the speeds are the
    per-contact values, for pooling over cases."""
    src, edit, fmap = pair.source, pair.edit, pair.frame_map
    contact = contacts(src)                                           # (T, 4)
    if 0 < len(src) - len(edit) < 4:           # the clip's last partial step, which the edit drops
        contact[len(edit):] = False
    t, k = np.nonzero(contact)
    h_src = src[:, FOOT_JOINTS, 1][t, k]
    h_edit = edit[:, FOOT_JOINTS, 1][fmap[t], k]
    float_cm = np.maximum(h_edit - h_src, 0.0) * 100
    skate_src = foot_speed(src)[t, k]
    skate_edit = foot_speed(edit)[fmap[t], k]
    unnamed = [p for p in body.PARTS if p not in parts]
    joints = sorted({j for p in unnamed for j in body.PART_JOINTS[p] if j != 0})
    unnamed_cm = None
    if joints:
        d = body.body_pose(src)[:, joints] - body.body_pose(edit)[fmap][:, joints]
        unnamed_cm = float(np.linalg.norm(d, axis=-1).mean() * 100)
    return {
        "contacts": int(len(t)),
        "float_cm": float_cm.round(3).tolist(),
        "float_p95_cm": float(np.percentile(float_cm, 95)) if len(t) else None,
        "skate_src_ms": float(skate_src.mean()) if len(t) else None,
        "skate_edit_ms": float(skate_edit.mean()) if len(t) else None,
        "penetration_cm": float(min(0.0, edit[..., 1].min()) * 100),
        "unnamed_cm": unnamed_cm,
        "trajectory_cm": None if "trajectory" in parts else float(trajectory_change(pair) * 100),
    }
