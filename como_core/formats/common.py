"""The last steps every importer shares: units, validation, canonical placement."""

from __future__ import annotations

import numpy as np

from ..canonical import canonicalize
from ..errors import MotionFormatError
from ..limits import check_duration, check_rate
from ..motion import CANONICAL_FPS, Motion, check_joints
from ..skeleton import SMPL22

# File unit → meters. A rig's units are guessed from its size when the user does not say.
UNIT_SCALES = {"m": 1.0, "dm": 0.1, "in": 0.0254, "cm": 0.01, "mm": 0.001}
TYPICAL_SIZE_M = 1.3   # hip→knee→ankle plus pelvis→neck of an adult, roughly
# Largest magnitude a file may hold (positions in any unit, angles in degrees): far beyond real
# motion, and small enough that forward kinematics and float32 never overflow to inf or NaN.
MAX_ABS_VALUE = 1e9


def guess_units(joints: np.ndarray) -> str | None:
    """The unit that makes the first frame's leg + trunk length closest to an adult's.

    None when there is no length to measure: a rig collapsed to a point.
    """
    j = SMPL22.index
    first = joints[0]
    size = sum(np.linalg.norm(first[a] - first[b]) for a, b in
               ((j("L_hip"), j("L_knee")), (j("L_knee"), j("L_ankle")), (j("pelvis"), j("neck"))))
    if not np.isfinite(size) or size <= 0:
        return None
    return min(UNIT_SCALES, key=lambda u: abs(np.log(size * UNIT_SCALES[u] / TYPICAL_SIZE_M)))


def unit_scale(units: str | None, joints: np.ndarray, source: str) -> tuple[str, float]:
    units = units or guess_units(joints)
    if units is None:  # a degenerate rig; falling back to "m" would hide it
        raise MotionFormatError(source, "cannot guess the units: the legs and trunk have zero length "
                                        "in the first frame (all joints at one point); pass the units")
    if units not in UNIT_SCALES:
        raise MotionFormatError(source, f"unknown units '{units}' (use one of {', '.join(UNIT_SCALES)})")
    return units, UNIT_SCALES[units]


def finish_import(joints: np.ndarray, source: str, source_format: str, provenance: dict,
                  canonical: bool = True, fps: float = CANONICAL_FPS) -> Motion:
    """Validate SMPL-22 joints in meters at ``fps`` and place them canonically."""
    joints = check_joints(joints, source, SMPL22.num_joints)
    if canonical:
        joints = canonicalize(joints)
    return Motion(joints=joints, fps=fps, source=source, source_format=source_format,
                  provenance=provenance)


def check_exportable(motion: Motion, target: str) -> None:
    """Refuse to write what this project's own readers would refuse: an export must read back."""
    joints = np.asarray(motion.joints)
    if joints.size and not (np.isfinite(joints).all() and np.abs(joints).max() <= MAX_ABS_VALUE):
        raise MotionFormatError(target, f"not exported: the joints hold NaN, infinite or absurdly large "
                                        f"values (beyond {MAX_ABS_VALUE:g} m)")
    problem = check_rate(float(motion.fps)) or check_duration(len(joints), float(motion.fps))
    if problem:
        raise MotionFormatError(target, f"not exported: {problem}")
