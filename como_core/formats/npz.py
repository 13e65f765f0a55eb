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
from ..motion import Motion, check_joints
from ..skeleton import SKELETONS, skeleton_for_joint_count


def save_npz(motion: Motion, path: str | Path, extra: dict[str, np.ndarray] | None = None) -> None:
    """Write a motion; ``extra`` adds arrays such as the K-hot grid."""
    arrays = {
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
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def _text(data, key: str, default: str = "") -> str:
    return str(data[key][()]) if key in data.files else default


def load_npz(path: str | Path) -> Motion:
    source = str(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise MotionFormatError(source, f"not a readable NPZ file ({exc})") from None
    with data:
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise MotionFormatError(source, "expected an .npz archive, found a single array")
        if "joints" not in data.files:
            raise MotionFormatError(source, f"field 'joints' is missing (fields: {', '.join(data.files) or 'none'})")
        try:
            joints = check_joints(data["joints"], f"{source} [joints]")
            fps = float(data["fps"]) if "fps" in data.files else 20.0
            name = _text(data, "skeleton")
            skeleton = SKELETONS.get(name) or skeleton_for_joint_count(joints.shape[1])
            if skeleton is None or skeleton.num_joints != joints.shape[1]:
                raise MotionFormatError(f"{source} [joints]", f"unknown skeleton with {joints.shape[1]} joints")
            if not (np.isfinite(fps) and 0 < fps <= 1000):
                raise MotionFormatError(f"{source} [fps]", f"fps must be in (0, 1000], got {fps}")
            features = data["features"] if "features" in data.files else None
            if features is not None and (features.ndim != 2 or features.shape[1] != skeleton.feature_dim):
                raise MotionFormatError(f"{source} [features]", f"expected (T-1, {skeleton.feature_dim}), got {features.shape}")
            levels = data["levels"].astype(np.int64) if "levels" in data.files else None
            if levels is not None and levels.ndim != 2:
                raise MotionFormatError(f"{source} [levels]", f"expected (L, categories), got {levels.shape}")
            provenance = json.loads(_text(data, "provenance", "{}") or "{}")
        except (ValueError, TypeError) as exc:
            if isinstance(exc, MotionFormatError):
                raise
            raise MotionFormatError(source, f"malformed field ({exc})") from None
        return Motion(joints=joints, fps=fps, skeleton=skeleton, source=source,
                      source_format=_text(data, "source_format", "npz") or "npz",
                      text=_text(data, "text"), features=features, levels=levels,
                      provenance=provenance if isinstance(provenance, dict) else {})
