"""The studio under Xvfb meets bad files where it starts: a malformed autosave in the recovery
folder, and a bad ``.como`` named on the command line. It starts, shows the error modal (no
traceback), and keeps working."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.hostile_files import patch_member, real_project, rewrite_project
from como_core.paths import REFERENCE_SAMPLE

from support import virtual_display

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = REFERENCE_SAMPLE
pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def display():
    with virtual_display("1280x800x24") as name:
        yield name


@pytest.fixture
def env(display, tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("COMO_AUTOSAVE_DIR", str(tmp_path / "autosave"))
    for var in ("COMO_LLM_BASE_URL", "COMO_LLM_CONFIG"):
        monkeypatch.delenv(var, raising=False)
    (tmp_path / "autosave").mkdir()
    return tmp_path


def frames(studio, n: int) -> None:
    for _ in range(n):
        studio.frame()


def test_a_malformed_autosave_is_skipped_and_reported_at_start(env):
    from app.studio.app import Studio
    from app.studio.automation import Driver
    from app.studio.ui_state import center

    good = real_project(env / "autosave" / "crashed.como")
    rewrite_project(good, env / "autosave" / "bad.como", meta=lambda m: m.update(chat=5, autosave_pid=-1))
    (env / "autosave" / "junk.como").write_bytes(b"[" * 1000)
    studio = Studio(SAMPLE, size=(1280, 720), visible=True, autosave=True, recover=True)
    try:
        frames(studio, 4)
        ui = studio.ui
        assert len(ui.errors) == 2 and all("autosave could not be read" in e for e in ui.errors), ui.errors
        assert "error-ok" in ui.rects and "recover" not in ui.rects   # the error modal, alone
        assert [r.path.name for r in studio.to_recover] == ["crashed.como"]
        d = Driver(studio)
        for left in (1, 0):
            for _ in d.click(*center(ui.rects["error-ok"])):
                studio.frame()
            frames(studio, 2)
            assert len(ui.errors) == left
        frames(studio, 3)
        assert "recover" in ui.rects                            # then the good one is offered
        for _ in d.click(*center(ui.rects["recover"])):
            studio.frame()
        assert studio.session.state.text == "walk" and not ui.errors
    finally:
        studio.close()


SCRIPT = """
import json

def run(studio, driver):
    yield from driver.frames(4)
    out = {{"errors": list(studio.ui.errors), "modal": "error-ok" in studio.ui.rects,
            "origin": studio.session.state.origin, "version": studio.session.version}}
    open({out!r}, "w").write(json.dumps(out))
    studio.ui.quit_requested = True
    yield
"""


@pytest.mark.parametrize("kind", ["nested-json", "unknown-method", "chat-5", "not-a-zip"])
def test_a_bad_project_on_the_command_line_shows_the_error_modal(env, kind, capsys):
    from app.studio.main import main

    good = real_project(env / "good.como")
    bad = env / f"{kind}.como"
    if kind == "nested-json":
        rewrite_project(good, bad, raw={"project.json": b"[" * 100_000})
    elif kind == "unknown-method":
        patch_member(rewrite_project(good, bad), "source.npy", method=99)
    elif kind == "chat-5":
        rewrite_project(good, bad, meta=lambda m: m.update(chat=5))
    else:
        bad.write_bytes(b"PK\x05\x06" + bytes(100))
    script = env / "script.py"
    result = env / "result.json"
    script.write_text(SCRIPT.format(out=str(result)))
    assert main([str(bad), "--size", "1280x720", "--script", str(script)]) == 0
    out = json.loads(result.read_text())
    assert out["modal"] and len(out["errors"]) == 1 and out["errors"][0].startswith(str(bad)), out
    assert out["version"] == 0 and out["origin"] == ""              # the empty document, unchanged
    assert "Traceback" not in capsys.readouterr().err
