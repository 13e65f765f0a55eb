"""More of the studio in a real window, driven by input events: generate from the chat panel,
save and reopen a project through the dialogs, select / mirror / copy / paste / stretch in the
timeline, fold a body-part group, edit through an LLM endpoint, recover a crashed session.
Each flow checks the engine's state and the rendered pixels.

Screenshots are kept in tests/artifacts/studio_flow_*.png.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import glfw
import numpy as np
import pytest

from support import WAIT_S
from test_studio_gui import SAMPLE, colorful, display, drive, region, settle, shot  # noqa: F401 (display: fixture)

pytestmark = pytest.mark.gui

API_KEY = "sk-flow-secret-never-shown"


@pytest.fixture
def make_studio(display, tmp_path, monkeypatch):  # noqa: F811  (display: the imported fixture)
    """Studios with a private config, autosave folder and environment (set before they start)."""
    from app.studio.app import Studio

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("COMO_AUTOSAVE_DIR", str(tmp_path / "autosave"))
    for var in ("COMO_LLM_BASE_URL", "COMO_LLM_MODEL", "COMO_LLM_API_KEY", "COMO_LLM_CONFIG"):
        monkeypatch.delenv(var, raising=False)
    made = []

    def make(path=SAMPLE, recover: bool = False, env: dict | None = None):
        for k, v in (env or {}).items():
            monkeypatch.setenv(k, v)
        made.append(Studio(path, size=(1280, 720), visible=True, autosave=True, recover=recover))
        return made[-1]

    yield make
    for s in made:
        if not s.window.should_close:
            s.close()


def until(condition, what: str = "the condition", timeout: float = WAIT_S):
    """Frames until ``condition()`` holds."""
    end = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < end, f"{what} did not happen within {timeout} s"
        yield


def title(studio) -> str:
    return glfw.get_window_title(studio.window.handle)


def type_into(d, rect, text: str):
    """Click a text field, select what it holds, type over it."""
    from app.studio.ui_state import center

    yield from d.click(*center(rect))
    yield from d.key("a", ctrl=True)
    yield from d.type(text)


def unfocus(studio, d):
    """Click the viewport, so that no text field has the keyboard (at start and after Enter the
    chat's instruction box has it) and shortcuts reach the studio."""
    x, y = studio.viewport.image_rect[:2]
    yield from d.click(x + 25, y + 25)


def pause(studio, d):
    yield from unfocus(studio, d)
    yield from d.key("space")
    assert not studio.ui.playing


def box(rect) -> tuple[float, float, float, float]:
    """A marked widget's (x0, y0, x1, y1) as region()'s (x, y, w, h)."""
    return rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]


def near(pixels: np.ndarray, color, tol: int = 60) -> int:
    return int((np.abs(pixels.astype(np.int32) - np.array(color)).sum(-1) < tol).sum())


def test_generate_then_save_as_and_reopen(make_studio, tmp_path):
    from app.studio.automation import Driver
    from app.studio.ui_state import center
    from engine.project import read_project

    studio = make_studio()
    s, ui, d = studio.session, studio.ui, Driver(studio)
    settle(studio, d.wait_ready(WAIT_S))
    opened = s.state
    assert title(studio) == "humanml3d_012314.npy - CoMo Studio"

    # generate: type a prompt in the chat panel, click Generate
    prompt = "a person walks forward and waves"
    assert ui.auto_length and "guidance" in ui.rects             # the length from the text, by default
    ui.auto_length = False                                       # here: the seconds slider's 6 s
    drive(studio, type_into(d, ui.rects["prompt"], prompt))
    assert ui.prompt == prompt
    drive(studio, d.click(*center(ui.rects["generate"])))
    settle(studio, until(lambda: s.history.labels()[-1].startswith("generate:"), "generation"))
    assert s.history.labels()[-1] == f"generate: {prompt}"
    assert s.state.text == prompt and s.state.origin == f"generated: {prompt}"
    assert 25 <= s.state.num_steps <= 35 and s.dirty                  # 6 s at 5 steps a second
    generated = s.state
    drive(studio, d.key("space"))                                     # pause: a still pose
    assert not ui.playing
    settle(studio, d.wait_ready(WAIT_S))
    assert len(s.display) == 4 * s.state.num_steps
    pixels = shot(studio, "flow_1_generate")
    assert colorful(region(pixels, studio.viewport.image_rect)) > 300, "no skeleton in the viewport"
    assert title(studio) == f"generated: {prompt} * - CoMo Studio"

    # Ctrl+Z (no text field has the keyboard after the button click) brings the opened file back
    drive(studio, d.key("z", ctrl=True))
    assert s.state is opened and not s.dirty
    drive(studio, d.key("z", ctrl=True, shift=True))
    assert s.state is generated

    # Ctrl+S on a never-saved document opens Save As; type an absolute path, Enter
    drive(studio, d.key("s", ctrl=True))
    drive(studio, d.frames(2))
    assert ui.dialog is not None and ui.dialog.mode == "save" and ui.dialog.name == "motion.como"
    project = tmp_path / "walk and wave.como"
    drive(studio, type_into(d, ui.rects["file-name"], str(project)))
    shot(studio, "flow_2_save_dialog")
    drive(studio, d.key("enter"))
    drive(studio, d.frames(2))
    assert ui.dialog is None and project.is_file() and not s.dirty
    back, meta = read_project(project)
    assert back.same_content(s.state) and s.state.path == str(project)
    assert meta["edits"] == s.history.labels()
    assert title(studio) == "walk and wave.como - CoMo Studio"
    assert ui.recent[0] == str(project)
    saved = s.state

    # back to the opened file, then File → Open (Ctrl+O): type the project's path, Enter
    drive(studio, d.key("z", ctrl=True))
    assert s.state is opened and s.dirty                # saved is the generated clip now
    drive(studio, d.key("o", ctrl=True))
    drive(studio, d.frames(2))
    assert ui.dialog is not None and ui.dialog.mode == "open"
    drive(studio, type_into(d, ui.rects["file-name"], str(project)))
    drive(studio, d.key("enter"))
    settle(studio, until(lambda: s.history.labels()[-1] == f"open {project.name}", "opening"))
    assert ui.dialog is None and s.state.same_content(saved) and not s.dirty
    settle(studio, d.wait_ready(WAIT_S))
    pixels = shot(studio, "flow_2_reopened")
    assert title(studio) == "walk and wave.como - CoMo Studio"
    assert colorful(region(pixels, studio.viewport.image_rect)) > 300

    # a file dropped on the window opens the same way (what glfw's drop callback records)
    studio.window.dropped.append(str(SAMPLE))
    settle(studio, until(lambda: s.history.labels()[-1] == f"open {SAMPLE.name}", "opening the drop"))
    drive(studio, d.frames(2))
    assert s.state.same_content(opened) and not s.dirty
    assert title(studio) == "humanml3d_012314.npy - CoMo Studio"
    assert ui.recent[:2] == [str(SAMPLE), str(project)]


def test_timeline_selection_mirror_copy_paste_stretch_and_fold(make_studio):
    from app.studio.automation import Driver
    from app.studio.timeline import LABEL_W, ROW_H, groups
    from app.studio.ui_state import Selection

    studio = make_studio()
    s, ui, d, tl = studio.session, studio.ui, Driver(studio), studio.timeline
    cb = s.codebook
    settle(studio, d.wait_ready(WAIT_S))
    drive(studio, pause(studio, d))
    before_pixels = shot(studio, "flow_3_before")

    # shift+drag a rectangle: four rows from the L-elbow one, steps 5-14
    elbow = next(c.id for c in cb.categories if c.meaning == "L-elbow bend angle")
    first = next(i for i, r in enumerate(tl.rows) if r.category == elbow)
    cats = tuple(r.category for r in tl.rows[first:first + 4])
    assert None not in cats
    drive(studio, d.drag(tl.cell_center(ui, cats[0], 5), tl.cell_center(ui, cats[-1], 14), shift=True))
    assert ui.selection == Selection(cats, 5, 15) and ui.picker is None
    pixels = shot(studio, "flow_3_selection")
    x0, y0 = tl.origin
    around = (x0 + 5 * ui.cell_w - 3, y0 + first * ROW_H - 3, 10 * ui.cell_w + 6, 4 * ROW_H + 6)
    edge = (120, 180, 255)                          # theme.SELECTION_EDGE
    assert near(region(pixels, around), edge) > 2 * 10 * ui.cell_w, "the selection is not drawn"
    assert near(region(before_pixels, around), edge) < 10

    # M mirrors the selected steps (every category: left and right trade places)
    old = s.state.grid
    drive(studio, d.key("m"))
    assert s.history.labels()[-1] == "mirror steps 5-15"
    assert np.array_equal(s.state.grid[5:15], cb.mirror_levels(old[5:15]))
    assert np.array_equal(s.state.grid[:5], old[:5]) and np.array_equal(s.state.grid[15:], old[15:])

    # Ctrl+C the rectangle, Esc, click the ruler at step 25 (the playhead), Ctrl+V
    drive(studio, d.key("c", ctrl=True))
    copied = np.array(s.state.grid[5:15])
    drive(studio, d.key("escape"))
    assert ui.selection is None
    drive(studio, d.click(*tl.ruler_point(ui, 25.5)))
    assert int(ui.frame // 4) == 25
    old = s.state.grid
    drive(studio, d.key("v", ctrl=True))
    assert s.history.labels()[-1] == "paste at step 25"
    new = s.state.grid
    assert np.array_equal(new[25:35][:, cats], copied[:, cats])
    others = [k for k in range(cb.num_categories) if k not in cats]
    assert np.array_equal(new[:, others], old[:, others]) and np.array_equal(new[:25], old[:25])

    # select again; ] plays the steps twice as fast (half as long), [ twice as slow
    L = s.state.num_steps
    drive(studio, d.drag(tl.cell_center(ui, cats[0], 5), tl.cell_center(ui, cats[-1], 14), shift=True))
    assert ui.selection == Selection(cats, 5, 15)
    drive(studio, d.key("right_bracket"))
    assert s.state.num_steps == L - 5 and ui.selection.steps == (5, 10)
    assert s.history.labels()[-1] == "time-stretch steps 5-15 ×0.5"
    drive(studio, d.key("left_bracket"))
    assert s.state.num_steps == L and ui.selection.steps == (5, 15)
    assert s.history.labels()[-1] == "time-stretch steps 5-10 ×2"
    settle(studio, d.wait_ready(WAIT_S))
    shot(studio, "flow_3_stretched")

    # fold the elbow's body-part group by clicking its header's label ("- left arm")
    header = max(i for i, r in enumerate(tl.rows[:first]) if r.category is None)
    group, n_rows = tl.rows[header].group, len(tl.rows)
    hx, hy = x0 - LABEL_W + 30, y0 + (header + 0.5) * ROW_H
    drive(studio, d.click(hx, hy))
    assert ui.collapsed == {group}
    assert len(tl.rows) == n_rows - len(groups(cb)[group])
    assert all(r.category is None for r in tl.rows if r.group == group)
    pixels = shot(studio, "flow_4_fold")
    # the row under the folded header is the next group's header now: header grey across the cells
    below = region(pixels, (x0 + 2, y0 + (header + 1) * ROW_H + 2, 200, ROW_H - 4))
    assert near(below, (52, 54, 62), 12) > 0.8 * below.shape[0] * below.shape[1]   # theme.HEADER_BG
    assert ui.selection is not None                # the folded rows' selection stays, undrawn
    drive(studio, d.click(hx, hy))                 # and unfold
    assert ui.collapsed == set() and len(tl.rows) == n_rows


def test_llm_backend_through_the_chat(make_studio):
    from app.studio.automation import Driver
    from app.studio.timeline import ROW_H
    from app.studio.ui_state import Selection, center

    from llm_server import ScriptedLLM

    with ScriptedLLM() as llm:
        studio = make_studio(env={"COMO_LLM_BASE_URL": llm.base_url, "COMO_LLM_MODEL": "scripted-model",
                                  "COMO_LLM_API_KEY": API_KEY})
        s, ui, d, tl = studio.session, studio.ui, Driver(studio), studio.timeline
        cb = s.codebook
        elbow = next(c.id for c in cb.categories if c.meaning == "L-elbow bend angle")
        llm.push(json.dumps({"categories": [elbow]}), json.dumps({"codes": [cb.code_id(elbow, 3)] * 5}))
        settle(studio, d.wait_ready(WAIT_S))
        drive(studio, pause(studio, d))

        # the selector: open the combo, click its second entry
        assert studio.chat.backends()[1] == f"LLM: scripted-model at {llm.base_url}"
        drive(studio, d.click(*center(ui.rects["backend"])))
        drive(studio, d.frames(2))
        shot(studio, "flow_5_backends")
        drive(studio, d.click(*center(ui.rects["backend-1"])))
        assert ui.backend == 1 and s.llm is not None and s.llm.model == "scripted-model"

        # a selection gives the model its window (the protocol's first step is skipped)
        drive(studio, d.drag(tl.cell_center(ui, elbow, 30), tl.cell_center(ui, elbow, 34), shift=True))
        assert ui.selection == Selection((elbow,), 30, 35)
        old = s.state.grid
        drive(studio, d.click(*center(ui.rects["instruction"])))
        drive(studio, d.type("bend the left elbow a lot"))
        drive(studio, d.key("enter"))
        entry = s.chat[-1]
        assert entry.instruction == "bend the left elbow a lot" and entry.backend == "scripted-model"
        settle(studio, until(lambda: entry.status != "pending", "the LLM's answer"))
        assert entry.status == "applied", entry.error
        assert len(llm.requests) == 2 and len(entry.transcript) > 0
        assert llm.requests[0]["headers"]["authorization"] == f"Bearer {API_KEY}"
        assert (s.state.grid[30:35, elbow] == 3).all()
        changed = np.argwhere(s.state.grid != old)
        assert len(changed) and set(changed[:, 0]) <= set(range(30, 35))
        assert s.history.labels()[-1] == "edit: bend the left elbow a lot"
        assert not any(API_KEY in b for b in studio.chat.backends())
        assert not any(API_KEY in line for line in [entry.plan, *entry.changes, json.dumps(entry.to_json())])
        settle(studio, d.wait_ready(WAIT_S))
        shot(studio, "flow_5_llm")
    # the changed cells are outlined (the selection's tint is off them once it is cleared)
    drive(studio, unfocus(studio, d))
    drive(studio, d.key("escape"))
    assert ui.selection is None
    pixels = shot(studio, "flow_5_llm_outlined")
    x, y = tl.cell_center(ui, elbow, 30)
    cells = region(pixels, (x - ui.cell_w / 2 - 1, y - ROW_H / 2 - 1, 5 * ui.cell_w + 2, ROW_H + 2))
    assert near(cells, (255, 214, 10), 25) > 5 * ui.cell_w, "the edited cells are not outlined"


def test_recovery_modal_after_a_crash(make_studio, tmp_path):
    from app.studio.automation import Driver
    from app.studio.ui_state import center
    from app.viewport import OrbitCamera
    from engine import Session
    from engine.commands import Paint
    from engine.project import save_project

    # what a crashed studio leaves: an autosave whose process is gone
    folder = tmp_path / "autosave"
    folder.mkdir()
    crashed = subprocess.Popen([sys.executable, "-c", ""])
    crashed.wait()
    work = Session(start_models=False, refine_process=False)
    work.open(SAMPLE)
    work.run(Paint(category=18, start=0, end=9, level=4))
    autosave = folder / f"{crashed.pid}-1.como"
    save_project(autosave, work.state, work.history.labels(), [], extra={"autosave_pid": crashed.pid})
    lost = work.state
    work.close()

    studio = make_studio(path=None, recover=True)
    s, ui, d = studio.session, studio.ui, Driver(studio)
    assert [r.path for r in studio.to_recover] == [autosave]
    drive(studio, d.frames(3))
    assert {"recover", "discard", "later"} <= set(ui.rects)
    pixels = shot(studio, "flow_6_recovery")
    button = region(pixels, box(ui.rects["recover"]))
    assert colorful(button) > 0.5 * button.shape[0] * button.shape[1], "no Recover button on screen"
    assert 0 < ui.fps < 200, "the frame rate shown is not a frame rate"

    drive(studio, d.click(*center(ui.rects["recover"])))
    assert studio.to_recover == [] and s.history.labels()[-1] == "recover autosave"
    assert np.array_equal(s.state.grid, lost.grid) and (s.state.grid[0:9, 18] == 4).all()
    assert s.state.origin == str(SAMPLE) and s.state.path == "" and s.dirty
    assert title(studio) == "humanml3d_012314.npy * - CoMo Studio"
    settle(studio, d.wait_ready(WAIT_S))
    drive(studio, pause(studio, d))
    pixels = shot(studio, "flow_6_recovered")
    gone = region(pixels, box(ui.rects["recover"]))
    assert colorful(gone) < 0.2 * gone.shape[0] * gone.shape[1], "the modal is still open"
    # the camera is fitted to the recovered clip's figure, not to the empty start (a point: the
    # skeleton then filled the view); a fitted skeleton covers a small part of it
    fitted = OrbitCamera()
    fitted.frame_figure(s.state.source, studio.viewport.target.aspect)
    assert studio.viewport.camera.distance == pytest.approx(fitted.distance)
    view = region(pixels, studio.viewport.image_rect)
    assert 300 < colorful(view) < 0.1 * view.shape[0] * view.shape[1], "the skeleton is not framed"
