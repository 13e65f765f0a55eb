"""Where a plan needs pose completion: its cell edits turned into the ``complete_pose``
operation (posebank.py) that the offline interpreter appends. Its ``cells`` are the cells the
edit decided (written by set_codes, shift_levels or scale_range, whether or not the level
changed) on the steps it changed."""

from __future__ import annotations

import numpy as np

from ...codebook import PAPER_CODEBOOK, Codebook
from ..plan import Operation
from .ops import apply_operation
from .posebank import bank_for

CELL_OPS = ("set_codes", "shift_levels", "scale_range")       # operations that decide cells
RESIZING = ("time_stretch", "insert_steps", "delete_steps")   # the interpreter orders these last


def decided_cells(op: Operation, shape: tuple[int, int]) -> np.ndarray:
    """(L, K) bool: the cells a cell operation decides (its categories over its window)."""
    out = np.zeros(shape, dtype=bool)
    a = op.args
    if op.name == "set_codes":
        out[a["start"]:a["start"] + len(a["levels"]), a["category"]] = True
    elif op.name in ("shift_levels", "scale_range"):
        out[a["start"]:a["end"], np.asarray(a["categories"], dtype=np.int64)] = True
    return out


def completion(grid, operations, codebook: Codebook = PAPER_CODEBOOK, parts=None
               ) -> tuple[int, Operation] | None:
    """Where to insert the complete_pose operation into ``operations`` (before the first that
    changes the grid's length) and the operation, or None when the cell edits change nothing or
    there is no pose bank for the codebook. ``parts``: complete only those body parts."""
    if bank_for(codebook) is None:
        return None
    g = codebook.validate_levels(grid)
    decided = np.zeros(g.shape, dtype=bool)
    changed = np.zeros(g.shape, dtype=bool)
    at = len(operations)
    for i, op in enumerate(operations):
        if op.name in RESIZING:
            at = i
            break
        after = apply_operation(g, op.name, op.args, codebook)
        if op.name in CELL_OPS:
            decided |= decided_cells(op, g.shape)
        changed |= after != g
        g = after
    cells = np.argwhere(decided & (decided & changed).any(1, keepdims=True))   # (n, 2)
    if not len(cells):
        return None
    args: dict[str, object] = {"cells": cells.tolist()}
    if parts is not None:
        args["parts"] = [p for p in codebook.body_parts if p in parts]
    return at, Operation("complete_pose", args)
