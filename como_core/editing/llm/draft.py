"""The offline interpreter's reading of an instruction, given to the LLM as a draft to correct.

``draft_for`` is the LLM path's one use of the interpreter: ``interpret(...)`` (its public call)
gives a plan; the draft is what that plan changes, read off the grid it produces (the window,
the categories whose cells change in it and their new codes, the parts, the goals), so any
kind of operation the interpreter writes is shown the same way. When the interpreter cannot
read the instruction there is no draft, and the LLM answers alone.

``named_parts`` finds the body parts an instruction names by a small word table, so that the
categories question offers only those parts' categories (a short prompt for a small model).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field

import numpy as np

from ...codebook import Codebook
from ..plan import EditNotUnderstood, EditPlan, Goal
from .schemas import PARTS

log = logging.getLogger("como.llm")


@dataclass(frozen=True)
class Draft:
    window: tuple[int, int]                             # code steps [start, end)
    categories: tuple[int, ...] = ()                    # ids whose codes change in the window
    levels: dict[int, list[int]] = field(default_factory=dict)   # id → new levels in the window
    parts: tuple[str, ...] = ()
    goals: tuple[Goal, ...] = ()


def draft_for(instruction: str, levels: np.ndarray, selection: tuple[int, int] | None,
              codebook: Codebook) -> Draft | None:
    """The interpreter's plan as a draft, or None when it cannot read the instruction."""
    from ..grid.ops import apply_plan
    from ..interpret.interpreter import interpret

    try:
        plan: EditPlan = interpret(instruction, levels, selection, codebook=codebook,
                                   complete=False)
        edited = apply_plan(levels, plan, codebook)
    except (EditNotUnderstood, ValueError):
        return None
    except Exception:   # the draft only helps: whatever breaks it, the LLM answers alone
        log.warning("the offline reading of %r failed; asking the LLM without a draft",
                    instruction[:80], exc_info=True)
        return None
    start, end = plan.window
    if edited.shape != levels.shape:         # steps inserted or cut: no cell-by-cell reading
        return Draft((start, end), parts=plan.parts, goals=plan.goals)
    changed = np.flatnonzero((edited[start:end] != levels[start:end]).any(axis=0))
    return Draft((start, end), tuple(int(c) for c in changed),
                 {int(c): [int(k) for k in edited[start:end, c]] for c in changed},
                 plan.parts, plan.goals)


# words → the body parts they name; a side word ("left", "right") before them picks one side
_PART_WORDS = {
    r"hands?|wrists?|fingers?|palms?": ("hand", "arm"),
    r"arms?|elbows?|shoulders?|forearms?": ("arm", "hand"),
    r"legs?|knees?|thighs?|shins?": ("leg", "foot"),
    r"foot|feet|ankles?|toes?|heels?": ("foot", "leg"),
    r"head|neck|face|chin": ("head",),
    r"torso|back|chest|spine|waist|hips?|trunk|bow|lean|crouch|squat": ("torso",),
    r"walk\w*|run\w*|speed|fast\w*|slow\w*|stop\w*|halt\w*|turn\w*|step\w*|jump\w*|move\w*":
        ("trajectory",),
}
_SIDED = {"hand", "arm", "leg", "foot"}
_MENTION = re.compile(r"\b(?:(left|right|both|either)\s+)?(" + "|".join(_PART_WORDS) + r")\b",
                      re.IGNORECASE)


def named_parts(instruction: str) -> tuple[str, ...]:
    """The body parts (schemas.PARTS names) an instruction names, in a stable order."""
    found: set[str] = set()
    for m in _MENTION.finditer(instruction):
        side, word = (m.group(1) or "").lower(), m.group(2).lower()
        parts = next(p for pattern, p in _PART_WORDS.items()
                     if re.fullmatch(pattern, word, re.IGNORECASE))
        sides = (side,) if side in ("left", "right") else ("left", "right")
        for part in parts:
            found |= {f"{s} {part}" for s in sides} if part in _SIDED else {part}
    return tuple(p for p in PARTS if p in found)
