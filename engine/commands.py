"""Commands: pure functions from a document state to the next one.

The session runs them and records the result in the history, so every change the studio can
make is undoable and testable without a screen. Grid changes go through como_core's edit
operations; each command marks the cells it changed (``DocState.changed``) for the timeline's
highlight. A command that cannot apply raises ValueError and the document stays as it was.
"""

from __future__ import annotations

import numpy as np

from como_core.codebook import codebook_named
from como_core.editing.grid import ops
from como_core.editing.motion.splice import changed_steps
from como_core.editing.parts import merge_parts
from como_core.editing.plan import EditPlan, shift_goal

from .state import DocState


def _changed(before: np.ndarray, after: np.ndarray, window: tuple[int, int] | None = None) -> np.ndarray:
    """Cells that differ; when the length changed, the steps of ``window`` in the new grid."""
    if before.shape == after.shape:
        return before != after
    mask = np.zeros(after.shape, bool)
    if window is not None:
        mask[window[0]:window[1]] = True
    return mask


def retimed_goals(goals, before: np.ndarray, after: np.ndarray) -> tuple:
    """Goals on ``before``'s steps moved to ``after``'s: steps before the change stay, steps after
    it shift by the change in length, steps inside scale with it; a goal left empty is dropped."""
    if len(before) == len(after) or not goals:
        return tuple(goals)
    p, q = changed_steps(before, after)
    lo, ln = len(before), len(after)

    def at(step: int) -> int:
        if step <= p:
            return step
        if step >= lo - q:
            return step + ln - lo
        return p + int(round((step - p) * (ln - q - p) / max(lo - q - p, 1)))

    moved = [shift_goal(g, at(g.steps[0]), min(at(g.steps[1]), ln)) for g in goals]
    return tuple(g for g in moved if g.steps[1] > g.steps[0])


def _with_grid(state: DocState, grid: np.ndarray, window: tuple[int, int] | None = None,
               plan: EditPlan | None = None) -> DocState:
    """The state with a new grid; a plan's goals join the document's, its parts the parts named
    so far (any other change names every part: nothing is held back after it)."""
    goals = retimed_goals(state.goals, state.grid, grid) + (tuple(plan.goals) if plan else ())
    parts = merge_parts(state.parts, plan.parts if plan else ())
    return state.with_(grid=grid, changed=_changed(state.grid, grid, window), goals=goals, parts=parts)


def paint(state: DocState, category: int, start: int, end: int, level: int) -> DocState:
    """One code over steps [start, end) of a category (a click or a drag in the timeline)."""
    cb = codebook_named(state.codebook)
    start, end = sorted((int(start), int(end)))
    grid = ops.set_codes(state.grid, int(category), start, [int(level)] * (end - start), codebook=cb)
    return _with_grid(state, grid)


def paint_cells(state: DocState, categories, start: int, end: int, level: int) -> DocState:
    """The same level over a rectangle of categories × steps (levels past a category's range
    are clipped to its last code)."""
    cb = codebook_named(state.codebook)
    start, end = sorted((int(start), int(end)))
    if not 0 <= start < end <= state.num_steps:
        raise ValueError(f"steps {start}-{end} are outside the {state.num_steps}-step grid")
    cats = np.asarray(sorted({int(c) for c in categories}), dtype=np.int64)
    if len(cats) == 0 or cats[0] < 0 or cats[-1] >= cb.num_categories:
        raise ValueError(f"categories must be 0-{cb.num_categories - 1}, got {list(categories)}")
    grid = np.array(state.grid, dtype=np.int64)
    grid[start:end, cats] = np.clip(int(level), 0, cb.sizes[cats] - 1)
    return _with_grid(state, grid)


def paste(state: DocState, start: int, block: np.ndarray, categories=None) -> DocState:
    """A copied block written over the grid from ``start`` (only ``categories`` if given); a
    block running past the end is cut there."""
    cb = codebook_named(state.codebook)
    block = np.asarray(block)[:max(0, state.num_steps - int(start))]
    if len(block) == 0:
        raise ValueError(f"cannot paste at step {start} of a {state.num_steps}-step grid")
    grid = ops.paste_steps(state.grid, int(start), block, categories, codebook=cb)
    return _with_grid(state, grid)


def mirror(state: DocState, start: int, end: int) -> DocState:
    """Swap left and right over steps [start, end)."""
    grid = ops.mirror_window(state.grid, int(start), int(end), codebook=codebook_named(state.codebook))
    return _with_grid(state, grid)


def time_stretch(state: DocState, start: int, end: int, factor: float) -> DocState:
    """Steps [start, end) play ``factor`` times as long; the rest shifts."""
    grid = ops.time_stretch(state.grid, int(start), int(end), float(factor),
                            codebook=codebook_named(state.codebook))
    new_end = int(start) + ops.stretched_length(int(end) - int(start), float(factor))
    return _with_grid(state, grid, (int(start), new_end))


def insert(state: DocState, start: int, steps: int | np.ndarray) -> DocState:
    grid = ops.insert_steps(state.grid, int(start), steps, codebook=codebook_named(state.codebook))
    return _with_grid(state, grid, (int(start), int(start) + len(grid) - state.num_steps))


def delete(state: DocState, start: int, end: int) -> DocState:
    grid = ops.delete_steps(state.grid, int(start), int(end), codebook=codebook_named(state.codebook))
    return _with_grid(state, grid)


def apply_edit(state: DocState, plan: EditPlan) -> DocState:
    """An instruction's plan (offline interpreter or LLM) applied to the grid."""
    grid = ops.apply_plan(state.grid, plan, codebook=codebook_named(state.codebook))
    return _with_grid(state, grid, plan.window, plan)


def set_text(state: DocState, text: str) -> DocState:
    return state.with_(text=str(text), changed=None)


def set_keywords(state: DocState, keywords: dict[str, str]) -> DocState:
    pairs = tuple((p, w.strip()) for p, w in keywords.items() if w and w.strip())
    return state.with_(keywords=pairs, changed=None)


def replace(state: DocState, new: DocState, what: str = "replace the document") -> DocState:
    """A whole new document (open a file, generate a clip, recover an autosave); ``what`` names
    the change in the history."""
    return new


# name → (function, label template); the session labels history entries from this table.
COMMANDS = {
    "paint": (paint, "paint {category_name} steps {start}-{end}"),
    "paint_cells": (paint_cells, "set {n_categories} categories, steps {start}-{end}"),
    "paste": (paste, "paste at step {start}"),
    "mirror": (mirror, "mirror steps {start}-{end}"),
    "time_stretch": (time_stretch, "time-stretch steps {start}-{end} ×{factor:g}"),
    "insert": (insert, "insert steps at {start}"),
    "delete": (delete, "delete steps {start}-{end}"),
    "apply_edit": (apply_edit, "edit: {instruction}"),
    "set_text": (set_text, "set the text"),
    "set_keywords": (set_keywords, "set the keywords"),
    "replace": (replace, "{what}"),
}
