"""Code grid → words per body part: runs of a category, a short summary, offline keywords.

Words come from the codebook's code meanings; "ignored"-type levels (the types' ``ignored``
levels) say nothing and are left out. A part's categories are those whose primary body part it is,
or, for a part that is nobody's primary part (the paper's codebook has no head category), those
that involve it at all.
"""

from __future__ import annotations

import numpy as np

from .codebook import PAPER_CODEBOOK, Codebook
from .units import STEPS_PER_SECOND


def runs(levels: np.ndarray, category_id: int) -> list[tuple[int, int, int]]:
    """Runs of equal levels of one category: (start_step, end_step, level), end exclusive."""
    col = np.asarray(levels)[:, category_id]
    if len(col) == 0:
        return []
    cuts = np.flatnonzero(col[1:] != col[:-1]) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [len(col)]])
    return [(int(s), int(e), int(col[s])) for s, e in zip(starts, ends)]


def part_categories(part: str, codebook: Codebook = PAPER_CODEBOOK) -> tuple[int, ...]:
    """The categories that speak for a body part (primary ones, else any that involve it)."""
    return (codebook.categories_for_part(part, primary_only=True)
            or codebook.categories_for_part(part))


def _ranked(levels: np.ndarray, part: str, codebook: Codebook) -> list[int]:
    """A part's categories with at least one non-ignored step, most changing first."""
    scored = []
    for cid in part_categories(part, codebook):
        col = levels[:, cid]
        said = ~np.isin(col, codebook.categories[cid].type.ignored)
        if said.any():
            changes = int((col[1:] != col[:-1]).sum())
            scored.append((-changes, -len(np.unique(col[said])), cid))
    return [cid for *_, cid in sorted(scored)]


def _said_runs(levels: np.ndarray, cid: int, codebook: Codebook, min_steps: int):
    """Non-ignored runs of at least min_steps steps (all non-ignored runs if none is that long),
    with neighbours of the same level merged."""
    cat = codebook.categories[cid]
    said = [r for r in runs(levels, cid) if not cat.is_ignored(r[2])]
    said = [r for r in said if r[1] - r[0] >= min_steps] or said
    merged: list[tuple[int, int, int]] = []
    for s, e, k in said:
        if merged and merged[-1][2] == k:
            merged[-1] = (merged[-1][0], e, k)
        else:
            merged.append((s, e, k))
    return merged


def summarize(levels: np.ndarray, codebook: Codebook = PAPER_CODEBOOK, fps_steps: float = STEPS_PER_SECOND,
              max_per_part: int = 2, max_runs: int = 5, min_steps: int = 2) -> list[str]:
    """A few lines per body part, the most changing categories first, e.g.
    "left leg: L-knee bent to almost 90 degrees (0.0-1.2 s), straight (1.2-3.0 s)".

    Ignored levels and runs shorter than ``min_steps`` steps are left out (flicker), so the spans
    may leave gaps; at most ``max_runs`` spans per line.
    """
    levels = codebook.validate_levels(levels)
    lines = []
    for part in codebook.body_parts:
        for cid in _ranked(levels, part, codebook)[:max_per_part]:
            cat = codebook.categories[cid]
            said = _said_runs(levels, cid, codebook, min_steps)
            words = [f"{cat.type.words[k]} ({s / fps_steps:.1f}-{e / fps_steps:.1f} s)"
                     for s, e, k in said[:max_runs]]
            if len(said) > max_runs:
                words.append("...")
            lines.append(f"{part}: " + cat.type.template.format(name=cat.name,
                                                                 word=", ".join(words)))
    return lines


def keywords(levels: np.ndarray, codebook: Codebook = PAPER_CODEBOOK) -> dict[str, str]:
    """Body part → one short phrase: the most frequent non-ignored code of the part's most
    varying category ("" where nothing is said, which training treats as a masked keyword)."""
    levels = codebook.validate_levels(levels)
    out = {}
    for part in codebook.body_parts:
        ranked = _ranked(levels, part, codebook)
        if not ranked:
            out[part] = ""
            continue
        cat = codebook.categories[ranked[0]]
        col = levels[:, cat.id]
        counts = np.bincount(col, minlength=cat.size)
        counts[list(cat.type.ignored)] = -1
        out[part] = cat.code_meaning(int(counts.argmax()))
    return out
