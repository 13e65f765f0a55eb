"""Motion file formats. ``load_motion`` / ``save_motion`` pick the reader or writer by extension."""

from __future__ import annotations

from importlib import import_module
from pathlib import Path

from ..errors import MotionFormatError
from ..motion import Motion

# extension → (module, function, the options it takes). Modules load on first use.
READERS = {
    ".bvh": ("bvh", "load_bvh", ("joint_map", "units")),
    ".npz": ("npz", "load_npz", ()),
    ".npy": ("humanml3d", "load_npy", ()),
    ".txt": ("deepmimic", "load_deepmimic", ("urdf",)),
    ".json": ("deepmimic", "load_deepmimic", ("urdf",)),
}
WRITERS = {
    ".bvh": ("bvh_writer", "save_bvh", ("rig",)),
    ".npz": ("npz", "save_npz", ()),
    ".npy": ("humanml3d", "save_npy", ("features",)),
}
FORMAT_NAMES = {".bvh": "BVH", ".npz": "NPZ", ".npy": "HumanML3D .npy", ".txt": "DeepMimic",
                ".json": "DeepMimic"}


def _resolve(table: dict, path: Path, verb: str, options: dict):
    entry = table.get(path.suffix.lower())
    if entry is None:
        raise MotionFormatError(path, f"cannot {verb} '{path.suffix or 'extension-less'}' files "
                                      f"(supported: {', '.join(table)})")
    module, name, accepted = entry
    func = getattr(import_module(f"{__name__}.{module}"), name)
    return func, {k: v for k, v in options.items() if k in accepted and v is not None}


def load_motion(path: str | Path, **options) -> Motion:
    """Read any supported motion file; options: joint_map, units (BVH), urdf (DeepMimic)."""
    path = Path(path)
    func, kwargs = _resolve(READERS, path, "read", options)
    if not path.is_file():
        raise MotionFormatError(path, "no such file")
    return func(path, **kwargs)


def save_motion(motion: Motion, path: str | Path, **options) -> None:
    """Write a motion by extension (.bvh, .npz, .npy); options: features=True for .npy,
    rig="source"|"smpl" for .bvh (default: the source rig when the motion has one)."""
    path = Path(path)
    func, kwargs = _resolve(WRITERS, path, "write", options)
    func(motion, path, **kwargs)
