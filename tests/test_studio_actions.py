"""The studio's action table without a window: every menu and shortcut action on a real session."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from app.studio.actions import ACTIONS, run_action
from app.studio.ui_state import Selection, UIState
from como_core.paths import SAMPLES
from engine import Session

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = SAMPLES / "humanml3d_012314.npy"


@pytest.fixture(scope="module")
def session():
    s = Session(start_models=False)
    s.open(SAMPLE)
    yield s
    s.close()


def test_readme_lists_every_shortcut():
    readme = (ROOT / "README.md").read_text()
    for label, shortcut, _, _ in ACTIONS.values():
        if shortcut:
            assert shortcut in readme, f"README misses {shortcut} ({label})"


def test_selection_actions_edit_the_grid_and_undo(session):
    s, ui = session, UIState()
    start = s.state
    L = start.num_steps
    run_action("paste", s, ui)
    assert ui.errors and "nothing to paste" in ui.errors.pop()
    assert s.state is start
    ui.selection = Selection((18, 19), 2, 6)
    run_action("copy", s, ui)
    block, cats = s.clipboard
    assert block.shape == (4, s.codebook.num_categories) and cats == (18, 19)
    ui.selection, ui.frame = None, 80.0                    # paste at the playhead: step 20
    run_action("paste", s, ui)
    assert np.array_equal(s.state.grid[20:24, [18, 19]], start.grid[2:6, [18, 19]])
    assert np.array_equal(s.state.grid[20:24, :18], start.grid[20:24, :18])
    ui.selection = Selection((18,), 10, 20)
    run_action("slower", s, ui)
    assert s.state.num_steps == L + 10 and ui.selection.steps == (10, 30)
    run_action("faster", s, ui)
    assert s.state.num_steps == L and ui.selection.steps == (10, 20)
    run_action("mirror", s, ui)
    assert np.array_equal(s.state.grid[10:20], s.codebook.mirror_levels(s.history.entries[-2].state.grid[10:20]))
    run_action("delete_steps", s, ui)
    assert s.state.num_steps == L - 10 and ui.selection is None
    run_action("delete_steps", s, ui)
    assert "select the steps" in ui.errors.pop()
    run_action("select_all", s, ui)
    assert ui.selection.steps == (0, L - 10) and len(ui.selection.categories) == s.codebook.num_categories
    for _ in range(5):                                      # paste, slower, faster, mirror, delete
        run_action("undo", s, ui)
    assert s.state is start
    run_action("redo", s, ui)
    assert s.state is not start


def test_file_actions_open_dialogs(session):
    s, ui = session, UIState()
    run_action("save", s, ui)                               # no project file yet: Save As
    assert ui.dialog.mode == "save" and ui.dialog.name == "humanml3d_012314.como"
    run_action("export_bvh", s, ui)
    assert ui.dialog.mode == "export" and ui.dialog.name.endswith(".bvh")
    run_action("open", s, ui)
    assert ui.dialog.mode == "open" and ".bvh" in ui.dialog.extensions
    run_action("play_pause", s, ui)
    assert ui.playing is False
    run_action("ghost", s, ui)
    assert ui.ghost is False


def test_chat_entries_say_what_was_understood_and_what_not(session):
    from app.studio.chat_panel import understanding
    from como_core.editing.interpret.semantic import shared_matcher

    shared_matcher().load()      # as the studio's model thread does (not a load racing the exit)
    done = session.instruct("raise the left hand at the end")
    said, missed = understanding(done)
    assert "'left hand' (body part)" in said and missed == "nothing"
    refused = session.instruct("raise the left hand like a windmill")
    said, missed = understanding(refused)
    assert refused.status == "failed" and "'raise'" in said and missed == "'windmill'"
