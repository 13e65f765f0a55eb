"""Compositional training grids in code space, and the content × keyword pairs held out of them.

A composite takes a base clip (a walk) and gives the categories of one body part's limb (the left
arm and hand) the codes of a donor clip that shows a keyword state there (a raise, whose left hand
is above the head): the donor's steps from the first to the last that show the state, played
back and forth to the base clip's length. The trajectory categories stay the base clip's, so a
walk keeps travelling. The composite's keyword for that part is a phrasing of the state, so the
generator learns to put a named state onto any action, including combinations the data never
shows.

``HELD_OUT_PAIRS`` (content label × state) never occur together in the training data (no clip
of the content shows the state, checked by ``tests/test_keyword_states.py``) and are never
composed either, with their mirror images: `como eval keywords` measures adherence on them, so a
pass there is generalization, not recall. They were chosen before the generator was trained.
"""

from __future__ import annotations

import numpy as np

from ..keyword_states import STATE_BY_KEY, STATES, mirror_state, shares, step_mask, swap_categories
from ..mirroring import mirror_text
from .dataset import DatasetSplit
from .texts import bare_label

# (content label, state key); each also holds out its mirror image (see held_out)
HELD_OUT_PAIRS: tuple[tuple[str, str], ...] = (
    ("walk", "left-hand-raised"),
    ("walk-turn-left", "lean-forward"),
    ("raise-up-left-hand", "knees-bent"),
)


def held_out() -> frozenset[tuple[str, str]]:
    """HELD_OUT_PAIRS and their mirror images (("walk", "right-hand-raised"), ...)."""
    pairs = set(HELD_OUT_PAIRS)
    pairs |= {(mirror_text(c), mirror_state(k)) for c, k in HELD_OUT_PAIRS}
    return frozenset(pairs)


def ping_pong(indices: np.ndarray, length: int) -> np.ndarray:
    """``length`` entries of indices played forward, backward, forward, ... (no repeated ends)."""
    if len(indices) == 1:
        return np.repeat(indices, length)
    cycle = np.concatenate([indices, indices[-2:0:-1]])
    return np.resize(cycle, length)


class Composer:
    """Donor clips per state over a split, and composites of its clips."""

    def __init__(self, split: DatasetSplit):
        self.split = split
        self.contents = [bare_label(c["content"]) for c in split.clips]
        self.shares = np.stack([shares(split.clip(i)[0], split.codebook)
                                for i in range(len(split))]) if len(split) else np.zeros((0, len(STATES)))
        mins = np.array([s.min_share for s in STATES])
        self.has = self.shares >= mins                                   # (C, S)
        self.donors = [np.flatnonzero(self.has[:, k]) for k in range(len(STATES))]
        self.excluded = held_out()
        self._swap = [swap_categories(s, split.codebook) for s in STATES]

    def allowed(self, content: str, key: str) -> bool:
        return (content, key) not in self.excluded

    def compose(self, base: int, levels: np.ndarray, rng: np.random.Generator):
        """(levels with one state's limb from a donor, the state's key), or (levels, None) when no
        state may be composed onto this clip."""
        content = self.contents[base]
        options = [k for k, s in enumerate(STATES) if len(self.donors[k])
                   and not self.has[base, k] and self.allowed(content, s.key)]
        if not options:
            return levels, None
        k = options[int(rng.integers(len(options)))]
        state = STATES[k]
        donor = int(self.donors[k][int(rng.integers(len(self.donors[k])))])
        donor_levels = self.split.clip(donor)[0]
        shows = np.flatnonzero(step_mask(donor_levels, state, self.split.codebook))
        span = np.arange(shows[0], shows[-1] + 1)
        rows = ping_pong(span, len(levels))
        out = levels.copy()
        cats = self._swap[k]
        out[:, cats] = donor_levels[rows][:, cats]
        return out, state.key


def state_phrase(key: str, rng: np.random.Generator) -> str:
    phrasings = STATE_BY_KEY[key].phrasings
    return phrasings[int(rng.integers(len(phrasings)))]
