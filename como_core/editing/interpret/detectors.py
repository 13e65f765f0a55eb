"""Where the source shows an action: detectors over a grid's codes, as a table.

"while waving", "when he kicks", "during the turn": the window is the steps where the source's
own codes show that action. Each row says which codes are true of a step while the action is
going on (all of them: an AND), by the codebook's category names and words, written for the
right side of a sided action (the left side is its mirror through the codebook's mirror map).
A row whose categories the codebook lacks (the turn without trajectory codes) cannot be
detected, and the interpreter says so.

The window of an action is its longest run of such steps, gaps of up to ``GAP`` steps closed (a
wave dips below the shoulder between swings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...codebook import Codebook

GAP = 2                                            # steps a run may pause and still be one


def _bent(up_to: int) -> tuple[str, ...]:
    return tuple(f"bent to almost {d} degrees" for d in range(10, up_to + 1, 10))


@dataclass(frozen=True)
class Sign:
    name: str                      # the action, as the anchors name it (vocabulary.ACTIONS)
    pattern: str                   # the words that name it as a time anchor
    sided: bool
    codes: dict                    # (type, category name) → the words that show it
    part: str = "arm"              # the vocabulary.PARTS part it is done with (a sided one: per side)
    min_run: int = 1               # steps it lasts at least (a walk's arm swing peaks for 1-2)
    rest: str = "source"           # taken away, its part returns to: "source", a step of the
                                   # source without it; "rest", the rest pose (targets.REST:
                                   # a tired or sad take's calm steps still stoop)

    @property
    def gerund(self) -> str:
        return {"raise": "raising", "wave": "waving", "squat": "squatting", "bow": "bowing",
                "run": "running"}.get(self.name, self.name + "ing")


SIGNS: tuple[Sign, ...] = (
    # a hand at or above its shoulder (at rest and in a walk's swing it is well below)
    Sign("raise", r"rais(?:e|es|ed|ing)|lift(?:s|ed|ing)?"
         r"|(?:(?:the|his|her|their|a) )?(?:arms?|hands?) (?:go(?:es)?|comes?|moves?) up"
         r"|(?<=they )(?:go|come|move) up|(?<=it )(?:goes|comes|moves) up", True,   # "when they go up"
         {("relpos_y", "R-hand vs R-shoulder"): ("ignored", "above")}, min_run=3),
    Sign("wave", r"wav(?:e|es|ed|ing)", True,
         {("relpos_y", "R-hand vs R-shoulder"): ("ignored", "above")}, min_run=3),
    Sign("punch", r"punch(?:es|ed|ing)?", True,
         {("relpos_z", "R-hand vs torso"): ("in front of",),
          ("angle", "R-elbow"): ("bent to almost 160 degrees", "bent to almost 170 degrees",
                                 "straight")}),
    Sign("kick", r"kick(?:s|ed|ing)?", True,
         {("ground", "R-foot"): ("ground-ignored",),
          ("relpos_z", "R-foot vs torso"): ("in front of",)}, part="leg"),
    Sign("jump", r"jump(?:s|ed|ing)?|hop(?:s|ped|ping)?|leap(?:s|ed|ing)?", False,
         {("ground", "L-foot"): ("ground-ignored",), ("ground", "R-foot"): ("ground-ignored",)}),
    Sign("squat", r"squat(?:s|ted|ting)?|crouch(?:es|ed|ing)?", False,
         {("angle", "L-knee"): _bent(120), ("angle", "R-knee"): _bent(120)}),
    Sign("clap", r"clap(?:s|ped|ping)?", False,
         {("distance", "L-hand vs R-hand"): ("very close", "slightly close")}),
    Sign("bow", r"bow(?:s|ed|ing)?|lean(?:s|ed|ing)? forwards?", False,
         {("relpos_z", "neck vs pelvis"): ("in front of",)}, part="torso", rest="rest"),
    Sign("turn", r"(?:go(?:es|ing)? )?(?:a)?round (?:the|a) (?:corner|bend)|turn(?:s|ed|ing)?"
         r"(?: (?:the|a) corner| around| round)?|spin(?:s|ning)?", False,
         {("root_turn", "root"): ("turns right fast", "turns right", "turns left",
                                  "turns left fast")}),
    Sign("walk", r"walk(?:s|ed|ing)?|strid(?:e|es|ing)|march(?:es|ing)?", False,
         {("root_forward", "root"): ("moves forward slowly", "moves forward at walking speed",
                                     "moves forward fast")}),
    Sign("run", r"run(?:s|ning)?|jog(?:s|ging)?|sprint(?:s|ing)?", False,
         {("root_forward", "root"): ("moves forward fast", "moves forward at running speed")}),
)
SIGN_BY_NAME = {s.name: s for s in SIGNS}
# the actions a direction names (vocabulary.DIRECTIONS by name): "no bowing" takes a bow away
DIRECTION_SIGNS = {"lean forward": "bow", "raise": "raise"}
# what a slow run's codes show instead: an elderly or tired jog moves forward at walking speed
NEAREST = {"run": "walk"}
# the limb a body part belongs to, for finding which sided action a part does
LIMB = {"hand": "arm", "arm": "arm", "elbow": "arm", "shoulder": "arm", "leg": "leg",
        "foot": "leg", "knee": "leg", "hip": "leg"}


class Undetectable(ValueError):
    """The codebook has no codes that show this action."""


def _category(codebook: Codebook, type_name: str, name: str):
    return next((c for c in codebook.categories if c.type.name == type_name and c.name == name),
                None)


def shows(grid: np.ndarray, sign: Sign, codebook: Codebook, side: str = "R") -> np.ndarray:
    """(L,) bool: the steps whose codes show the action (on ``side`` for a sided one)."""
    g = np.asarray(grid)
    out = np.ones(len(g), dtype=bool)
    for (type_name, name), words in sign.codes.items():
        cat = _category(codebook, type_name, name)
        if cat is None:
            raise Undetectable(f"the codes cannot show {sign.gerund} (no {name} "
                               f"{type_name.replace('_', ' ')} codes)")
        levels = np.array([cat.type.words.index(w) for w in words])
        if side == "L":
            mirror = codebook.categories[int(codebook.mirror_categories[cat.id])]
            levels = codebook.mirror_codes[cat.offset + levels] - mirror.offset
            cat = mirror
        out &= np.isin(g[:, cat.id], levels)
    return sustained(out, sign.min_run)


def sustained(mask: np.ndarray, steps: int) -> np.ndarray:
    """``mask`` without its runs of True shorter than ``steps``."""
    out = np.zeros_like(mask)
    for s, e in runs(mask, gap=0):
        if e - s >= steps:
            out[s:e] = True
    return out


def runs(mask: np.ndarray, gap: int = GAP) -> list[tuple[int, int]]:
    """[start, end) runs of True, gaps of up to ``gap`` False steps closed."""
    idx = np.flatnonzero(mask)
    if not len(idx):
        return []
    out, start, last = [], int(idx[0]), int(idx[0])
    for i in idx[1:]:
        if i - last > gap + 1:
            out.append((start, last + 1))
            start = int(i)
        last = int(i)
    return out + [(start, last + 1)]


def action_steps(grid, sign: Sign, codebook: Codebook, sides=("L", "R")) -> np.ndarray:
    """(L,) bool: the action on any of ``sides`` (sided actions) or at all."""
    if not sign.sided:
        return shows(grid, sign, codebook)
    return np.any([shows(grid, sign, codebook, s) for s in sides], axis=0)


def action_window(grid, sign: Sign, codebook: Codebook, sides=("L", "R")
                  ) -> tuple[int, int] | None:
    """The longest run of steps that show the action, or None when the source never does."""
    found = runs(action_steps(grid, sign, codebook, sides))
    return max(found, key=lambda r: (r[1] - r[0], -r[0])) if found else None


def movement_window(grid, run: tuple[int, int], categories, gap: int = 3,
                    reach: float = 3.0) -> tuple[int, int]:
    """``run`` widened over the movement into and out of it: outwards while the categories'
    codes still change from step to step, through pauses of up to ``gap`` steps (a slow bow
    leaves a bin only every few steps), by at most ``reach`` times the run's length on each side
    (a kick among steps: the legs' codes never rest). Slowing "the bow" slows going down and
    coming up too; the codes that show a bow hold only near its deepest."""
    g = np.asarray(grid)[:, list(categories)]
    if g.shape[1] == 0:
        return run
    changes = np.r_[False, (g[1:] != g[:-1]).any(axis=1)]        # step i differs from i - 1
    s, e = run
    lo, hi = max(0, s - int(reach * (e - s))), min(len(g), e + int(reach * (e - s)))
    while (back := next((k for k in range(s - 1, max(s - 1 - gap, lo) - 1, -1) if changes[k]),
                        None)) is not None and back > lo:
        s = back - 1                                             # the step it changed from
    while (ahead := next((k for k in range(e, min(e + gap, hi)) if changes[k]), None)) is not None:
        e = ahead + 1
    return s, e


def acting_sides(grid, sign: Sign, codebook: Codebook, window=None) -> dict[str, int]:
    """Steps per side (L, R) that show a sided action, within ``window`` if given."""
    s, e = window or (0, len(grid))
    return {side: int(shows(grid, sign, codebook, side)[s:e].sum()) for side in ("L", "R")}
