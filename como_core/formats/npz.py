"""NPZ: the ML-pipeline format. Plain arrays only, read with allow_pickle=False.

Keys: joints (T,J,3) float32, fps, skeleton, and when known features (T-1,D) float32,
levels (L,70) int16, text, source_format, provenance (a JSON string).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import MotionFormatError
from ..limits import MAX_GRID_STEPS, check_duration, check_rate
from ..motion import Motion, check_joints
from ..skeleton import SKELETONS, skeleton_for_joint_count
from ..units import CANONICAL_FPS
from .archive import ZIP_ERRORS, open_archive
from .common import check_exportable
from .npy import check_npy_header, read_npy  # noqa: F401  (check_npy_header: for older importers)


def save_npz(motion: Motion, path: str | Path, extra: dict[str, np.ndarray] | None = None) -> None:
    """Write a motion; ``extra`` adds arrays such as the K-hot grid."""
    arrays: dict[str, np.ndarray | np.generic] = {
        "joints": motion.joints.astype(np.float32),
        "fps": np.float32(motion.fps),
        "skeleton": np.str_(motion.skeleton.name),
        "text": np.str_(motion.text),
        "source_format": np.str_(motion.source_format),
        "provenance": np.str_(json.dumps(motion.provenance)),
    }
    if motion.features is not None:
        arrays["features"] = motion.features.astype(np.float32)
    if motion.levels is not None:
        arrays["levels"] = motion.levels.astype(np.int16)
    arrays.update(extra or {})
    check_exportable(motion, str(path))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, allow_pickle=False, **arrays)


def read_arrays(archive, source: str) -> dict[str, np.ndarray]:
    """Every ``.npy`` member of a checked archive, by name without the suffix (others are skipped,
    as np.load would hand them back as bytes)."""
    arrays = {}
    for info in archive.infolist():
        if info.filename.endswith(".npy"):
            name = info.filename.removesuffix(".npy")
            try:
                with archive.open(info) as fh:
                    arrays[name] = read_npy(fh, info.file_size, f"{source} [{name}]")
            except MotionFormatError:
                raise
            except (*ZIP_ERRORS, RuntimeError, ValueError) as exc:   # RuntimeError: zipfile's checks
                raise MotionFormatError(f"{source} [{name}]", f"cannot read the member ({str(exc)[:200]})") from None
    return arrays


def _text(data: dict, key: str, source: str, default: str = "") -> str:
    if key not in data:
        return default
    if data[key].ndim != 0 or data[key].dtype.kind not in "US":
        raise MotionFormatError(f"{source} [{key}]", f"expected a string, got {data[key].dtype} {data[key].shape}")
    return str(data[key][()])


def _read_npz(path: str | Path, source: str, required: str) -> dict[str, np.ndarray]:
    """The arrays of a checked NPZ archive that has the field ``required``."""
    if not zipfile.is_zipfile(path):
        raise MotionFormatError(source, "not an NPZ archive (not a zip file)")
    with open_archive(path, source, "an NPZ archive") as archive:
        data = read_arrays(archive, source)
    if required not in data:
        raise MotionFormatError(source, f"field '{required}' is missing (fields: {', '.join(data) or 'none'})")
    return data


def load_npz(path: str | Path) -> Motion:
    source = str(path)
    data = _read_npz(path, source, "joints")
    try:
        joints = check_joints(data["joints"], f"{source} [joints]")
        fps = _fps(data, source)
        problem = check_duration(len(joints), fps)
        if problem:
            raise MotionFormatError(f"{source} [fps]", problem)
        name = _text(data, "skeleton", source)
        skeleton = SKELETONS.get(name) or skeleton_for_joint_count(joints.shape[1])
        if skeleton is None or skeleton.num_joints != joints.shape[1]:
            raise MotionFormatError(f"{source} [joints]", f"unknown skeleton with {joints.shape[1]} joints")
        features = data.get("features")
        if features is not None and (features.ndim != 2 or features.shape[1] != skeleton.feature_dim):
            raise MotionFormatError(f"{source} [features]",
                                    f"expected (T-1, {skeleton.feature_dim}), got {features.shape}")
        if features is not None and not np.issubdtype(features.dtype, np.floating):
            raise MotionFormatError(f"{source} [features]", f"expected floats, got {features.dtype}")
        if features is not None and not np.isfinite(features).all():
            raise MotionFormatError(f"{source} [features]", "features hold NaN or infinite values")
        levels = data.get("levels")
        # Integers only: a float NaN level would cast to a garbage code (with a warning).
        if levels is not None and (levels.ndim != 2 or not np.issubdtype(levels.dtype, np.integer)):
            raise MotionFormatError(f"{source} [levels]",
                                    f"expected integer (L, categories), got {levels.dtype} {levels.shape}")
        if levels is not None and not 1 <= len(levels) <= MAX_GRID_STEPS:
            raise MotionFormatError(f"{source} [levels]", f"expected 1 to {MAX_GRID_STEPS} steps, got {len(levels)}")
        levels = levels.astype(np.int64) if levels is not None else None
        provenance = _provenance(data, source)
        text, source_format = _text(data, "text", source), _text(data, "source_format", source, "npz") or "npz"
    except (ValueError, TypeError, OverflowError) as exc:
        if isinstance(exc, MotionFormatError):
            raise
        raise MotionFormatError(source, f"malformed field ({exc})") from None
    return Motion(joints=joints, fps=fps, skeleton=skeleton, source=source, source_format=source_format,
                  text=text, features=features, levels=levels, provenance=provenance)


def _fps(data: dict, source: str) -> float:
    if "fps" not in data:
        return CANONICAL_FPS
    value = data["fps"]
    if value.size != 1 or not (np.issubdtype(value.dtype, np.floating) or np.issubdtype(value.dtype, np.integer)):
        raise MotionFormatError(f"{source} [fps]", f"expected one number, got {value.dtype} {value.shape}")
    fps = float(value.reshape(()))
    problem = check_rate(fps)
    if problem:
        raise MotionFormatError(f"{source} [fps]", problem)
    return fps


def _provenance(data: dict, source: str) -> dict:
    """The provenance JSON as a dict of plain values (else a MotionFormatError naming the field)."""
    text = _text(data, "provenance", source, "{}") or "{}"
    try:
        value = json.loads(text)
    except (ValueError, RecursionError) as exc:   # RecursionError: deep JSON; ValueError: 4300+ digit ints
        raise MotionFormatError(f"{source} [provenance]", f"not valid JSON ({str(exc)[:200]})") from None
    if not isinstance(value, dict):
        raise MotionFormatError(f"{source} [provenance]", f"expected a JSON object, got {type(value).__name__}")
    return value


def load_levels(path: str | Path) -> np.ndarray:
    """(L, K) int64 code grid from an NPZ's ``levels`` (as `como encode` and `como edit` write
    it, or any script: the other fields are optional)."""
    source = str(path)
    levels = _read_npz(path, source, "levels")["levels"]
    if levels.ndim != 2 or not np.issubdtype(levels.dtype, np.integer) or not 1 <= len(levels) <= MAX_GRID_STEPS:
        raise MotionFormatError(f"{source} [levels]",
                                f"expected an integer (L, categories) grid of 1 to {MAX_GRID_STEPS} steps, "
                                f"got {levels.dtype} {levels.shape}")
    return levels.astype(np.int64)
