"""HumanML3D / KIT-ML ``.npy`` clips: ``new_joints`` (T,J,3) or ``new_joint_vecs`` (T,D).

The two are told apart by shape: (T, 22, 3) / (T, 263) for HumanML3D (20 fps), (T, 21, 3) /
(T, 251) for KIT-ML (12.5 fps). Feature files are turned into joints by the features module.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import MotionFormatError
from ..features import features_to_joints, joints_to_features
from ..limits import MAX_MEMBER_BYTES, MiB, check_duration
from ..motion import Motion, check_joints
from ..skeleton import KIT21, SKELETONS, SMPL22
from .common import MAX_ABS_VALUE, check_exportable
from .npy import read_npy

DATASET_FPS = {SMPL22.name: 20.0, KIT21.name: 12.5}


def load_npy(path: str | Path) -> Motion:
    source = str(path)
    try:
        with open(path, "rb") as fh:  # checked first: np.load would try a pickle or a zip
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_MEMBER_BYTES:
                raise MotionFormatError(source, f"the file is {size / MiB:.0f} MiB; .npy clips up to "
                                                f"{MAX_MEMBER_BYTES // MiB} MiB are read")
            arr = read_npy(fh, size, source)
    except OSError as exc:
        raise MotionFormatError(source, f"not a readable .npy array ({exc})") from None
    # Real numbers: complex passes np.number but loses its imaginary part in the cast.
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise MotionFormatError(source, f"expected an array of real numbers, got dtype {arr.dtype}")
    by_joints = {s.num_joints: s for s in SKELETONS.values()}
    by_dim = {s.feature_dim: s for s in SKELETONS.values()}
    if arr.ndim == 3 and arr.shape[2] == 3 and arr.shape[1] in by_joints:
        skeleton = by_joints[arr.shape[1]]
        joints, features, kind = check_joints(arr, source), None, "joints"
    elif arr.ndim == 2 and arr.shape[1] in by_dim:
        skeleton = by_dim[arr.shape[1]]
        if len(arr) == 0 or not _within(arr, MAX_ABS_VALUE):  # the bound keeps FK finite
            raise MotionFormatError(source, "features are empty or hold NaN, infinite or absurdly large values")
        features = arr.astype(np.float32)
        joints, kind = check_joints(features_to_joints(features, skeleton), source), "features"
    else:
        raise MotionFormatError(
            source, f"shape {arr.shape} is neither joints (T, 22|21, 3) nor features (T, 263|251)")
    problem = check_duration(len(joints), DATASET_FPS[skeleton.name])
    if problem:
        raise MotionFormatError(source, problem)
    return Motion(joints=joints, fps=DATASET_FPS[skeleton.name], skeleton=skeleton, source=source,
                  source_format="humanml3d", features=features,
                  provenance={"format": "humanml3d", "array": kind})


def _within(arr: np.ndarray, bound: float) -> bool:
    """All values finite and of magnitude at most ``bound``, without overflowing on the way
    (float16 cannot hold 1e9; abs(INT_MIN) wraps to a negative)."""
    if np.issubdtype(arr.dtype, np.floating):
        return bool(np.isfinite(arr).all()) and (float(np.finfo(arr.dtype).max) <= bound
                                                 or bool((np.abs(arr) <= bound).all()))
    return bool(((arr >= -bound) & (arr <= bound)).all())


def save_npy(motion: Motion, path: str | Path, features: bool = False) -> None:
    """Write joints (default) or the 263-dim features, HumanML3D's two per-clip arrays."""
    if features:
        arr = motion.features if motion.features is not None else joints_to_features(motion.joints, motion.skeleton)
    else:
        arr = motion.joints
    check_exportable(motion, str(path))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.save(fh, np.asarray(arr, dtype=np.float32))
