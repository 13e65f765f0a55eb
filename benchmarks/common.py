"""Timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import time
from pathlib import Path

from como_core import paths


def best_of(fn, repeats: int = 7, clock=time.perf_counter) -> float:
    """Best time of ``repeats`` calls, in seconds (best-of filters scheduler noise): wall time,
    or with ``clock=time.process_time`` this process's CPU time, what a call costs whatever else
    the machine runs (wall time on a loaded shared machine is mostly waiting for a core)."""
    fn()  # warm caches and lazy imports
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append(clock() - start)
    return min(times)


def shared_data() -> Path:
    found = paths.shared_data()
    if found is None or not (found / "samples").is_dir():
        raise SystemExit("shared data not found: set COMO_SHARED_DATA to .../shared/data")
    return found


def default_walk_path() -> Path:
    return shared_data() / "samples" / "dataset-1_walk_normal_001.bvh"
