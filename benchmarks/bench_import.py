"""BVH import speed: ours against the PyPI package bvhio on the same file, in the same run.

    .venv/bin/python benchmarks/bench_import.py [BVH]

Two comparisons: parsing alone (text → channel arrays), and parsing plus world positions of
every joint in every frame (what an importer needs). Also times a full ``load_bvh`` (retarget,
20 fps resampling, canonical placement) on a synthetic 10 s, 30 fps clip.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.common import best_of, default_walk_path  # noqa: E402
from como_core.formats.bvh import BvhFile, bvh_positions, dump_bvh, load_bvh, read_bvh  # noqa: E402


def bvhio_positions(path: str) -> np.ndarray:
    import bvhio

    root = bvhio.readAsHierarchy(path)
    joints = root.layout()
    frames = len(root.Keyframes) if root.Keyframes else len(joints[0][0].Keyframes)
    out = np.empty((frames, len(joints), 3))
    for f in range(frames):
        root.loadPose(f)
        for j, (joint, _, _) in enumerate(joints):
            p = joint.PositionWorld
            out[f, j] = (p.x, p.y, p.z)
    return out


def ten_second_clip(path: Path) -> Path:
    """The walk sample looped to 10 s at 30 fps (300 frames), written to a temp file."""
    bvh = read_bvh(path)
    reps = int(np.ceil(300 / len(bvh.motion)))
    motion = np.tile(bvh.motion, (reps, 1))[:300]
    out = Path(tempfile.mkdtemp()) / "ten_seconds.bvh"
    out.write_text(dump_bvh(BvhFile(bvh.joints, bvh.frame_time, motion, str(out))))
    return out


def main() -> None:
    import bvhio

    path = Path(sys.argv[1]) if len(sys.argv) > 1 else default_walk_path()
    frames = len(read_bvh(path).motion)
    print(f"file: {path.name} ({frames} frames)")
    ours_parse = best_of(lambda: read_bvh(path))
    theirs_parse = best_of(lambda: bvhio.readAsBvh(str(path)))
    print(f"parse only:        ours {ours_parse * 1e3:7.2f} ms   bvhio {theirs_parse * 1e3:8.2f} ms"
          f"   ratio {theirs_parse / ours_parse:5.1f}x")
    ours_full = best_of(lambda: bvh_positions(read_bvh(path)))
    theirs_full = best_of(lambda: bvhio_positions(str(path)), repeats=3)
    err = np.abs(bvh_positions(read_bvh(path)) - bvhio_positions(str(path))).max()
    print(f"parse + world pos: ours {ours_full * 1e3:7.2f} ms   bvhio {theirs_full * 1e3:8.2f} ms"
          f"   ratio {theirs_full / ours_full:5.1f}x   (max disagreement {err:.2e} file units)")
    clip = ten_second_clip(path)
    full = best_of(lambda: load_bvh(clip))
    print(f"load_bvh, 10 s at 30 fps (parse, FK, retarget, 20 fps, canonical): {full * 1e3:.2f} ms "
          f"(target <= 50 ms)")


if __name__ == "__main__":
    main()
