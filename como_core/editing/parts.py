"""Which joints an edit may move: the body parts its plan names, and what each part carries.

``EditPlan.parts`` names the parts an instruction is about (skeleton.BODY_PARTS, plus
``TRAJECTORY`` for the root's path and speed). Splicing and refinement hold everything else at
the source's: an edited left arm leaves the legs, the other arm and the walk as they were.
Empty parts mean "not stated" (hand painting, older plans): nothing is held.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from ..skeleton import BODY_PARTS, SMPL22, Skeleton

TRAJECTORY = "trajectory"
ALL_PARTS = BODY_PARTS + (TRAJECTORY,)

# A named part moves the parts it carries: a hand hangs off its arm and an arm ends in its
# hand (the wrist's bone is the forearm), a leg and its foot likewise; a bending torso takes the
# neck and head with it; the root's path is walked by the legs.
CARRIES = {
    "torso": ("head",),
    "left arm": ("left hand",), "left hand": ("left arm",),
    "right arm": ("right hand",), "right hand": ("right arm",),
    "left leg": ("left foot",), "left foot": ("left leg",),
    "right leg": ("right foot",), "right foot": ("right leg",),
    TRAJECTORY: ("left leg", "left foot", "right leg", "right foot"),
}
# the parts whose change sets the pelvis height (a crouch lowers it)
HEIGHT_PARTS = frozenset({"left leg", "right leg", "left foot", "right foot"})


def check_parts(parts: Iterable[str]) -> tuple[str, ...]:
    """The parts as a tuple; an unknown name raises ValueError naming it."""
    out = tuple(parts)
    bad = [p for p in out if p not in ALL_PARTS]
    if bad:
        raise ValueError(f"unknown body part {bad[0]!r} (known: {', '.join(ALL_PARTS)})")
    return out


def moved_parts(parts: Iterable[str]) -> frozenset[str]:
    """The named parts with everything they carry; every part when none is named."""
    named = set(check_parts(parts))
    if not named:
        return frozenset(ALL_PARTS)
    for p in list(named):
        named.update(CARRIES.get(p, ()))
    return frozenset(named)


def merge_parts(held: tuple[str, ...], parts: Iterable[str]) -> tuple[str, ...]:
    """The parts a document's edits named so far after one more edit (unstated: all parts)."""
    parts = check_parts(parts) or ALL_PARTS
    return tuple(p for p in ALL_PARTS if p in set(held) | set(parts))


class Hold:
    """What of the source a splice keeps, for the parts an edit names."""

    def __init__(self, parts: Iterable[str], skeleton: Skeleton = SMPL22):
        moved = moved_parts(parts)
        self.joints = np.asarray([p in moved for p in skeleton.body_part])   # (J,) the edit moves
        self.path = TRAJECTORY not in moved          # the root's path and heading stay the source's
        self.height = not (moved & HEIGHT_PARTS)     # the pelvis height stays the source's
        self.anything = self.path or self.height or not self.joints.all()
