"""The motion value every importer returns and every exporter takes."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from .errors import MotionFormatError
from .skeleton import SMPL22, Skeleton
from .units import CANONICAL_FPS  # noqa: F401  (re-exported: importers take it from here)

if TYPE_CHECKING:                    # formats.rig imports formats.bvh, which imports this module
    from .formats.rig import SourceRig


@dataclass(frozen=True)
class Motion:
    joints: np.ndarray                 # (T, J, 3) float32, meters, Y up
    fps: float
    skeleton: Skeleton = SMPL22
    source: str = ""                   # where it came from (a path, or a description)
    source_format: str = ""            # bvh, deepmimic, humanml3d, npz
    text: str = ""
    features: np.ndarray | None = None  # (T-1, D) HumanML3D features when known
    levels: np.ndarray | None = None    # (L, 70) code grid when known
    provenance: dict = field(default_factory=dict)
    rig: SourceRig | None = None        # the rig of a BVH import (same-rig export)

    @property
    def num_frames(self) -> int:
        return int(self.joints.shape[0])

    @property
    def duration(self) -> float:
        return self.num_frames / self.fps

    def with_(self, **changes) -> Motion:
        return replace(self, **changes)


def check_joints(joints: np.ndarray, source: str, num_joints: int | None = None) -> np.ndarray:
    """Validate a joints array (shape, frames, finiteness) and return it as float32."""
    arr = np.asarray(joints)
    if arr.ndim != 3 or arr.shape[-1] != 3:
        raise MotionFormatError(source, f"joints must have shape (T, J, 3), got {arr.shape}")
    if num_joints is not None and arr.shape[1] != num_joints:
        raise MotionFormatError(source, f"expected {num_joints} joints, got {arr.shape[1]}")
    if arr.shape[0] == 0:
        raise MotionFormatError(source, "the motion has zero frames")
    # Real numbers only: complex would lose its imaginary part in the cast (np.number allows it).
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise MotionFormatError(source, f"joints must be real numbers, got dtype {arr.dtype}")
    bad = ~np.isfinite(arr)
    if bad.any():
        frame = int(np.argwhere(bad)[0][0])
        raise MotionFormatError(source, f"joints hold NaN or infinite values (first at frame {frame})")
    # Finite in float64 is not enough: 1e39 becomes inf in the float32 we return.
    huge = np.abs(arr) > np.finfo(np.float32).max
    if huge.any():
        frame = int(np.argwhere(huge)[0][0])
        raise MotionFormatError(source, f"joints hold values too large for float32 (first at frame {frame})")
    return arr.astype(np.float32, copy=False)
