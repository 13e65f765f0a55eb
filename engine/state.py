"""The document's content as one immutable value.

Every change makes a new ``DocState``; undo keeps the old ones. Arrays are frozen (read-only),
so a state can be shared between the history, the re-synthesis worker and the autosave thread
without copies and without anyone changing it under another's feet.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from como_core.formats.rig import SourceRig


def frozen(array, dtype) -> np.ndarray:
    """A read-only copy (or the same array when it already is one of the right dtype)."""
    a = np.asarray(array)
    if a.dtype != dtype or a.flags.writeable:
        a = np.array(a, dtype=dtype)
        a.flags.writeable = False
    return a


@dataclass(frozen=True)
class DocState:
    """What a document holds. ``source`` is the reference motion (canonical, 20 fps) that
    ``base_grid`` was parsed from; ``grid`` is the edited code grid; the motion on screen is the
    source spliced with the decoding of ``grid`` wherever the grid differs from ``base_grid``."""

    source: np.ndarray                  # (T, 22, 3) float32, meters, 20 fps
    base_grid: np.ndarray               # (L0, K) int16, the source's own codes
    grid: np.ndarray                    # (L, K) int16, the codes being edited
    codebook: str = "trajectory"        # codebook_named() name the grids use
    text: str = ""                      # the description (prompt for generation)
    keywords: tuple[tuple[str, str], ...] = ()   # (body part, phrase) pairs for the generator
    origin: str = ""                    # the file the motion came from
    path: str = ""                      # the .como project file, once saved
    # what the instructions applied so far asked beyond codes (plan.py): joint-space goals the
    # refinement realizes at every re-synthesis (steps of ``grid``), and the body parts they
    # named (parts.merge_parts: every part once any change did not say)
    goals: tuple = ()
    parts: tuple[str, ...] = ()
    changed: np.ndarray | None = field(default=None, compare=False)  # (L, K) bool: last edit's cells
    rig: SourceRig | None = field(default=None, compare=False)  # the BVH source's own rig

    def __post_init__(self):
        object.__setattr__(self, "source", frozen(self.source, np.float32))
        object.__setattr__(self, "base_grid", frozen(self.base_grid, np.int16))
        object.__setattr__(self, "grid", frozen(self.grid, np.int16))
        if self.changed is not None:
            object.__setattr__(self, "changed", frozen(self.changed, bool))
        object.__setattr__(self, "keywords", tuple((str(p), str(w)) for p, w in self.keywords))
        object.__setattr__(self, "goals", tuple(self.goals))
        object.__setattr__(self, "parts", tuple(self.parts))

    @property
    def num_steps(self) -> int:
        return int(self.grid.shape[0])

    @property
    def keyword_dict(self) -> dict[str, str]:
        return dict(self.keywords)

    def with_(self, **changes) -> DocState:
        return replace(self, **changes)

    def same_content(self, other: DocState) -> bool:
        """Equal in every saved field (arrays compared by value)."""
        return (np.array_equal(self.source, other.source)
                and np.array_equal(self.base_grid, other.base_grid)
                and np.array_equal(self.grid, other.grid)
                and (self.codebook, self.text, self.keywords, self.origin, self.path, self.goals, self.parts)
                == (other.codebook, other.text, other.keywords, other.origin, other.path, other.goals,
                    other.parts))


def empty_state(codebook: str = "trajectory", num_categories: int = 74) -> DocState:
    """A one-second standing-still placeholder until something is loaded."""
    return DocState(source=np.zeros((20, 22, 3), np.float32),
                    base_grid=np.zeros((5, num_categories), np.int16),
                    grid=np.zeros((5, num_categories), np.int16), codebook=codebook)
