"""A seeded slice of the offline fuzz run (benchmarks/fuzz_inputs.py): 300 cases over BVH, NPZ,
.npy, DeepMimic and .como, each accepted with finite joints or refused with MotionFormatError
naming the file; any other exception or a numpy warning fails. The full run (100,000 cases) and
its figures are in docs/BENCHMARKS.md."""

from __future__ import annotations

import pytest

from benchmarks.fuzz_inputs import FORMATS, load_seeds, run_case

SEED = 2024          # not the benchmark's seed: the slice adds cases rather than repeating them
PER_FORMAT = 60


@pytest.fixture(scope="module")
def seeds():
    return load_seeds()


@pytest.mark.parametrize("fmt", FORMATS)
def test_fuzz_slice(fmt, seeds, tmp_path):
    outcomes = [run_case(fmt, k, SEED, seeds, tmp_path) for k in range(PER_FORMAT)]
    failed = [f"{fmt}:{k}: {o.detail}" for k, o in enumerate(outcomes) if o.kind == "failed"]
    assert not failed, "\n".join(failed) + f"\nreplay: benchmarks/fuzz_inputs.py --seed {SEED} --replay FORMAT:K"
    kinds = {o.kind for o in outcomes}
    assert "refused" in kinds                 # the mutations reach the checks
