"""Timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import os
import time
from pathlib import Path


def best_of(fn, repeats: int = 7) -> float:
    """Best wall time of ``repeats`` calls, in seconds (best-of filters scheduler noise)."""
    fn()  # warm caches and lazy imports
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def shared_data() -> Path:
    root = Path(__file__).resolve().parents[1]
    for c in [os.environ.get("COMO_SHARED_DATA"), root.parent / "shared" / "data", "/work/shared/data"]:
        if c and (Path(c) / "samples").is_dir():
            return Path(c)
    raise SystemExit("shared data not found: set COMO_SHARED_DATA to .../shared/data")


def default_walk_path() -> Path:
    return shared_data() / "samples" / "dataset-1_walk_normal_001.bvh"
