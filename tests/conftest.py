"""Shared fixtures: where the real data lives, and the vendored HumanML3D sample."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures"


def find_shared_data() -> Path | None:
    """../shared/data beside the checkout (or above it), $COMO_SHARED_DATA, or /work/shared/data."""
    candidates = [os.environ.get("COMO_SHARED_DATA")]
    candidates += [str(p / "shared" / "data") for p in ROOT.parents]
    candidates.append("/work/shared/data")
    for c in candidates:
        if c and (Path(c) / "samples").is_dir():
            return Path(c)
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    found = find_shared_data()
    if found is None:
        pytest.fail("the shared data folder was not found: set COMO_SHARED_DATA to .../shared/data")
    return found


@pytest.fixture(scope="session")
def bandai_samples(shared_data) -> list[Path]:
    files = sorted((shared_data / "samples").glob("*.bvh"))
    assert len(files) == 4, files
    return files


@pytest.fixture(scope="session")
def deepmimic_clips(shared_data) -> list[Path]:
    files = sorted((shared_data / "deepmimic").glob("humanoid3d_*.txt"))
    assert len(files) == 15, files
    return files


@pytest.fixture(scope="session")
def humanml3d_dir() -> Path:
    return FIXTURES / "humanml3d"
