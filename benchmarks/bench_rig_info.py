"""`como info` on a foreign rig: a 10 s, 120 fps BVH with fingers and a prop, no built-in scheme.

    .venv/bin/python benchmarks/bench_rig_info.py

The rig is the one of issue 12 (Mixamo-like names, one spine joint, no neck, fingers; XYZ
rotation order), written by the tests' rig maker from the Bandai walk sample looped to 10 s.
Times the whole command in-process (parse, map by topology, forward kinematics, 20 fps
resampling, canonical placement, printing) as wall time and as this process's CPU time (best of
15 each: on a loaded shared machine the wall time is mostly waiting for a core), a same-rig
export of the clip, and a `como edit` round trip onto the same rig.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from rigs import issue_rig, write_rig  # noqa: E402

from app.cli import main  # noqa: E402
from benchmarks.common import best_of, default_walk_path  # noqa: E402
from como_core.formats import load_motion, save_motion  # noqa: E402
from como_core.formats.bvh import bvh_positions, load_bvh, read_bvh  # noqa: E402
from como_core.skeleton import SMPL22  # noqa: E402


def main_bench() -> int:
    walk = load_bvh(default_walk_path()).joints
    loops = int(np.ceil(201 / len(walk)))
    step = walk[-1, 0] - walk[0, 0]
    step[1] = 0.0
    joints = np.concatenate([walk + k * step for k in range(loops)])[:201]      # 10 s at 20 fps
    with tempfile.TemporaryDirectory() as tmp:
        path = write_rig(Path(tmp) / "lab.bvh", joints, issue_rig(), fps=120, order="XYZ")
        bvh = read_bvh(path)
        print(f"{path.name}: {len(bvh.motion)} frames at {bvh.fps:.0f} fps, {len(bvh.joints)} joints, "
              f"{bvh.motion.shape[1]} channels")

        def info():
            with contextlib.redirect_stdout(io.StringIO()):
                assert main(["info", str(path)]) == 0

        motion = load_bvh(path)
        print(f"como info (in-process): wall {best_of(info, 15) * 1e3:.1f} ms, "
              f"CPU {best_of(info, 15, time.process_time) * 1e3:.1f} ms (load average {os.getloadavg()[0]:.1f})")
        export = lambda: save_motion(motion, Path(tmp) / "out.bvh", rig="source")   # noqa: E731
        print(f"same-rig export, unedited (rows copied): {best_of(export) * 1e3:.1f} ms")
        edited = motion.with_(joints=motion.joints + np.float32(0.01))
        export = lambda: save_motion(edited, Path(tmp) / "out.bvh", rig="source")   # noqa: E731
        print(f"same-rig export, every frame edited (posed): {best_of(export, 3) * 1e3:.1f} ms")
        round_trip(path, Path(tmp))
    return 0


def round_trip(path: Path, tmp: Path, instruction: str = "raise the left hand at the end") -> None:
    """`como edit` onto the same rig: frames outside the edit against the source, the edited
    frames' joints (re-imported) against the edit's own joints (its NPZ)."""
    with contextlib.redirect_stdout(io.StringIO()):
        for out in ("edited.bvh", "edited.npz"):
            assert main(["edit", str(path), instruction, "-o", str(tmp / out)]) == 0
    a, b = read_bvh(path), read_bvh(tmp / "edited.bvh")
    pa, pb = bvh_positions(a), bvh_positions(b)
    half = len(pa) // 2                                  # "at the end": the first half is untouched
    copied = (b.motion[:half] == a.motion[:half]).all(axis=1).mean()
    first = int(np.argmax(np.abs(pb - pa).max(axis=(1, 2)) > 0.1))  # first frame moved > 1 mm
    print(f"como edit \"{instruction}\" onto the source rig: {len(b.motion)} frames at {b.fps:.0f} fps, "
          f"same names/offsets/channels: {b.names == a.names}; first half ({half} frames): max "
          f"{10 * np.abs(pb[:half] - pa[:half]).max():.4f} mm from the source, {100 * copied:.1f} % "
          f"of its rows the source's exactly; first frame moved > 1 mm: {first}")
    target = load_motion(tmp / "edited.npz").joints
    again = load_bvh(tmp / "edited.bvh")
    have = [SMPL22.index(c) for c in again.rig.mapping.joints]           # the rig's own joints
    err = np.linalg.norm(again.joints[:len(target)] - target, axis=-1)[first // 6:]
    print(f"  edited frames re-imported vs the edit's joints: the rig's {len(have)} mapped joints "
          f"mean {1e3 * err[:, have].mean():.1f} mm, max {1e3 * err[:, have].max():.1f} mm; all 22 "
          f"(synthesized ones too) mean {1e3 * err.mean():.1f} mm")


if __name__ == "__main__":
    raise SystemExit(main_bench())
