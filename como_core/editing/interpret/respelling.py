"""Typos and stretched words, read as the word the tables know ("kness" → knees, "shoud" →
should, "wavin" → waving, "waaay" → way, "alot" → a lot): the second chance of a clause that
still refuses after spelling.py's word-by-word corrections.

Only a clause that would otherwise be refused is respelled, and a respelling is kept only when
the respelled clause is understood whole; the plan says what it read each word as. So a word
that is no typo of a table's word ("windmill", "cartwheel") is still refused, naming it.

The lexicon is every word the interpreter's tables are written with (their source text: the
patterns, exemplars, pose descriptions, stopwords), with the common inflections their
patterns spell as groups ("wav(?:e|es|ed|ing)" gives wave, waves, waved, waving).
"""

from __future__ import annotations

import functools
import inspect
import re
from difflib import SequenceMatcher

from .spelling import shared_speller

MIN_LENGTH = 5        # shorter words are respelled only when stretched ("sooo") or run together
                      # ("alot"): "skid" is one letter from "skip", "slid" and "said"
MAX_TRIES = 6         # respelled clauses tried, closest first
RUN_ON = ("a", "in", "on", "at", "to")        # the small words typed onto the next ("backflip" is no typo)
STRETCH = re.compile(r"([a-z])\1{2,}")          # a letter said three times or more


@functools.cache
def lexicon() -> frozenset[str]:
    """The words the tables are written with (see the module docstring)."""
    from . import detectors, exemplars, moods, pace, poses, targets, timing, vocabulary

    words: set[str] = set(vocabulary.STOPWORDS)
    for module in (vocabulary, timing, targets, moods, pace, detectors, poses, exemplars):
        source = inspect.getsource(module)
        words |= set(re.findall(r"[a-z]+", source))
        for stem, ends in re.findall(r"\b([a-z]+)\(\?:([a-z|]+)\)\??", source):
            words |= {stem + end for end in ends.split("|")}
    return frozenset(w for w in words if len(w) > 1 or w in "ai")


def _edits(word: str) -> set[str]:
    """Every string one deletion, insertion, substitution or swap of neighbours away."""
    letters = "abcdefghijklmnopqrstuvwxyz"
    cuts = [(word[:i], word[i:]) for i in range(len(word) + 1)]
    return ({a + b[1:] for a, b in cuts if b}
            | {a + b[1] + b[0] + b[2:] for a, b in cuts if len(b) > 1}
            | {a + c + b[1:] for a, b in cuts if b for c in letters}
            | {a + c + b for a, b in cuts for c in letters})


def candidates(word: str, known: frozenset[str]) -> list[str]:
    """What an unknown word may be a typo of, closest first (none for a known word or a number)."""
    if word in known or not word.isalpha():
        return []
    found: list[str] = []
    if STRETCH.search(word):                    # "waaay", "soooo", "reeeally"
        found += [w for w in (STRETCH.sub(r"\1", word), STRETCH.sub(r"\1\1", word)) if w in known]
        if not found:
            found += candidates(STRETCH.sub(r"\1", word), known)[:1]
    if len(word) >= 4:                          # "alot", "abit", "infront": a small word run on
        found += [f"{word[:i]} {word[i:]}" for i in range(1, 3)
                  if word[:i] in RUN_ON and word[i:] in known]
    if len(word) >= MIN_LENGTH and not shared_speller().is_english(word):   # "pants" is no "wants"
        near = sorted(_edits(word) & known, key=lambda w: (w[0] != word[0], -SequenceMatcher(None, word, w).ratio(), w))
        found += [w for w in near if len(w) >= MIN_LENGTH - 1]     # "elbos": elbow
    return list(dict.fromkeys(found))


def respellings(text: str, known: frozenset[str] | None = None) -> list[tuple[str, list[tuple[str, str]]]]:
    """The clause with its unknown words respelled, closest first: (text, [(typo, word)])."""
    known = lexicon() if known is None else known
    words = text.split()
    options = [candidates(w, known)[:3] for w in words]
    if not any(options):
        return []
    first = [o[0] if o else w for w, o in zip(words, options)]
    tries = [first] + [first[:i] + [alt] + first[i + 1:] for i, o in enumerate(options) for alt in o[1:]]
    return [(" ".join(t), [(w, f) for w, f in zip(words, t) if w != f]) for t in tries[:MAX_TRIES]]
