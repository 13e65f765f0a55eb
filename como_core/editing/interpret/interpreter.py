"""The offline interpreter: an instruction (+ the grid, + an optional step selection) → EditPlan.

No network. Clauses are split at ".", ";", "then", and "and" before a verb; each is read in two
layers:

1. **Anchors, from the word tables** (vocabulary.py, timing.py, targets.py, detectors.py): time
   phrases and action-anchored times ("while waving": the steps where the source's codes show
   it) → a step window; body parts and sides ("the other hand": the side that does not act in
   the source); directions, actions, contacts ("on the hips"), speeds, moods; the modifiers
   that change a meaning ("instead", "only"). Every word a table explains is marked.
2. **The intent**: when the anchors explain every word and name an edit, their kind decides
   (``ANCHOR_KINDS``, in order). Otherwise the clause is embedded and matched against the
   intent table's exemplars (exemplars.py, semantic.py): the closest intent, from a cosine
   similarity of ``semantic.CLAUSE_MIN``, says what to do and fills in what the anchors left
   open; a word neither explains makes it refuse. Until the encoder is loaded (the studio loads
   it in the background), the word tables alone decide, and the plan says so.

The kind's builder (``BUILDERS``) writes the operations, the joint-space goals (plan.py) and the
body parts the plan is about (``EditPlan.parts``; pose completion fills in only those). Which
categories each kind touches, and how, is intents.py's part.

Anything it cannot do raises EditNotUnderstood naming what it understood and what it did not,
and nothing changes. The limits are listed in docs/EDITING.md.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field, replace

import numpy as np

from ...codebook import PAPER_CODEBOOK, Codebook
from ...skeleton import BODY_PARTS, SMPL22
from ..grid.completion import CELL_OPS, completion
from ..grid.ops import apply_operation, stretched_length
from ..plan import EditNotUnderstood, EditPlan, JointGoal, MeasureGoal, Operation, PoseGoal, RootGoal, shift_goal
from . import detectors as D
from . import moods as MOODS
from . import pace as PACE
from . import poses as P
from . import respelling as RESPELLING
from . import targets as T
from . import vocabulary as V
from .describe import STEPS_PER_SECOND, describe_change, span
from .intents import Edits, Mention, Step
from .semantic import CLAUSE_MIN, IntentMatcher, Match, shared_matcher
from .spelling import shared_speller
from .timing import TIME_PHRASES, TimeError, When, resolve

ALL_PARTS = BODY_PARTS + ("trajectory",)
# a hand does not move without its arm, nor a foot without its leg (and the other way round):
# the plan names the whole limb, so refinement holds the other limbs, not half of this one
LIMBS = {f"{side} {a}": (f"{side} {b}",) for side in ("left", "right")
         for a, b in (("hand", "arm"), ("arm", "hand"), ("foot", "leg"), ("leg", "foot"))}
CANDIDATES = 4        # intents the matcher tries, closest first, for a pose that explains the clause
POSE_MIN = 0.60       # a described pose is read from this similarity on (a pose takes the limbs far)
POSE_WORD_MIN = 0.42  # a word a pose explains when the pose is not the closest intent
# a comparison that says how the rest of its clause looks: "like a sleepwalker", "as if ..."
SIMILE = re.compile(r"\b(?:like|as if|as though)\b(?! this| that)(?: \w+)+?"
                    r"(?=(?: the (?:left|right) one)?$)")       # "(the right one)" after it stays
# a comparison that says why or in what mood, with its own subject or verb ("like he's shocked",
# "as if he ate too much", "like standing at attention"): it does not change what moves
SIMILE_REASON = re.compile(r"(?:like|as if|as though) (?:(?:he|she|they|it|you|i|we|someone|somebody"
                           r"|hes|shes|theyre|youre|im)\b"
                           r"|\w+ing\b"
                           # a subject of its own and its verb: "like the stomach hurts", "like a
                           # mom waiting for ...", "like a cowboy who ..."
                           r"|(?:the|a|an) (?:\w+ )?\w+ (?:is|s|was|are|were|has|who|that|\w+s|\w+ing)\b)")
# ... or with a subject of its own, not the body ("like the sun's in his eyes", "like his team
# just scored"): the things in it are the reason's, not something the body holds
OTHER_SUBJECT = re.compile(r"(?:like|as if|as though) (?:the|his|her|their|a|an|some) (?:\w+ )?"
                           r"(?:s|is|are|was|were|has|had|just)\b")
OUTSIDE_MIN = 0.6     # a word of a comparison this close to a thing outside the motion refuses
# a comparison about the character at the end, after another one ("arms out like a big T,
# kinda like hes waiting to get scanned at the airport"): the rest is read with its own
TRAILING_SCENE = re.compile(r"(?:\b(?:kinda|kind of|sort of|sorta|just) )?\b(?:like|as if|as though)"
                            r" (?:he|she|they|hes|shes|theyre)\b(?: \w+)*$")
# ... unless the thing is what a gesture is aimed at, far from the body ("like he's flagging down
# a bus", "as if greeting a friend"): it moves nothing the way a held sword would
GESTURE_AT = re.compile(r"\b(?:flag\w* (?:down|over)|hail\w*|greet\w*|signal\w*|beckon\w*"
                        r"|call\w* (?:out )?to|wav\w* (?:at|to|down|over)|cheer\w* (?:for|on)"
                        r"|get\w* (?:\w+ )?attention|attract\w*|catch\w* (?:\w+ )?eye)\b")
# ... or unless it only says the situation the body is in, handling nothing ("like a mom waiting
# for her kid", "like hes passing a friend on the street"); a thing held, carried, sat or stood
# on, or played is part of the motion ("like he holds a sword", "as if carrying a box")
HANDLES = re.compile(r"\b(?:hold\w*|carr\w*|grab\w*|grip\w*|wield\w*|swing\w*|lift\w*|push\w*"
                     r"|pull\w*|throw\w*|catch\w*|kick\w*|hit\w*|sit\w*|sat|lean\w*|rid\w*|drag\w*"
                     r"|pick\w*|hug\w*|balanc\w*|juggl\w*|play\w*|stand\w* on|with|held|threw|toss\w*"
                     r"|punch\w*|rode|drink\w*|eat\w*|us(?:e|es|ed|ing)|wear\w*|wore|caught|shoot\w*"
                     r"|dribbl\w*|driv\w*|climb\w*)\b")
# (but "annoyed at someone" names nobody: indefinite pronouns bring in nothing)
INDEFINITE = frozenset("someones somebodys anyones everyones "
                       "someone somebody anyone anybody everyone everybody something anything "
                       "everything nothing nobody".split())
# a reason given after the edit ("... for balance", "... so nobody hears him", "..., it feels
# sluggish"): it says why, not what, and is set aside when the rest is an edit of its own
# "..., he's supposed to be left handed in my story", "..., he's not sure he's allowed": a
# statement about him after the edit (after "like" / "as if" it is a comparison: SIMILE_REASON,
# with its checks); read without it first when the rest reads alone (a weak meaning match of the
# whole clause, "stays at his side he's not sure" as a mirror, must not win over the edit)
STATEMENT = (r"(?<!like )(?<!if )(?<!though )(?<!while )(?<!whilst )(?<!when )(?<!as )(?<!until )(?<!till )"
             r"(?<!before )(?<!after )(?<!once )(?<!where )(?<!whenever )"
             r"(?:he|she|they|i|we) (?:s|is|re|are|m|am|was|were|knows?|has|have"
             r"|wants?|feels?|thinks?|doesn t|isn t|can t)\b(?= \w)")
REASON = re.compile(r"\b(?:because|since|so that|so (?:nobody|no one|that|he|she|it|they|you)"
                    rf"|{STATEMENT}"
                    r"|for (?:balance|effect|fun|emphasis|stability)|(?:it|this|that) (?:feels|looks|seems))"
                    r"\b(?: \w+)*$")
# a sentence that only says who he is or why ("He's late for his own wedding.", "As if the
# first one is still sore from yesterday."): set aside when the word tables read nothing in it
CONTEXT = re.compile(r"^(?:(?:and|but|so|because|cause|coz|cuz) )?"
                     r"(?:(?:he|she|they|it|i|we|you|this|that|there)"
                     r" (?:s|is|re|are|m|am|was|were|has|have|had|knows?|wants?|needs?|feels?|looks?|seems?"
                     r"|thinks?|just|kinda|doesn t|don t|isn t|can t|does|did|should|would|will)\b"
                     r"|(?:as if|as though) )")
# a remark after the edit on how the source looks or what the edit is for, with its own subject
# and verb ("..., it reads better", "that would be cool", "its dragging"): set aside when the rest
# reads alone and the remark names no part, side or modifier (Interpreter.says_nothing)
REMARK = re.compile(r"\b(?:it|its|this|that|which|they)(?: (?:s|is|are|re|was|were|would|will|d|ll"
                    r"|just|kinda|really|looks?|feels?|seems?|reads?|gets?|goes|go))+ \w+(?: \w+)*$"
                    r"|\b(?:feels|looks|seems)(?: \w+){1,3}$")
# a sentence of its own about the character or the take ("he s late for his own wedding", "she s
# a righty", "its the wrong one for the scene im making")
CHARACTER = re.compile(r"(?:he|she|they|hes|shes|theyre|it|its|this|that)\b")
# ... but a remark that asks for something, or says what he wears or holds, is a request
ASKS = re.compile(r"\b(?:should|must|needs? to|has to|have to|make|give|add|put|wear\w*|dress\w*"
                  r"|hold\w*|carr\w*|turn\w* into|become\w*)\b")
# a statement before the edit that says why, joined by "so" ("he's proud, not sorry, so barely tip")
LEAD_REASON = re.compile(r"^(?:he|she|they|it|i|we) (?:s|is|re|are|m|am|was|were|feels?|looks?)\b.*?\bso (?=\w)")
# the kinds whose comparison only says how it feels ("like he forgot something", "as if she just
# got good news"): the manner of the whole body, not a place a limb goes
MANNER = ("mood", "speed", "stop", "pause")
# "the left hand on the hip and the right one up", "one hand on the head, the other on the
# belly": each side's limb its own clause (else one clause gives both hands both goals); "the
# other" then is the side the clause before named, not the source's other side
_LIMB_WORDS = r"(?:one|hand|arm|foot|leg|knee|elbow|palm|fist|wrist)s?"
PAIRED_CLAUSE = (rf"(?<!\bleft)(?<!\bright)(?<!\bleft )(?<!\bright ),?\s*\band\b"
                 rf"(?=\s+(?:the |his |her )?(?:(?:left|right) {_LIMB_WORDS}|other(?: {_LIMB_WORDS})?)"
                 rf" (?!and\b)\w)"
                 rf"|,(?=\s*(?:and )?(?:the |his |her )?(?:(?:left|right) {_LIMB_WORDS}|other(?: {_LIMB_WORDS})?)"
                 rf" (?!and\b)\w)")
# ", he just stands there", ", she's proud": a new subject and its verb start a clause of their own
NEW_SUBJECT = r",(?=\s*(?:and |but )?(?:he|she|they|hes|shes|theyre) \w)"
A_POSE = re.compile(r"\bA[- ]?(?:pose|shape)\b")
OTHER_ONE = re.compile(rf"^(?:and )?(?:the |his |her )?(other)\b( {_LIMB_WORDS}\b)?")
# a side named with no part ("the left one"): its part is the source's
LONE_SIDE = re.compile(r"(?:the )?(?:left|right)(?: one| side)?")
# the anchors' kinds a described pose may take the place of ("stretch the arms out in front
# like a sleepwalker" reads a straighten and a forward; the pose says where the hands go)
POSE_OVER = (None, "direction", "contact", "pose")
# a limb "moves the most" when its own codes change this many times as often as the other's
MOVES_MORE = 1.5
# words the meaning matcher may never explain away: each changes what the edit means
NEVER_GUESSED = frozenset("not never except but unless no nor without instead only other "
                          "opposite neither".split()
                          # a judgement says no edit ("make it better" is not "slower")
                          + "better worse nicer cooler prettier good bad great awesome best "
                            "perfect".split())


def plain(text: str, idle) -> str:
    """The clause as the meaning matcher reads it: without its fillers (V.DISCOURSE), the words
    set aside as harmless and the frame of the request (V.REQUEST), which only dilute its
    likeness to the exemplars ("could you make him hold the palm out": 0.58, without: 0.81)."""
    kept = " ".join(w for w in text.split() if w not in idle and w not in V.DISCOURSE)
    return _regex(V.REQUEST).sub("", kept, count=1).strip() or text


@functools.cache
def _regex(pattern: str) -> re.Pattern:
    return re.compile(rf"\b(?:{pattern})\b")


def thesaurus(text: str) -> str:
    """The text with vocabulary.SYNONYMS applied, in order."""
    for pattern, words in V.SYNONYMS:
        text = _regex(pattern).sub(words, text)
    return text


@dataclass
class Reading:
    """One clause, and which of its characters the tables have explained so far."""
    text: str
    used: list[tuple[int, int]] = field(default_factory=list)
    understood: list[str] = field(default_factory=list)
    earlier: tuple[str, ...] = ()     # the sides the clauses before it named ("..., the other stays")
    before: tuple = ()                # the parts the clause before moved ("..., then back down")
    after: int = 0                    # the step where the clause before ended

    def again(self, text: str) -> Reading:
        """Another text read in this one's place (what the clauses before said stays)."""
        return Reading(text, earlier=self.earlier, before=self.before, after=self.after)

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


@dataclass
class Anchors:
    """What the word tables read in one clause."""
    whens: list
    said: tuple[int, int] | None
    mirror: bool
    pause: bool
    cut: bool
    stop: bool
    stop_verb: bool           # "stop" itself: stop the body, or take an action away
    remove: bool
    contacts: list            # (Contact, target sides)
    mentions: list
    speed: float | None
    moods: list
    actions: list
    strength: str
    markers: list
    directions: list
    modifiers: dict           # modifier name → the character offset where it was said
    unsupported: list
    replaced: tuple | None = None     # "instead of waving": (Sign or None, side or None)
    pose: P.Pose | None = None        # a pose described freely (poses.py), from the meaning matcher
    degrees: float | None = None      # an angle said in degrees ("bent at a right angle")
    amount: float | None = None       # a distance said in units, metres ("10 cm lower")
    doing: list = field(default_factory=list)   # "the waving arm": actions that say which side
    height: str | None = None         # "to shoulder height": a body point the hand goes to (T.HEIGHTS)
    timed: bool = False
    selected: bool = False        # the user's selection gives the window
    rest: bool = False            # "keep the rest": what the plan's parts hold anyway
    goes_on: bool = False         # "then resume the walk": the motion goes on as it was
    holds: bool = False           # "and holds it for a beat": the stop before it, held
    stands: bool = False          # "he just stands there": a stop, unless it says how another edit looks
    remark: bool = False          # "it's going way too fast": what is wrong with the source (pace.COMMENT)
    details: list = field(default_factory=list)   # said, no codes for it, the rest still done

    @property
    def moving(self) -> list:
        return [m for m in self.mentions if not m.reference]

    @property
    def signs(self) -> list:
        """The actions its directions name ("bowing", "the raise"), for taking them away."""
        return [D.SIGN_BY_NAME[D.DIRECTION_SIGNS[d.name]] for d, _ in self.directions
                if d.name in D.DIRECTION_SIGNS]


@dataclass
class Clause:
    """One clause being planned: its anchors, window and what the builders collected."""
    r: Reading
    a: Anchors
    grid: np.ndarray
    window: tuple[int, int]
    notes: list = field(default_factory=list)
    goals: list = field(default_factory=list)
    parts: set = field(default_factory=set)
    match: Match | None = None
    steps: list = field(default_factory=list)
    other_side: bool = False      # "the other hand": the side that acts in the source hands over
    pose: str | None = None       # the described pose it placed the limbs in (poses.py)
    prefix: bool = False          # only a time or an "instead of": it anchors the next clause
    kind: str | None = None       # the builder that wrote it (ANCHOR_KINDS, intents)
    idle: bool = False            # says only that the rest stays: no edit of its own
    point: int | None = None      # a pause's step (a hold after it makes it last: a stop)


# The anchors' kind when the word tables explain the clause, first true row wins.
ANCHOR_KINDS = (
    ("mirror", lambda a: a.mirror),
    ("pause", lambda a: a.pause),
    # "stop", "no more walking" ("don't stop" and a bare "no more" stop nothing)
    ("stop", lambda a: a.stop or (a.stands and not (a.remove or a.moving or a.contacts or a.directions
                                                     or any(not x.locomotion for x in a.actions)))
                       or ((a.stop_verb or a.remove and a.actions) and not (a.stop_verb and a.remove)
                                  and not (a.moving or a.contacts or a.cut)
                                  and all(x.locomotion for x in a.actions) and not a.signs)),
    ("cut", lambda a: a.cut and a.timed and not (a.actions or a.mentions or a.signs)),
    ("remove", lambda a: (a.remove or a.stop_verb or a.cut) and (a.actions or a.mentions or a.signs)),
    # a contact with no hand named beside a bow ("bow almost to the floor") is the bow's extent
    # ("reach down and touch the floor": a direction with no part named goes with the contact)
    ("contact", lambda a: a.contacts and (not a.directions or any(
        m.part.name in ("hand", "arm") for m in a.moving) or not (
        a.moving or any(d.default_part for d, _ in a.directions)))),
    ("speed", lambda a: a.speed is not None),
    ("mood", lambda a: a.moods),
    ("amplify", lambda a: a.markers and (a.actions or a.mentions) and not a.directions),
    ("action", lambda a: any(x.codes for x in a.actions)),
    ("direction", lambda a: a.directions),
    ("substitute", lambda a: ("instead" in a.modifiers or any(m.other for m in a.moving))
                             and a.moving),                        # "use the left hand instead"
    ("restrict", lambda a: "only" in a.modifiers and a.moving),        # "only the right hand"
    # "hold pose at end", nothing else said: the body holds still (after a stop: that stop)
    ("stop", lambda a: a.holds and not (a.moving or a.actions or a.directions or a.contacts)),
)


def held_codes(grid: np.ndarray, cat, level: int, window: tuple[int, int], label: str) -> list[Step]:
    """A set_codes step holding ``cat`` at ``level`` over ``window``; none when it already is."""
    s, e = window
    new = [level] * (e - s)
    if not (grid[s:e, cat.id] != new).any():
        return []
    return [Step(Operation("set_codes", {"category": cat.id, "start": s, "levels": new}), label)]


class Interpreter:
    """Reads instructions against one codebook."""

    def __init__(self, codebook: Codebook = PAPER_CODEBOOK, matcher: IntentMatcher | None = None):
        self.codebook = codebook
        self.edits = Edits(codebook)
        self.verbs = V.CLAUSE_VERBS
        self.matcher = matcher
        self.builders = {"mirror": self.build_mirror, "pause": self.build_pause,
                         "cut": self.build_cut, "stop": self.build_stop,
                         "remove": self.build_remove, "contact": self.build_contact,
                         "speed": self.build_speed, "mood": self.build_mood,
                         "amplify": self.build_amplify, "action": self.build_action,
                         "direction": self.build_direction, "substitute": self.build_substitute,
                         "restrict": self.build_substitute, "pose": self.build_pose}

    # -- the whole instruction ----------------------------------------------------------------

    def interpret(self, instruction: str, grid, selection: tuple[int, int] | None = None,
                  complete: bool = True, wait: bool = True) -> EditPlan:
        grid = self.codebook.validate_levels(grid)
        L = len(grid)
        if selection is not None:
            s, e = int(selection[0]), int(selection[1])
            if not 0 <= s < e <= L:
                raise EditNotUnderstood(f"the selection [{s}, {e}) is not inside the clip's "
                                        f"{L} steps")
            selection = (s, e)
        clauses, fixed = self.split(instruction, wait)
        clauses = self.joined_holds(clauses, grid)
        if not clauses:
            raise EditNotUnderstood("the instruction is empty; try e.g. 'raise the left hand "
                                    "at the end'")
        matcher = self.matcher or shared_matcher()
        steps: list = []
        understood: list[str] = [f"'{wrong}' (read as '{right}')" for wrong, right in fixed]
        notes: list[str] = []
        windows: list = []
        goals: list = []
        clause_goals: list[tuple[list, list]] = []    # (goals, the clause's own length changes)
        parts: set[str] = set()
        prefix = None
        earlier: tuple[str, ...] = ()
        last: Clause | None = None           # the clause before
        prev_parts: tuple = ()
        prev_end = 0
        context: list[EditNotUnderstood] = []        # sentences set aside (CONTEXT)
        sides: tuple = ()                    # the limb sides the last clause named
        limb = "hand"                        # and the limb
        for i, text in enumerate(clauses):
            if len(sides) == 1 and (other := OTHER_ONE.match(text)):    # "..., the other one up"
                side = V.SIDE_NAMES["L" if sides[0] == "R" else "R"]
                text = (text[:other.start(1)] + side + ("" if other[2] else f" {limb}")
                        + text[other.end(1):])
            try:
                c = self.clause_spelled(text, grid, selection, matcher, prefix, wait, earlier,
                                        (prev_parts, prev_end))
            except EditNotUnderstood as exc:
                if prefix is not None or not self.is_context(text, grid, matcher):
                    raise
                context.append(exc)
                understood.append(f"'{text}' (set aside: it says who or why, not what moves)")
                continue
            earlier = tuple(dict.fromkeys(earlier + tuple(s for m in c.a.moving for s in m.sides)))
            prev_parts, prev_end = tuple(c.a.moving), c.window[1]
            sides = tuple(dict.fromkeys(x for m in c.a.moving for x in m.sides))
            limb = next((m.part.name for m in c.a.moving), limb)
            if c.prefix:                     # only a time or an "instead of": for the next clause
                if i == len(clauses) - 1:
                    raise self.not_understood(c.r, c.a, [], matcher)
                prefix, understood = c.a, understood + c.r.understood
                continue
            prefix = None
            # "stops dead ... and holds it for a beat": the hold is the stop said before it;
            # "freeze on the halfway count, hold it like a statue": the freeze lasts, a stop
            if c.a.holds and c.kind == "stop" and not c.a.stop and last is not None \
                    and last.kind in ("stop", "pause"):
                if last.kind == "pause" and last.point is not None and not any(w.duration for w in c.a.whens):
                    steps = [st for st in steps if not any(st is x for x in last.steps)]
                    clause_goals = [cg for cg in clause_goals if cg[0] is not last.goals]
                    last.steps, last.goals, last.window = [], [], (last.point, len(grid))
                    last.steps = self.build_stop(last)
                    last.r.understood.append(f"'{c.r.text}' (the pause lasts: a stop)")
                    steps += last.steps
                    clause_goals.append((last.goals, []))
                c.idle = True
            if c.idle:
                understood += c.r.understood
                continue
            # a mood said twice ("make it look sad. shoulders slumped"): one stretch, one goal
            # each (two clauses' tired paces multiplied to 2.6x)
            said = {(o.label, o.op.name, repr(o.op.args)): o.op for o in steps}
            own = [said.get((st.label, st.op.name, repr(st.op.args)), st.op)
                   for st in c.steps if st.op.name in RESIZES]
            steps += [st for st in c.steps if st.op.name != "time_stretch"
                      or (st.label, st.op.name, repr(st.op.args)) not in said]
            last = c
            windows.append(c.window)
            understood += c.r.understood
            notes += c.notes
            clause_goals.append((c.goals, own))
            parts |= c.parts
        # a clause's goals are in the source's steps; another clause's stretch, pause or cut
        # moves them ("walk twice as fast, then halt at the end": the stop ends the shorter clip)
        resizes = [op for _, own in clause_goals for op in own]
        for own_goals, own in clause_goals:
            others = [op for op in resizes if not any(op is x for x in own)]
            goals += [moved_goal(g, others) for g in own_goals]
        if not windows and context:          # nothing but context: its own reason
            raise context[0]
        if not windows:                      # "keep the rest" alone: nothing to do
            raise EditNotUnderstood(f"{instruction!r}: understood {', '.join(understood)}; "
                                    "missing what to change")
        goals = list(dict.fromkeys(goals))
        steps = self.ordered(steps)
        parts |= {limb for p in parts for limb in LIMBS.get(p, ())}
        named = [p for p in ALL_PARTS if p in parts]
        if complete and (found := completion(grid, [s.op for s in steps], self.codebook,
                                             parts=[p for p in named if p in BODY_PARTS])):
            steps.insert(found[0], Step(found[1], "complete the pose from the pose bank "
                                                  "(companion codes of the named body parts)"))
        window = (min(w[0] for w in windows), max(w[1] for w in windows))
        summary = ["understood: " + ", ".join(understood), "not understood: nothing",
                   "parts: " + (", ".join(named) or "none")]
        before = grid
        for step in steps:
            if step.op.name == "complete_pose":       # its bank search happens when applied
                summary.append(f"{step.label}: {len(step.op.args['cells'])} edited cells")
                continue
            after = apply_operation(before, step.op.name, step.op.args, self.codebook)
            summary.append(f"{step.label}: {describe_change(before, after, self.codebook)}")
            before = after
        summary += [f"goal: {describe_goal(g)}" for g in goals]
        if not matcher.ready and matcher.state != "not loaded":
            notes.append("read with the word tables only (the meaning matcher is "
                         f"{matcher.state})")
        if not steps and not goals:
            notes.append("nothing to change: the codes already say so")
        summary += [f"note: {n}" for n in notes]
        return EditPlan(instruction, window, tuple(s.op for s in steps), tuple(summary),
                        goals=tuple(goals), parts=tuple(named))

    def split(self, instruction: str, wait: bool = True) -> tuple[list[str], list[tuple[str, str]]]:
        """The clauses, normalized, and the misspelt words read as table words (spelling.py)."""
        text = re.sub(A_POSE, "arms in an A shape", instruction)   # before "A" is an article
        text = text.lower().replace("’", "'").replace("'", " ")
        for pattern, written in V.SHORTHAND:
            text = re.sub(pattern, written, text)
        # sentence ends (keep 1.5); a question or exclamation ends one before a sentence of its own
        # ("... instead? the left one kinda blocks ..."), else it is a comma ("... hand? the right one")
        text = re.sub(r"\.(?!\d)|[?!]+(?=\s+(?:he|she|hes|shes|it|its|they|theyre|i|im|this|that)\b)",
                      " ; ", text)
        text = re.sub(r"[?!]", " , ", text)
        text = re.sub(r"[^a-z0-9.;, ]+", " ", text)
        text, fixed = shared_speller().correct_text(text, wait)
        text = thesaurus(text)
        text = re.sub(V.PARTICLE_VERB, r"\g<verb> \g<particle>\g<object>", text)   # "take it out"
        parts = re.split(rf"\s*(?:;|,?\s*\b(?:and )?then\b|,?\s*\band\b(?=\s+(?:{self.verbs})\b)"
                         rf"|,(?=\s*(?:(?:only|just) )?(?:{self.verbs})\b)"
                         rf"|,(?=\s*(?:(?:only|just|but) )?(?:the )?(?:left|right|other|opposite)(?: \w+)? "
                         rf"(?:{self.verbs}|{V.STATE_VERBS})\b)"
                         rf"|,(?=\s*{V.TOO_REMARK})"
                         rf"|{PAIRED_CLAUSE}|{NEW_SUBJECT})"
                         rf"\s*", text)
        return [" ".join(p.replace(",", " ").split()) for p in parts if p and p.strip(" ,")], fixed

    def is_context(self, text: str, grid, matcher: IntentMatcher | None = None) -> bool:
        """A sentence that says who or why (CONTEXT) in which the word tables read no part, no
        movement, no action, contact, mood or speed, and the body handles nothing ("he is holding
        a cup" is a prop: refused); nor does it ask for anything or name a thing outside the
        motion (says_nothing: "it should be red" is refused)."""
        if not CONTEXT.match(text) or HANDLES.search(text):
            return False
        quiet = self.says_nothing(text, grid, matcher)     # read once: its anchors say the rest
        return quiet is not None and not quiet.a.unsupported

    def clause_spelled(self, text: str, grid, selection, matcher: IntentMatcher,
                       prefix: Anchors | None, wait: bool, earlier: tuple[str, ...] = (),
                       before: tuple = ((), 0)) -> Clause:
        """One clause read; one it cannot read is read again with its unknown words respelled
        (respelling.py: "kness", "shoud", "waaay"), and kept only when it is then understood whole."""
        try:
            return self.clause(Reading(text, earlier=earlier, before=before[0], after=before[1]), grid, selection,
                               matcher, prefix, wait)
        except EditNotUnderstood as exc:
            for fixed, fixes in RESPELLING.respellings(text):
                try:
                    c = self.clause(Reading(thesaurus(fixed), earlier=earlier, before=before[0], after=before[1]),
                                    grid, selection,
                                    matcher, prefix, wait)
                except EditNotUnderstood:
                    continue
                c.r.understood[:0] = [f"'{typo}' (read as '{word}')" for typo, word in fixes]
                return c
            raise exc from None

    def joined_holds(self, clauses: list[str], grid) -> list[str]:
        """Clauses that only say how long the one before holds ("..., hold whole clip", "...
        and keep it there throughout", "hold it") read as part of it: their time is its time."""
        out: list[str] = []
        for text in clauses:
            if out and self.only_holds(text, grid):
                out[-1] = f"{out[-1]} {text}"
            else:
                out.append(text)
        return out

    def only_holds(self, text: str, grid) -> bool:
        r = Reading(text)
        try:
            a = self.read(r, grid, None)
        except EditNotUnderstood:
            return False
        said = a.mentions or a.directions or a.actions or a.contacts or a.moods or a.speed \
            or a.stop or a.stop_verb or a.mirror or a.pause or a.cut or a.remove or a.replaced \
            or a.modifiers or a.rest or a.unsupported
        return not said and not r.leftover() and _regex(V.KEEP).search(text) is not None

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
                    f0, f1 = merged[key].op.args["factor"], s.op.args["factor"]
                    # the same way twice ("half tempo, slow and controlled") is said once: the
                    # stronger; opposite ways make up one another
                    f = (max(f0, f1) if f0 > 1 else min(f0, f1)) if (f0 > 1) == (f1 > 1) else f0 * f1
                    s = Step(Operation("time_stretch", dict(s.op.args, factor=f)),
                             f"{merged[key].label}; {s.label} (together {f:.2g}x as long)")
                merged[key] = s
        placed: list[Step] = []
        for s in sorted([*merged.values(), *resize], key=lambda s: -s.op.args["start"]):
            # a window that overlaps one already resized (a stretch inside another's window)
            # ends where that resize moved its end (the grid is shorter or longer by then)
            inside = [p.op for p in placed if p.op.args["start"] < s.op.args.get("end", -1)]
            if inside and s.op.name != "insert_steps":
                end = moved_step(s.op.args["end"], inside, end=True)
                s = Step(Operation(s.op.name, dict(s.op.args, end=max(end, s.op.args["start"] + 1))), s.label)
            placed.append(s)
        return rest + placed

    # -- one clause -----------------------------------------------------------------------------

    def read(self, r: Reading, grid: np.ndarray, selection) -> Anchors:
        """The anchors of one clause, in reading order (what one table takes, the next cannot)."""
        L = len(grid)
        goes_on = bool(r.find(V.CONTINUES, "the motion goes on as it was"))   # before "after he walks"
        whens = self.action_times(r, grid)
        # "he never gets going": the whole clip (a stop)
        whens += [When(m[0], 0, L) for m in r.find(V.NEVER_STARTS, "stop: the whole clip")]
        whens += [rule(m, L) for pattern, rule in TIME_PHRASES for m in r.find(pattern, "time")]
        try:
            said = resolve(whens, L)
        except TimeError as exc:
            raise EditNotUnderstood(f"{r.text!r}: {exc}") from None
        replaced = self.replaced(r)
        # "don't bend the knees as much": a degree turned down, not an action taken away
        fewer = _regex(rf"(?:{V.NOT_AS_MUCH[0]}) .*\b(?:{V.NOT_AS_MUCH[1]})").search(r.text) is not None
        if fewer:
            r.find(V.NOT_AS_MUCH[0], "less")
            r.find(V.NOT_AS_MUCH[1], "less")
        rest = bool(r.find(V.THE_REST, "the rest as it is"))     # before "alone" reads as "only"
        details = [reason for pat, reason in V.DETAILS if r.find(pat, "a detail")]   # before the parts
        modifiers = {name: ms[0].start() for name, pattern in V.MODIFIERS.items()
                     if (ms := r.find(pattern, f"{name}"))}
        if replaced is not None:
            modifiers.setdefault("instead", 0)
        remark = bool(r.find(PACE.COMMENT, "a remark on the source"))
        stop = bool(r.find(V.STOP, "stop")) or any(w.phrase and _regex(V.NEVER_STARTS).fullmatch(w.phrase)
                                                  for w in whens)
        early = [V.VERB_DIRECTIONS[name] for name, pattern in V.EARLY_DIRECTIONS
                 if r.find(pattern, f"direction: {name}")]
        angle = next((V.RIGHT_ANGLE if m[1] else float(m[2] or m[3]) for m in r.find(V.ANGLE, "angle")), None)
        doing = [x.name for x in V.ACTIONS if x.sided
                 and r.find(rf"(?:{x.pattern}){V.ACTING_PART}", f"which side: the one that does {x.name}")]
        doing += [name for name, pattern in V.ACTING_DIRECTIONS
                  if r.find(rf"(?:{pattern}){V.ACTING_PART}", f"which side: the one that does {name}")]
        height = next((m["h"] or m["h2"] for m in r.find(V.HEIGHT, "height")), None)
        amount = next((float(m[1]) * (1.0 if re.fullmatch(V.METRES, m[2]) else V.UNITS[m[2][0]])
                       for m in r.find(V.AMOUNT, "amount")), None)
        r.find(V.LEVEL_OF, "its height")
        r.find(V.MANNER, "how the action looks")
        a = Anchors(
            whens=whens, said=said, replaced=replaced,
            mirror=bool(r.find(V.MIRROR, "mirror")), pause=bool(r.find(V.PAUSE, "pause")),
            stop=stop, cut=bool(r.find(V.CUT, "cut")),
            stop_verb=bool(r.find(V.STOP_VERB, "stop")), remove=bool(r.find(V.REMOVE, "remove")),
            moods=(found_moods := self.moods_of(r))[0],
            contacts=self.contacts(r), mentions=self.mentions(r), speed=self.speed(r),
            actions=[x for x in V.ACTIONS if r.find(x.pattern, f"action: {x.name}")],
            strength="normal", markers=[], directions=[], modifiers=modifiers, unsupported=[])
        r.find(T.RECIPROCAL, "each other")
        if a.mirror:
            r.find(V.MIRROR_SIDES, "mirror")
        a.rest = rest
        a.goes_on = goes_on
        a.remark = remark
        if a.moods:
            r.find(MOODS.APPEARS, "how it looks")       # "make him look happy": no gaze
            r.find(PACE.PACE, "the mood's pace")         # "a more calm speed": the mood's own
        a.holds = bool(r.find(V.HOLD_IT, "held"))
        a.stands = bool(r.find(V.STANDS, "stands where it is"))
        r.find(V.KEEP, "keep")            # "keep" says nothing more than the edit itself
        r.find(V.IN_PLACE, "in place")    # "wait a bit on the spot": where it already is
        r.find(V.AS_IF)                   # "as if tired" is "like ..." (a stopword): no edit
        too = bool(r.find(V.TOO, "comparative: less"))   # before the strengths: "too much"
        little = bool(r.find(V.TOO_LITTLE, "comparative: more"))    # "too small": more
        a.strength = next((name for name, pat in V.STRENGTHS if r.find(pat, f"strength: {name}")),
                          "normal")
        a.directions = self.directions(r)        # before the markers: "lean even more forward"
        read = {d.name for d, _ in a.directions}
        a.directions[:0] = [(d, "verb") for d in early if d.name not in read]
        a.markers = [V.COMPARATIVE_MARKERS[m[0]]
                     for m in r.find("|".join(V.COMPARATIVE_MARKERS), "comparative")]
        a.markers += [-1] if fewer else []
        a.markers += [1] if r.find(V.NOT_ENOUGH, "comparative: more") else []
        a.markers += [1] if little else []
        a.markers += [-1] if too else []
        a.markers += [-1] if found_moods[1] else []               # "not so sad" alone: less sad
        a.degrees = angle
        a.amount = amount
        if height is not None and not a.directions:      # "R hand up to shoulder height": raised to it
            up = T.HEIGHTS[height][1] > T.HEIGHT_LOW or all(m.part.name == "knee" for m in a.moving)
            a.directions = [(V.VERB_DIRECTIONS["raise" if up else "lower"], "verb")]
        if angle is not None and not a.directions and any(
                m.part.name in V.HINGE_PARTS for m in a.moving):
            a.directions = [(V.VERB_DIRECTIONS["bend"], "verb")]    # "elbows at 90": bent to it
        a.doing = doing
        a.height = height
        a.details = details
        a.unsupported = [reason for pat, reason in V.UNSUPPORTED if r.find(pat)]
        for m in a.mentions:           # "raise a hand": the one that moves more, else the right
            if m.one and not m.sides:
                m.sides = (self.mover(grid, m.part) or "R",)
                r.understood.append(f"'{m.text}' = the {V.SIDE_NAMES[m.sides[0]]} one (either will do)")
        if selection is not None:
            r.find(V.SELECTED, "selection")       # "slower in these frames"
            r.understood.append(f"selection {span(*selection)}")
        a.timed = selection is not None or said is not None
        a.selected = selection is not None
        self.lone_sides(r, a, grid)
        return a

    def lone_sides(self, r: Reading, a: Anchors, grid) -> None:
        """"do it with the left instead of the right": a side named alone, with nothing else to
        say which limb, is the limb whose one-sided action the source shows (a kick: the leg)."""
        if a.actions or a.directions or a.contacts or len(a.moving) > 1:
            return
        limb = self.one_sided_limb(grid)
        for m in a.mentions:
            if limb is not None and LONE_SIDE.fullmatch(m.text) and m.part is not limb:
                m.part = limb
                r.understood.append(f"'{m.text}' = the {limb.name} (one side's moves in the source)")

    def one_sided_limb(self, grid) -> V.Part | None:
        """The limb one side of which acts in the source: by a one-sided action's codes (one
        side MOVES_MORE times the other's steps), else by its code changes (mover)."""
        for sign in D.SIGNS:
            if sign.sided:
                try:
                    n = D.acting_sides(grid, sign, self.codebook)
                except D.Undetectable:
                    continue
                if max(n.values()) > MOVES_MORE * min(n.values()):
                    return next(p for p in V.PARTS if p.name == sign.part)
        gaps = {}
        for name in ("arm", "leg"):
            part = next(p for p in V.PARTS if p.name == name)
            if self.mover(grid, part) is not None:
                moves = self.moves(grid, part)
                gaps[name] = abs(moves["L"] - moves["R"])
        best = max(gaps, key=lambda k: gaps[k]) if gaps else None
        return next(p for p in V.PARTS if p.name == best) if best else None

    def clause(self, r: Reading, grid: np.ndarray, selection, matcher: IntentMatcher,
               prefix: Anchors | None = None, wait: bool = True) -> Clause:
        """One clause read and built; failing that, without its comparison ("like a
        sleepwalker", "as if ..."), which only says how the rest looks: the rest is read alone
        and matched by meaning with the comparison included."""
        said = re.search(rf"\b(?:{STATEMENT})(?: \w+)*$", r.text)
        rest = " ".join(r.text[:said.start()].split()) if said else ""
        if said is not None and rest:
            try:
                c = self.clause_once(r.again(rest), grid, selection, matcher, prefix, wait)
            except EditNotUnderstood:
                pass
            else:
                if not c.prefix and c.kind is not None:
                    c.r.understood.append(f"'{said[0]}' (set aside: it says why)")
                    return c
        try:
            return self.clause_once(r, grid, selection, matcher, prefix, wait)
        except EditNotUnderstood as exc:
            # a sentence about who he is or why ("he s a general inspecting the troops", "she s
            # a righty"): no edit of its own, when it names nothing the tables read
            if CHARACTER.match(r.text) and not HANDLES.search(r.text) \
                    and (quiet := self.says_nothing(r.text, grid, matcher)) is not None:
                quiet.r.understood.append(f"'{r.text}' (set aside: it says who or why, not what)")
                return Clause(quiet.r, quiet.a, grid, (0, len(grid)), idle=True)
            aside = self.aside(r, grid, selection, matcher, prefix, wait)
            if aside is not None:
                return aside
            scene = TRAILING_SCENE.search(r.text)
            if scene is not None and scene.start() > 0 and not HANDLES.search(scene[0]):
                try:
                    c = self.clause(Reading(r.text[:scene.start()].strip()), grid, selection, matcher,
                                    prefix, wait)
                except EditNotUnderstood:
                    pass
                else:
                    c.r.understood.append(f"'{scene[0]}' (a reason or a mood: not an edit of its own)")
                    return c
            m = SIMILE.search(r.text)
            rest = " ".join((r.text[:m.start()] + r.text[m.end():]).split()) if m else ""
            if m is None or not rest:
                raise exc from None
            try:
                c = self.clause_once(r.again(rest), grid, selection, matcher, prefix, wait,
                                     meaning=r.text)
            except EditNotUnderstood:
                raise exc from None           # the whole clause's reason, not the shorter one's
            if not matcher.ready:
                raise exc from None
            # a comparison that brings in a thing ("like he holds a sword") is no look or reason
            words = [w for w in m[0].split()[1:] if w not in V.STOPWORDS and w not in INDEFINITE]
            near = matcher.match(r.text, words).outside if words else {}
            aimed = SIMILE_REASON.match(m[0]) and (GESTURE_AT.search(m[0]) or not HANDLES.search(m[0]))
            other = OTHER_SUBJECT.match(m[0])
            if not (aimed or other) and any(near.get(w, 0.0) >= OUTSIDE_MIN for w in words):
                raise exc from None
            if SIMILE_REASON.match(m[0]) or other:     # why it is done: kept aside
                c.r.understood.append(f"'{m[0]}' (a reason or a mood: not an edit of its own)")
                return c
            if self.restates(m[0], grid, c):
                c.r.understood.append(f"'{m[0]}' (a comparison: it says the same)")
                return c
            # the comparison must say the pose the rest reads as ("like a flamingo" does not
            # illustrate a raised hand)
            # (or the contact it reads as: "hands on hips like superman")
            targets = {contact.name for contact, _ in c.a.contacts}
            intent = next((it for it in matcher.intents
                           if (c.pose is not None and it.args.get("pose") == c.pose)
                           or (c.pose is None and it.kind == "contact"
                               and it.args.get("target") in targets)), None)
            if intent is None or matcher.match(r.text, among=lambda it: it is intent).score < CLAUSE_MIN:
                raise exc from None
            c.r.understood.append(f"'{m[0]}' (a comparison: how it looks)")
            return c

    def restates(self, comparison: str, grid, c: Clause) -> bool:
        """Whether a comparison only says again what the rest does ("raise the knee high, like
        marching", "bend forward at the waist, like bowing"): every word of it is read by the
        word tables (or is filler, V.SIMILE_FILLER) and what they read agrees with the rest: its
        actions and directions are the rest's."""
        words = Reading(re.sub(rf"^(?:{'|'.join(('like', 'as if', 'as though'))})\s*", "", comparison))
        try:
            a = self.read(words, grid, None)
        except EditNotUnderstood:            # "like very tired after he run": no time of the source's
            return False
        if [w for w in words.leftover() if w not in V.SIMILE_FILLER] or a.unsupported:
            return False
        said = {x.name for x in a.actions} | {d.name for d, _ in a.directions}
        ours = {x.name for x in c.a.actions} | {d.name for d, _ in c.a.directions}
        return bool(said) and said <= ours | {"walk"} and not (a.moods or a.contacts or a.mentions)

    def as_in_the_source(self, a: Anchors, grid) -> bool:
        """The clause only names the walk or run the source already does ("walk normally, then
        halt"): it says what stays, not an edit."""
        if not a.actions or a.mentions or a.directions or a.said or a.modifiers or a.moods \
                or not all(x.locomotion for x in a.actions):
            return False
        try:
            return all(any(D.action_window(grid, D.SIGN_BY_NAME[n], self.codebook) is not None
                           for n in (x.name, D.NEAREST.get(x.name, x.name))) for x in a.actions)
        except (KeyError, D.Undetectable):
            return False

    def reads_alone(self, word: str, grid) -> bool:
        """Whether a table reads the word on its own (a side, a speed, a time): it means
        something here even where the tables could not place it."""
        r = Reading(word)
        try:
            self.read(r, grid, None)
        except EditNotUnderstood:
            return True
        return bool(r.understood)

    def says_nothing(self, remark: str, grid, matcher: IntentMatcher | None = None) -> Clause | None:
        """A remark that names no body part, side, action, direction, time, mood, speed, stop or
        word the matcher may never guess ("it reads better" says nothing; "it should be the left
        one" does), asks for nothing ("it should be red") and names nothing outside the motion
        ("he s wearing a hat"), read as an idle clause; else None."""
        if ASKS.search(remark):
            return None
        outside = [w for w in remark.split() if w not in V.STOPWORDS and w not in INDEFINITE]
        if outside and (matcher is None or not matcher.ready or matcher.outside is None
                        or float((matcher.embed(outside) @ matcher.outside.T).max()) >= OUTSIDE_MIN):
            return None
        words = Reading(remark)
        try:
            a = self.read(words, grid, None)
        except EditNotUnderstood:
            return None
        says = (a.mentions or a.contacts or a.modifiers or a.actions or a.directions or a.whens
                    or a.moods or a.speed is not None or a.stop or a.stop_verb or a.pause or a.cut
                    or a.remove or a.mirror or a.markers
                    or set(remark.split()) & (NEVER_GUESSED - {"better", "worse"}))
        return None if says else Clause(words, a, grid, (0, len(grid)), idle=True)

    def aside(self, r: Reading, grid, selection, matcher, prefix, wait) -> Clause | None:
        """The clause without a trailing reason (REASON, any edit) or comparison (SIMILE, an edit
        of MANNER only), when the rest reads alone; else None."""
        for pattern, kinds in ((REASON, None), (SIMILE, MANNER), (REMARK, None)):
            m = pattern.search(r.text)
            rest = " ".join(r.text[:m.start()].split()) if m else ""
            if m is None or not rest or pattern is REMARK and self.says_nothing(m[0], grid, matcher) is None:
                continue
            c: Clause | None
            try:
                c = self.clause_once(r.again(rest), grid, selection, matcher, prefix, wait)
            except EditNotUnderstood:
                c = self.aside(r.again(rest), grid, selection, matcher, prefix, wait)
            if c is not None and not c.prefix and (kinds is None or c.kind in kinds):
                c.r.understood.append(f"'{m[0]}' (set aside: it says why or how it feels)")
                return c
        # "he's proud, not sorry, so barely tip from the waist": a statement first, then the edit
        m = LEAD_REASON.match(r.text)
        if m is not None and m.end() < len(r.text):
            try:
                c = self.clause_once(r.again(r.text[m.end():]), grid, selection, matcher, prefix, wait)
            except EditNotUnderstood:
                return None
            if not c.prefix:
                c.r.understood.append(f"'{m[0].strip()}' (set aside: it says why)")
                return c
        return None

    def clause_once(self, r: Reading, grid: np.ndarray, selection, matcher: IntentMatcher,
                    prefix: Anchors | None = None, wait: bool = True,
                    meaning: str | None = None) -> Clause:
        a = self.read(r, grid, selection)
        if prefix is not None:               # "as the arm goes up, spread the feet": its time
            a.whens = prefix.whens + a.whens
            a.said = a.said or prefix.said
            a.timed = a.timed or prefix.timed
            a.replaced = a.replaced or prefix.replaced
            a.modifiers = {**prefix.modifiers, **a.modifiers}
        self.other_than_earlier(r, a, grid)
        if r.before and not a.mentions and a.directions and not any(d.default_part for d, _ in a.directions):
            # "R hand up, then back down": a direction with no part is about the part before
            a.mentions = [replace(m) for m in r.before]
            r.understood.append("the " + ", ".join(m.text for m in a.mentions) + " (named before)")
            if a.said is None and 0 < r.after < len(grid):       # and it comes after it
                a.said, a.timed = (r.after, len(grid)), True
        kind = next((name for name, holds in ANCHOR_KINDS if holds(a)), None)
        left = r.leftover()
        partless = kind == "direction" and not a.moving and not any(
            d.default_part for d, _ in a.directions)
        # a limb named with nothing to do ("stand on the left leg"): perhaps a pose
        partless = partless or (kind is None and bool(a.moving) and not (a.said or a.modifiers))
        match = None
        if (left or partless) and not a.unsupported:
            # the encoder is loaded only when a clause needs it: now, or in the background
            matcher.load() if wait else matcher.start()
        # a hedge or filler the tables lack ("honestly", "totally") says nothing about the edit
        # (a table word the tables could not place, "right", "slowly", means something here)
        idle = matcher.harmless([w for w in left if w not in NEVER_GUESSED and not self.reads_alone(w, grid)]) \
            if left and matcher.ready and not a.unsupported else {}
        if idle:
            r.understood += [f"'{w}' (filler)" for w in idle]
            left = [w for w in left if w not in idle]
        if (left or partless) and matcher.ready and not a.unsupported:
            match = self.best_match(matcher, plain(meaning or r.text, idle),
                                    [w for w in left if w not in NEVER_GUESSED], a, kind)
            if match is not None:
                kind = self.merge(a, match, kind)
                r.understood.append(f"read as '{match.intent.name}' ({match.score:.2f} like "
                                    f"'{match.exemplar}')")
            else:
                match = None
        unknown = [w for w in left if w in NEVER_GUESSED or match is None or not match.explains(w)]
        if unknown and kind is not None and matcher.ready and not a.unsupported \
                and not set(unknown) & NEVER_GUESSED:
            # words the reading does not need ("stop dead at fr 60", "for the vtuber model lol")
            weightless = matcher.weightless(r.text, unknown)
            if len(weightless) == len(unknown):
                r.understood += [f"'{w}' (no edit of its own: the clause means the same without it)"
                                 for w in weightless]
                unknown = []
        if not unknown and kind is None and (a.goes_on or a.remark) and not a.mentions:
            return Clause(r, a, grid, (0, len(grid)), idle=True)   # "then let the last third play as it is"
        if not unknown and kind is None and (a.said or a.replaced or a.modifiers) \
                and not (a.mentions or a.unsupported):
            return Clause(r, a, grid, (0, len(grid)), prefix=True)
        if not unknown and kind is None and a.rest and not (a.mentions or a.actions or a.said):
            return Clause(r, a, grid, (0, len(grid)), idle=True)   # "..., keep the rest"
        if not unknown and kind is None and self.as_in_the_source(a, grid):
            return Clause(r, a, grid, (0, len(grid)), idle=True)   # "walk, then stop at the end"
        if not unknown and kind is None and all(w in V.STOPWORDS or w in idle for w in r.text.split()):
            return Clause(r, a, grid, (0, len(grid)), idle=True)   # "..., just that", "thanks!"
        if unknown or kind is None:
            raise self.not_understood(r, a, unknown, matcher)
        window = selection or a.said or (0, len(grid))
        c = Clause(r, a, grid, window, notes=[f"not done: {why}" for why in a.unsupported + a.details],
                   match=match)
        self.resolve_other_side(c)
        self.resolve_replaced_side(c)
        if kind == "direction":
            self.resolve_vague_sides(c)
        if kind in ("action", "direction") and ({"instead", "only"} & set(a.modifiers)
                                                or c.other_side) and self.acting_elsewhere(c):
            kind = "substitute"              # the source does it on another side: move it over
        if kind != "substitute" and a.replaced is not None:
            self.take_away_replaced(c)
        if kind == "remove" and a.actions and self.pose_of_directions(a) is not None:
            # "the arm hangs straight down, no swing": a pose held is the swing taken away
            kind = "direction"
            r.understood.append(f"a held pose, without {', '.join(x.name for x in a.actions)}")
        c.kind = kind
        try:
            c.steps += self.builders[kind](c)
        except EditNotUnderstood:
            # the words' own reading cannot be built ("hands behind the head": no codes move a
            # hand back): a pose its meaning matches may still place the limbs
            if match is not None or not (pose := self.pose_match(r, a, kind, matcher, meaning, wait)):
                raise
            c = Clause(r, a, grid, window, notes=c.notes, match=pose)
            c.steps += self.build_pose(c)
        c.steps += self.relations_of(c)
        return c

    def pose_match(self, r: Reading, a: Anchors, kind, matcher: IntentMatcher, meaning, wait
                   ) -> Match | None:
        """The pose intent the clause means, when it is the closest intent and close enough."""
        if a.unsupported:
            return None
        matcher.load() if wait else matcher.start()
        if not matcher.ready:
            return None
        match = matcher.match(meaning or r.text)
        if match.intent.kind != "pose" or match.score < POSE_MIN or not self.fits(a, match, kind):
            return None
        self.merge(a, match, kind)
        r.understood.append(f"read as '{match.intent.name}' ({match.score:.2f} like "
                            f"'{match.exemplar}')")
        return match

    def relations_of(self, c: Clause) -> list[Step]:
        """The clause's cell edits, and the relative positions they imply between the joints
        they moved and the ones they did not (cross_relations)."""
        if not c.steps or any(st.op.name not in CELL_OPS for st in c.steps):
            return []
        after = c.grid
        for st in c.steps:
            after = apply_operation(after, st.op.name, st.op.args, self.codebook)
        s, e = c.window
        new = {int(cid): after[s:e, cid] for cid in np.flatnonzero((after[s:e] != c.grid[s:e]).any(0))}
        return [Step(op, f"follows: {label}") for op, label in self.cross_relations(c.grid, c.window, new)]

    def best_match(self, matcher: IntentMatcher, text: str, words: list[str], a: Anchors,
                   kind: str | None) -> Match | None:
        """The closest intent, if it fits what the anchors read and explains the words the
        tables left; else the closest described pose (from POSE_MIN) that does both, else the
        closest intent if it fits at all."""
        top = matcher.match(text, words)
        fit = top.score >= (POSE_MIN if top.intent.kind == "pose" else CLAUSE_MIN) \
            and self.fits(a, top, kind)
        if fit and all(top.explains(w) for w in words):
            return top
        scores = matcher.per_intent(matcher.embed([text]))[0]
        said = self.pose_of_directions(a)       # the directions name it: close is enough
        first = [i for i, it in enumerate(matcher.intents) if said and it.args.get("pose") == said.name]
        # the closest intents, and every pose the words' directions agree with (a short clause
        # scores by its body part: "arms out front" is closer to "arms out to the sides")
        agreed = [i for i in np.argsort(-scores) if self.agreed_pose(a, matcher.intents[i])]
        for i in dict.fromkeys(first + list(np.argsort(-scores)[:CANDIDATES]) + agreed):
            intent = matcher.intents[i]
            least = CLAUSE_MIN if (said and intent.args.get("pose") == said.name) \
                or self.agreed_pose(a, intent) else POSE_MIN
            if intent.kind != "pose" or scores[i] < least or intent is top.intent \
                    or not self.fits(a, Match(intent, 0, "", {}), kind):
                continue
            m = matcher.match(text, words, among=lambda it, intent=intent: it is intent)
            # a pose the clause is not closest to explains a word only when clearly close to it
            if all(m.explains(w) and (m.says(w) or m.word_scores.get(w, 0.0) >= POSE_WORD_MIN)
                   for w in words):
                return m
        return top if fit else None

    @staticmethod
    def agreed_pose(a: Anchors, intent) -> bool:
        """A pose the words' own directions all agree with, and that names one of them."""
        if intent.kind != "pose" or not a.directions:
            return False
        pose = P.POSE_BY_NAME[intent.args["pose"]]
        return all(d.name in pose.agrees for d, _ in a.directions)

    @staticmethod
    def fits(a: Anchors, match: Match, kind: str | None) -> bool:
        """The intent may fill in for the anchors: it agrees with the directions they read (an
        intent never turns "bend" into "lean"), and overrides another kind only when close."""
        direction = match.intent.args.get("direction")
        if a.directions and direction and not any(d.name == direction for d, _ in a.directions):
            return False
        if match.intent.kind == "pose":
            # a described pose says more than the directions it reads as; its limb must be named
            pose = P.POSE_BY_NAME[match.intent.args["pose"]]
            # (a part that is no limb, "over the chest", is where the pose puts it)
            # ("elbows tucked in, no flaring": a removal of nothing the tables know says how
            # the pose looks)
            removes_nothing = kind == "remove" and not (a.actions or a.signs or a.replaced)
            return ((kind in POSE_OVER or removes_nothing)
                    and all(d.name in pose.agrees for d, _ in a.directions)
                    and all(P.LIMB_OF.get(m.part.name, pose.limb) == pose.limb for m in a.moving))
        return kind in (None, match.intent.kind)

    def merge(self, a: Anchors, match: Match, kind: str | None) -> str:
        """Fill what the anchors left open from the matched intent; the intent's kind."""
        args = match.intent.args
        if "direction" in args and not any(d.name == args["direction"] for d, _ in a.directions):
            d = next(d for d in V.DIRECTIONS if d.name == args["direction"] and d.kind == "verb")
            a.directions = a.directions + [(d, "comparative" if a.markers else "verb")]
        if "parts" in args and not a.moving:
            a.mentions = a.mentions + [Mention(p, ("L", "R") if p.plural else (), p.name, False)
                                       for p in V.PARTS if p.name in args["parts"]]
        if "action" in args and not any(x.name == args["action"] for x in a.actions):
            a.actions = a.actions + [x for x in V.ACTIONS if x.name == args["action"]]
        if "target" in args and not a.contacts:
            a.contacts = [(T.CONTACT_BY_NAME[args["target"]], ())]
        if "factor" in args and a.speed is None:
            a.speed = PACE.strengthened(float(args["factor"]), a.strength)
        if "mood" in args and not a.moods:
            a.moods = [m for m in MOODS.MOODS if m.name == args["mood"]]
        if "pose" in args:
            a.pose = P.POSE_BY_NAME[args["pose"]]
        return match.intent.kind

    def not_understood(self, r: Reading, a: Anchors, unknown: list[str],
                       matcher: IntentMatcher) -> EditNotUnderstood:
        said = ", ".join(r.understood) or "nothing"
        why = ("; " + "; ".join(a.unsupported)) if a.unsupported else ""
        if unknown:
            loading = ("" if matcher.ready or matcher.state.startswith("failed")
                       else " (the meaning matcher is still loading)")
            return EditNotUnderstood(f"{r.text!r}: understood {said}; not understood: "
                                     + ", ".join(f"'{w}'" for w in unknown) + loading + why)
        missing = ("what to do with it (try raise, lower, bend, straighten, spread, wave, "
                   "stop ..., slower, faster)" if a.mentions or r.understood
                   else "a body part, a movement or a speed I know")
        return EditNotUnderstood(f"{r.text!r}: understood {said}; missing {missing}{why}")

    # -- the readers --------------------------------------------------------------------------

    def action_times(self, r: Reading, grid) -> list[When]:
        """"while waving", "when he kicks", "during the turn", "after the jump": the steps where
        the source's codes show the action (detectors.py)."""
        lead = (r"(?:right |just |soon |shortly |immediately )?(?P<lead>while|whilst|when(?:ever)?|as"
                r"|during|throughout|through|thru|after|before|until|till|once|each time|every time"
                r"|the moment|as soon as|in the middle of|at|on"
                r"|(?:the |that )?(?:bit|part|moment|section|time) (?:where|when))")
        # who does it: a pronoun, or the limb itself ("while the hand is waving")
        who = (r"(?:(?:he|she|they|it|you|we|i|hes|shes|theyre|youre|the person|the figure|the man"
               r"|the woman|the character"
               r"|(?:the|his|her|their) (?:(?:left|right) )?(?:hands?|arms?|legs?|foot|feet)) )?"
               r"(?:to )?(?:is |s |are |re |was |were |does |did |starts |started |begins |began |keeps "
               r"|start |begin )?"
               r"(?:to |on )?")
        # the limb a one-sided action is done with ("while raising the hand"); after a walk or
        # a turn a limb starts the edit ("while he walks the arms swing more")
        limb = r"(?: (?:the|his|her|their|a) (?:(?:left|right) )?(?:hands?|arms?|legs?|foot|feet)(?: up)?)?"
        what = r"(?: hello| goodbye| bye| hi| around)?"
        out = []
        for sign in D.SIGNS:
            obj = (limb if sign.sided else "") + what
            for m in r.find(rf"{lead} {who}(?:(?:the|a|his|her|their) )?(?:{sign.pattern}){obj}",
                            f"time: {sign.name}"):
                try:
                    steps = D.action_steps(grid, sign, self.codebook)
                except D.Undetectable as exc:
                    raise EditNotUnderstood(f"{r.text!r}: '{m[0]}': {exc}") from None
                found = D.runs(steps)
                if not found and sign.name in D.NEAREST:       # "while he runs": a slow jog
                    found = D.runs(D.action_steps(grid, D.SIGN_BY_NAME[D.NEAREST[sign.name]],
                                                  self.codebook))
                if not found:
                    raise EditNotUnderstood(f"{r.text!r}: '{m[0]}': the source's codes never "
                                            f"show {sign.gerund}, so there is no time to "
                                            f"edit by")
                s, e = max(found, key=lambda w: (w[1] - w[0], -w[0]))
                lead_word = m["lead"]
                if lead_word in ("at", "on") and not re.search(rf"\b(?:the|his|her|their|a) (?:{sign.pattern})", m[0]):
                    continue                   # "at the kick", "on the jump"; not "at waving"
                if lead_word == "after":
                    out.append(When(m[0], e, None) if e < len(grid) else When(m[0], s, e))
                elif lead_word in ("before", "until", "till"):
                    # an action under way from the first step: "before" it is the clip's start,
                    # a point (a pause goes there)
                    out.append(When(m[0], 0, s) if s > 0 else When(m[0], 0))
                else:
                    out.append(When(m[0], s, e))
        return out

    @staticmethod
    def moods_of(r: Reading) -> tuple[list, bool]:
        """The moods a clause names, and whether they are only the ones it says it does not
        want ("not so sad": left out beside another mood, alone a mood turned down)."""
        unwanted = [m for m in MOODS.MOODS
                    if r.find(rf"{MOODS.NEGATED}(?:{m.pattern})", f"mood not wanted: {m.name}")]
        wanted = [m for m in MOODS.MOODS if r.find(m.pattern, f"mood: {m.name}")]
        return (wanted, False) if wanted or not unwanted else (unwanted, True)

    def contacts(self, r: Reading) -> list:
        """(Contact, target sides) for "on the hips", "touch the left knee", ..."""
        found = []
        for contact in T.CONTACTS:
            # "bend at the waist" says where the body folds (a lean), not a contact
            pattern = (rf"(?<!closer )(?<!nearer )(?<!bend )(?<!bends )(?<!bent )(?<!bending )"
                       rf"(?:{T.CONTACT_LEAD})(?:(?:the|his|her|their|each"
                       rf"|both) )?(?:(?P<side>left|right|both|other|opposite) )?"
                       rf"(?:(?:the|his|her) )?(?:{contact.pattern})")
            for m in r.find(pattern, f"contact: {contact.name}"):
                sides = V.SIDES.get(m["side"] or "", ())
                found.append((contact, sides))
        if found:                         # "rest the hand on the knee": the verb of a contact
            r.find(T.CONTACT_VERBS, "contact")
        return found

    def mentions(self, r: Reading) -> list[Mention]:
        found = []
        for part in V.PARTS:
            forms = f"(?P<pl>{part.plural})|(?P<sg>{part.singular})" if part.plural else \
                f"(?P<sg>{part.singular})"
            pattern = rf"(?:(?P<s1>left|right|both|{V.OTHER_SIDE})(?: and (?P<s2>left|right))? )?" \
                      rf"(?:(?:the|his|her|their|your|my) )?(?:{forms})"
            for m in r.find(pattern, "body part"):
                before = r.text[:m.start()]
                # "the other hand"; "switch hands": the other one takes over
                other = m["s1"] in ("other", "opposite") or (
                    not m["s1"] and re.search(rf"\b(?:{V.SWITCH}) (?:the |which )?$", before) is not None)
                sides = () if other else tuple(dict.fromkeys(
                    s for word in (m["s1"], m["s2"]) if word for s in V.SIDES[word]))
                if part.plural and not sides and m["pl"] and not other:
                    sides = ("L", "R")
                ref = re.search(rf"\b(?:{V.REFERENCE_WORDS}) (?:(?:the|his|her|their|your|my) )?$", before)
                if ref and re.search(rf"\b(?:{V.NOMINAL}) of (?:(?:the|his|her|their) )?$", before):
                    ref = None                  # "the raising of the hand": the hand moves
                if ref and re.search(rf"\b(?:{V.SWITCH})(?: (?:it|them|that|this))?(?: over)? to "
                                     r"(?:(?:the|his|her|their) )?$",
                                     before):
                    ref = None                  # "switch to the left hand": it takes over
                one = not sides and not other and m["sg"] is not None and re.search(
                    r"\b(?:a|one|either|any) $", before) is not None
                found.append(Mention(part, sides, m[0], ref is not None, other, one))
        for m in r.find(rf"(?<!to )(?<!of )(?<!to the )(?<!of the )(?<!each )(?<!one )"
                        rf"(?:the )?(?P<s>left|right|{V.OTHER_SIDE})"
                        rf"(?: one| side(?! of)|(?= (?:instead|only|alone|too|not)\b)"
                        rf"|(?= (?:{V.STATE_VERBS}|{V.CLAUSE_VERBS})\b)|$)",
                        "body part"):
            part = next((x.part for x in found if x.part.plural), V.PARTS[0])
            other = m["s"] in ("other", "opposite")
            found.append(Mention(part, () if other else V.SIDES[m["s"]], m[0], False, other))
        sided = [m.sides for m in found if m.sides and m.part.plural]
        for men in found:                    # "the right arm at the elbow": the elbow is right
            if men.ambiguous and sided and not men.other:
                men.sides = sided[0]
        return found

    def speed(self, r: Reading) -> float | None:
        """The time-stretch factor the clause's speed words say (pace.py), or None."""
        factor = None
        for pattern, rule in PACE.MULTIPLES:
            if (m := r.find(pattern, "speed")):
                factor = float(rule(m[0]))
                break
        rate = None if factor is not None else next(
            (PACE.rate(m) for m in r.find(PACE.RATE, "speed: a rate")), None)
        if factor is None:
            factor = self.pace_words(r)
        if rate is not None and rate > 0:
            # a rate beside a pace word is its amount ("slow the wave 2x": twice as slow);
            # alone, a player's rate ("2x": twice as fast, "0.5x": half speed)
            slow = factor is not None and factor > 1
            factor = max(rate, 1 / rate) if slow else (
                min(rate, 1 / rate) if factor is not None else 1 / rate)
        if factor is not None:
            r.find(PACE.PACE, "speed")       # "at a relaxed pace": the pace noun says nothing more
        return factor

    def pace_words(self, r: Reading) -> float | None:
        """A pace said in words ("pick up the pace", "slow it right down"), scaled by a strength
        word beside it."""
        found = None
        for verb, particle, factor in PACE.SPLIT_VERBS:
            gap = rf"(?=(?: \w+){{0,{PACE.SPLIT_GAP}}}? {particle}\b)"
            if r.find(rf"(?:{verb}){gap}", "speed"):
                r.find(particle, "speed")         # its particle, after it
                found = factor
                break
        if found is None:
            found = next((f for pattern, f in PACE.SPEEDS if r.find(pattern, "speed")), None)
        if found is None:
            return None
        for pattern, f in PACE.SPEEDS:        # the same pace said again ("like slow-mo"): the
            if (f > 1) == (found > 1) and r.find(pattern, "speed"):        # strongest counts
                found = max(found, f) if found > 1 else min(found, f)
        # a strength word read later scales it; peek without consuming
        strength = next((name for name, pat in V.STRENGTHS if _regex(pat).search(r.text)),
                        "normal")
        return PACE.strengthened(float(found), strength)

    def directions(self, r: Reading) -> list[tuple[V.Direction, str]]:
        """(direction, kind) per direction named; comparative if any of its words is one."""
        found: dict[str, tuple[V.Direction, str]] = {}
        for d in V.DIRECTIONS:
            if r.find(d.pattern, f"direction: {d.name}"):
                first, kind = found.get(d.name, (d, d.kind))
                found[d.name] = (first, "comparative" if "comparative" in (kind, d.kind) else kind)
        return list(found.values())

    # -- sides that depend on the source ------------------------------------------------------

    def sign_of(self, c: Clause, part: V.Part | None = None) -> D.Sign | None:
        """The detector for what the clause is about: its action, else its direction (a sided
        one, done with ``part``'s limb when given)."""
        names = [x.name for x in c.a.actions] + [d.name.split()[0] for d, _ in c.a.directions]
        limb = D.LIMB.get(part.name) if part is not None else None
        return next((D.SIGN_BY_NAME[n] for n in names if n in D.SIGN_BY_NAME
                     and D.SIGN_BY_NAME[n].sided and limb in (None, D.SIGN_BY_NAME[n].part)),
                    None)

    def acting_side(self, c: Clause, part: V.Part) -> str | None:
        """The side whose part does the clause's action in the source (the one that does it
        more when both do), else the one whose limb's codes show its one-sided actions more
        ("use the other foot" on a kick), else the side whose part moves the most; None when
        alike."""
        sign = self.sign_of(c, part)
        if sign is None:
            # "do it with the opposite arm": what the source's limb does, a held raise included
            # (a held limb changes few codes, so moving more would not find it)
            limb = D.LIMB.get(part.name)
            steps = {"L": 0, "R": 0}
            for s in D.SIGNS:
                if s.sided and s.part == limb:
                    try:
                        for k, n in D.acting_sides(c.grid, s, self.codebook).items():
                            steps[k] += n
                    except D.Undetectable:
                        continue
            top = max(steps, key=lambda k: steps[k])
            low = steps["R" if top == "L" else "L"]
            return top if steps[top] > MOVES_MORE * low else self.mover(c.grid, part)
        acting = self.acting(c, sign)
        if len(acting) != 1:
            try:
                counts = D.acting_sides(c.grid, sign, self.codebook)
            except D.Undetectable:
                return None
            return None if counts["L"] == counts["R"] else max(counts, key=lambda k: counts[k])
        return acting[0]

    def resolve_other_side(self, c: Clause) -> None:
        """"the other hand": the side that does not act in the source."""
        for m in c.a.mentions:
            if not m.other:
                continue
            acting = self.acting_side(c, m.part)
            if acting is None:
                raise EditNotUnderstood(f"{c.r.text!r}: '{m.text}': both sides act alike in the "
                                        f"source, so there is no other one; say left or right")
            m.sides = ("L",) if acting == "R" else ("R",)
            m.other, c.other_side = False, True
            c.r.understood.append(f"'{m.text}' = the {V.SIDE_NAMES[m.sides[0]]} one (the "
                                  f"{V.SIDE_NAMES[acting]} one acts in the source)")

    def other_than_earlier(self, r: Reading, a: Anchors, grid) -> None:
        """"only the right hand goes up, the other stays down": where the source does not say
        which side is the other (both act alike), the side not named by the clauses before; what
        it does is this clause's own (no substitution)."""
        if len(r.earlier) != 1:
            return
        for m in a.moving:
            if m.other and self.acting_side(Clause(r, a, grid, (0, len(grid))), m.part) is None:
                m.sides, m.other = (("L",) if r.earlier[0] == "R" else ("R",)), False
                r.understood.append(f"'{m.text}' = the {V.SIDE_NAMES[m.sides[0]]} one (the other "
                                    "one was named before)")

    def resolve_replaced_side(self, c: Clause) -> None:
        """"instead of waving, hold the hand up": the hand is the one that did what is replaced."""
        sign = (c.a.replaced or (None, None))[0]
        if sign is None or not sign.sided:
            return
        for m in c.a.moving:
            if m.ambiguous and D.LIMB.get(m.part.name) == sign.part and (acting := self.acting(c, sign)):
                m.sides = tuple(acting)
                c.r.understood.append(f"'{m.text}' = the {' and '.join(V.SIDE_NAMES[x] for x in acting)}"
                                      f" one (it does the {sign.name} in the source)")

    def resolve_vague_sides(self, c: Clause) -> None:
        """"lower the arm", "less knee bend": a paired part named without a side is the side
        that acts (or moves the most) in the source; failing that, both for a joint's bend
        (V.BOTH_WHEN_VAGUE: people bend both knees), else it stays vague and is asked about."""
        if not c.a.moving and not any(d.default_part for d, _ in c.a.directions):
            # "the raise should be much higher": the limb that does it in the source
            for d, _ in c.a.directions:
                sign = D.SIGN_BY_NAME.get(d.name)
                acting = self.acting(c, sign) if sign is not None and sign.sided else []
                part = next((p for p in V.PARTS if sign is not None and p.name == sign.part), None)
                if acting and part is not None:
                    c.a.mentions.append(Mention(part, tuple(acting), part.name, False))
                    c.r.understood.append(f"the {' and '.join(V.SIDE_NAMES[s] for s in acting)} "
                                          f"{part.name} (it does {d.name} in the source)")
                    break
        for m in c.a.moving:
            if not m.ambiguous or m.other:
                continue
            doing = [D.SIGN_BY_NAME[n] for n in c.a.doing if n in D.SIGN_BY_NAME]
            acting = [s for sign in doing for s in self.acting(c, sign)]
            side = acting[0] if len(set(acting)) == 1 else self.acting_side(c, m.part)
            if side is not None:
                m.sides = (side,)
                c.r.understood.append(f"'{m.text}' = the {V.SIDE_NAMES[side]} one (it acts in "
                                      f"the source)")
            elif any(d.moves[0][0] in V.BOTH_WHEN_VAGUE for d, _ in c.a.directions):
                m.sides = ("L", "R")
                c.r.understood.append(f"'{m.text}' = both")

    # -- the builders, one per kind -------------------------------------------------------------

    def whole(self, c: Clause) -> None:
        c.parts |= set(ALL_PARTS)

    def build_mirror(self, c: Clause) -> list[Step]:
        """The window's codes mirrored, and the body playing the source's mirror image (a
        PoseGoal: the decoded mirror of the codes alone lands 15-25 cm off it)."""
        self.whole(c)
        c.goals.append(PoseGoal(BODY_PARTS, c.window, mirror=True))
        return [Step(Operation("mirror_window", {"start": c.window[0], "end": c.window[1]}),
                     f"mirror {span(*c.window)} left/right")]

    def build_pause(self, c: Clause) -> list[Step]:
        """Insert held steps that stand still: the pose of the step before, with the trajectory
        and the legs of standing (as a stop), and a RootGoal over them."""
        timed = any(w.duration for w in c.a.whens) and not c.a.selected
        part = next((w for w in c.a.whens if w.duration is None and w.start is not None
                     and w.end is not None), None)
        # "freeze at the end", "pause for the last part": nothing follows to resume, so the
        # motion stops there and stays stopped (a stop, not inserted steps)
        if not timed and part is not None and part.anchor_end and not c.a.selected:
            c.notes.append("a pause that lasts to the end: a stop")
            return self.build_stop(c)
        self.whole(c)
        n = c.window[1] - c.window[0] if timed else round(V.PAUSE_SECONDS * STEPS_PER_SECOND)
        # "pause (for 2 s) in the middle": halfway through the part named, not at its edge;
        # "after 2 s", "halfway" (a point, open to the clip's end) or no time: where it starts
        s = c.window[0] if part is None or c.a.selected else \
            min(len(c.grid), (max(0, math.floor(part.start)) + min(len(c.grid), math.ceil(part.end))) // 2)
        if c.a.holds and not timed and not c.a.selected:
            # "freeze on the halfway count, hold it like a statue": the freeze lasts, a stop
            c.window = (s, len(c.grid))
            c.notes.append("a pause that is held: a stop from there on")
            return self.build_stop(c)
        block = np.repeat(c.grid[max(s - 1, 0)][None], n, axis=0)
        for cat, word in self.standing():
            block[:, cat.id] = cat.type.words.index(word)
        c.goals.append(RootGoal((s, s + n), max_speed=T.STOP_SPEED, plant_feet=True))
        c.point = s
        return [Step(Operation("insert_steps", {"start": s, "steps": block.tolist()}),
                     f"pause {n} steps at step {s}, standing still")]

    def standing(self) -> list:
        """(category, word) of standing still: the trajectory's and the legs' codes."""
        return [(cat, word) for cat in self.codebook.categories
                if (word := T.STILL.get(cat.type.name)
                    or T.STANDING.get((cat.type.name, cat.name))) is not None]

    def build_cut(self, c: Clause) -> list[Step]:
        if c.window == (0, len(c.grid)):
            raise EditNotUnderstood(f"{c.r.text!r}: cutting every step would leave nothing")
        self.whole(c)
        return [Step(Operation("delete_steps", {"start": c.window[0], "end": c.window[1]}),
                     f"cut {span(*c.window)}")]

    def build_stop(self, c: Clause) -> list[Step]:
        """Stand still over the window: the trajectory codes of standing, the legs' codes of
        standing, and a RootGoal that stops the root and plants the feet."""
        L = len(c.grid)
        if not c.a.timed:
            c.window = (L - max(1, round(L / 3)), L)
            c.notes.append(f"stop: no time said, the end ({span(*c.window)})")
        s, e = c.window
        steps = []
        for cat, word in self.standing():
            new = [cat.type.words.index(word)] * (e - s)
            if (c.grid[s:e, cat.id] != new).any():
                steps.append(Step(Operation("set_codes", {"category": cat.id, "start": s,
                                                          "levels": new}), "stand still"))
        if not any(cat.type.name in T.STILL for cat in self.codebook.categories):
            c.notes.append("this codebook has no trajectory codes: the root goal stops it")
        c.goals.append(RootGoal((s, e), max_speed=T.STOP_SPEED, plant_feet=True))
        c.parts |= {"left leg", "right leg", "left foot", "right foot", "trajectory"}
        return steps

    def build_remove(self, c: Clause, sign: D.Sign | None = None) -> list[Step]:
        """Take an action (or a named part's movement) away: its parts return to a step of the
        source without it (else to the rest pose of targets.REST) over the window."""
        r, a, grid = c.r, c.a, c.grid
        s, e = c.window
        named = [m for m in a.moving if not m.ambiguous]
        sign = sign or next((D.SIGN_BY_NAME[x.name] for x in a.actions
                             if x.name in D.SIGN_BY_NAME), None) or self.sign_of(c) \
            or next(iter(a.signs), None)
        vague = [m for m in a.mentions if m.ambiguous]     # "no raising of the hand"
        if vague and not named and (acting := self.acting_side(c, vague[0].part)):
            named = [Mention(vague[0].part, (acting,), vague[0].text, False)]   # the one that acts
            sign = sign or self.sign_of(c)
        if not named and not a.actions and not a.mentions and sign is not None:
            # "remove the bow", "no more raising": the part that does it (each side that does)
            doing = tuple(self.acting(c, sign)) if sign.sided else ()
            if sign.sided and not doing:
                raise EditNotUnderstood(f"{r.text!r}: the source shows no {sign.gerund} to take "
                                        f"away")
            named = [Mention(next(p for p in V.PARTS if p.name == sign.part), doing,
                             sign.gerund, False)]
        if named or not a.actions:
            if not named:
                raise EditNotUnderstood(f"{r.text!r}: which {a.mentions[0].part.name}? say left, "
                                        f"right or both")
            body_parts = [bp for m in named for bp in m.body_parts()]
            if sign is not None and sign.sided:     # the hand's raise is the whole arm's
                limb = next(p for p in V.PARTS if p.name == sign.part)
                body_parts += [bp for m in named
                               for bp in Mention(limb, m.sides, "", False).body_parts()]
            who = " and ".join(m.text for m in named)
        else:
            body_parts, names = [], []
            for x in a.actions:
                sides = self.edits.active_sides(grid, c.window, x) if x.sided else [""]
                body_parts += [bp.format(side=side) for bp in x.body_parts for side in sides]
                names.append(x.name + (f" ({' and '.join(sides)})" if x.sided else ""))
            who = " and ".join(names)
        c.parts |= set(body_parts)
        rest: int | None = s
        if sign is not None:
            try:
                showing = D.action_steps(grid, sign, self.codebook)
            except D.Undetectable:
                showing = np.zeros(len(grid), bool)
            if showing[s]:
                calm = np.flatnonzero(~showing)
                before, after = calm[calm < s], calm[calm >= e]
                rest = (int(before[-1]) if len(before) else int(after[0]) if len(after)
                        else None)
        steps = []
        # categories of the removed parts only (with the torso as a reference): the distance
        # between the hands stays with the hand that goes on, and the trunk's own tilts (pelvis
        # vs shoulder) stay with the trunk (a bow in the wave's place)
        # (the root's path is the trajectory's, not the trunk's: a bow taken away keeps it)
        cats = [cid for cid in self.edits.part_categories(body_parts)
                if set(bps := self.codebook.categories[cid].body_parts) - {"torso", "head"}
                <= set(body_parts) and bps[0] in body_parts
                and self.codebook.categories[cid].type.name not in T.STILL]
        held = grid[rest, cats] if rest is not None else self.rest_levels(cats)
        if sign is not None and sign.rest == "rest":     # the trunk upright, not as the source stoops
            held = [level if rest is None else self.rest_levels([cid], int(level))[0]
                    for cid, level in zip(cats, held)]
            rest = None
        for cid, level in zip(cats, held):
            new = [int(level)] * (e - s)
            if (grid[s:e, cid] != new).any():
                where = f"from step {rest}" if rest is not None else "at rest"
                steps.append(Step(Operation("set_codes", {"category": cid, "start": s,
                                                          "levels": new}),
                                  f"stop {who}: hold {where}"))
        self.ground_goals(c, steps)
        return steps

    def cross_relations(self, grid, window, new: dict) -> list[tuple[Operation, str]]:
        """Relative positions between a joint that changed and one that did not, derived through
        a reference both are compared to: the left hand back at rest below the neck while the
        right stays above it puts "L-hand vs R-hand" at "below" (a held "level" would keep the
        hands together). ``new``: category → its new levels over the window."""
        s, e = window
        by_joints = {(c.type.name, c.joints): c for c in self.codebook.categories}
        out = []
        for c in self.codebook.categories:
            if not c.type.antisymmetric or c.id in new or len(c.joints) != 2:
                continue
            a, b = c.joints
            for (type_name, joints), via_a in by_joints.items():
                if type_name != c.type.name or len(joints) != 2 or joints[0] != a:
                    continue
                ref = joints[1]
                via_b = by_joints.get((type_name, (b, ref)))
                if via_b is None \
                        or (via_a.id in new) == (via_b.id in new):
                    continue                         # exactly one of the two joints changed
                la = np.asarray(new.get(via_a.id, grid[s:e, via_a.id]))
                lb = np.asarray(new.get(via_b.id, grid[s:e, via_b.id]))
                levels = np.clip(la - lb + c.size // 2, 0, c.size - 1)
                if (levels != grid[s:e, c.id]).any():
                    out.append((Operation("set_codes", {"category": c.id, "start": s,
                                                        "levels": levels.tolist()}),
                                f"{c.meaning} through {ref}"))
                break
        return out

    def rest_levels(self, cats: list[int], otherwise: int | None = None) -> list[int]:
        """The rest codes (targets.REST, mirrored for the left) where the table has one, else
        ``otherwise`` or the category's middle level."""
        table = {}
        for (type_name, name), word in T.REST.items():
            cat = self.edits.by_name.get((type_name, name))
            if cat is None:
                continue
            level = cat.type.words.index(word)
            table[cat.id] = level
            mirror, (ml,) = self.edits.mirrored(cat, [level])
            table[mirror.id] = ml
        return [table.get(cid, self.codebook.categories[cid].size // 2 if otherwise is None else otherwise)
                for cid in cats]

    def build_contact(self, c: Clause) -> list[Step]:
        """A hand on a body point: a JointGoal per hand, and the codes that agree with it."""
        s, e = c.window
        movers = [m for m in c.a.moving if m.part.name in ("hand", "arm")]
        elbow_out = any(m.part.name == "elbow" for m in c.a.moving) and \
            any(d.name == "spread" for d, _ in c.a.directions)
        steps = []
        for contact, target_sides in c.a.contacts:
            hands = tuple(side for m in movers for side in m.sides)
            if not hands and movers and contact.sided and target_sides:
                hands = target_sides
            if not hands:
                plural = any(m.part.plural and m.text.endswith("s") for m in movers)
                if target_sides:
                    hands = (target_sides if contact.pairing == "same" else
                             tuple("L" if t == "R" else "R" for t in target_sides))
                elif plural or (contact.sided and not movers):
                    hands = ("L", "R")
                else:
                    hands = ("R",)
                    c.notes.append(f"{contact.name}: no hand named, the right one is used")
            for hand in dict.fromkeys(hands):
                if contact.sided:
                    tside = (target_sides[0] if len(target_sides) == 1 else
                             hand if contact.pairing == "same" or len(hands) > 1
                             else ("L" if hand == "R" else "R"))
                else:
                    tside = ""
                target = contact.target.format(s=tside)
                x, y, z = contact.offset
                c.goals.append(JointGoal(f"{hand}_wrist", target, (s, e), contact.within,
                                         (x if hand == "R" else -x, y, z)))
                c.parts |= {f"{V.SIDE_NAMES[hand]} arm", f"{V.SIDE_NAMES[hand]} hand"}
                if elbow_out or contact.elbow:
                    (ex, ey, ez), within = (contact.elbow or T.ELBOW_OUT[0]), T.ELBOW_OUT[1]
                    if elbow_out:
                        ex = min(ex, T.ELBOW_OUT[0][0])     # out, at least as far as it says
                    c.goals.append(JointGoal(f"{hand}_elbow", f"{hand}_shoulder", (s, e), within,
                                             (ex if hand == "R" else -ex, ey, ez)))
                for cat, level in self.table_codes(contact.codes, hand):
                    if not set(cat.body_parts) & {f"{V.SIDE_NAMES[hand]} arm",
                                                  f"{V.SIDE_NAMES[hand]} hand"}:
                        c.parts |= set(cat.body_parts)        # a bow to reach the floor
                    steps += held_codes(c.grid, cat, level, (s, e),
                                        f"{V.SIDE_NAMES[hand]} hand on the {contact.name}")
            lean = self.edits.by_name.get(("relpos_z", "neck vs pelvis"))
            if contact.bow and lean is not None:     # bend over to reach it (bend.lean_trunk)
                c.goals.append(MeasureGoal(lean.id, (s, e), 1, contact.bow))
                c.parts |= set(lean.body_parts)
        return steps

    def build_speed(self, c: Clause) -> list[Step]:
        """A time stretch: the source's own poses play at the new rate (retime.py), so the plan
        names the trajectory (the root's speed) and only the parts a mood word beside it moves."""
        if not c.a.timed:
            c.window = self.action_window(c) or self.edits.locate(c.grid, c.a.actions,
                                                                  c.a.directions, c.a.mentions)
        c.parts.add("trajectory")
        steps = [Step(Operation("time_stretch", {"start": c.window[0], "end": c.window[1],
                                                 "factor": c.a.speed}),
                      f"play {span(*c.window)} {c.a.speed:.2g}x as long")]
        return steps + self.build_mood(c, own=False)

    def action_window(self, c: Clause) -> tuple[int, int] | None:
        """"hurry up the raising of the hands", "take the bow slower": the steps where the
        source's codes show the action the clause names (detectors.py), or None."""
        for sign in D.SIGNS:
            if sign.name in ("walk", "run") or not _regex(sign.pattern).search(c.r.text):
                continue                                          # "walk faster": the whole walk
            try:
                found = D.action_window(c.grid, sign, self.codebook)
            except D.Undetectable:
                continue
            if found is not None:
                bps = [bp.format(side=side) for p in V.PARTS if p.name == sign.part
                       for bp in p.body_parts for side in ("left", "right")]
                found = D.movement_window(c.grid, found, self.edits.part_categories(bps))
                c.notes.append(f"the speed is about {sign.gerund}, going into it and out: "
                               f"{span(*found)}")
                return found
        return None

    def build_mood(self, c: Clause, own: bool = True) -> list[Step]:
        """A mood's shifts, swings and pace; it names the parts whose codes it writes (the root's
        path stays the source's, retimed where the mood changes the pace)."""
        goals: list = []
        steps = self.edits.moods(c.grid, c.window, c.a.moods, self.less(c), goals)
        self.parts_of_steps(c, steps)
        # "bend the knees a little, kinda bouncy"; "hunch over like an old man" (the trunk the
        # direction implies): the direction said beside the mood is done as well
        # ... and so is an action it adds ("a lil jump, like a happy hop": the jump, happily)
        acts = own and any(x.codes for x in c.a.actions)
        if acts or own and c.a.directions and (c.a.moving or any(d.default_part for d, _ in c.a.directions)):
            said = len(c.goals)
            try:
                steps = (self.build_action(c) if acts else self.build_direction(c)) + steps
            except EditNotUnderstood:        # "sad, shoulders slumped": how the mood looks
                c.notes.append("the body parts named say how the mood looks")
            # the direction's goals over its steps as the mood's slower pace plays them
            resizes = [st.op for st in steps if st.op.name in RESIZES]
            c.goals[said:] = [moved_goal(g, resizes) for g in c.goals[said:]]
            # the words' own direction says how the body goes ("bend the knees more, sneaky
            # like"): the mood keeps its pace and holds, not its measures on other parts
            if any(st.label and not st.label.startswith(tuple(m.name for m in c.a.moods)) for st in steps):
                goals = [g for g in goals if not isinstance(g, MeasureGoal)]
        # a joint the words place ("head hanging low") goes where they say, not where the mood's
        # default puts it (two goals on one joint would pull it between them)
        placed = {g.joint for g in c.goals if isinstance(g, JointGoal)}
        goals = [g for g in goals if not (isinstance(g, JointGoal) and g.joint in placed)]
        c.goals += goals
        c.parts |= {bp for g in goals for bp in (
            self.codebook.categories[g.category].body_parts[:1] if isinstance(g, MeasureGoal)
            else (SMPL22.body_part[SMPL22.index(g.joint)],))}
        return steps

    def build_amplify(self, c: Clause) -> list[Step]:
        steps = self.edits.amplify(c.grid, c.window, c.a.actions, c.a.mentions, self.less(c))
        self.parts_of_steps(c, steps)
        return steps

    def build_action(self, c: Clause) -> list[Step]:
        actions = [x for x in c.a.actions if x.codes]
        steps = self.edits.add(c.grid, c.window, actions, c.a.mentions, c.notes)
        self.parts_of_steps(c, steps, [x for x in actions], c.a.mentions)
        self.bend_goals(c, steps)
        self.ground_goals(c, steps)
        for x in actions:                 # a crouch is held where the body goes, not only coded
            if x.name in P.ACTION_POSES:
                pose = P.POSE_BY_NAME[P.ACTION_POSES[x.name]]
                steps += self.pose_steps(c, pose, self.pose_sides(c, pose))
        return steps

    def build_direction(self, c: Clause) -> list[Step]:
        heads = [m for m in c.a.moving if m.part.name == "head"]
        if heads and all(d.name in T.HEAD for d, _ in c.a.directions):
            steps = self.head_goals(c)
            others = [m for m in c.a.moving if m.part.name != "head"]
            if not others:
                return steps
            # "shoulders slumped, head hanging": the head goes down; the rest where codes say it
            said = c.a.mentions
            c.a.mentions = [m for m in said if m not in heads]
            try:
                return steps + self.build_direction(c)
            except EditNotUnderstood:
                c.notes.append(f"only the head: no codes move the {', '.join(m.part.name for m in others)} that way")
                return steps
            finally:
                c.a.mentions = said
        if not c.a.moving and any(d.default_part for d, _ in c.a.directions):
            # "bow way lower": a direction without a part of its own says how the other goes
            c.a.directions = [(d, k) for d, k in c.a.directions if d.default_part]
        comparative = bool(c.a.markers) or any(k == "comparative" for _, k in c.a.directions)
        steps = self.edits.modify(c.r, c.grid, c.window, c.a.directions, c.a.mentions,
                                  comparative, c.a.strength, self.less(c))
        moving = c.a.moving or [Mention(p, (), p.name, False) for p in V.PARTS
                                for d, _ in c.a.directions if p.name == d.default_part]
        c.parts |= {bp for m in moving for bp in m.body_parts()}
        hinges = self.hinges_of(c) if c.a.degrees is not None else []
        if c.a.degrees is not None and not hinges:
            if not any(d.name in T.DEEP for d, _ in c.a.directions):
                raise EditNotUnderstood(f"{c.r.text!r}: an angle in degrees is for a knee, an "
                                        f"elbow or the trunk's lean")
            # "bow almost 90 degrees": a deep bow (the goal's margin, past the source's)
            c.a.strength = "strong" if c.a.degrees >= V.DEEP_DEGREES else c.a.strength
        if comparative and (c.a.amount is not None or c.a.degrees is not None and hinges):
            steps, hinges = self.by_amount(c, steps), []
        elif comparative and c.a.strength == "weak":
            steps = self.slightly(c, steps)
        if hinges:
            steps = self.at_degrees(c, steps, hinges)
        elif comparative:
            self.degree_goals(c, steps)
        else:
            self.bend_goals(c, steps)
        self.together_goals(c, comparative)
        self.deep_goals(c)
        knee_up = c.a.height in T.KNEE_HEIGHTS and all(m.part.name == "knee" for m in c.a.moving)
        if c.a.height is not None and not knee_up:
            self.height_goals(c)
        elif knee_up:                    # "right knee up to hip height": the knee lifted (the pose)
            steps += self.direction_pose(c)
        elif not c.a.contacts and (not comparative or self.narrow_for_pose(c)):
            pose = self.pose_of_directions(c.a)
            if pose is not None and self.on_each_step(c, pose):
                # the lift on each step says it all: the directions' codes over the whole
                # window ("knee above the other") would lift the leg through its stances too
                legs = {n for m in c.a.moving for n in m.body_parts()}
                steps = [st for st in steps if "category" not in st.op.args or not legs
                         & set(self.codebook.categories[st.op.args["category"]].body_parts)]
            steps += self.direction_pose(c)
        self.apart_goals(c, comparative)
        return steps

    def slightly(self, c: Clause, steps: list[Step]) -> list[Step]:
        """"a bit lower", "slightly higher": a position's three levels are ±15 cm bands, so
        even one level moves a hand 30 cm; a weak shift of such a code is a MeasureGoal of
        targets.SLIGHTLY past the source instead."""
        out = []
        for st in steps:
            cats = [self.codebook.categories[i] for i in st.op.args.get("categories", [])]
            if st.op.name != "shift_levels" or not cats or any(cat.type.name not in T.SLIGHTLY
                                                               for cat in cats):
                out.append(st)
                continue
            for cat in cats:
                c.goals.append(MeasureGoal(cat.id, c.window, int(np.sign(st.op.args["delta"])),
                                           T.SLIGHTLY[cat.type.name]))
        return out

    def by_amount(self, c: Clause, steps: list[Step]) -> list[Step]:
        """"10 cm lower", "bend the knees 20 degrees more": a comparative by a stated amount is a
        MeasureGoal that far past the source (metres for distances and positions, degrees for
        a hinge's angle) in place of the level shift."""
        unit = "angle" if c.a.amount is None else "metres"
        amount = c.a.degrees if c.a.amount is None else c.a.amount
        assert amount is not None
        out = []
        for st in steps:
            cats = [self.codebook.categories[i] for i in st.op.args.get("categories", [])]
            fits = [cat for cat in cats if (cat.type.name == "angle") == (unit == "angle")
                    and cat.type.name in T.STATED_UNITS]
            if st.op.name != "shift_levels" or not fits:
                out.append(st)
                continue
            for cat in fits:
                c.goals.append(MeasureGoal(cat.id, c.window, int(np.sign(st.op.args["delta"])), float(amount)))
        if len(out) == len(steps):
            raise EditNotUnderstood(f"{c.r.text!r}: an amount in {'degrees' if unit == 'angle' else 'units'} "
                                    "needs a measure it can move (a hand's height, a gap, a hinge's bend)")
        return out

    def height_goals(self, c: Clause) -> None:
        """"raise the arms to shoulder height": each named hand reaches out in front (to the
        side, when the clause spreads the arms) at the height of that body point
        (targets.HEIGHTS: a JointGoal from its own shoulder)."""
        hands = [(m, side) for m in c.a.moving if P.LIMB_OF.get(m.part.name) == "arm" for side in m.sides]
        if not hands:
            raise EditNotUnderstood(f"{c.r.text!r}: a height ('{c.a.height} height') is where a "
                                    f"hand goes; name the hand or arm")
        assert c.a.height is not None
        x, y, z = T.HEIGHTS[c.a.height]
        sideways = any(d.name == "spread" for d, _ in c.a.directions)   # "out to the sides at ..."
        for _, side in hands:
            out = 1.0 if side == "L" else -1.0                  # x is the body's left
            offset = (out * z, y, 0.0) if sideways else (-out * x, y, z)
            c.goals.append(JointGoal(f"{side}_wrist", f"{side}_shoulder", c.window, T.HEIGHT_WITHIN,
                                     offset))

    def hinges_of(self, c: Clause) -> list:
        """The angle categories of the knees and elbows the clause's moving parts hold."""
        hinges = []
        for m in c.a.moving:
            for joint in m.part.joints:
                kind = joint.partition("_")[2]
                if not kind:                  # spine, neck, head: no sided hinge
                    continue
                for side in m.sides:
                    cat = self.edits.by_name.get(("angle", f"{side}-{kind}"))
                    if cat is not None and cat not in hinges:
                        hinges.append(cat)
        return hinges

    def at_degrees(self, c: Clause, steps: list[Step], hinges: list) -> list[Step]:
        """"keep the elbow bent at a right angle": the named hinges' angle codes set to the
        level holding that angle over the window (bend.py then puts the joint inside it)."""
        assert c.a.degrees is not None
        s, e = c.window
        out = [st for st in steps if st.op.args.get("category") not in {h.id for h in hinges}]
        for cat in hinges:
            level = int(np.searchsorted(np.asarray(cat.type.cuts), c.a.degrees - 1e-6))
            out.append(Step(Operation("set_codes", {"category": cat.id, "start": s,
                                                    "levels": [level] * (e - s)}),
                            f"{cat.meaning}: {cat.type.words[level]}"))
        return out

    def narrow_for_pose(self, c: Clause) -> bool:
        """A comparative whose pose (poses.WIDEN_TO_POSE) the source is still narrower than."""
        pose = self.pose_of_directions(c.a)
        if pose is None or pose.name not in P.WIDEN_TO_POSE or c.a.markers or c.a.strength == "weak":
            return False
        key, word = P.WIDEN_TO_POSE[pose.name]
        cat = self.edits.by_name.get(key)
        s, e = c.window
        return cat is not None and np.median(c.grid[s:e, cat.id]) <= cat.type.words.index(word)

    # -- poses: where the limbs go, relative to the body (poses.py) -----------------------------

    def build_pose(self, c: Clause) -> list[Step]:
        """A pose described freely: a JointGoal per aim of each posed limb, and its codes."""
        assert c.a.pose is not None                      # merge() set it from the match
        return self.pose_steps(c, c.a.pose, self.pose_sides(c, c.a.pose))

    def direction_pose(self, c: Clause) -> list[Step]:
        """The directions read on one kind of limb name a pose ("point ahead with the right
        arm": the arm out in front): its aims and codes besides the directions' own."""
        pose = self.pose_of_directions(c.a)
        return self.pose_steps(c, pose, self.pose_sides(c, pose)) if pose else []

    @staticmethod
    def pose_of_directions(a: Anchors) -> P.Pose | None:
        """The pose (poses.DIRECTION_POSES) that the directions read on the named parts say."""
        said = frozenset(d.name for d, _ in a.directions)
        parts = {m.part.name for m in a.moving}
        refs = {m.part.name for m in a.mentions if m.reference}
        for names, directions, pose_name, allowed in P.DIRECTION_POSES:
            if parts and parts <= set(names) and said == directions and refs <= set(allowed):
                return P.POSE_BY_NAME[pose_name]
        return None

    def pose_sides(self, c: Clause, pose: P.Pose) -> tuple[str, ...]:
        """The sides whose limb takes the pose: the named ones (for a pose on one leg, the other
        leg), else both or, for a one-sided pose, the right one."""
        named = tuple(dict.fromkeys(side for m in c.a.moving if P.LIMB_OF.get(m.part.name) == pose.limb
                                    for side in m.sides))
        if pose.support and not named:        # "balance on the right foot": the contact words
            named = tuple(dict.fromkeys(side for contact, sides in c.a.contacts
                                        if P.LIMB_OF.get(contact.name) == pose.limb for side in sides))
        # "stand on the left leg": the right one lifts; "lift the left leg": the left one does
        lifted = any(d.name == "raise" for d, _ in c.a.directions)
        if pose.support and named and not lifted:
            if len(named) > 1:
                raise EditNotUnderstood(f"{c.r.text!r}: '{pose.name}' stands on one {pose.limb}; "
                                        f"say which (left or right)")
            return ("L",) if named[0] == "R" else ("R",)
        if named:
            return named
        if pose.both and not pose.support:
            return ("L", "R")
        c.notes.append(f"{pose.name}: no side named, the right {pose.limb} is "
                       f"{'lifted' if pose.support else 'used'}")
        return ("R",)

    @staticmethod
    def on_each_step(c: Clause, pose: P.Pose) -> bool:
        """A pose that lifts a leg said of a walk's steps ("lift the right knee high on every
        step, like marching"): the leg goes up on each of its own swings and stands between
        (JointGoal.swings), with no codes held over the whole window, which would hold the
        foot up through every stance while the body walks on."""
        return pose.support and any(x.locomotion for x in c.a.actions)

    def pose_steps(self, c: Clause, pose: P.Pose, sides) -> list[Step]:
        s, e = c.window
        steps = []
        stepwise = self.on_each_step(c, pose)
        have = {(g.joint, g.target) for g in c.goals if isinstance(g, JointGoal)}
        for side in sides:
            other = "L" if side == "R" else "R"
            mirror = 1.0 if side == "R" else -1.0
            for aim in pose.aims:
                joint, target = aim.joint.format(s=side, o=other), aim.target.format(s=side, o=other)
                if (joint, target) in have:
                    continue
                have.add((joint, target))
                x, y, z = aim.offset
                c.goals.append(JointGoal(joint, target, (s, e), aim.within, (x * mirror, y, z), stepwise))
            # a pose that places the other side's limb too (a dab) moves it
            placed = {side} | ({other} if any(a.joint.startswith("{o}") for a in pose.aims) else set())
            c.parts |= {bp.format(side=V.SIDE_NAMES[x]) for x in placed for bp in P.LIMB_PARTS[pose.limb]}
            for cat, level in () if stepwise else self.table_codes(pose.codes, side):
                steps += held_codes(c.grid, cat, level, (s, e), f"{pose.name} ({V.SIDE_NAMES[side]})")
        c.parts |= set(pose.extra_parts)
        c.pose = pose.name
        c.r.understood.append(f"pose: {pose.name} ({', '.join(V.SIDE_NAMES[x] for x in sides)})")
        return steps

    def table_codes(self, codes: dict, side: str) -> list:
        """A table row's codes, written for the right side ((type, name) → word), as (category,
        level) pairs on ``side`` (mirrored for the left); categories this codebook lacks skipped."""
        out = []
        for (type_name, name), word in codes.items():
            cat = self.edits.by_name.get((type_name, name))
            if cat is None:
                continue
            level = cat.type.words.index(word)
            if side == "L":
                cat, (level,) = self.edits.mirrored(cat, [level])
            out.append((cat, int(level)))
        return out

    def apart_goals(self, c: Clause, comparative: bool) -> None:
        """"spread the knees", "hands closer together": the distance between the two sides'
        joints past the source's (targets.APART), where no pose or contact already places them."""
        for d, _ in c.a.directions:
            sign = {"spread": 1, "bring together": -1}.get(d.name)
            if sign is None or (not comparative and sign < 0):
                continue                                # an absolute "together" has its goal
            for m in c.a.moving:
                if set(m.sides) != {"L", "R"}:
                    continue
                # knees brought together turn in over feet that stay (knock-kneed); only
                # spread knees take their feet with them
                for name, margin in T.APART.get(m.part.name, ())[:None if sign > 0 else 1]:
                    cat = self.edits.by_name.get(("distance", name))
                    placed = {g.joint for g in c.goals if isinstance(g, JointGoal)}
                    placed |= {j.replace("_ankle", "_foot") for j in placed}   # a placed ankle places its foot
                    if cat is None or any(j in placed for j in cat.joints) or any(
                            isinstance(g, MeasureGoal) and g.category == cat.id for g in c.goals):
                        continue
                    # "not so wide": the comparative turned around
                    c.goals.append(MeasureGoal(cat.id, c.window, sign * self.less(c), margin))
                self.level_goals(c, m.part.name)

    def head_goals(self, c: Clause) -> list[Step]:
        """"hang the head", "head up": no codes say it; the head placed from the neck
        (targets.HEAD), realized by refinement (the draft shows the codes' motion)."""
        said = list(dict.fromkeys(T.HEAD[d.name] for d, _ in c.a.directions))
        if len(said) != 1:
            raise EditNotUnderstood(f"{c.r.text!r}: the head goes either up or down, not both")
        c.goals.append(JointGoal("head", "neck", c.window, T.HEAD_WITHIN, said[0]))
        c.parts.add("head")
        return []

    def level_goals(self, c: Clause, part: str) -> None:
        """The heights a sideways edit keeps (targets.LEVEL), where no direction moves them."""
        if any(d.name in T.VERTICAL for d, _ in c.a.directions):
            return
        placed = {g.joint for g in c.goals if isinstance(g, JointGoal)}    # a pose places them
        for key in T.LEVEL.get(part, ()):
            cat = self.edits.by_name.get(key)
            if cat is not None and not any(j in placed for j in cat.joints) and not any(
                    isinstance(g, MeasureGoal) and g.category == cat.id for g in c.goals):
                c.goals.append(MeasureGoal(cat.id, c.window, 1, 0.0))

    def deep_goals(self, c: Clause) -> None:
        """A bow is deeper than its code: a MeasureGoal past the source (targets.DEEP); "bow
        less" goes back from the source's by the type's margin (targets.MARGINS)."""
        for d, _ in c.a.directions:
            if d.name in T.DEEP and not any(isinstance(g, MeasureGoal) for g in c.goals):
                type_name, name, direction, margin = T.DEEP[d.name]
                cat = self.edits.by_name.get((type_name, name))
                if cat is None:
                    continue
                if self.less(c) < 0:
                    margin = T.MARGINS.get(type_name, margin)
                elif c.a.strength == "strong" or c.a.markers:
                    margin *= 1.5
                elif c.a.strength == "weak":
                    margin *= 0.5
                c.goals.append(MeasureGoal(cat.id, c.window, direction * self.less(c), margin))

    @staticmethod
    def less(c: Clause) -> int:
        return -1 if -1 in c.a.markers else 1

    def parts_of_steps(self, c: Clause, steps, actions=(), mentions=()) -> None:
        """The named parts of an action or an amplification: its mentions' parts with sides,
        else the body parts of the categories it writes."""
        for m in mentions:
            if not m.reference and m.sides:
                c.parts |= set(m.body_parts())
        for step in steps:
            cats = [step.op.args["category"]] if "category" in step.op.args else \
                step.op.args.get("categories", [])
            for cid in cats:
                c.parts |= set(self.codebook.categories[cid].body_parts[:1])

    # -- degrees past the last level, together, instead -----------------------------------------

    def degree_goals(self, c: Clause, steps: list[Step]) -> None:
        """A comparative as a MeasureGoal: on the types of targets.MEASURED always (a joint's
        bend, read in degrees past the source's), elsewhere on cells already at their
        category's last level (by targets.MARGINS); a refusal where it cannot go on."""
        s, e = c.window
        for step in [st for st in steps if st.op.name == "shift_levels"]:
            delta = step.op.args["delta"]
            for cid in step.op.args["categories"]:
                cat = self.codebook.categories[cid]
                end = cat.size - 1 if delta > 0 else 0
                at_end = c.grid[s:e, cid] == end
                per_level = T.MEASURED.get(cat.type.name)
                if per_level is not None and not at_end.all():
                    c.goals.append(MeasureGoal(cid, (s, e), 1 if delta > 0 else -1,
                                               per_level * abs(delta)))
                    continue
                if not at_end.any():
                    continue
                if (cat.type.name, end if end == 0 else -1) in T.BOUNDED:
                    if at_end.all():
                        raise EditNotUnderstood(
                            f"{c.r.text!r}: {cat.meaning} is already "
                            f"'{cat.type.words[end]}', as far as it can go")
                    continue
                margin = T.MARGINS.get(cat.type.name)
                if margin is not None:
                    c.goals.append(MeasureGoal(cid, (s, e), 1 if delta > 0 else -1, margin))

    def bend_goals(self, c: Clause, steps: list[Step]) -> None:
        """A joint bent or straightened to a code (a squat, "bend the left elbow", "straight
        legs"): its angle also moves past the source's on every frame, by the mean of the
        levels it is set away (targets.MEASURED per level), when they all move one way."""
        for step in [st for st in steps if st.op.name == "set_codes"]:
            cid = step.op.args["category"]
            per_level = T.MEASURED.get(self.codebook.categories[cid].type.name)
            if per_level is None:
                continue
            s = step.op.args["start"]
            new = np.asarray(step.op.args["levels"])
            delta = new - c.grid[s:s + len(new), cid]
            if (delta > 0).any() and (delta < 0).any() or not delta.any():
                continue
            c.goals.append(MeasureGoal(cid, (s, s + len(new)), int(np.sign(delta.sum())),
                                       per_level * float(np.abs(delta).mean())))

    def ground_goals(self, c: Clause, steps: list[Step]) -> None:
        """A foot an edit lifts off the floor (a kick): its height past the source's by
        targets.LIFT on each run of steps whose codes lift it; where they lift both feet (a hop),
        both feet's joints to a hop's height (targets.AIRBORNE); a foot put back on the floor
        where the source lifted it (a kick taken away), its ankle at the floor (PLANTED)."""
        lifted: dict[tuple[int, str, str], np.ndarray] = {}       # (category, side, kind) → steps
        for step in [st for st in steps if st.op.name == "set_codes"]:
            cat = self.codebook.categories[step.op.args["category"]]
            if cat.type.name not in T.LIFT or len(cat.joints) != 1:
                continue
            side, kind = cat.joints[0].split("_", 1)
            s, new = step.op.args["start"], np.asarray(step.op.args["levels"])
            before = c.grid[s:s + len(new), cat.id]
            c.goals += [JointGoal(joint.format(s=side), "floor", (s + a, s + b), T.AIRBORNE_WITHIN,
                                  (0.0, height, 0.0))
                        for a, b in D.runs(new < before, gap=0) for joint, height in T.PLANTED.get(kind, ())]
            mask = np.zeros(len(c.grid), bool)
            mask[s:s + len(new)] = new > before
            lifted[cat.id, side, kind] = mask
        feet = [m for (_, _, kind), m in lifted.items() if kind in T.PLANTED]
        air = np.logical_and.reduce(feet) if len(feet) > 1 else np.zeros(len(c.grid), bool)
        for (cid, _, _), mask in lifted.items():
            margin = T.LIFT[self.codebook.categories[cid].type.name]
            c.goals += [MeasureGoal(cid, run, 1, margin) for run in D.runs(mask & ~air, gap=0)]
        c.goals += [JointGoal(joint.format(s=side), "floor", run, T.AIRBORNE_WITHIN, (0.0, height, 0.0))
                    for run in D.runs(air, gap=0) for side in ("L", "R") for joint, height in T.AIRBORNE]

    def together_goals(self, c: Clause, comparative: bool) -> None:
        """"feet together", "hands together": the two sides' joints within a distance."""
        if comparative or not any(d.name == "bring together" for d, _ in c.a.directions):
            return
        for m in c.a.moving:
            joint = T.TOGETHER.get(m.part.name)
            if joint and set(m.sides) == {"L", "R"}:
                c.goals.append(JointGoal(f"L_{joint[0]}", f"R_{joint[0]}", c.window, joint[1]))

    def replaced(self, r: Reading) -> tuple | None:
        """"instead of waving", "in place of the wave", "instead of the right", "rather than
        over the head", "replace the wave with a bow": (the Sign replaced or None, its side or
        None), read before the rest."""
        signs = "|".join(f"(?P<{x.name}>{x.pattern})" for x in D.SIGNS)
        pattern = (rf"(?:instead of|rather than|in place of|{V.REPLACE}) (?:(?:the|a|an|his|her) )?"
                   rf"(?:(?P<side>left|right)(?! and (?:the )?(?:left|right))(?: one| side| hand| arm| leg| foot)?"
                   rf"|(?:{signs})(?: (?:good ?bye|bye|hello|hi))?"
                   rf"(?: (?:the|his|her|their|a) (?:(?:left|right) )?(?:hands?|arms?|legs?|foot|feet))?"
                   rf"|(?P<overhead>(?:over|above) (?:the |his |her )?head|up high))")
        for m in r.find(pattern, "instead of"):
            name = next((x.name for x in D.SIGNS if m[x.name]), "raise" if m["overhead"] else None)
            return (D.SIGN_BY_NAME[name] if name else None,
                    V.SIDES[m["side"]][0] if m["side"] else None)
        return None

    def source_sign(self, c: Clause) -> D.Sign | None:
        """The sided action the source shows with the clause's limb ("use the left hand
        instead": whatever the right hand did)."""
        limbs = {D.LIMB.get(m.part.name) for m in c.a.moving}
        # "use the other leg", "the left instead of the right": when no code shows a kick, the
        # leg that clearly moves more
        return self.shown_sign(c.grid, limbs) or next(
            (sign for sign in D.SIGNS if sign.sided and sign.part in limbs and self.acting(c, sign)),
            None)

    def shown_sign(self, grid, limbs: set) -> D.Sign | None:
        """The first one-sided action done with one of ``limbs`` that the grid's codes show."""
        for sign in D.SIGNS:
            if sign.sided and sign.part in limbs:
                try:
                    if any(D.acting_sides(grid, sign, self.codebook).values()):
                        return sign
                except D.Undetectable:
                    continue
        return None

    @staticmethod
    def named_sides(c: Clause) -> set[str]:
        """The sides a substitution gives the action to: "only"/"just" names one part (the
        first: "wave just the right hand and leave the left one down")."""
        moving = [m for m in c.a.moving if m.sides]
        moving = moving[:1] if "only" in c.a.modifiers else moving
        return {s for m in moving for s in m.sides}

    def acting_elsewhere(self, c: Clause) -> bool:
        """The clause's own action shows in the source on a side it does not name (or the
        clause names the side it replaces: "kick with the left leg instead of the right")."""
        sign = self.sign_of(c)
        named = self.named_sides(c)
        if sign is None or not named:
            return False
        if c.a.replaced is not None and c.a.replaced[1] not in (None, *named):
            return True
        return bool(set(self.acting(c, sign)) - named)

    def acting(self, c: Clause, sign: D.Sign) -> list[str]:
        """The sides that do a sided action in the source: by its codes (detectors.SIGNS), else,
        when they show it on neither side or on both alike, the one side whose limb moves the
        most (a kick whose foot the codes see behind the body is still the leg that moves)."""
        try:
            counts = D.acting_sides(c.grid, sign, self.codebook)
        except D.Undetectable:
            counts = {"L": 0, "R": 0}
        if any(counts.values()):
            return [s for s in ("L", "R") if counts[s]]
        mover = self.mover(c.grid, next(p for p in V.PARTS if p.name == sign.part))
        return [mover] if mover else []

    def mover(self, grid, part: V.Part) -> str | None:
        """The side whose paired part clearly moves more (MOVES_MORE times the code changes of
        the other in the categories of that side alone, so both sides count alike), or None."""
        moves = self.moves(grid, part)
        top = max(moves, key=lambda k: moves[k])
        low = moves["R" if top == "L" else "L"]
        return top if moves[top] > MOVES_MORE * low else None

    def moves(self, grid, part: V.Part) -> dict[str, int]:
        """Code changes per side (L, R) in the categories of that side's ``part`` alone."""
        moves = {}
        for side in ("L", "R"):
            own = set(Mention(part, (side,), "", False).body_parts())
            cats = [c.id for c in self.codebook.categories if set(c.body_parts) <= own]
            moves[side] = int((np.diff(grid[:, cats], axis=0) != 0).sum()) if cats else 0
        return moves

    def rest_steps(self, c: Clause, sign: D.Sign, sides, window) -> list[Step]:
        """Take a sided action away from ``sides`` over ``window`` (build_remove's rule)."""
        part = next(p for p in V.PARTS if p.name == sign.part)
        action = [x for x in V.ACTIONS if x.name == sign.name]
        a = Anchors(**{**c.a.__dict__, "actions": action,
                       "mentions": [Mention(part, tuple(sides), part.name, False)]})
        sub = replace(c, a=a, window=window, notes=[], goals=[], parts=set(), steps=[])
        steps = self.build_remove(sub, sign)
        c.parts |= sub.parts
        return steps

    def take_away_replaced(self, c: Clause) -> None:
        """"instead of waving, put the hands on the hips": the replaced action stops (first,
        so the clause's own edit writes over it), and the window is where it was."""
        if c.a.replaced is None:
            return
        sign, side = c.a.replaced
        if sign is None:
            return
        sides = (side,) if side else ("L", "R") if sign.sided else ()
        try:
            window = D.action_window(c.grid, sign, self.codebook, sides or ("L", "R"))
        except D.Undetectable as exc:
            raise EditNotUnderstood(f"{c.r.text!r}: {exc}") from None
        if window is None:
            c.notes.append(f"instead: the source shows no {sign.gerund}")
            return
        if not c.a.timed:
            c.window = window
        if sign.sided:
            acting = [s for s, n in D.acting_sides(c.grid, sign, self.codebook, c.window).items()
                      if n]
            c.steps += [Step(st.op, f"instead of {sign.gerund}: {st.label}")
                        for st in self.rest_steps(c, sign, acting, c.window)]
        c.r.understood.append(f"'{sign.gerund}' is replaced")

    def build_substitute(self, c: Clause) -> list[Step]:
        """"use the left hand instead", "kick with the other leg", "raise just the right arm".

        A side that does not do the action takes it over: the two limbs swap what they do (their
        codes through the codebook's mirror map, and a PoseGoal each playing the other's motion
        mirrored), so the side that did it now does what the named one did. Named sides that
        already do it keep it; another side that does it stops (its rest codes, held at a step
        of the source where it rests). With no time said, the whole clip: the limb's lift and
        drop lie outside the steps whose codes show the action."""
        replaced_sign, replaced_side = c.a.replaced or (None, None)
        sign = replaced_sign or self.sign_of(c) or self.source_sign(c)
        named = sorted(self.named_sides(c))
        if sign is None or not named:
            raise EditNotUnderstood(f"{c.r.text!r}: understood {', '.join(c.r.understood)}; "
                                    f"missing which action to move (the source shows no "
                                    f"one-sided action with that part)")
        acting = [replaced_side] if replaced_side else [s for s in self.acting(c, sign)
                                                        if s not in named]
        # "use both hands instead of just the one": the other side copies it, none stops
        if not acting and not (len(named) > 1 and "instead" in c.a.modifiers):
            if "only" in c.a.modifiers:
                c.notes.append(f"only: no other side shows {sign.gerund}; nothing else changes")
                return []
            raise EditNotUnderstood(f"{c.r.text!r}: the source shows no {sign.gerund} on "
                                    f"another side to replace")
        if not c.a.timed:
            c.window = (0, len(c.grid))
        s, e = c.window
        part = next(p for p in V.PARTS if p.name == sign.part)
        limb = {side: Mention(part, (side,), "", False).body_parts() for side in ("L", "R")}
        # "only" keeps a named side that shows the action at all; a substitution hands it over
        # to a side that does not do it most of the time
        least = 1e-9 if "only" in c.a.modifiers else 0.5
        takers = [side for side in named
                  if D.shows(c.grid, sign, self.codebook, side)[s:e].mean() < least]
        steps: list[Step] = []
        said = c.a.directions or any(x.codes for x in c.a.actions)
        if "only" in c.a.modifiers and said and c.a.timed:
            # "for the last second, just the left arm up": over the time said the named side
            # does what the clause says (as far as it does not already); a side that does it
            # there stops
            steps += self.build_direction(c) if c.a.directions else self.build_action(c)
            stopped = [x for x in acting if x not in named
                       and D.shows(c.grid, sign, self.codebook, x)[s:e].any()]
            takers = []
        elif takers and len(named) == 1:
            steps += self.swap_limbs(c, limb["L"] + limb["R"], sign.name)
            c.goals += [PoseGoal(tuple(limb[side]), c.window, mirror=True) for side in ("L", "R")]
            stopped = []
        else:
            for side in takers:          # both sides named: the other one copies the action
                steps += self.copy_limb(c, limb["R" if side == "L" else "L"], sign.name)
                c.goals.append(PoseGoal(tuple(limb[side]), c.window, mirror=True))
            stopped = [x for x in acting if x not in named]
        c.parts |= {bp for side in set(takers) | set(stopped) | (set(acting) if takers else set())
                    for bp in limb[side]}
        for side in stopped:
            steps += [Step(st.op, f"the {V.SIDE_NAMES[side]} side stops: {st.label}")
                      for st in self.rest_steps(c, sign, [side], c.window)]
            rest = self.rest_step(c, sign, side)
            if rest is not None:
                c.goals.append(PoseGoal(tuple(limb[side]), c.window, hold_step=rest))
        c.r.understood.append(f"{sign.gerund} moves to the {' and '.join(V.SIDE_NAMES[x] for x in named)}"
                              f" side")
        return steps

    def swap_limbs(self, c: Clause, body_parts: list[str], what: str) -> list[Step]:
        """Both sides' limbs exchange their codes over the window (mirrored)."""
        s, e = c.window
        cats = sorted({cid for bp in body_parts for cid in self.codebook.categories_for_part(bp)})
        steps = []
        for cid in cats:
            cat = self.codebook.categories[cid]
            mirror, levels = self.edits.mirrored(cat, c.grid[s:e, cid].tolist())
            if (c.grid[s:e, mirror.id] != levels).any():
                steps.append(Step(Operation("set_codes", {"category": mirror.id, "start": s,
                                                          "levels": levels}),
                                  f"the sides swap the {what} (mirrored)"))
        return steps

    def copy_limb(self, c: Clause, body_parts: list[str], what: str) -> list[Step]:
        """The other side's limb takes these parts' codes over the window (mirrored)."""
        s, e = c.window
        steps = []
        for bp in body_parts:
            for cid in self.codebook.categories_for_part(bp, True):
                cat = self.codebook.categories[cid]
                mirror, levels = self.edits.mirrored(cat, c.grid[s:e, cid].tolist())
                if (c.grid[s:e, mirror.id] != levels).any():
                    steps.append(Step(Operation("set_codes", {
                        "category": mirror.id, "start": s, "levels": levels}),
                        f"the other side does the {bp}'s {what} (mirrored)"))
        return steps

    def rest_step(self, c: Clause, sign: D.Sign, side: str) -> int | None:
        """A step of the source where ``side`` does not do the action: the first of the calm
        run before the action's steps in the window, else of the run after them."""
        s, e = c.window
        showing = D.shows(c.grid, sign, self.codebook, side)
        inside = np.flatnonzero(showing[s:e]) + s
        if not len(inside):
            return None
        calm = np.flatnonzero(~showing)
        before, after = calm[calm < inside[0]], calm[calm > inside[-1]]
        if len(before):
            gaps = np.flatnonzero(np.diff(before) > 1)
            return int(before[gaps[-1] + 1] if len(gaps) else before[0])
        return int(after[-1]) if len(after) else None


RESIZES = ("time_stretch", "insert_steps", "delete_steps")


def moved_step(p: int, ops, end: bool = False) -> int:
    """Where step boundary ``p`` of the source grid lands after the length changes ``ops`` (their
    windows in the source's steps and apart, as Interpreter.ordered applies them); ``end``: the
    boundary ends a window (steps inserted at it come after it)."""
    shift = 0
    for op in ops:
        a = op.args
        if op.name == "time_stretch":
            n = a["end"] - a["start"]
            m = stretched_length(n, a["factor"])
            if p >= a["end"]:
                shift += m - n
            elif p > a["start"]:
                shift += round((p - a["start"]) * m / n) - (p - a["start"])
        elif op.name == "insert_steps":
            count = a["steps"] if isinstance(a["steps"], int) else len(a["steps"])
            if p > a["start"] or (p == a["start"] and not end):
                shift += count
        elif op.name == "delete_steps":
            shift -= min(max(p - a["start"], 0), a["end"] - a["start"])
    return p + shift


def moved_goal(goal, ops):
    """The goal over its steps as they land after ``ops`` (moved_step); itself without any."""
    if not ops:
        return goal
    s, e = moved_step(goal.steps[0], ops), moved_step(goal.steps[1], ops, end=True)
    return shift_goal(goal, s, max(e, s + 1))


def describe_goal(goal) -> str:
    if isinstance(goal, JointGoal):
        off = "" if not any(goal.offset) else f" + ({', '.join(f'{v:g}' for v in goal.offset)}) m"
        return (f"{goal.joint} within {goal.within:g} m of {goal.target}{off}, "
                f"{'on each step of ' if goal.swings else ''}{span(*goal.steps)}")
    if isinstance(goal, RootGoal):
        limits = [f"speed <= {goal.max_speed:g} m/s" if goal.max_speed is not None else "",
                  f"speed >= {goal.min_speed:g} m/s" if goal.min_speed is not None else "",
                  "feet planted" if goal.plant_feet else ""]
        return f"root {', '.join(x for x in limits if x)}, {span(*goal.steps)}"
    if isinstance(goal, PoseGoal):
        how = ("mirrored" if goal.mirror else "") + (f" as at step {goal.hold_step}"
                                                      if goal.hold_step is not None else "")
        return f"{', '.join(goal.parts)} play the source's pose ({how.strip()}), {span(*goal.steps)}"
    if not goal.margin:                     # a level kept (targets.LEVEL)
        return (f"category {goal.category} no {'lower' if goal.direction > 0 else 'higher'} "
                f"than the source, {span(*goal.steps)}")
    return (f"category {goal.category} {'+' if goal.direction > 0 else '-'}{goal.margin:g} past "
            f"the source, {span(*goal.steps)}")


@functools.lru_cache(maxsize=8)
def interpreter_for(codebook: Codebook) -> Interpreter:
    return Interpreter(codebook)


def warm(codebook: Codebook = PAPER_CODEBOOK, wait: bool = True) -> Interpreter:
    """Build the interpreter and load the meaning matcher (in the background unless ``wait``)."""
    it = interpreter_for(codebook)
    shared_matcher().load() if wait else shared_matcher().start()
    shared_speller().load() if wait else shared_speller().start()
    return it


def interpret(instruction: str, grid, selection: tuple[int, int] | None = None,
              codebook: Codebook = PAPER_CODEBOOK, complete: bool = True,
              wait: bool = True) -> EditPlan:
    """Turn an instruction into an EditPlan for ``grid``; ``selection`` (code steps [start, end))
    overrides any time phrase; ``complete`` appends complete_pose (complete.py) after the cell
    edits, for the named parts only. When the word tables do not explain a clause, the meaning
    matcher is needed: ``wait`` loads it then (seconds, once per process); without ``wait`` it
    starts loading in the background and the word tables read alone until it is ready (the
    studio's GUI thread). Raises EditNotUnderstood, changing nothing,
    when it cannot."""
    return interpreter_for(codebook).interpret(instruction, grid, selection, complete, wait)
