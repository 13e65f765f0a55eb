"""What a non-editable install gets: the wheel's contents, and the library's way of finding its
assets and data (never a folder of one machine, never a path relative to the checkout)."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from como_core import paths

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("como_core", "engine", "app")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    out = tmp_path_factory.mktemp("wheel")
    # no build isolation: the venv's setuptools, so the test needs no package index
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(out), str(ROOT)], check=True, capture_output=True, timeout=600)
    (built,) = out.glob("como_studio-*.whl")
    with zipfile.ZipFile(built) as z:
        yield z


def test_wheel_carries_every_asset_and_the_licence(wheel):
    names = set(wheel.namelist())
    assets = {p.relative_to(ROOT).as_posix() for p in paths.ASSETS.rglob("*")
              if p.is_file() and "__pycache__" not in p.parts}
    assert {"como_core/assets/models/decoder.safetensors", "como_core/assets/models/generator.json",
            "como_core/assets/samples/humanml3d_012314.npy"} <= assets
    assert assets <= names, sorted(assets - names)
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "como_core/assets/LICENSES.md" in names          # the weights' CC BY-NC notes travel too


def test_wheel_holds_the_packages_and_nothing_of_the_checkout(wheel):
    names = wheel.namelist()
    sources = {p.relative_to(ROOT).as_posix() for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")
               if "__pycache__" not in p.parts}
    assert sources <= set(names), sorted(sources - set(names))
    tops = {n.split("/")[0] for n in names}
    assert tops - set(PACKAGES) == {next(t for t in tops if t.endswith(".dist-info"))}, tops
    entry_points = wheel.read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert "como = app.cli:main" in entry_points and "como-studio = app.studio.main:main" in entry_points
    metadata = wheel.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    (torch,) = re.findall(r"^Requires-Dist: torch\b(.*)$", metadata, re.M)
    assert "==" not in torch, f"the library pins torch ({torch}); the pin belongs in setup.sh"


def test_no_module_finds_files_relative_to_the_checkout():
    """Assets come from como_core.paths (importlib.resources), so installs have them."""
    offenders = []
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            for n, line in enumerate(p.read_text().splitlines(), 1):
                if re.search(r"__file__\)\.resolve\(\)\.parents\[|/work/shared", line):
                    offenders.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_assets_are_package_data_of_como_core():
    assert paths.ASSETS == Path(paths.__file__).resolve().parent / "assets"
    assert (paths.MODELS / "decoder.json").is_file() and paths.DEEPMIMIC_URDF.is_file()
    assert paths.EVALUATOR.with_suffix(".safetensors").is_file() and paths.POSEBANK.is_file()


def test_shared_data_comes_from_the_argument_then_the_environment(tmp_path, monkeypatch):
    given, env = tmp_path / "given", tmp_path / "env"
    monkeypatch.setenv("COMO_SHARED_DATA", str(env))
    assert paths.shared_data(given) == given
    assert paths.shared_data() == env               # taken as given: a wrong one fails where it is read
    monkeypatch.delenv("COMO_SHARED_DATA")
    found = paths.shared_data()
    assert found is None or found.parts[-2:] == ("shared", "data") and ROOT.is_relative_to(found.parents[1])


def test_shared_data_falls_back_to_the_users_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("COMO_SHARED_DATA", raising=False)
    monkeypatch.setenv("COMO_CACHE", str(tmp_path))
    assert paths.shared_data(checkout=None) is None        # as when installed from a wheel
    (tmp_path / "shared-data").mkdir()
    assert paths.shared_data(checkout=None) == tmp_path / "shared-data"
    beside = tmp_path / "work" / "shared" / "data"
    beside.mkdir(parents=True)
    assert paths.shared_data(checkout=tmp_path / "work" / "como") == beside
    assert paths.cache_dir() == tmp_path
