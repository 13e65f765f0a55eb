"""Commands: one frozen dataclass per change the studio can make, ``apply(state)`` giving the
next document state and ``label(state)`` the words the history shows for it.

The session runs them (``session.run(Paint(category=18, start=3, end=9, level=5))``) and
records the result in the history, so every change is undoable and testable without a screen,
and a misspelt command or argument is a type error rather than a lookup that fails at run time.
Grid changes go through como_core's edit operations; each command marks the cells it changed
(``DocState.changed``) for the timeline's highlight. A command that cannot apply raises
ValueError and the document stays as it was.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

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


class Command(Protocol):
    def apply(self, state: DocState) -> DocState:
        """The next state (ValueError when the command cannot apply: nothing changes)."""
        ...

    def label(self, state: DocState) -> str:
        """What the history calls the change made to ``state``."""
        ...


def _steps(start: int, end: int) -> tuple[int, int]:
    """[start, end) either way round (a drag may go right to left)."""
    a, b = int(start), int(end)
    return (a, b) if a <= b else (b, a)


@dataclass(frozen=True)
class Paint:
    """One code over steps [start, end) of a category (a click or a drag in the timeline)."""
    category: int
    start: int
    end: int
    level: int

    def apply(self, state: DocState) -> DocState:
        start, end = _steps(self.start, self.end)
        grid = ops.set_codes(state.grid, int(self.category), start, [int(self.level)] * (end - start),
                             codebook=codebook_named(state.codebook))
        return _with_grid(state, grid)

    def label(self, state: DocState) -> str:
        name = codebook_named(state.codebook).categories[int(self.category)].name
        return f"paint {name} steps {self.start}-{self.end}"


@dataclass(frozen=True)
class PaintCells:
    """The same level over a rectangle of categories × steps (levels past a category's range
    are clipped to its last code)."""
    categories: Sequence[int]
    start: int
    end: int
    level: int

    def apply(self, state: DocState) -> DocState:
        cb = codebook_named(state.codebook)
        start, end = _steps(self.start, self.end)
        if not 0 <= start < end <= state.num_steps:
            raise ValueError(f"steps {start}-{end} are outside the {state.num_steps}-step grid")
        cats = np.asarray(sorted({int(c) for c in self.categories}), dtype=np.int64)
        if len(cats) == 0 or cats[0] < 0 or cats[-1] >= cb.num_categories:
            raise ValueError(f"categories must be 0-{cb.num_categories - 1}, got {list(self.categories)}")
        grid = np.array(state.grid, dtype=np.int64)
        grid[start:end, cats] = np.clip(int(self.level), 0, cb.sizes[cats] - 1)
        return _with_grid(state, grid)

    def label(self, state: DocState) -> str:
        return f"set {len(set(self.categories))} categories, steps {self.start}-{self.end}"


@dataclass(frozen=True, eq=False)
class Paste:
    """A copied block written over the grid from ``start`` (only ``categories`` if given); a
    block running past the end is cut there."""
    start: int
    block: np.ndarray
    categories: Sequence[int] | None = None

    def apply(self, state: DocState) -> DocState:
        block = np.asarray(self.block)[:max(0, state.num_steps - int(self.start))]
        if len(block) == 0:
            raise ValueError(f"cannot paste at step {self.start} of a {state.num_steps}-step grid")
        grid = ops.paste_steps(state.grid, int(self.start), block, self.categories,
                               codebook=codebook_named(state.codebook))
        return _with_grid(state, grid)

    def label(self, state: DocState) -> str:
        return f"paste at step {self.start}"


@dataclass(frozen=True)
class Mirror:
    """Swap left and right over steps [start, end)."""
    start: int
    end: int

    def apply(self, state: DocState) -> DocState:
        grid = ops.mirror_window(state.grid, int(self.start), int(self.end),
                                 codebook=codebook_named(state.codebook))
        return _with_grid(state, grid)

    def label(self, state: DocState) -> str:
        return f"mirror steps {self.start}-{self.end}"


@dataclass(frozen=True)
class TimeStretch:
    """Steps [start, end) play ``factor`` times as long; the rest shifts."""
    start: int
    end: int
    factor: float

    def apply(self, state: DocState) -> DocState:
        start, end, factor = int(self.start), int(self.end), float(self.factor)
        grid = ops.time_stretch(state.grid, start, end, factor, codebook=codebook_named(state.codebook))
        return _with_grid(state, grid, (start, start + ops.stretched_length(end - start, factor)))

    def label(self, state: DocState) -> str:
        return f"time-stretch steps {self.start}-{self.end} ×{self.factor:g}"


@dataclass(frozen=True, eq=False)
class Insert:
    """Steps inserted at ``start``: a count (holding the pose there) or the rows to insert."""
    start: int
    steps: int | np.ndarray

    def apply(self, state: DocState) -> DocState:
        start = int(self.start)
        grid = ops.insert_steps(state.grid, start, self.steps, codebook=codebook_named(state.codebook))
        return _with_grid(state, grid, (start, start + len(grid) - state.num_steps))

    def label(self, state: DocState) -> str:
        return f"insert steps at {self.start}"


@dataclass(frozen=True)
class Delete:
    start: int
    end: int

    def apply(self, state: DocState) -> DocState:
        grid = ops.delete_steps(state.grid, int(self.start), int(self.end),
                                codebook=codebook_named(state.codebook))
        return _with_grid(state, grid)

    def label(self, state: DocState) -> str:
        return f"delete steps {self.start}-{self.end}"


@dataclass(frozen=True, eq=False)
class ApplyEdit:
    """An instruction's plan (offline interpreter or LLM) applied to the grid."""
    plan: EditPlan

    def apply(self, state: DocState) -> DocState:
        grid = ops.apply_plan(state.grid, self.plan, codebook=codebook_named(state.codebook))
        return _with_grid(state, grid, self.plan.window, self.plan)

    def label(self, state: DocState) -> str:
        return f"edit: {self.plan.instruction}"


@dataclass(frozen=True)
class SetText:
    text: str

    def apply(self, state: DocState) -> DocState:
        return state.with_(text=str(self.text), changed=None)

    def label(self, state: DocState) -> str:
        return "set the text"


@dataclass(frozen=True)
class SetKeywords:
    keywords: Mapping[str, str] = field(default_factory=dict)

    def apply(self, state: DocState) -> DocState:
        pairs = tuple((p, w.strip()) for p, w in self.keywords.items() if w and w.strip())
        return state.with_(keywords=pairs, changed=None)

    def label(self, state: DocState) -> str:
        return "set the keywords"


@dataclass(frozen=True, eq=False)
class Replace:
    """A whole new document (open a file, generate a clip, recover an autosave); ``what`` names
    the change in the history."""
    new: DocState
    what: str = "replace the document"

    def apply(self, state: DocState) -> DocState:
        return self.new

    def label(self, state: DocState) -> str:
        return self.what

