"""The pose-code timeline: one row per category grouped by body part, one column per code step.

Click a cell or drag along a row to pick a code for that range; shift-drag selects a rectangle
(copy, paste, mirror, stretch, and the steps an instruction applies to); click the ruler to move
the playhead; ctrl+wheel zooms, wheel over the ruler or shift+wheel scrolls in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from imgui_bundle import imgui

from como_core.codebook import PAPER_CODEBOOK
from como_core.units import STEP, STEPS_PER_SECOND
from engine.commands import Paint

from . import theme
from .ui_state import Selection, UIState, mark

ROW_H = 15.0
LABEL_W = 270.0
RULER_H = 22.0


@dataclass(frozen=True)
class Row:
    group: str
    category: int | None          # None: the group's header row


def group_of(codebook, category) -> str:
    # categories past the paper's 70 are the trajectory extension (codebook.TRAJECTORY_CATEGORIES)
    return "trajectory" if category.id >= PAPER_CODEBOOK.num_categories else category.body_parts[0]


def groups(codebook) -> dict[str, list[int]]:
    order = list(codebook.body_parts) + ["trajectory"]
    out: dict[str, list[int]] = {g: [] for g in order}
    for c in codebook.categories:
        out.setdefault(group_of(codebook, c), []).append(c.id)
    return {g: ids for g, ids in out.items() if ids}


def visible_rows(codebook, collapsed: set[str]) -> list[Row]:
    rows = []
    for g, ids in groups(codebook).items():
        rows.append(Row(g, None))
        if g not in collapsed:
            rows += [Row(g, c) for c in ids]
    return rows


class Timeline:
    """Draws the grid and turns mouse gestures into engine commands."""

    def __init__(self, session):
        self.session = session
        self.codebook = session.codebook
        self.palette = theme.category_palette(self.codebook)
        self.rows: list[Row] = []
        self.origin = (0.0, 0.0)          # screen position of step 0 / first row (for automation)
        self._fitted = None               # the document the zoom was fitted to

    # -- geometry (also used by the automation driver to click real cells) --------------------

    def cell_center(self, ui: UIState, category: int, step: int) -> tuple[float, float]:
        row = next(i for i, r in enumerate(self.rows) if r.category == category)
        x0, y0 = self.origin
        return x0 + (step - ui.first_step + 0.5) * ui.cell_w, y0 + (row + 0.5) * ROW_H

    def ruler_point(self, ui: UIState, step: float) -> tuple[float, float]:
        x0, _ = self.origin
        return x0 + (step - ui.first_step) * ui.cell_w, self.ruler_y + RULER_H / 2

    def _hit(self, ui: UIState, mx: float, my: float) -> tuple[int, int]:
        x0, y0 = self.origin
        step = ui.first_step + int(np.floor((mx - x0) / ui.cell_w))
        row = int(np.floor((my - y0) / ROW_H))
        return row, step

    # -- drawing ------------------------------------------------------------------------------

    def draw(self, ui: UIState) -> None:
        s, cb = self.session, self.codebook
        grid = s.state.grid
        L = len(grid)
        self._toolbar(ui, L)
        avail = imgui.get_content_region_avail()
        fit = (id(s.state.source), int(avail.x))
        if fit != self._fitted:     # a new document or a new panel width: fit the steps to the width
            ui.cell_w = float(np.clip((avail.x - LABEL_W - 16) / max(L, 1), 4.0, 40.0))
            ui.first_step, self._fitted = 0, fit
        cols = max(1, int((avail.x - LABEL_W) / ui.cell_w))
        ui.first_step = int(np.clip(ui.first_step, 0, max(0, L - cols)))
        self._ruler(ui, L, cols)

        self.rows = visible_rows(cb, ui.collapsed)
        imgui.begin_child("timeline-rows", imgui.ImVec2(0, 0), imgui.ChildFlags_.none,
                          imgui.WindowFlags_.no_move)
        dl = imgui.get_window_draw_list()
        top = imgui.get_cursor_screen_pos()
        self.origin = (top.x + LABEL_W, top.y)
        height = len(self.rows) * ROW_H
        width = imgui.get_content_region_avail().x
        imgui.invisible_button("timeline-cells", imgui.ImVec2(max(width, 1), max(height, 1)),
                               imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right)
        hovered, active = imgui.is_item_hovered(), imgui.is_item_active()
        clip_top, clip_bottom = imgui.get_window_pos().y, imgui.get_window_pos().y + imgui.get_window_size().y
        first_row = max(0, int((clip_top - top.y) / ROW_H))
        last_row = min(len(self.rows), int((clip_bottom - top.y) / ROW_H) + 1)
        x0, y0 = self.origin
        shown = range(ui.first_step, min(L, ui.first_step + cols))
        changed = s.state.changed
        for i in range(first_row, last_row):
            r, y = self.rows[i], y0 + i * ROW_H
            if r.category is None:
                dl.add_rect_filled(imgui.ImVec2(top.x, y), imgui.ImVec2(top.x + width, y + ROW_H), theme.HEADER_BG)
                fold = "+" if r.group in ui.collapsed else "-"
                dl.add_text(imgui.ImVec2(top.x + 4, y), theme.TEXT, f"{fold} {r.group}")
                continue
            c = cb.categories[r.category]
            dl.add_text(imgui.ImVec2(top.x + 14, y), theme.DIM_TEXT, c.meaning)
            col = grid[:, r.category]
            colors = self.palette[r.category]
            k = shown.start                 # one rectangle per run of equal codes
            while k < shown.stop:
                e = k + 1
                while e < shown.stop and col[e] == col[k]:
                    e += 1
                xa, xb = x0 + (k - ui.first_step) * ui.cell_w, x0 + (e - ui.first_step) * ui.cell_w
                dl.add_rect_filled(imgui.ImVec2(xa, y + 1), imgui.ImVec2(xb - 1, y + ROW_H - 1), colors[int(col[k])])
                k = e
            if changed is not None and changed.shape == grid.shape:
                for k in np.flatnonzero(changed[shown.start:shown.stop, r.category]) + shown.start:
                    xa = x0 + (k - ui.first_step) * ui.cell_w
                    dl.add_rect(imgui.ImVec2(xa, y + 1), imgui.ImVec2(xa + ui.cell_w - 1, y + ROW_H - 1), theme.CHANGED)
        self._overlays(ui, dl, L, cols, height)
        self._mouse(ui, hovered, active, L)
        self._picker(ui)                   # popups live in the child's ID scope, where they open
        imgui.end_child()

    def _toolbar(self, ui: UIState, L: int) -> None:
        imgui.text(f"{L} steps, {L / STEPS_PER_SECOND:.1f} s")
        imgui.same_line()
        imgui.set_next_item_width(120)
        _, ui.cell_w = imgui.slider_float("zoom", ui.cell_w, 4.0, 40.0, "%.0f px")
        sel = ui.selection
        if sel:
            imgui.same_line()
            imgui.text(f"selected: steps {sel.start}-{sel.end} ({sel.start / 5:.1f}-{sel.end / 5:.1f} s), "
                       f"{len(sel.categories)} rows")
            imgui.same_line()
            if imgui.small_button("clear"):
                ui.selection = None

    def _ruler(self, ui: UIState, L: int, cols: int) -> None:
        dl = imgui.get_window_draw_list()
        p = imgui.get_cursor_screen_pos()
        self.ruler_y = p.y
        x0 = p.x + LABEL_W
        imgui.invisible_button("timeline-ruler", imgui.ImVec2(max(imgui.get_content_region_avail().x, 1), RULER_H))
        dl.add_rect_filled(imgui.ImVec2(x0, p.y), imgui.ImVec2(x0 + cols * ui.cell_w, p.y + RULER_H), theme.GRID_BG)
        every = max(1, int(np.ceil(40 / (ui.cell_w * STEPS_PER_SECOND))))   # a label every ≥ 40 px
        for sec in range(int(ui.first_step / STEPS_PER_SECOND), int((ui.first_step + cols) / STEPS_PER_SECOND) + 1):
            x = x0 + (sec * STEPS_PER_SECOND - ui.first_step) * ui.cell_w
            if x < x0 or sec * STEPS_PER_SECOND > L:
                continue
            dl.add_line(imgui.ImVec2(x, p.y + RULER_H - 8), imgui.ImVec2(x, p.y + RULER_H), theme.DIM_TEXT)
            if sec % every == 0:
                dl.add_text(imgui.ImVec2(x + 2, p.y + 1), theme.TEXT, f"{sec}s")
        if imgui.is_item_active():
            ui.scrubbing = True
            step = ui.first_step + (imgui.get_mouse_pos().x - x0) / ui.cell_w
            ui.frame = float(np.clip(step * STEP, 0, max(0, L * STEP - 1)))
        else:
            ui.scrubbing = False
        if imgui.is_item_hovered():
            wheel = imgui.get_io().mouse_wheel
            if wheel:
                ui.first_step = int(ui.first_step - wheel * 4)

    def _overlays(self, ui: UIState, dl, L: int, cols: int, height: float) -> None:
        x0, y0 = self.origin
        sel = ui.selection
        if sel:
            rows = [i for i, r in enumerate(self.rows) if r.category in sel.categories]
            if rows:
                a = imgui.ImVec2(x0 + (sel.start - ui.first_step) * ui.cell_w, y0 + min(rows) * ROW_H)
                b = imgui.ImVec2(x0 + (sel.end - ui.first_step) * ui.cell_w, y0 + (max(rows) + 1) * ROW_H)
                dl.add_rect_filled(a, b, theme.SELECTION)
                # imgui-bundle's add_rect is (p_min, p_max, col, rounding, thickness, flags): the
                # old positional (0.0, 0, 2.0) put 2.0 in flags, a TypeError whenever a selection showed
                dl.add_rect(a, b, theme.SELECTION_EDGE, rounding=0.0, thickness=2.0)
        if ui.drag and not ui.drag[2]:                     # the range a drag is about to paint
            row, start, _ = ui.drag
            _, now = self._hit(ui, *imgui.get_mouse_pos())
            a, b = sorted((start, int(np.clip(now, 0, L - 1))))
            dl.add_rect_filled(imgui.ImVec2(x0 + (a - ui.first_step) * ui.cell_w, y0 + row * ROW_H),
                               imgui.ImVec2(x0 + (b + 1 - ui.first_step) * ui.cell_w, y0 + (row + 1) * ROW_H),
                               theme.PAINT)
        x = x0 + (ui.frame / STEP - ui.first_step) * ui.cell_w
        if x0 <= x <= x0 + cols * ui.cell_w:
            dl.add_line(imgui.ImVec2(x, y0), imgui.ImVec2(x, y0 + height), theme.PLAYHEAD, 2.0)
            dl.add_line(imgui.ImVec2(x, self.ruler_y), imgui.ImVec2(x, self.ruler_y + RULER_H), theme.PLAYHEAD, 2.0)

    def _mouse(self, ui: UIState, hovered: bool, active: bool, L: int) -> None:
        io = imgui.get_io()
        mx, my = imgui.get_mouse_pos()
        row, step = self._hit(ui, mx, my)
        on_row = hovered and 0 <= row < len(self.rows)
        inside = on_row and mx >= self.origin[0]          # over the cells, not the labels
        ui.hover = None
        if inside and 0 <= step < L and self.rows[row].category is not None:
            ui.hover = (self.rows[row].category, step)
            c = self.codebook.categories[ui.hover[0]]
            level = int(self.session.state.grid[step, c.id])
            imgui.set_tooltip(f"{c.meaning}\nstep {step} ({step / STEPS_PER_SECOND:.1f} s): "
                              f"{c.code_meaning(level)}\nclick or drag to set a code, shift+drag to select")
        if hovered and io.mouse_wheel:
            if io.key_ctrl:
                ui.cell_w = float(np.clip(ui.cell_w * (1.15 ** io.mouse_wheel), 4.0, 40.0))
            elif io.key_shift:
                ui.first_step = int(ui.first_step - io.mouse_wheel * 4)
        # A group header folds from anywhere on its row: its "- group" label and fold marker are
        # drawn in the label column, where a click used to do nothing (only the cells counted).
        if imgui.is_mouse_clicked(imgui.MouseButton_.left) and on_row and self.rows[row].category is None:
            ui.collapsed ^= {self.rows[row].group}
            return
        if imgui.is_mouse_clicked(imgui.MouseButton_.left) and inside and 0 <= step < L:
            ui.drag = (row, step, io.key_shift)
        if imgui.is_mouse_clicked(imgui.MouseButton_.right) and inside and ui.hover:
            imgui.open_popup("timeline-context")
        if ui.drag and not imgui.is_mouse_down(imgui.MouseButton_.left):
            row0, step0, selecting = ui.drag
            ui.drag = None
            row1 = int(np.clip(row, 0, len(self.rows) - 1))
            a, b = sorted((step0, int(np.clip(step, 0, L - 1))))
            if selecting:
                lo, hi = sorted((row0, row1))
                cats = tuple(r.category for r in self.rows[lo:hi + 1] if r.category is not None)
                ui.selection = Selection(cats, a, b + 1) if cats else None
            elif self.rows[row0].category is not None:
                ui.picker = (self.rows[row0].category, a, b + 1)
        self._context_menu(ui)

    def _context_menu(self, ui: UIState) -> None:
        if imgui.begin_popup("timeline-context"):
            from .actions import ACTIONS, run_action
            for name in ("copy", "paste", "mirror", "slower", "faster", "delete_steps", "select_all"):
                label, shortcut = ACTIONS[name][:2]
                if imgui.menu_item(label, shortcut, False, True)[0]:
                    run_action(name, self.session, ui)
            imgui.end_popup()

    def _picker(self, ui: UIState) -> None:
        if ui.picker and not imgui.is_popup_open("code-picker"):
            imgui.open_popup("code-picker")            # e.g. set by the automation driver
        if imgui.begin_popup("code-picker"):
            cat, a, b = ui.picker
            c = self.codebook.categories[cat]
            imgui.text(f"{c.meaning}, steps {a}-{b} ({a / 5:.1f}-{b / 5:.1f} s)")
            imgui.separator()
            current = self.session.state.grid[a:b, cat]
            for level in range(c.size):
                dl = imgui.get_window_draw_list()
                p = imgui.get_cursor_screen_pos()
                dl.add_rect_filled(p, imgui.ImVec2(p.x + 12, p.y + 14), self.palette[cat][level])
                imgui.dummy(imgui.ImVec2(16, 14))
                imgui.same_line()
                now = " (now)" if (current == level).all() else ""
                clicked = imgui.selectable(f"{level}: {c.code_meaning(level)}{now}##code{level}", False)[0]
                mark(ui, f"code-{level}")
                if clicked:
                    self.session.run(Paint(category=cat, start=a, end=b, level=level))
                    ui.picker = None
            imgui.end_popup()
        else:
            ui.picker = None                           # closed by a click elsewhere or Escape
