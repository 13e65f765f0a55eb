"""Edit operations on code grids: pure functions over (L, K) integer level grids.

Every operation takes the grid first, returns a new grid and never changes its input; windows are
code steps [start, end) (5 steps per second). Levels are checked against the codebook on the way
in, and every result holds only valid codes per category. The GUI, the CLI, the offline
interpreter and the LLM protocol all edit through these functions, by name, via ``apply_plan``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...codebook import PAPER_CODEBOOK, Codebook
from ..plan import EditPlan
from .posebank import complete_pose


def _grid(grid, codebook: Codebook) -> np.ndarray:
    """A validated int64 copy of a (L, K) grid (copied here so that no operation can ever write
    into its caller's array, whatever validate_levels returns)."""
    g = codebook.validate_levels(grid)
    if g.ndim != 2 or len(g) == 0:
        raise ValueError(f"a grid must have shape (L >= 1, {codebook.num_categories}), "
                         f"got {g.shape}")
    return g.copy()


def _int(value, what: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{what} must be an integer step, got {value!r}")
    return int(value)


def _window(grid: np.ndarray, start, end) -> tuple[int, int]:
    start, end = _int(start, "start"), _int(end, "end")
    if not 0 <= start < end <= len(grid):
        raise ValueError(f"window [{start}, {end}) is not inside the grid's {len(grid)} steps")
    return start, end


def _categories(categories, codebook: Codebook) -> np.ndarray:
    cats = np.atleast_1d(np.asarray(categories))
    if cats.ndim != 1 or len(cats) == 0 or not np.issubdtype(cats.dtype, np.integer):
        raise ValueError(f"categories must be a non-empty list of ids, got {categories!r}")
    bad = cats[(cats < 0) | (cats >= codebook.num_categories)]
    if len(bad):
        raise ValueError(f"category {int(bad[0])} does not exist "
                         f"(ids 0..{codebook.num_categories - 1})")
    return cats.astype(np.int64)


def set_codes(grid, category: int, start: int, levels: Sequence[int],
              codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Write one category's levels over steps [start, start + len(levels))."""
    g = _grid(grid, codebook)
    cat = int(_categories([category], codebook)[0])
    lv = np.atleast_1d(np.asarray(levels))
    if lv.ndim != 1 or len(lv) == 0 or not np.issubdtype(lv.dtype, np.integer):
        raise ValueError(f"levels must be a non-empty list of integers, got {levels!r}")
    start, end = _window(g, start, _int(start, "start") + len(lv))
    c = codebook.categories[cat]
    if lv.min() < 0 or lv.max() >= c.size:
        raise ValueError(f"category {cat} ({c.meaning}) has levels 0..{c.size - 1}, "
                         f"got {lv.tolist()}")
    g[start:end, cat] = lv
    return g


def shift_levels(grid, categories: Sequence[int], start: int, end: int, delta,
                 codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Add ``delta`` (one int, or one per category) to levels over a window, clamped per category.

    A level's direction is its category type's word order (angle: bent ... straight; distance:
    very close ... very wide; positions: below/ignored/above), so callers pick the sign from the
    codebook's words, not from category names.
    """
    g = _grid(grid, codebook)
    cats = _categories(categories, codebook)
    start, end = _window(g, start, end)
    d = np.broadcast_to(np.asarray(delta), cats.shape)
    if not np.issubdtype(d.dtype, np.integer):
        raise ValueError(f"delta must be integers, got {delta!r}")
    g[start:end, cats] = np.clip(g[start:end, cats] + d, 0, codebook.sizes[cats] - 1)
    return g


def scale_range(grid, categories: Sequence[int], start: int, end: int, factor: float,
                codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Widen (factor > 1) or narrow (< 1) how far each category swings about its window median."""
    g = _grid(grid, codebook)
    cats = _categories(categories, codebook)
    start, end = _window(g, start, end)
    if not (np.isfinite(factor) and factor >= 0):
        raise ValueError(f"factor must be a finite number >= 0, got {factor!r}")
    block = g[start:end, cats].astype(np.float64)                  # (n, C)
    centre = np.median(block, axis=0)                               # (C,)
    scaled = np.floor(centre + factor * (block - centre) + 0.5)
    g[start:end, cats] = np.clip(scaled, 0, codebook.sizes[cats] - 1).astype(np.int64)
    return g


def stretched_length(steps: int, factor: float) -> int:
    """Steps a window of ``steps`` takes after time_stretch by ``factor`` (at least 1)."""
    return max(1, int(np.floor(steps * factor + 0.5)))


def level_values(t) -> np.ndarray:
    """(levels,) a typical measurement per level of a threshold type: the middle of its interval,
    half the neighbouring interval's width past the last cut at the open ends (a forward speed's
    levels: -0.6, 0, 0.6, 1.35, 2.1, 2.7 m/s; runs in the data have a median of 2.69)."""
    cuts = np.asarray(t.cuts, dtype=np.float64)
    inner = (cuts[:-1] + cuts[1:]) / 2
    edge = (cuts[-1] - cuts[0]) / 2 if len(cuts) > 1 else max(abs(cuts[0]), 1.0)
    first = cuts[0] - (cuts[1] - cuts[0] if len(cuts) > 1 else edge) / 2
    last = cuts[-1] + (cuts[-1] - cuts[-2] if len(cuts) > 1 else edge) / 2
    return np.concatenate([[first], inner, [last]])


def _per_second(codebook: Codebook):
    """The category groups whose measure is a rate (speeds, turn rate): they scale with time."""
    from ...posecodes import MEASURES

    return [g for g in codebook.groups if MEASURES[g.type.measure].temporal]


def time_stretch(grid, start: int, end: int, factor: float,
                 codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Play a window ``factor`` times as long (2 = half speed), by nearest-step resampling.

    The grid's length changes by the window's change; the steps after it shift. Codes of rates
    (the trajectory's speeds and turn rate) are divided by the factor through their levels'
    typical values (level_values), so a run played twice as long travels at walking speed
    instead of skating at running speed. Without rate codes, stretching by f >= 1 and then by
    1/f gives the grid back exactly.
    """
    g = _grid(grid, codebook)
    start, end = _window(g, start, end)
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"factor must be a finite number > 0, got {factor!r}")
    n = end - start
    m = stretched_length(n, factor)
    src = start + np.minimum(((np.arange(m) + 0.5) * n / m).astype(np.int64), n - 1)  # (m,)
    window = g[src]
    for group in _per_second(codebook):
        values = level_values(group.type)[window[:, group.columns]] / factor
        window[:, group.columns] = group.type.quantize(values)
    return np.concatenate([g[:start], window, g[end:]])


def insert_steps(grid, start: int, steps, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Insert steps before step ``start``: a (n, K) block, or a count n that holds the step
    before (the first step when inserting at 0)."""
    g = _grid(grid, codebook)
    start = _int(start, "start")
    if not 0 <= start <= len(g):
        raise ValueError(f"cannot insert at step {start} of a {len(g)}-step grid")
    if isinstance(steps, (int, np.integer)) and not isinstance(steps, (bool, np.bool_)):
        if steps < 1:
            raise ValueError(f"insert at least one step, got {steps}")
        block = np.repeat(g[max(start - 1, 0)][None], int(steps), axis=0)
    else:
        block = _grid(steps, codebook)
    return np.concatenate([g[:start], block, g[start:]])


def delete_steps(grid, start: int, end: int, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Remove steps [start, end); at least one step must remain."""
    g = _grid(grid, codebook)
    start, end = _window(g, start, end)
    if end - start == len(g):
        raise ValueError("cannot delete every step of the grid")
    return np.concatenate([g[:start], g[end:]])


def copy_steps(grid, start: int, end: int, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """A (end - start, K) copy of a window, for paste_steps or insert_steps."""
    g = _grid(grid, codebook)
    start, end = _window(g, start, end)
    return g[start:end].copy()


def paste_steps(grid, start: int, steps, categories: Sequence[int] | None = None,
                codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Overwrite steps from ``start`` with a copied block (only ``categories`` if given)."""
    g = _grid(grid, codebook)
    block = _grid(steps, codebook)
    start, end = _window(g, start, _int(start, "start") + len(block))
    cats = (np.arange(codebook.num_categories) if categories is None
            else _categories(categories, codebook))
    g[start:end, cats] = block[:, cats]
    return g


def mirror_window(grid, start: int, end: int, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Swap left and right over a window (the codebook's mirror map of categories and codes)."""
    g = _grid(grid, codebook)
    start, end = _window(g, start, end)
    g[start:end] = codebook.mirror_levels(g[start:end])
    return g


# The operations a plan may name; each maps (grid, **args, codebook) → a new grid.
# complete_pose (complete.py): the edited steps' companion codes from the nearest real pose.
OPERATIONS = {f.__name__: f for f in (set_codes, shift_levels, scale_range, time_stretch,
                                      insert_steps, delete_steps, paste_steps, mirror_window,
                                      complete_pose)}


def apply_operation(grid, name: str, args: dict, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """Run one operation by name; a bad name or argument raises ValueError saying which."""
    func = OPERATIONS.get(name)
    if func is None:
        raise ValueError(f"unknown edit operation {name!r} (known: {', '.join(OPERATIONS)})")
    try:
        return func(grid, **args, codebook=codebook)
    except TypeError as exc:  # missing or unexpected keyword arguments
        raise ValueError(f"{name}: bad arguments {sorted(args)} ({exc})") from None


def apply_plan(grid, plan: EditPlan, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """The grid after all of a plan's operations, in order; the input grid is left unchanged."""
    g = _grid(grid, codebook)
    for k, op in enumerate(plan.operations):
        try:
            g = apply_operation(g, op.name, op.args, codebook)
        except ValueError as exc:
            raise ValueError(f"operation {k + 1} ({op.name}): {exc}") from None
    return codebook.validate_levels(g)
