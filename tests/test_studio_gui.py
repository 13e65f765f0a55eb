"""The studio in a real window under Xvfb, driven by input events: open → paint → instruct →
undo → export, checking the engine state and the rendered pixels at each step.

Screenshots are kept in tests/artifacts/studio_*.png.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from como_core.formats.bvh import load_bvh
from como_core.paths import SAMPLES

from support import WAIT_S, virtual_display

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = SAMPLES / "humanml3d_012314.npy"
ARTIFACTS = ROOT / "tests" / "artifacts"
pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def display():
    """A private Xvfb screen (CI installs xvfb; on a desktop the tests use their own anyway)."""
    with virtual_display("1600x1000x24") as name:
        yield name


@pytest.fixture
def studio(display, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))     # recent files
    monkeypatch.setenv("COMO_AUTOSAVE_DIR", str(tmp_path / "autosave"))
    for var in ("COMO_LLM_BASE_URL", "COMO_LLM_CONFIG"):
        monkeypatch.delenv(var, raising=False)
    from app.studio.app import Studio

    s = Studio(SAMPLE, size=(1280, 720), visible=True, autosave=True, recover=False)
    yield s
    if not s.window.should_close:
        s.close()


def drive(studio, steps, limit: int = 3000) -> None:
    """Run a driver generator, one studio frame per step."""
    for n, _ in enumerate(steps):
        studio.frame()
        assert n < limit, "the script did not finish"


def settle(studio, steps) -> None:
    """Run a waiting generator (wait_ready, until) that bounds itself in seconds: on a loaded
    machine frames get slower and a frame count says nothing."""
    drive(studio, steps, limit=10**9)


def shot(studio, name: str) -> np.ndarray:
    studio.frame()
    pixels = studio.frame(capture=True)
    from app.viewport import save_png

    ARTIFACTS.mkdir(exist_ok=True)
    save_png(pixels, ARTIFACTS / f"studio_{name}.png")
    return pixels


def region(pixels: np.ndarray, rect) -> np.ndarray:
    x, y, w, h = (int(round(v)) for v in rect)
    return pixels[y:y + h, x:x + w].astype(np.int32)


def colorful(pixels: np.ndarray) -> int:
    """Pixels with a clear hue (skeleton bones, code cells); the UI chrome and floor are grey."""
    return int(((pixels.max(-1) - pixels.min(-1)) > 70).sum())


def test_open_paint_instruct_undo_export(studio, tmp_path):
    from app.studio.automation import Driver
    from app.studio.ui_state import center

    s, ui, d = studio.session, studio.ui, Driver(studio)
    settle(studio, d.wait_ready(WAIT_S))
    assert s.state.origin == str(SAMPLE) and s.state.num_steps == 42 and not s.dirty
    assert studio.first_frame_s is not None
    ui.playing = False                                    # a still pose: pixels comparable
    pixels = shot(studio, "1_open")
    view = region(pixels, studio.viewport.image_rect)
    assert colorful(view) > 300, "no skeleton in the viewport"
    x0, y0 = studio.timeline.origin
    cells = pixels[int(y0):int(y0) + 200, int(x0):int(x0) + 300].astype(np.int32)
    assert colorful(cells) > 5000, "the code grid is not drawn"
    assert len(np.unique(cells.reshape(-1, 3), axis=0)) > 8       # several levels, several colors

    # paint: drag along the L-elbow row from step 5 to 15, then pick code 3 in the popup
    cat = next(c.id for c in s.codebook.categories if c.meaning == "L-elbow bend angle")
    drive(studio, d.drag(studio.timeline.cell_center(ui, cat, 5), studio.timeline.cell_center(ui, cat, 15)))
    assert ui.picker == (cat, 5, 16)
    drive(studio, d.frames(2))
    drive(studio, d.click(*center(ui.rects["code-3"])))
    assert (s.state.grid[5:16, cat] == 3).all() and s.history.labels()[-1].startswith("paint")
    assert s.state.changed[5:16, cat].all() and s.dirty
    settle(studio, d.wait_ready(WAIT_S))
    assert not np.allclose(s.display, s.state.source[:len(s.display)])   # re-synthesized
    pixels = shot(studio, "2_paint")
    rows = pixels[int(y0):, int(x0):]
    yellow = (np.abs(rows - np.array([255, 214, 10])).sum(-1) < 60).sum()
    assert yellow > 40, "the painted cells are not highlighted"
    painted = s.state

    # an instruction typed into the chat and sent with Enter
    drive(studio, d.click(*center(ui.rects["instruction"])))
    drive(studio, d.type("raise the left hand at the end"))
    drive(studio, d.key("enter"))
    entry = s.chat[-1]
    assert entry.instruction == "raise the left hand at the end" and entry.status == "applied", entry.error
    assert s.applied(entry) and s.state is not painted
    settle(studio, d.wait_ready(WAIT_S))
    before = region(pixels, studio.viewport.image_rect)
    ui.frame = 160.0                                                # the end, where the hand goes up
    pixels = shot(studio, "3_instruction")
    assert np.abs(region(pixels, studio.viewport.image_rect) - before).sum() > 0

    # undo with Ctrl+Z (the chat box has the keyboard: click the viewport first)
    drive(studio, d.click(*center((studio.viewport.image_rect[0], studio.viewport.image_rect[1],
                                   studio.viewport.image_rect[0] + 50, studio.viewport.image_rect[1] + 50))))
    drive(studio, d.key("z", ctrl=True))
    assert s.state is painted and not s.applied(entry)
    settle(studio, d.wait_ready(WAIT_S))
    shot(studio, "4_undo")

    # export BVH through the dialog: Ctrl+E, type a path into the name field, Enter
    drive(studio, d.key("e", ctrl=True))
    drive(studio, d.frames(2))
    assert ui.dialog is not None and ui.dialog.name.endswith(".bvh")
    out = tmp_path / "exported.bvh"
    drive(studio, d.click(*center(ui.rects["file-name"])))
    drive(studio, d.key("a", ctrl=True))
    drive(studio, d.type(str(out)))
    drive(studio, d.key("enter"))
    drive(studio, d.frames(2))
    assert ui.dialog is None and out.is_file()
    back = load_bvh(out, canonical=False, fps=20)
    assert back.num_frames == len(s.display)
    assert np.linalg.norm(back.joints - s.display, axis=-1).mean() < 0.01
    shot(studio, "5_export")


def test_bad_file_shows_an_error_and_keeps_the_document(studio, tmp_path):
    from app.studio.automation import Driver
    from app.studio.ui_state import center

    s, ui, d = studio.session, studio.ui, Driver(studio)
    settle(studio, d.wait_ready(WAIT_S))
    before, labels = s.state, s.history.labels()
    bad = tmp_path / "truncated.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition\n")
    studio.window.dropped.append(str(bad))               # what glfw's drop callback records
    drive(studio, d.frames(30))
    s.wait(WAIT_S)
    drive(studio, d.frames(3))
    assert ui.errors and "truncated.bvh" in ui.errors[0]
    ok = ui.rects["error-ok"]
    button = (ok[0], ok[1], ok[2] - ok[0], ok[3] - ok[1])              # region()'s (x, y, w, h)
    shown = region(shot(studio, "6_error"), button)
    assert s.state is before and s.history.labels() == labels
    drive(studio, d.click(*center(ok)))
    assert not ui.errors
    gone = region(shot(studio, "6_error_closed"), button)
    assert colorful(shown) > 0.5 * shown.shape[0] * shown.shape[1], "no OK button on screen"
    assert np.abs(shown - gone).sum() > 0, "the error dialog stayed on screen"
