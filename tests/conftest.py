"""Shared fixtures: where the real data lives, and the vendored HumanML3D sample."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from como_core import paths

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures"

# The slow tier (`-m slow`; the default run leaves it out): tests or modules that took over ~10 s
# each in a `--durations=0` run on the busy 2-core machine. A prefix of the node id.
SLOW = (
    "tests/test_evaluation.py",                     # the evaluator's features over a split; a CLI run
    "tests/test_distributed.py",                    # torchrun with two processes, resumed
    "tests/test_packaging.py",                      # builds the wheel
    "tests/test_generate.py::test_cli_generate_writes_bvh_and_npz",     # three processes, MiniLM each
    "tests/test_generate.py::test_a_repeated_prompt_never_loads_the_text_encoder",
    "tests/test_fuzz_bvh.py::test_extreme_values_import_or_fail_cleanly",
    "tests/test_fuzz_bvh.py::test_mutated_bvh_imports_or_fails_cleanly",
    "tests/test_engine.py::test_export_bvh_and_npz",                    # waits for refinement
    "tests/test_edit_cli.py::test_the_command_line_process",
    "tests/test_seams.py",                          # a fresh interpreter imports every inference module
)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared data folder as the library finds it ($COMO_SHARED_DATA, else shared/data beside
    or above the checkout); a missing one fails, never skips."""
    found = paths.shared_data()
    if found is None or not (found / "samples").is_dir():
        where = found or "no shared/data beside or above the checkout"
        pytest.fail(f"the shared data folder was not found ({where}): set COMO_SHARED_DATA to .../shared/data")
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


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, deepmimic_clips) -> Path:
    """A built dataset: six DeepMimic clips and four HumanML3D-layout clips (two mirrored)."""
    from como_core.skeleton import mirror_joints
    from como_core.training.dataset import BuildInputs, build_dataset

    root = tmp_path_factory.mktemp("tiny-data")
    dm = root / "dm"
    dm.mkdir()
    for f in deepmimic_clips[:6]:
        shutil.copy(f, dm / f.name)
    hml = root / "hml"
    (hml / "new_joints").mkdir(parents=True)
    joints = np.load(FIXTURES / "humanml3d" / "new_joints" / "012314.npy")
    for k, (a, b) in enumerate([(0, 120), (40, 170)], 1):
        np.save(hml / "new_joints" / f"{k:06d}.npy", joints[a:b])
        np.save(hml / "new_joints" / f"M{k:06d}.npy", mirror_joints(joints[a:b]))
    out = root / "ds"
    build_dataset(out, BuildInputs(deepmimic=dm, humanml3d=[hml]), progress=False)
    return out


@pytest.fixture(scope="session")
def minilm():
    """The real offline sentence encoder, loaded once per test session."""
    from como_core.models.text_encoder import MiniLMEncoder

    return MiniLMEncoder()


@pytest.fixture(scope="session")
def cached_minilm(minilm):
    """The real sentence encoder behind one memory cache for the session: the trainers' tests
    embed the same phrasings, each once."""
    from como_core.models.text_encoder import CachedEncoder

    return CachedEncoder(minilm)


@pytest.fixture(scope="session")
def bundled_decoder():
    """The embedded default decoder (read-only in the tests that share it)."""
    from como_core.models.decoder import load_decoder

    return load_decoder(paths.MODELS / "decoder")


@pytest.fixture(scope="session")
def trajectory_walk():
    """The HumanML3D sample's walk and its trajectory-codebook grid, cut to whole code steps as
    the splices return them."""
    from como_core.codebook import codebook_named
    from como_core.formats import load_motion
    from como_core.posecodes import encode

    joints = load_motion(paths.SAMPLES / "humanml3d_012314.npy").joints
    grid = encode(joints, codebook=codebook_named("trajectory"))
    return joints[:4 * len(grid)], grid


@pytest.fixture
def one_thread():
    """Tiny models run fastest on one thread (and leave the other core to other work)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
