"""The menu bar, the file dialog, error and recovery modals."""

from __future__ import annotations

import os
from pathlib import Path

from imgui_bundle import imgui

from .actions import ACTIONS, MENUS, run_action
from .ui_state import FileDialog, UIState, mark, remember

SPINNER = "|/-\\"


def menu_bar(session, ui: UIState) -> None:
    if not imgui.begin_main_menu_bar():
        return
    for title, names in MENUS.items():
        if not imgui.begin_menu(title):
            continue
        for name in names:
            if name is None:
                imgui.separator()
            elif name == "recent":
                _recent_menu(session, ui)
            else:
                label, shortcut = ACTIONS[name][:2]
                if name == "undo" and session.history.undo_label():
                    label = f"Undo {session.history.undo_label()[:40]}"
                if name == "redo" and session.history.redo_label():
                    label = f"Redo {session.history.redo_label()[:40]}"
                enabled = {"undo": session.history.can_undo, "redo": session.history.can_redo,
                           "paste": session.clipboard is not None}.get(name, True)
                checked = getattr(ui, name, False) if name in ("follow", "ghost", "trail", "loop") else False
                if imgui.menu_item(label, shortcut, checked, enabled)[0]:
                    run_action(name, session, ui)
        imgui.end_menu()
    _status(session, ui)
    imgui.end_main_menu_bar()


def _recent_menu(session, ui: UIState) -> None:
    if imgui.begin_menu("Open Recent", bool(ui.recent)):
        for path in ui.recent:
            if imgui.menu_item(path, "", False, True)[0]:
                open_file(session, ui, path)
        imgui.end_menu()


def document_title(session) -> str:
    """The document's file name, with " *" while it has unsaved changes."""
    name = Path(session.state.path or session.state.origin or "untitled").name
    return f"{name}{' *' if session.dirty else ''}"


def _status(session, ui: UIState) -> None:
    """Right side of the menu bar: what runs in the background, the document, frame rate."""
    busy = session.busy
    text = f"{document_title(session)}   {ui.fps:4.0f} fps"
    if busy:
        spin = SPINNER[int(imgui.get_time() * 8) % 4]
        text = f"{spin} {', '.join(busy)}   " + text
    width = imgui.calc_text_size(text).x
    imgui.same_line(imgui.get_window_width() - width - 16)
    imgui.text(text)


def open_file(session, ui: UIState, path) -> None:
    """Open in the background; a bad file comes back as an error notice, the document unchanged."""
    session.open_async(path)
    remember(ui, path)


def file_dialog(session, ui: UIState) -> None:
    d = ui.dialog
    if d is None:
        return
    title = {"open": "Open", "save": "Save project", "export": "Export"}[d.mode]
    if not imgui.is_popup_open(f"{title}###file-dialog"):
        imgui.open_popup(f"{title}###file-dialog")
    imgui.set_next_window_size(imgui.ImVec2(640, 440), imgui.Cond_.appearing)
    opened, _ = imgui.begin_popup_modal(f"{title}###file-dialog")
    if not opened:
        return
    imgui.text(f"folder: {d.folder}")
    imgui.begin_child("files", imgui.ImVec2(0, -60), imgui.ChildFlags_.borders)
    folder = Path(d.folder)
    if imgui.selectable("../", False)[0]:
        d.folder = str(folder.parent)
    try:
        entries = sorted(folder.iterdir(), key=lambda p: (not p.is_dir(), p.name.lower()))
    except OSError as exc:
        entries = []
        imgui.text_colored(imgui.ImVec4(1, 0.5, 0.4, 1), str(exc))
    for p in entries:
        if p.name.startswith("."):
            continue
        if p.is_dir():
            if imgui.selectable(f"{p.name}/", False)[0]:
                d.folder = str(p)
        elif p.suffix.lower() in d.extensions:
            clicked = imgui.selectable(p.name, p.name == d.name, imgui.SelectableFlags_.allow_double_click)[0]
            if clicked:
                d.name = p.name
                if imgui.is_mouse_double_clicked(imgui.MouseButton_.left):
                    _finish(session, ui, d)
    imgui.end_child()
    imgui.set_next_item_width(-200)
    entered, d.name = imgui.input_text("##name", d.name, imgui.InputTextFlags_.enter_returns_true)
    mark(ui, "file-name")
    imgui.same_line()
    if imgui.button(title, imgui.ImVec2(90, 0)) or entered:
        _finish(session, ui, d)
    imgui.same_line()
    if imgui.button("Cancel", imgui.ImVec2(90, 0)) or imgui.is_key_pressed(imgui.Key.escape):
        ui.dialog = None
    imgui.text_disabled(" ".join(d.extensions))
    if d.mode == "export" and ".bvh" in d.extensions and session.state.rig is not None:
        imgui.same_line()
        _, d.source_rig = imgui.checkbox("onto the source rig (its joints, offsets, frame rate)",
                                         d.source_rig)
    if ui.dialog is None:
        imgui.close_current_popup()
    imgui.end_popup()


def _finish(session, ui: UIState, d: FileDialog) -> None:
    if not d.name.strip():
        return
    path = Path(os.path.expanduser(d.name))
    path = path if path.is_absolute() else Path(d.folder) / path
    if path.is_dir():
        d.folder, d.name = str(path), ""
        return
    try:
        if d.mode == "open":
            open_file(session, ui, path)
        elif d.mode == "save":
            remember(ui, session.save(path))
        else:
            rig = None if session.state.rig is None else "source" if d.source_rig else "smpl"
            session.export(path if path.suffix else path.with_suffix(d.extensions[0]), rig=rig)
    except (ValueError, OSError) as exc:     # MotionFormatError is a ValueError
        ui.errors.append(str(exc))
    ui.dialog = None


def error_modal(session, ui: UIState) -> None:
    """Errors from actions and from background work, one at a time."""
    for n in session.notices[ui.notices_seen:]:
        if n.level == "error":
            ui.errors.append(n.text)
    ui.notices_seen = len(session.notices)
    if not ui.errors:
        return
    if not imgui.is_popup_open("Error###error"):
        imgui.open_popup("Error###error")
    imgui.set_next_window_size(imgui.ImVec2(560, 0), imgui.Cond_.appearing)
    opened, _ = imgui.begin_popup_modal("Error###error", None, imgui.WindowFlags_.always_auto_resize)
    if opened:
        imgui.push_text_wrap_pos(540)
        imgui.text(ui.errors[0])
        imgui.pop_text_wrap_pos()
        imgui.text_disabled("the document was not changed")
        ok = imgui.button("OK", imgui.ImVec2(120, 0))
        mark(ui, "error-ok")
        if ok or imgui.is_key_pressed(imgui.Key.enter):
            ui.errors.pop(0)
            imgui.close_current_popup()
        imgui.end_popup()


def recovery_modal(session, ui: UIState, found: list) -> list:
    """Offer the autosaves crashed sessions left; returns what is still to decide."""
    if not found:
        return found
    if not imgui.is_popup_open("Recover unsaved work?###recover"):
        imgui.open_popup("Recover unsaved work?###recover")
    opened, _ = imgui.begin_popup_modal("Recover unsaved work?###recover", None,
                                        imgui.WindowFlags_.always_auto_resize)
    if not opened:
        return found
    r = found[0]
    imgui.text(f"A session that did not exit cleanly left unsaved work ({r.saved_at}):")
    imgui.text(f"  {r.origin or 'untitled'}, {r.edits} changes")
    keep = found
    clicked = imgui.button("Recover", imgui.ImVec2(120, 0))
    mark(ui, "recover")
    if clicked:
        try:
            session.recover(r.path)
        except ValueError as exc:
            ui.errors.append(str(exc))
        keep = found[1:]
    imgui.same_line()
    clicked = imgui.button("Discard", imgui.ImVec2(120, 0))
    mark(ui, "discard")
    if clicked:
        r.path.unlink(missing_ok=True)
        keep = found[1:]
    imgui.same_line()
    clicked = imgui.button("Later", imgui.ImVec2(120, 0))
    mark(ui, "later")
    if clicked:
        keep = []
    if keep is not found:
        imgui.close_current_popup()
    imgui.end_popup()
    return keep
