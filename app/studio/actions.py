"""Every command of the menus, the shortcuts and the context menus, as one table.

name → (label, shortcut shown, key chord (ctrl, shift, imgui key name) or None, function).
A function takes (session, ui) and calls the engine; a ValueError it raises is shown to the user
and changes nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from imgui_bundle import imgui

from como_core.errors import MotionFormatError
from engine import commands

from .ui_state import FileDialog, Selection, UIState

OPEN_EXT = (".bvh", ".npz", ".npy", ".como", ".txt")


def _folder(session) -> str:
    path = session.state.path or session.state.origin
    return str(Path(path).parent) if path and Path(path).parent.is_dir() else os.getcwd()


def _stem(session) -> str:
    path = session.state.path or session.state.origin
    return Path(path).stem if path and not path.startswith("generated") else "motion"


def _steps(session, ui: UIState) -> tuple[int, int]:
    """The selection's steps, else the whole clip."""
    return ui.selection.steps if ui.selection else (0, session.state.num_steps)


def _playhead_step(session, ui: UIState) -> int:
    return int(np.clip(ui.frame // 4, 0, session.state.num_steps - 1))


def open_dialog(session, ui):
    ui.dialog = FileDialog("open", _folder(session), extensions=OPEN_EXT)


def save(session, ui):
    if session.state.path:
        session.save()
    else:
        save_as(session, ui)


def save_as(session, ui):
    ui.dialog = FileDialog("save", _folder(session), f"{_stem(session)}.como", (".como",))


def export_bvh(session, ui):
    ui.dialog = FileDialog("export", _folder(session), f"{_stem(session)}_edited.bvh", (".bvh",))


def export_npz(session, ui):
    ui.dialog = FileDialog("export", _folder(session), f"{_stem(session)}_edited.npz", (".npz",))


def quit_(session, ui):
    ui.quit_requested = True


def undo(session, ui):
    session.undo()


def redo(session, ui):
    session.redo()


def copy(session, ui):
    a, b = _steps(session, ui)
    cats = ui.selection.categories if ui.selection else None
    session.clipboard = (np.array(session.state.grid[a:b]), cats)


def paste(session, ui):
    if session.clipboard is None:
        raise ValueError("nothing to paste: copy a selection first (Ctrl+C)")
    block, cats = session.clipboard
    at = ui.selection.start if ui.selection else _playhead_step(session, ui)
    session.run(commands.Paste(start=at, block=block, categories=cats))


def mirror(session, ui):
    a, b = _steps(session, ui)
    session.run(commands.Mirror(start=a, end=b))


def slower(session, ui):
    a, b = _steps(session, ui)
    session.run(commands.TimeStretch(start=a, end=b, factor=2.0))
    if ui.selection:
        ui.selection = Selection(ui.selection.categories, a, a + 2 * (b - a))


def faster(session, ui):
    a, b = _steps(session, ui)
    session.run(commands.TimeStretch(start=a, end=b, factor=0.5))
    if ui.selection:
        ui.selection = Selection(ui.selection.categories, a, a + max(1, (b - a + 1) // 2))


def delete_steps(session, ui):
    if not ui.selection:
        raise ValueError("select the steps to delete first (shift+drag in the timeline)")
    session.run(commands.Delete(start=ui.selection.start, end=ui.selection.end))
    ui.selection = None


def select_all(session, ui):
    ui.selection = Selection(tuple(range(session.codebook.num_categories)), 0, session.state.num_steps)


def clear_selection(session, ui):
    ui.selection = None


def play_pause(session, ui):
    ui.playing = not ui.playing


def toggle(field):
    def flip(session, ui):
        setattr(ui, field, not getattr(ui, field))
    return flip


def step_frames(n):
    def move(session, ui):
        ui.playing = False
        ui.frame = float(np.clip(round(ui.frame) + n, 0, len(session.display) - 1))
    return move


ACTIONS = {
    "open": ("Open...", "Ctrl+O", (True, False, "o"), open_dialog),
    "save": ("Save", "Ctrl+S", (True, False, "s"), save),
    "save_as": ("Save As...", "Ctrl+Shift+S", (True, True, "s"), save_as),
    "export_bvh": ("Export BVH...", "Ctrl+E", (True, False, "e"), export_bvh),
    "export_npz": ("Export NPZ...", "", None, export_npz),
    "quit": ("Quit", "Ctrl+Q", (True, False, "q"), quit_),
    "undo": ("Undo", "Ctrl+Z", (True, False, "z"), undo),
    "redo": ("Redo", "Ctrl+Shift+Z", (True, True, "z"), redo),
    "redo_y": ("Redo", "Ctrl+Y", (True, False, "y"), redo),
    "copy": ("Copy", "Ctrl+C", (True, False, "c"), copy),
    "paste": ("Paste", "Ctrl+V", (True, False, "v"), paste),
    "mirror": ("Mirror left/right", "M", (False, False, "m"), mirror),
    "slower": ("Slower (x2 longer)", "[", (False, False, "left_bracket"), slower),
    "faster": ("Faster (x0.5)", "]", (False, False, "right_bracket"), faster),
    "delete_steps": ("Delete steps", "Del", (False, False, "delete"), delete_steps),
    "select_all": ("Select all", "Ctrl+A", (True, False, "a"), select_all),
    "clear_selection": ("Clear selection", "Esc", (False, False, "escape"), clear_selection),
    "play_pause": ("Play / pause", "Space", (False, False, "space"), play_pause),
    "follow": ("Follow camera", "F", (False, False, "f"), toggle("follow")),
    "ghost": ("Ghost of the source", "G", (False, False, "g"), toggle("ghost")),
    "trail": ("Root trail", "T", (False, False, "t"), toggle("trail")),
    "loop": ("Loop", "L", (False, False, "l"), toggle("loop")),
    "prev_frame": ("Previous frame", "Left", (False, False, "left_arrow"), step_frames(-1)),
    "next_frame": ("Next frame", "Right", (False, False, "right_arrow"), step_frames(1)),
}
MENUS = {
    "File": ["open", "recent", "save", "save_as", None, "export_bvh", "export_npz", None, "quit"],
    "Edit": ["undo", "redo", None, "copy", "paste", "mirror", "slower", "faster", "delete_steps", None,
             "select_all", "clear_selection"],
    "View": ["play_pause", "loop", "follow", "ghost", "trail"],
}


def run_action(name: str, session, ui: UIState) -> None:
    try:
        ACTIONS[name][3](session, ui)
    except (ValueError, MotionFormatError, OSError) as exc:
        ui.errors.append(str(exc))


def handle_shortcuts(session, ui: UIState) -> None:
    """Key chords, unless a text field has the keyboard."""
    io = imgui.get_io()
    if io.want_text_input:
        return
    for name, (_, _, chord, _) in ACTIONS.items():
        if chord is None:
            continue
        ctrl, shift, key = chord
        if io.key_ctrl == ctrl and io.key_shift == shift and imgui.is_key_pressed(getattr(imgui.Key, key)):
            run_action(name, session, ui)
