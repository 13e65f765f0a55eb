"""Timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import time
from pathlib import Path

from como_core import paths


def best_of(fn, repeats: int = 7) -> float:
    """Best wall time of ``repeats`` calls, in seconds (best-of filters scheduler noise)."""
    fn()  # warm caches and lazy imports
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def best_cpu_of(fn, repeats: int = 7) -> float:
    """Best CPU time of this process over ``repeats`` calls, in seconds: what a call costs
    whatever else the machine runs (wall time on a loaded shared machine is mostly waiting)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def shared_data() -> Path:
    found = paths.shared_data()
    if found is None or not (found / "samples").is_dir():
        raise SystemExit("shared data not found: set COMO_SHARED_DATA to .../shared/data")
    return found


def default_walk_path() -> Path:
    return shared_data() / "samples" / "dataset-1_walk_normal_001.bvh"
