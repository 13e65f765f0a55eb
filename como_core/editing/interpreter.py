"""The offline interpreter: an instruction (+ the grid, + an optional step selection) → EditPlan.

No network, no model: the instruction is read against the tables of vocabulary.py and timing.py,
and every decision about codes goes through the codebook (types, joints, words, mirror map).

Reading one clause (clauses are split at ";", "then", and "and" before a verb):
1. time phrases → a step window (the user's selection, when given, replaces it);
2. body-part mentions → moving joints (sides: left/right/both; "to/above the X" marks a reference);
3. what to do, in this order of precedence:
   - whole steps: mirror a window left/right, pause (insert held steps), cut a window out;
   - remove an action ("stop waving halfway"): hold its parts' codes from the window's first step;
   - speed ("bend down slower"): time-stretch the window; the other words only locate it;
   - style or mood ("more energetic"): widen or narrow code swings, shift, stretch (MOODS);
   - more or less of a movement ("swing the arms more"): widen or narrow the parts' swings;
   - add an action ("wave the right hand at the end"): write its code pattern over the window;
   - body-part modification ("bend the left elbow more", "keep both knees deeply bent"):
     comparatives shift levels; absolute states set every step at least as far as a target.
Which categories each kind of edit touches, and how, is intents.py's part.

Anything it cannot map raises EditNotUnderstood with what it understood and what it did not, and
nothing changes. What it cannot do at all is listed in docs/EDITING.md.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field

import numpy as np

from ..codebook import PAPER_CODEBOOK, Codebook
from . import vocabulary as V
from .complete import completion
from .describe import STEPS_PER_SECOND, describe_change, span
from .intents import Edits, Mention, Step
from .ops import apply_operation
from .plan import EditNotUnderstood, EditPlan, Operation
from .timing import TIME_PHRASES, TimeError, resolve


@functools.cache
def _regex(pattern: str) -> re.Pattern:
    return re.compile(rf"\b(?:{pattern})\b")


@dataclass
class Reading:
    """One clause, and which of its characters the tables have explained so far."""
    text: str
    used: list[tuple[int, int]] = field(default_factory=list)
    understood: list[str] = field(default_factory=list)

    def find(self, pattern: str, what: str | None = None) -> list[re.Match]:
        """Matches that overlap nothing explained yet; they become explained."""
        found = []
        for m in _regex(pattern).finditer(self.text):
            if m.end() > m.start() and not any(m.start() < e and s < m.end() for s, e in self.used):
                self.used.append(m.span())
                found.append(m)
                if what:
                    self.understood.append(f"'{m[0]}' ({what})")
        return found

    def leftover(self) -> list[str]:
        mask = np.ones(len(self.text), dtype=bool)
        for s, e in self.used:
            mask[s:e] = False
        rest = "".join(c if keep else " " for c, keep in zip(self.text, mask))
        return [w for w in rest.split() if w not in V.STOPWORDS and not re.fullmatch(r"[\d.]+", w)]


class Interpreter:
    """Reads instructions against one codebook."""

    def __init__(self, codebook: Codebook = PAPER_CODEBOOK):
        self.codebook = codebook
        self.edits = Edits(codebook)
        self.verbs = V.CLAUSE_VERBS

    # -- the whole instruction ----------------------------------------------------------------

    def interpret(self, instruction: str, grid, selection: tuple[int, int] | None = None,
                  complete: bool = True) -> EditPlan:
        grid = self.codebook.validate_levels(grid)
        L = len(grid)
        if selection is not None:
            s, e = int(selection[0]), int(selection[1])
            if not 0 <= s < e <= L:
                raise EditNotUnderstood(f"the selection [{s}, {e}) is not inside the clip's "
                                        f"{L} steps")
            selection = (s, e)
        clauses = self.split(instruction)
        if not clauses:
            raise EditNotUnderstood("the instruction is empty; try e.g. 'raise the left hand "
                                    "at the end'")
        steps, understood, notes, windows = [], [], [], []
        for text in clauses:
            r = Reading(text)
            clause_steps, window, clause_notes = self.clause(r, grid, selection)
            steps += clause_steps
            windows.append(window)
            understood += r.understood
            notes += clause_notes
            if r.leftover():
                notes.append("ignored: " + ", ".join(f"'{w}'" for w in r.leftover()))
        steps = self.ordered(steps)
        if complete and (found := completion(grid, [s.op for s in steps], self.codebook)):
            steps.insert(found[0], Step(found[1], "complete the pose from the pose bank "
                                                  "(companion codes of the edited body parts)"))
        window = (min(w[0] for w in windows), max(w[1] for w in windows))
        summary = ["understood: " + ", ".join(understood)]
        before = grid
        for step in steps:
            after = apply_operation(before, step.op.name, step.op.args, self.codebook)
            summary.append(f"{step.label}: {describe_change(before, after, self.codebook)}")
            before = after
        if not steps:
            notes.append("nothing to change: the codes already say so")
        summary += [f"note: {n}" for n in notes]
        return EditPlan(instruction, window, tuple(s.op for s in steps), tuple(summary))

    def split(self, instruction: str) -> list[str]:
        text = instruction.lower().replace("’", "'").replace("'", " ")
        text = re.sub(r"\.(?!\d)", " ; ", text)             # sentence ends; keep 1.5
        text = re.sub(r"[^a-z0-9.;, ]+", " ", text)
        parts = re.split(rf"\s*(?:;|,?\s*\b(?:and )?then\b|,?\s*\band\b(?=\s+(?:{self.verbs})\b)"
                         rf"|,(?=\s*(?:{self.verbs})\b))\s*", text)
        return [" ".join(p.replace(",", " ").split()) for p in parts if p and p.strip(" ,")]

    @staticmethod
    def ordered(steps: list[Step]) -> list[Step]:
        """Operations that change the length last (stretches one per window, factors multiplied),
        the latest window first, so that none moves the steps another operation names."""
        rest = [s for s in steps if s.op.name not in ("time_stretch", "insert_steps",
                                                       "delete_steps")]
        resize = [s for s in steps if s.op.name in ("insert_steps", "delete_steps")]
        merged: dict[tuple[int, int], Step] = {}
        for s in steps:
            if s.op.name == "time_stretch":
                key = (s.op.args["start"], s.op.args["end"])
                if key in merged:
                    f = merged[key].op.args["factor"] * s.op.args["factor"]
                    s = Step(Operation("time_stretch", dict(s.op.args, factor=f)),
                             f"{merged[key].label}; {s.label} (together {f:.2g}x as long)")
                merged[key] = s
        return rest + sorted([*merged.values(), *resize], key=lambda s: -s.op.args["start"])

    # -- one clause -----------------------------------------------------------------------------

    def clause(self, r: Reading, grid: np.ndarray, selection) -> tuple[list[Step], tuple, list]:
        L = len(grid)
        whens = [rule(m, L) for pattern, rule in TIME_PHRASES for m in r.find(pattern, "time")]
        try:
            said = resolve(whens, L)
        except TimeError as exc:
            raise EditNotUnderstood(f"{r.text!r}: {exc}") from None
        mirror = bool(r.find(V.MIRROR, "mirror"))
        pause = bool(r.find(V.PAUSE, "pause"))
        cut = bool(r.find(V.CUT, "cut"))
        mentions = self.mentions(r)
        speed = self.speed(r)
        moods = [mood for mood in V.MOODS if r.find(mood.pattern, f"mood: {mood.name}")]
        actions = [a for a in V.ACTIONS if r.find(a.pattern, f"action: {a.name}")]
        remove = bool(r.find(V.REMOVE, "remove"))
        r.find(V.KEEP, "keep")             # "keep" says nothing more than the edit itself: understood
        strength = next((name for name, pat in V.STRENGTHS if r.find(pat, f"strength: {name}")),
                        "normal")
        markers = [V.COMPARATIVE_MARKERS[m[0]]
                   for m in r.find("|".join(V.COMPARATIVE_MARKERS), "comparative")]
        directions = self.directions(r)
        unsupported = [reason for pat, reason in V.UNSUPPORTED if r.find(pat)]
        if selection is not None:
            r.understood.append(f"selection {span(*selection)}")
        window = selection or said or (0, L)
        less = -1 if -1 in markers else 1
        notes = [f"not done: {reason}" for reason in unsupported]

        timed = selection is not None or said is not None
        if mirror:
            steps = [Step(Operation("mirror_window", {"start": window[0], "end": window[1]}),
                          f"mirror {span(*window)} left/right")]
        elif pause:
            n = (window[1] - window[0] if any(w.duration for w in whens) and selection is None
                 else round(V.PAUSE_SECONDS * STEPS_PER_SECOND))
            steps = [Step(Operation("insert_steps", {"start": window[0], "steps": n}),
                          f"pause {n} steps at step {window[0]}")]
        elif (cut or remove) and timed and not (actions or mentions):
            if window == (0, L):
                raise EditNotUnderstood(f"{r.text!r}: cutting every step would leave nothing")
            steps = [Step(Operation("delete_steps", {"start": window[0], "end": window[1]}),
                          f"cut {span(*window)}")]
        elif remove and (actions or mentions):
            steps = self.edits.remove(r, grid, window, actions, mentions)
        elif speed is not None:
            if selection is None and said is None:
                window = self.edits.locate(grid, actions, directions, mentions)
            steps = [Step(Operation("time_stretch", {"start": window[0], "end": window[1],
                                                     "factor": speed}),
                          f"play {span(*window)} {speed:.2g}x as long")]
            steps += self.edits.moods(grid, window, moods, less)
        elif moods:
            steps = self.edits.moods(grid, window, moods, less)
        elif markers and (actions or mentions) and not directions:
            steps = self.edits.amplify(grid, window, actions, mentions, less)
        elif any(a.codes for a in actions):
            steps = self.edits.add(grid, window, [a for a in actions if a.codes], mentions, notes)
        elif directions:
            comparative = bool(markers) or any(kind == "comparative" for _, kind in directions)
            steps = self.edits.modify(r, grid, window, directions, mentions, comparative,
                                strength, less)
        else:
            raise self.not_understood(r, unsupported, mentions)
        return steps, window, notes

    def not_understood(self, r: Reading, unsupported: list[str], mentions) -> EditNotUnderstood:
        said = ", ".join(r.understood) or "nothing"
        rest = " ".join(r.leftover())
        why = ("; " + "; ".join(unsupported)) if unsupported else ""
        missing = ("what to do with it (try raise, lower, bend, straighten, spread, wave, "
                   "stop ..., slower, faster)" if mentions or r.understood
                   else "a body part, a movement or a speed I know")
        return EditNotUnderstood(f"{r.text!r}: understood {said}; missing {missing}"
                                 + (f"; not understood: '{rest}'" if rest else "") + why)

    # -- the readers --------------------------------------------------------------------------

    def mentions(self, r: Reading) -> list[Mention]:
        found = []
        for part in V.PARTS:
            forms = f"(?P<pl>{part.plural})|(?P<sg>{part.singular})" if part.plural else \
                f"(?P<sg>{part.singular})"
            pattern = rf"(?:(?P<s1>left|right|both)(?: and (?P<s2>left|right))? )?" \
                      rf"(?:(?:the|his|her|their) )?(?:{forms})"
            for m in r.find(pattern, "body part"):
                sides = tuple(dict.fromkeys(s for word in (m["s1"], m["s2"]) if word
                                            for s in V.SIDES[word]))
                if part.plural and not sides and m["pl"]:
                    sides = ("L", "R")
                before = r.text[:m.start()]
                ref = re.search(rf"\b(?:{V.REFERENCE_WORDS}) (?:(?:the|his|her|their) )?$", before)
                found.append(Mention(part, sides, m[0], ref is not None))
        sided = [m.sides for m in found if m.sides and m.part.plural]
        for m in found:                      # "the right arm at the elbow": the elbow is right
            if m.ambiguous and sided:
                m.sides = sided[0]
        return found

    def speed(self, r: Reading) -> float | None:
        m = r.find(V.NUMBER_TIMES, "speed")
        if m:
            n = float(m[0][1])
            return n if m[0][2].startswith("slow") else 1.0 / n
        for pattern, factor in V.SPEEDS:
            if r.find(pattern, "speed"):
                # a strength word read later scales it; peek without consuming
                strength = next((name for name, pat in V.STRENGTHS
                                 if _regex(pat).search(r.text)), "normal")
                return float(factor ** V.SPEED_STRENGTH[strength])
        return None

    def directions(self, r: Reading) -> list[tuple[V.Direction, str]]:
        """(direction, kind) per direction named; comparative if any of its words is one."""
        found: dict[str, tuple[V.Direction, str]] = {}
        for d in V.DIRECTIONS:
            if r.find(d.pattern, f"direction: {d.name}"):
                first, kind = found.get(d.name, (d, d.kind))
                found[d.name] = (first, "comparative" if "comparative" in (kind, d.kind) else kind)
        return list(found.values())

@functools.lru_cache(maxsize=8)
def interpreter_for(codebook: Codebook) -> Interpreter:
    return Interpreter(codebook)


def interpret(instruction: str, grid, selection: tuple[int, int] | None = None,
              codebook: Codebook = PAPER_CODEBOOK, complete: bool = True) -> EditPlan:
    """Turn an instruction into an EditPlan for ``grid``; ``selection`` (code steps [start, end))
    overrides any time phrase; ``complete`` appends complete_pose (complete.py) after the cell
    edits. Raises EditNotUnderstood, changing nothing, when it cannot."""
    return interpreter_for(codebook).interpret(instruction, grid, selection, complete)
