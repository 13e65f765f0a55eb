"""Pose-code parser and feature extraction throughput on a long concatenated clip.

    .venv/bin/python benchmarks/bench_parser.py [--frames N]

The clip is every bundled and shared sample (HumanML3D, DeepMimic, Bandai) imported, concatenated
and tiled to N frames (default 1,000,000) of float32 joints. Frames/s counts input frames; the
parser reads every 4th one (DESIGN §4).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks.common import best_of, shared_data  # noqa: E402
from como_core.features import joints_to_features  # noqa: E402
from como_core.formats import load_motion  # noqa: E402
from como_core.paths import SAMPLES  # noqa: E402
from como_core.posecodes import encode  # noqa: E402


def long_clip(frames: int) -> np.ndarray:
    data = shared_data()
    paths = [SAMPLES / "humanml3d_012314.npy",
             *sorted((data / "deepmimic").glob("*.txt")), *sorted((data / "samples").glob("*.bvh"))]
    clips = [load_motion(p).joints for p in paths]
    base = np.concatenate(clips)
    return np.tile(base, (int(np.ceil(frames / len(base))), 1, 1))[:frames].astype(np.float32)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=1_000_000)
    args = parser.parse_args()
    joints = long_clip(args.frames)
    t = best_of(lambda: encode(joints), repeats=5)
    print(f"parser: {len(joints):,} frames in {t * 1e3:.0f} ms = {len(joints) / t / 1e6:.2f} M frames/s "
          f"(target >= 1 M frames/s)")
    chunk = joints[:100_000]
    t = best_of(lambda: joints_to_features(chunk), repeats=3)
    print(f"features (joints -> 263-dim): {len(chunk):,} frames in {t * 1e3:.0f} ms = "
          f"{len(chunk) / t / 1e3:.0f} k frames/s")
    clip = joints[:196]
    t = best_of(lambda: joints_to_features(clip), repeats=20)
    print(f"features of one 196-frame clip: {t * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
