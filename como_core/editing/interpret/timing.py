"""Time phrases → code-step windows: "at the end", "halfway", "after 2 seconds", "for 1 second",
"from 2 to 4 seconds", ... as a table of patterns, each with a small rule.

A phrase yields a window [start, end) in code steps (5 per second), an open start point
("after 2 s", "halfway": from there to the end of the clip) or a duration ("for 1 s"), which
combines with a window or point found beside it; "from the start" and "to the end" say nothing
of their own. Thirds stand for the start, middle and end.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

from .describe import STEPS_PER_SECOND

_WORD_NUMBERS = {"a": 1, "an": 1, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5,
                 "six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10, "a half": 0.5,
                 "half a": 0.5, "half an": 0.5, "twenty": 20, "fifteen": 15, "twelve": 12}
NUMBER = (r"(\d+(?:\.\d+)?|a half|half an?|an?|one|two|three|four|five|six|seven|eight|nine|ten"
          r"|twelve|fifteen|twenty)")
UNIT = r"(seconds?|secs?|s|frames?|fr|steps?)"
# frames are the canonical 20 fps ones (4 per step)
_STEPS_PER_UNIT = {"s": STEPS_PER_SECOND, "sec": STEPS_PER_SECOND, "second": STEPS_PER_SECOND,
                   "frame": 0.25, "fr": 0.25, "step": 1.0}


def number(text: str) -> float:
    text = text.strip()
    return float(_WORD_NUMBERS[text]) if text in _WORD_NUMBERS else float(text)


def steps(value: str, unit: str) -> float:
    unit = unit if unit == "s" else unit.rstrip("s")     # seconds → second, frames → frame
    return number(value) * _STEPS_PER_UNIT[unit]


@dataclass(frozen=True)
class When:
    """What one phrase says: a window, an open start, or a duration (steps, possibly fractional)."""
    phrase: str
    start: float | None = None
    end: float | None = None      # None with a start: until the end of the clip
    duration: float | None = None
    anchor_end: bool = False      # a duration counts back from the end ("at the end for 1 s")


def _third(L: int) -> int:
    return max(1, round(L / 3))


# (pattern, rule(match, L) → When). In match order: longer phrases first.
Rule = Callable[[re.Match, int], When]
TIME_PHRASES: tuple[tuple[str, Rule], ...] = (
    (rf"(?:from|between) {NUMBER} ?{UNIT}? ?(?:to|and|until|till) {NUMBER} ?{UNIT}",
     lambda m, L: When(m[0], steps(m[1], m[2] or m[4]), steps(m[3], m[4]))),
    # "frames 20-60" (the dash was dropped with the punctuation)
    (r"(?:frames?|fr) (\d+) (?:to |through |thru |and )?(\d+)",
     lambda m, L: When(m[0], steps(m[1], "frame"), steps(m[2], "frame"))),
    # ("last 1s", terse, without its "the": a number says it is a span)
    (rf"(?:(?:for|during|in|over|within) )?(?:the first (?:{NUMBER} ?)?|first {NUMBER} ?){UNIT}",
     lambda m, L: When(m[0], 0, steps(m[1] or m[2] or "1", m[3]))),
    (rf"(?:(?:for|during|in|over|within) )?(?:the (?:last|final) (?:{NUMBER} ?)?|(?:last|final) {NUMBER} ?){UNIT}",
     lambda m, L: When(m[0], L - steps(m[1] or m[2] or "1", m[3]), L, anchor_end=True)),
    # "from the start", "to the end": the clip's own ends, no window of their own
    (r"(?:from|since) the (?:very )?(?:start|beginning)|(?:to|until|till) (?:the )?(?:very )?end"
     r"|after ?wards?|after that|thereafter|after$",      # "idle after": from there on
     lambda m, L: When(m[0])),
    (r"(?:(?:in|for|during) )?the first half",
     lambda m, L: When(m[0], 0, L // 2)),
    (r"(?:(?:after|past|from|beyond) )?(?:the )?half ?way(?: point| mark| count| across)?(?: through)?"
     r"|(?:after|past|beyond) the half(?! of)"
     r"|(?:in |for |during )?the (?:second|latter|back) half|from the middle(?: on)?|after the middle",
     lambda m, L: When(m[0], L // 2)),
    # "for a while": longer than a moment
    (r"(?:for )?(?:a|some) (?:good |little )?while", lambda m, L: When(m[0], duration=2 * STEPS_PER_SECOND)),
    # "for a moment", "a beat": a short while, a second
    (r"for (?:a|one) (?:moment|beat|bit|sec|second or so)|(?:for )?a split second"
     r"|momentarily|briefly|(?:a|one|some) (?:short |brief |little )?(?:moment|sec)s?",
     lambda m, L: When(m[0], duration=STEPS_PER_SECOND)),
    (rf"(?:after|from|starting at|beginning at|at|by) (?:the )?{NUMBER} ?{UNIT}(?: mark| point)?(?: on)?",
     lambda m, L: When(m[0], steps(m[1], m[2]))),
    (r"(?:after|from|starting at|beginning at|at|by|on) (?:the )?(?:frame|fr|f) (\d+)",
     lambda m, L: When(m[0], steps(m[1], "frame"))),
    (rf"(?:until|till|before|up to) {NUMBER} ?{UNIT}",
     lambda m, L: When(m[0], 0, steps(m[1], m[2]))),
    (rf"for (?:about |around |roughly )?{NUMBER} ?{UNIT}",
     lambda m, L: When(m[0], duration=steps(m[1], m[2]))),
    (r"(?:(?:at|in|near|towards?|during|for|through) )?the (?:very )?(?:start|beginning|opening)"
     r"(?: (?:part|bit|section|moments?))?|the (?:first|early|opening) (?:part|bit|section|moments?)"
     r"|(?:at|near|towards?) (?:start|beginning)|(?:the )?(?:first|opening) third"
     r"|at first|initially|to begin with|to start with|early on",
     lambda m, L: When(m[0], 0, _third(L))),
    (r"(?:(?:at|in|near|towards?|during|for|through) )?the (?:very )?(?:end|ending|finish)"
     r"(?: (?:part|bit|section))?|the (?:last|final|closing) (?:part|bit|section|moments?|stretch)"
     r"|(?:at|near|towards?|by) (?:end|finish)|(?:the )?(?:last|final|closing) third"
     r"|finally|at last|in the end",
     lambda m, L: When(m[0], L - _third(L), L, anchor_end=True)),
    (r"(?:in|at|around|during|for|through) the middle(?: (?:part|bit|section))?"
     r"|mid ?way(?: through)?|the middle (?:part|bit|section)"
     r"|(?:at |in )?mid(?: ?point| (?:clip|motion|animation|section|walk|run|take))?",
     lambda m, L: When(m[0], L // 3, max(L // 3 + 1, L - L // 3))),
    # a bare span ("1s idle hold"), said after every phrase that gives it a place
    (r"(\d+(?:\.\d+)?) ?(seconds?|secs?|s)(?: long)?",
     lambda m, L: When(m[0], duration=steps(m[1], m[2]))),
    (r"throughout|the whole (?:time|clip|motion|way|thing)|all (?:the )?time"
     r"|the entire (?:time|clip|motion)|all along|always|constantly|at all times"
     r"|(?:in|for|during) this (?:bit|part|section|clip)",
     lambda m, L: When(m[0], 0, L)),
)


class TimeError(ValueError):
    """A time phrase that does not fit the clip, or two that contradict each other."""


def resolve(whens: list[When], L: int) -> tuple[int, int] | None:
    """The [start, end) step window that the phrases of one clause describe, clamped to the clip.

    None when there are no phrases. A lone duration starts at the beginning; a duration beside an
    end-anchored window counts back from its end.
    """
    whens = [w for w in whens if (w.start, w.end, w.duration) != (None, None, None)]
    if not whens:
        return None
    windows = [w for w in whens if w.duration is None]
    durations = [w for w in whens if w.duration is not None]
    if len(windows) > 1:
        # one window inside another from the same edge ("the last bit ... for the last 2
        # seconds"): the inner one is the more exact ("from 2 to 3 s after 1 s" contradicts)
        spans = [(w.start or 0.0, float(L) if w.end is None else w.end) for w in windows]
        inner = min(range(len(spans)), key=lambda i: spans[i][1] - spans[i][0])
        a0, b0 = spans[inner]
        if all((abs(a - a0) < 1e-9 and b0 <= b + 1e-9) or (abs(b - b0) < 1e-9 and a <= a0 + 1e-9)
               for a, b in spans):
            windows = [windows[inner]]
    if len(windows) > 1 or len(durations) > 1:
        raise TimeError("two different times: " + " / ".join(repr(w.phrase) for w in whens))
    base = windows[0] if windows else When("", 0, None)
    start = base.start if base.start is not None else 0.0
    end = float(L) if base.end is None else base.end
    if durations:
        d = durations[0].duration
        assert d is not None                                  # durations keeps only those with one
        start, end = (end - d, end) if base.anchor_end else (start, start + d)
    s, e = max(0, math.floor(start + 1e-9)), min(L, math.ceil(end - 1e-9))
    said = " ".join(repr(w.phrase) for w in whens)
    if s >= L:
        raise TimeError(f"{said} is past the end of the clip ({L / STEPS_PER_SECOND:.1f} s)")
    if e <= s:
        raise TimeError(f"{said} gives an empty window")
    return s, e
