"""Edits in words: which steps, which categories, from which codes to which (codebook meanings).

Used for a plan's summary (one line per operation) and for the CLI's detailed listing. Nothing
here decides anything; it compares a grid before and after an operation.
"""

from __future__ import annotations

import numpy as np

from ...codebook import PAPER_CODEBOOK, Codebook
from ...units import STEPS_PER_SECOND


def span(start: int, end: int) -> str:
    """'steps 10-15 (2.0-3.0 s)' for the window [start, end)."""
    return (f"steps {start}-{end} ({start / STEPS_PER_SECOND:.1f}-"
            f"{end / STEPS_PER_SECOND:.1f} s)")


def level_words(codebook: Codebook, category: int, levels, limit: int = 3) -> str:
    """The distinct levels of a category in order of appearance, as the codebook's words."""
    seen = list(dict.fromkeys(int(k) for k in np.asarray(levels).reshape(-1)))
    words = [codebook.categories[category].type.words[k] for k in seen[:limit]]
    return ", ".join(words) + (", ..." if len(seen) > limit else "")


def category_changes(before: np.ndarray, after: np.ndarray,
                     codebook: Codebook = PAPER_CODEBOOK) -> list[str]:
    """One line per changed category of two same-length grids:
    'L-knee bend angle, steps 0-6 (0.0-1.2 s): straight, bent to almost 170 degrees → bent to
    almost 90 degrees'."""
    changed = before != after                                      # (L, K)
    lines = []
    for cid in map(int, np.flatnonzero(changed.any(axis=0))):
        steps = np.flatnonzero(changed[:, cid])
        s, e = int(steps[0]), int(steps[-1]) + 1
        lines.append(f"{codebook.categories[cid].meaning}, {span(s, e)}: "
                     f"{level_words(codebook, cid, before[steps, cid])} → "
                     f"{level_words(codebook, cid, after[steps, cid])}")
    return lines


def describe_change(before: np.ndarray, after: np.ndarray, codebook: Codebook = PAPER_CODEBOOK,
                    max_categories: int = 3) -> str:
    """A short account of what an operation changed."""
    if len(before) != len(after):
        return (f"the clip goes from {len(before)} to {len(after)} steps "
                f"({len(before) / STEPS_PER_SECOND:.1f} s → {len(after) / STEPS_PER_SECOND:.1f} s)")
    lines = category_changes(before, after, codebook)
    if not lines:
        return "no code changes (already so)"
    cells = int((before != after).sum())
    more = len(lines) - max_categories
    shown = "; ".join(lines[:max_categories]) + (f"; and {more} more categories" if more > 0 else "")
    cats = f"{len(lines)} categor{'y' if len(lines) == 1 else 'ies'}"
    return f"{cells} cell{'' if cells == 1 else 's'} in {cats}: {shown}"
