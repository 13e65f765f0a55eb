"""What the interpreter does with what it read: the plan's operations for each kind of edit.

Each method of :class:`Edits` turns one kind of request (hold, pattern, shift, target, scale,
mood) into ``Step``s (an operation and the words that label it in the plan's summary). Which
categories a request touches comes from the codebook alone (see ``_roles``): an angle when its
middle joint moves; a distance when both joints move (or one moves relative to a named
reference); a relative position when one joint moves and the other does not, with the sign
flipped when the moving joint is the second of the pair. ``r`` is the clause being read
(interpreter.Reading): its text and what was understood, for messages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...codebook import Category, Codebook
from ..grid.ops import stretched_length
from ..plan import EditNotUnderstood, JointGoal, MeasureGoal, Operation
from . import vocabulary as V
from .describe import span


@dataclass
class Mention:
    part: V.Part
    sides: tuple[str, ...]        # ("L",), ("R",), ("L", "R"); () for midline or unsaid sides
    text: str
    reference: bool               # "to the right shoulder": a point of reference, not moving
    other: bool = False           # "the other hand": its side is read from the source
    one: bool = False             # "a hand", "one arm": either side will do

    @property
    def ambiguous(self) -> bool:
        """A paired part named without a side ("raise the hand")."""
        return self.part.plural is not None and not self.sides

    @property
    def joints(self) -> set[str]:
        sides = self.sides or ("",)
        return {j.format(s=s) for j in self.part.joints for s in sides}

    def body_parts(self) -> list[str]:
        sides = [V.SIDE_NAMES[s] for s in self.sides] or [""]
        return [bp.format(side=s) for bp in self.part.body_parts for s in sides]


@dataclass
class Step:
    op: Operation
    label: str


def _kind(joint: str) -> str:
    """'L_wrist' → 'wrist': a joint's kind without its side."""
    return joint[2:] if joint[:2] in ("L_", "R_") else joint


def _toward(cat: Category, word: str) -> int:
    """+1 if ``word`` lies above the middle of the category type's word order, else -1."""
    return 1 if cat.type.words.index(word) > (cat.size - 1) / 2 else -1


def _roles(codebook: Codebook, type_name: str, moved: set[str], reference: set[str]):
    """(category, role) for the categories of a type that the moving joints change; role -1 when
    the moving joint is the second of an antisymmetric pair (so its level moves the other way)."""
    for c in codebook.categories:
        if c.type.name != type_name:
            continue
        j, flip = c.joints, (-1 if c.type.antisymmetric else 1)
        if len(j) == 3:
            role = int(j[1] in moved)
        elif len(j) == 1:
            role = int(j[0] in moved)
        else:
            a, b = j[0] in moved, j[1] in moved
            if reference:
                role = 1 if a and j[1] in reference else (flip if b and j[0] in reference else 0)
            elif a and b:
                role = 0 if c.type.antisymmetric else 1      # e.g. the distance between the feet
            elif a != b and c.type.antisymmetric:
                role = 1 if a else -1
            else:
                role = 0
        if role:
            yield c, role


def _anchored(c: Category, role: int, word: str) -> bool:
    """An absolute position fits this pair: the other joint is a sensible point to compare with."""
    moving, other = (c.joints[0], c.joints[1]) if role > 0 else (c.joints[1], c.joints[0])
    return _kind(other) in V.ANCHORS.get(word, {}).get(_kind(moving), ())


class Edits:
    """The operation builders, for one codebook."""

    def __init__(self, codebook: Codebook):
        self.codebook = codebook
        self.by_name = {(c.type.name, c.name): c for c in codebook.categories}

    def part_categories(self, body_parts) -> list[int]:
        cats: list[int] = []
        for bp in body_parts:
            cats += self.codebook.categories_for_part(bp)
        return sorted(set(cats))

    def active_sides(self, grid, window, action: V.Action) -> list[str]:
        """The sides whose parts move the most in the window (both if neither moves)."""
        s, e = window
        moves = {}
        for side in ("left", "right"):
            cats = [c for bp in action.body_parts
                    for c in self.codebook.categories_for_part(bp.format(side=side), True)]
            moves[side] = int((np.diff(grid[s:e, cats], axis=0) != 0).sum()) if cats else 0
        top = max(moves.values())
        return [side for side, n in moves.items() if top and n * 2 >= top] or ["left", "right"]

    def locate(self, grid, actions, directions, mentions) -> tuple[int, int]:
        """Where the named action happens: the steps where its codes leave their first value."""
        body_parts = [bp.format(side=side) for a in actions for bp in a.body_parts
                      for side in ("left", "right")]
        body_parts += [bp for m in mentions for bp in m.body_parts()]
        body_parts += [bp for d, _ in directions if d.default_part
                       for p in V.PARTS if p.name == d.default_part for bp in p.body_parts]
        cats = self.part_categories(body_parts)
        if not cats:
            return 0, len(grid)
        differs = np.flatnonzero((grid[:, cats] != grid[0, cats]).any(axis=1))
        if len(differs) == 0:
            return 0, len(grid)
        return max(0, int(differs[0]) - 1), int(differs[-1]) + 1

    def moods(self, grid, window, moods, less: int, goals: list | None = None) -> list[Step]:
        """A mood's effects (moods.Mood) over the window; its "past" effects append
        MeasureGoals to ``goals`` (their steps: the window after the mood's own stretch)."""
        s, e = window
        steps = []
        for mood in moods:
            label = f"{'less ' if less < 0 else ''}{mood.name}"
            for effect in mood.effects:
                kind, args = effect[0], effect[1:]
                if kind == "stretch":
                    steps.append(Step(Operation("time_stretch", {"start": s, "end": e,
                                                                 "factor": args[0] ** less}),
                                      f"{label}: play {span(s, e)} {args[0] ** less:.2g}x as long"))
                    continue
                if kind in ("past", "hold"):
                    stretch = np.prod([x[1] ** less for x in mood.effects if x[0] == "stretch"])
                    after = (s, s + stretched_length(e - s, float(stretch)))
                    if goals is None:
                        continue
                    if kind == "past":
                        goals += [MeasureGoal(c.id, after, _toward(c, args[1]) * less, args[2])
                                  for key in args[0] if (c := self.by_name.get(key)) is not None]
                    elif less > 0:           # a held joint has no "less" (a less proud head is the source's)
                        joint, target, offset, within = args
                        goals.append(JointGoal(joint, target, after, within, offset))
                    continue
                parts, types = args[0], args[1]
                moved = {j for p in V.PARTS if p.name in parts for j in
                         Mention(p, ("L", "R") if p.plural else (), "", False).joints}
                found = [(c, role) for t in types for c, role in
                         _roles(self.codebook, t, moved, set())]
                if kind == "scale":
                    steps.append(Step(Operation("scale_range", {
                        "categories": [c.id for c, _ in found], "start": s, "end": e,
                        "factor": args[2] ** less}), f"{label}: swing {'/'.join(parts)} "
                                                     f"{args[2] ** less:.2g}x as far"))
                else:
                    word, amount = args[2], args[3]
                    steps += self.shifts(found, window, lambda c, role, w=word, a=amount:
                                         _toward(c, w) * role * a * less,
                                         f"{label}: {'/'.join(parts)} towards '{word}'")
        return steps

    def amplify(self, grid, window, actions, mentions, less: int) -> list[Step]:
        """"swing the arms more", "walk with less leg movement": widen or narrow the swings of the
        named parts' (or the action's) angles and distances."""
        body_parts = [bp for m in mentions if not m.ambiguous for bp in m.body_parts()]
        body_parts = body_parts or [bp.format(side=side) for a in actions for bp in a.body_parts
                                    for side in ("left", "right")]
        cats = [c for c in self.part_categories(body_parts)
                if self.codebook.categories[c].type.name in V.AMPLIFIED_TYPES]
        factor = V.AMPLIFY ** less
        who = " and ".join([m.text for m in mentions] or [a.name for a in actions])
        return [Step(Operation("scale_range", {"categories": cats, "start": window[0],
                                               "end": window[1], "factor": factor}),
                     f"{who}: swing {factor:.2g}x as far")] if cats else []

    def shifts(self, found, window, delta_of, label) -> list[Step]:
        """shift_levels operations, one per distinct delta."""
        by_delta: dict[int, list[int]] = {}
        for c, role in found:
            by_delta.setdefault(int(delta_of(c, role)), []).append(c.id)
        return [Step(Operation("shift_levels", {"categories": cats, "start": window[0],
                                                "end": window[1], "delta": d}), label)
                for d, cats in sorted(by_delta.items()) if d]

    def add(self, grid, window, actions, mentions, notes) -> list[Step]:
        """Write each action's code pattern over the window (mirrored for the left side)."""
        s, e = window
        n = e - s
        steps = []
        for a in actions:
            sides = sorted({side for m in mentions for side in m.sides}) if a.sided else ["R"]
            if not sides:
                sides = ["R"]
                notes.append(f"{a.name}: no side named, the right one is used")
            for side in sides:
                for (type_name, name), words in a.codes.items():
                    cat = self.by_name[(type_name, name)]
                    levels = [cat.type.words.index(w) for w in words]
                    if side == "L":
                        cat, levels = self.mirrored(cat, levels)
                    if a.mode == "cycle":
                        seq = [levels[i % len(levels)] for i in range(n)]
                    else:
                        seq = [levels[i * len(levels) // n] for i in range(n)]
                    if (grid[s:e, cat.id] != seq).any():
                        steps.append(Step(Operation("set_codes", {"category": cat.id, "start": s,
                                                                  "levels": seq}),
                                          f"{a.name} ({V.SIDE_NAMES[side] if a.sided else 'both'})"))
        return steps

    def mirrored(self, cat: Category, levels: list[int]) -> tuple[Category, list[int]]:
        codes = self.codebook.mirror_codes[cat.offset + np.asarray(levels)]
        mirror = self.codebook.categories[int(self.codebook.mirror_categories[cat.id])]
        return mirror, [int(k) for k in codes - mirror.offset]

    def modify(self, r, grid, window, directions, mentions, comparative, strength, less
               ) -> list[Step]:
        """Body-part modification: shift (comparative) or set towards a target (absolute)."""
        moving = [m for m in mentions if not m.reference]
        reference = {j for m in mentions if m.reference for j in m.joints}
        self.check_conflicts(r, directions)
        s, e = window
        steps: list[Step] = []
        untouched: list[EditNotUnderstood] = []
        for d, _ in directions:
            parts = moving or [Mention(p, (), p.name, False) for p in V.PARTS
                               if p.name == d.default_part]
            if not parts:
                raise EditNotUnderstood(f"{r.text!r}: understood {', '.join(r.understood)}; "
                                        f"missing which body part to {d.name} (e.g. the knees, "
                                        f"the left elbow, both hands)")
            vague = next((m for m in parts if m.ambiguous), None)
            if vague:
                raise EditNotUnderstood(f"{r.text!r}: which {vague.part.name}? say left, right "
                                        f"or both")
            moved = {j for m in parts for j in m.joints}
            who = " and ".join(m.text for m in parts)
            label = f"{d.name} {who}" + (" (less)" if less < 0 else " (more)" if comparative else "")
            touched = []
            for type_name, word in d.moves:
                found = list(_roles(self.codebook, type_name, moved, reference))
                if comparative:
                    amount = V.SHIFT_AMOUNTS.get(type_name, V.SHIFT_AMOUNTS[None])[strength]
                    steps += self.shifts(found, window, lambda c, role, w=word, a=amount:
                                         _toward(c, w) * role * a * less, label)
                    touched += found
                    continue
                for c, role in found:
                    if c.type.antisymmetric and not reference and not _anchored(c, role, word):
                        continue
                    touched.append((c, role))
                    limbs = {m.part.name for m in parts}
                    table = next((t for (p, key), t in V.PART_TARGETS.items()
                                  if key == (type_name, word) and limbs <= set(p)),
                                 V.TARGETS.get((type_name, word), {}))
                    target = c.type.words.index(table.get(strength, word))
                    if role < 0:
                        target = c.size - 1 - target
                    cur = grid[s:e, c.id]
                    sign = _toward(c, word) * role
                    new = np.maximum(cur, target) if sign > 0 else np.minimum(cur, target)
                    if (new != cur).any():
                        steps.append(Step(Operation("set_codes", {"category": c.id, "start": s,
                                                                  "levels": new.tolist()}), label))
            if not touched:
                untouched.append(EditNotUnderstood(
                    f"{r.text!r}: the codebook has no codes to {d.name} {who}"
                    + (" without a second part or a reference (e.g. 'both feet', 'closer to the "
                       "right shoulder')" if d.moves[0][0] == "distance" else "")))
        # "stretch the hand higher": a direction the part has no codes for is the other's manner
        if untouched and len(untouched) == len(directions):
            raise untouched[0]
        return steps

    @staticmethod
    def check_conflicts(r, directions) -> None:
        words: dict[str, tuple[str, str]] = {}
        for d, _ in directions:
            for type_name, word in d.moves:
                other = words.setdefault(type_name, (word, d.name))
                if other[0] != word:
                    raise EditNotUnderstood(f"{r.text!r}: '{other[1]}' and '{d.name}' pull the "
                                            f"same codes in opposite directions")
