"""NPZ: the ML-pipeline format. Plain arrays only, read with allow_pickle=False.

Keys: joints (T,J,3) float32, fps, skeleton, and when known features (T-1,D) float32,
levels (L,70) int16, text, source_format, provenance (a JSON string).
"""

from __future__ import annotations

import json
import math
import tokenize
import zipfile
import zlib
from pathlib import Path
from typing import BinaryIO

import numpy as np

from ..atomic import atomic_path
from ..errors import MotionFormatError
from ..motion import Motion, check_joints
from ..skeleton import SKELETONS, skeleton_for_joint_count
from ..units import CANONICAL_FPS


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


# What reading a damaged archive member raises, besides ValueError.
ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError)


def check_npy_header(fh: BinaryIO, size: int, source: str) -> None:
    """Refuse an .npy stream of ``size`` bytes that holds objects or declares more data than follows.

    numpy allocates what the header declares before it reads: 100 bytes declaring a
    (10**12, 22, 3) array would raise MemoryError rather than say the file is bad.
    """
    if fh.read(len(np.lib.format.MAGIC_PREFIX)) != np.lib.format.MAGIC_PREFIX:
        raise MotionFormatError(source, "not a NumPy array (no .npy header)")
    fh.seek(0)
    version = np.lib.format.read_magic(fh)
    # Versions 2 and 3 share the header layout (3 only allows UTF-8 field names).
    read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    try:  # a header numpy cannot read as a literal is tokenized as Python 2 wrote it: TokenError
        shape, _, dtype = read_header(fh)
    except (ValueError, SyntaxError, RecursionError, tokenize.TokenError) as exc:
        raise MotionFormatError(source, f"malformed .npy header ({exc})") from None
    if dtype.hasobject:
        raise MotionFormatError(source, "an array of Python objects: its pickle is never loaded (unsafe)")
    declared, present = math.prod(shape) * dtype.itemsize, size - fh.tell()
    if declared > present:
        raise MotionFormatError(source, f"the header declares a {shape} {dtype} array ({declared} bytes), "
                                        f"but only {present} bytes follow")


def _check_archive(path: str | Path, source: str) -> None:
    """A zip of sound .npy arrays, checked before np.load (which would try a pickle otherwise)."""
    if not zipfile.is_zipfile(path):
        raise MotionFormatError(source, "not an NPZ archive (not a zip file)")
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            if info.filename.endswith(".npy"):  # np.load hands other members back as bytes
                with archive.open(info) as fh:
                    check_npy_header(fh, info.file_size, f"{source} [{info.filename.removesuffix('.npy')}]")


def _text(data, key: str, default: str = "") -> str:
    return str(data[key][()]) if key in data.files else default


def load_npz(path: str | Path) -> Motion:
    source = str(path)
    try:
        _check_archive(path, source)
        data = np.load(path, allow_pickle=False)
    except MotionFormatError:
        raise
    except (OSError, ValueError, *ZIP_ERRORS) as exc:
        raise MotionFormatError(source, f"not a readable NPZ file ({exc})") from None
    with data:
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise MotionFormatError(source, "expected an .npz archive, found a single array")
        if "joints" not in data.files:
            raise MotionFormatError(source, f"field 'joints' is missing (fields: {', '.join(data.files) or 'none'})")
        try:
            joints = check_joints(data["joints"], f"{source} [joints]")
            fps = float(data["fps"].item()) if "fps" in data.files else CANONICAL_FPS  # float(1-d) is deprecated
            name = _text(data, "skeleton")
            skeleton = SKELETONS.get(name) or skeleton_for_joint_count(joints.shape[1])
            if skeleton is None or skeleton.num_joints != joints.shape[1]:
                raise MotionFormatError(f"{source} [joints]", f"unknown skeleton with {joints.shape[1]} joints")
            if not (np.isfinite(fps) and 0 < fps <= 1000):
                raise MotionFormatError(f"{source} [fps]", f"fps must be in (0, 1000], got {fps}")
            features = data["features"] if "features" in data.files else None
            if features is not None and (features.ndim != 2 or features.shape[1] != skeleton.feature_dim):
                raise MotionFormatError(f"{source} [features]", f"expected (T-1, {skeleton.feature_dim}), got {features.shape}")
            if features is not None and not np.issubdtype(features.dtype, np.floating):
                raise MotionFormatError(f"{source} [features]", f"expected floats, got {features.dtype}")
            if features is not None and not np.isfinite(features).all():
                raise MotionFormatError(f"{source} [features]", "features hold NaN or infinite values")
            levels = data["levels"] if "levels" in data.files else None
            # Integers only: a float NaN level would cast to a garbage code (with a warning).
            if levels is not None and (levels.ndim != 2 or not np.issubdtype(levels.dtype, np.integer)):
                raise MotionFormatError(f"{source} [levels]",
                                        f"expected integer (L, categories), got {levels.dtype} {levels.shape}")
            levels = levels.astype(np.int64) if levels is not None else None
            provenance = json.loads(_text(data, "provenance", "{}") or "{}")
        except (ValueError, TypeError, RecursionError, *ZIP_ERRORS) as exc:  # RecursionError: deep JSON
            if isinstance(exc, MotionFormatError):
                raise
            raise MotionFormatError(source, f"malformed field ({exc})") from None
        return Motion(joints=joints, fps=fps, skeleton=skeleton, source=source,
                      source_format=_text(data, "source_format", "npz") or "npz",
                      text=_text(data, "text"), features=features, levels=levels,
                      provenance=provenance if isinstance(provenance, dict) else {})
