"""Pose completion: after an edit, make each edited step a pose that real motion has.

An edit writes a few categories (the knee angles, the wrist vs the neck) while the other ~65
codes of the step still describe the old pose, and the decoder follows the majority. So for each
step with edited cells, ``complete_steps`` looks up the **pose bank** (the distinct code steps of
the Bandai clips of the training split, como_core/assets/posebank.npz, about 36k rows) for the row that

1. agrees with all of the step's edited cells (if no row does: with as many of them as any row),
2. of those, is closest in Hamming distance to the step's unedited cells (the rest of the pose as
   it was), plus ``smooth`` times its distance to the previous step's completed companions (so
   that consecutive steps stay alike instead of flickering between near-equal rows),
3. of those, comes first in the bank (rows are stored most frequent first),

and copies that row's codes into the step's **companions**: the categories that share a body part
(codebook ``body_parts``) with an edited category. Edited cells stay exactly as edited, all other
categories as they were. The search is vectorized over the bank: rows and steps are kept as bit
sets of their one-hot codes, so the agreement of a step with every row is one AND and a popcount
(about a millisecond a step).

``complete_pose`` is the grid operation (ops.py's table); completion.py decides where a plan
needs it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...codebook import PAPER_CODEBOOK, Codebook
from ...paths import POSEBANK

BANK_PATH = POSEBANK
SMOOTH = 1.0              # weight of the previous step's companions against the step's own cells


@dataclass(frozen=True)
class PoseBank:
    """Distinct code steps of real motion, most frequent first."""
    rows: np.ndarray          # (N, K) int8 levels
    counts: np.ndarray        # (N,) how often each row occurs in the source split
    categories: tuple[str, ...]   # (K,) the meanings of the columns (codebook category order)
    sizes: np.ndarray         # (K,) levels per category
    source: str = ""          # where the rows come from
    offsets: np.ndarray = field(init=False, repr=False)   # (K,) each category's first code id
    bits: np.ndarray = field(init=False, repr=False)      # (W, N) uint64: the rows as bit sets

    def __post_init__(self):
        offsets = np.concatenate([[0], np.cumsum(self.sizes)[:-1]]).astype(np.int64)
        object.__setattr__(self, "offsets", offsets)                         # (K,) first code
        bits = np.ascontiguousarray(self.code_bits(self.rows).T)             # (W, N) uint64
        object.__setattr__(self, "bits", bits)

    @property
    def num_categories(self) -> int:
        return self.rows.shape[1]

    def fits(self, codebook: Codebook) -> bool:
        """The codebook's first categories are the bank's columns."""
        k = self.num_categories
        return (codebook.num_categories >= k
                and tuple(c.meaning for c in codebook.categories[:k]) == self.categories
                and np.array_equal(codebook.sizes[:k], self.sizes))

    def code_bits(self, levels, mask=None) -> np.ndarray:
        """(..., W) uint64: the one-hot codes of (..., K) levels as bit sets (only the categories
        where ``mask`` is True), so that two steps' agreement is the popcount of an AND."""
        lv = np.asarray(levels, dtype=np.int64)
        width = 64 * (int(self.sizes.sum()) // 64 + 1)                       # a spare last bit
        hot = np.zeros(lv.shape[:-1] + (width,), dtype=bool)
        codes = self.offsets + lv                                            # (..., K) code ids
        keep = np.ones(lv.shape, bool) if mask is None else np.asarray(mask, bool)
        np.put_along_axis(hot, np.where(keep, codes, width - 1), True, axis=-1)
        if mask is not None:
            hot[..., width - 1] = False        # the slot the masked-out categories pointed at
        return np.packbits(hot, axis=-1, bitorder="little").view(np.uint64)


if hasattr(np, "bitwise_count"):
    def _agreement(bits: np.ndarray, code_set: np.ndarray) -> np.ndarray:
        """(N,) how many of a code set's (W,) codes each of (W, N) bank rows has."""
        return np.bitwise_count(bits & code_set[:, None]).sum(0, dtype=np.int16)
else:                                   # numpy < 2.0
    _POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.int64)

    def _agreement(bits: np.ndarray, code_set: np.ndarray) -> np.ndarray:
        both = np.ascontiguousarray((bits & code_set[:, None]).T)              # (N, W)
        return _POPCOUNT[both.view(np.uint8)].sum(-1)


def build_bank(levels, codebook: Codebook = PAPER_CODEBOOK, source: str = "") -> PoseBank:
    """The bank of a (S, K) level array: its distinct rows, most frequent first (then in lexical
    order, so the same levels always give the same bank)."""
    lv = codebook.validate_levels(levels).astype(np.int8)
    rows, counts = np.unique(lv, axis=0, return_counts=True)        # lexical order
    order = np.argsort(-counts, kind="stable")
    return PoseBank(rows[order], counts[order].astype(np.int64),
                    tuple(c.meaning for c in codebook.categories), codebook.sizes.copy(), source)


def save_bank(bank: PoseBank, path: str | Path) -> None:
    np.savez_compressed(path, rows=bank.rows.astype(np.int8),
                        counts=np.minimum(bank.counts, 2**16 - 1).astype(np.uint16),
                        categories=np.array(bank.categories), sizes=bank.sizes.astype(np.int8),
                        source=np.array(bank.source))


def read_bank(path: str | Path) -> PoseBank:
    with np.load(path, allow_pickle=False) as z:
        return PoseBank(z["rows"].astype(np.int8), z["counts"].astype(np.int64),
                        tuple(str(c) for c in z["categories"]), z["sizes"].astype(np.int64),
                        str(z["source"]))


@functools.lru_cache(maxsize=1)
def default_bank() -> PoseBank | None:
    """como_core/assets/posebank.npz, read once; None when the file is missing."""
    return read_bank(BANK_PATH) if BANK_PATH.is_file() else None


def bank_for(codebook: Codebook) -> PoseBank | None:
    """The default bank if it fits the codebook, else None (completion is then not offered)."""
    bank = default_bank()
    return bank if bank is not None and bank.fits(codebook) else None


def companion_mask(edited_mask, codebook: Codebook = PAPER_CODEBOOK, parts=None) -> np.ndarray:
    """(L, K) bool: per step, the categories that share a body part with an edited category of
    that step and are not edited themselves. With ``parts`` (the body parts an instruction
    names), only categories about a named part: raising the right hand may change its distance
    to the left shoulder (refinement moves the right hand, and holds the left arm), but never
    the left hand's own codes (its height against the neck)."""
    edited = np.asarray(edited_mask, dtype=bool)                              # (L, K)
    member = np.array([[p in c.body_parts for p in codebook.body_parts]
                       for c in codebook.categories], dtype=np.int64)        # (K, P)
    touched = (edited.astype(np.int64) @ member) > 0                         # (L, P)
    out = ((touched.astype(np.int64) @ member.T) > 0) & ~edited
    if parts is not None:
        named = set(parts)
        inside = np.array([bool(set(c.body_parts) & named) for c in codebook.categories])
        out &= inside                                                        # (K,) broadcast
    return out


def nearest_row(bank: PoseBank, step, fixed, previous=None, companions=None,
                smooth: float = SMOOTH, companion_weight: float = 1.0) -> int:
    """The bank row for one step (rules 1-3 of the module notes). ``step`` (K,) levels, ``fixed``
    (K,) bool its edited cells, ``companions`` (K,) bool the cells the row will write;
    ``previous`` (K,) the completed step before, if any. Closeness counts the unedited cells
    that stay as 1 each, the companions as ``companion_weight`` (1: all unedited cells alike,
    rule 2; 0: the companions may take any real pose that fits the rest of the body)."""
    fixed = np.asarray(fixed, bool)
    comp = np.zeros_like(fixed) if companions is None else np.asarray(companions, bool)
    agree = _agreement(bank.bits, bank.code_bits(step, fixed))               # (N,)
    cand = np.flatnonzero(agree == agree.max())                              # rule 1
    bits = bank.bits[:, cand]                                                # (W, n)
    if companion_weight == 1:                                                # rule 2
        score = _agreement(bits, bank.code_bits(step, ~fixed)).astype(np.float64)
    else:
        score = _agreement(bits, bank.code_bits(step, ~fixed & ~comp)).astype(np.float64)
        if companion_weight:
            score += companion_weight * _agreement(bits, bank.code_bits(step, comp))
    if previous is not None and smooth:
        score += smooth * _agreement(bits, bank.code_bits(previous, comp))
    return int(cand[np.argmax(score)])                                       # rule 3: first


def complete_steps(grid, edited_mask, bank: PoseBank, codebook: Codebook = PAPER_CODEBOOK,
                   smooth: float = SMOOTH, companion_weight: float = 1.0, parts=None
                   ) -> np.ndarray:
    """The grid with each edited step's companion categories taken from its nearest bank row.

    ``grid`` (L, K) levels, ``edited_mask`` (L, K) bool (True: edited, kept as it is). Only the
    bank's categories (the codebook's first ``bank.num_categories``) take part; a step without
    edited cells among them is left as it is. Pure: the input is not changed.
    """
    g = codebook.validate_levels(grid).copy()
    mask = np.asarray(edited_mask, dtype=bool)
    if mask.shape != g.shape:
        raise ValueError(f"edited_mask has shape {mask.shape}, the grid {g.shape}")
    if not bank.fits(codebook):
        raise ValueError(f"the pose bank's {bank.num_categories} categories are not the "
                         f"codebook's first ones")
    k = bank.num_categories
    fixed = mask[:, :k]                                                      # (L, k)
    companions = companion_mask(mask, codebook, parts)[:, :k]
    done = -2                                                                # last completed
    for t in map(int, np.flatnonzero(fixed.any(1))):
        prev = g[t - 1, :k] if done == t - 1 else None
        row = nearest_row(bank, g[t, :k], fixed[t], prev, companions[t], smooth,
                          companion_weight)
        c = np.flatnonzero(companions[t])
        g[t, c] = bank.rows[row, c]
        done = t
    return g


def complete_pose(grid, cells, codebook: Codebook = PAPER_CODEBOOK, parts=None) -> np.ndarray:
    """The complete_pose operation: complete_steps with the default bank, ``cells`` the edited
    (step, category) pairs, ``parts`` the body parts it may fill in (default: any)."""
    g = codebook.validate_levels(grid)
    bank = bank_for(codebook)
    if bank is None:
        raise ValueError(f"no pose bank for this codebook ({BANK_PATH} is missing or has "
                         f"other categories)")
    c = np.asarray(cells)
    if c.size == 0:
        return g.copy()
    if c.ndim != 2 or c.shape[1] != 2 or not np.issubdtype(c.dtype, np.integer):
        raise ValueError(f"cells must be a list of [step, category] pairs, got {cells!r}")
    if (c < 0).any() or (c[:, 0] >= len(g)).any() or (c[:, 1] >= codebook.num_categories).any():
        raise ValueError(f"a cell is outside the grid's {g.shape[0]} steps x "
                         f"{codebook.num_categories} categories")
    if parts is not None:
        unknown = [p for p in parts if p not in codebook.body_parts]
        if unknown:
            raise ValueError(f"parts: unknown body parts {unknown} (known: "
                             f"{', '.join(codebook.body_parts)})")
        parts = tuple(parts)
    mask = np.zeros(g.shape, dtype=bool)
    mask[c[:, 0], c[:, 1]] = True
    return _completed(g.tobytes(), g.shape, mask.tobytes(), codebook, parts).copy()


@functools.lru_cache(maxsize=4)
def _completed(grid: bytes, shape: tuple, mask: bytes, codebook: Codebook,
               parts: tuple | None = None) -> np.ndarray:
    """complete_steps by value, remembered: the interpreter applies a plan for its summary, and
    apply_plan then applies it again to the same grid."""
    g = np.frombuffer(grid, dtype=np.int64).reshape(shape)
    m = np.frombuffer(mask, dtype=bool).reshape(shape)
    bank = bank_for(codebook)
    assert bank is not None                   # complete_pose checked it before asking
    return complete_steps(g, m, bank, codebook, parts=parts)


def forget_completions() -> None:
    """Drop the remembered complete_steps results (for timing a fresh edit)."""
    _completed.cache_clear()


def write_default_bank(data_dir, path: str | Path = BANK_PATH) -> PoseBank:
    """Build como_core/assets/posebank.npz from the Bandai clips of a dataset cache's training split."""
    from ...dataset_cache import load_split

    split = load_split(data_dir, "train")
    keep = [i for i, r in enumerate(split.clips) if str(r.get("source", "")).startswith("bandai")]
    levels = np.concatenate([split.clip(i)[0] for i in keep])
    bank = build_bank(levels, split.codebook,
                      source=f"distinct code steps of the {len(keep)} Bandai-Namco Research Motion "
                             f"clips ({len(levels)} steps) of the training split (CC BY-NC 4.0)")
    save_bank(bank, path)
    default_bank.cache_clear()
    forget_completions()
    return bank
