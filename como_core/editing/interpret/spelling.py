"""Misspelt words read as the word of the tables they were meant to be ("straigten", "hault",
"rigth", "ovr").

A word is corrected only when it is no English word (pyspellchecker's English list: "shirt" and
"dancer" are words of their own, never "short" or "dance"), is none of the tables' own words,
and one table word is closest to it (difflib's ratio, no tie) within one edit (a letter added,
dropped, changed, or two swapped) from five letters on, two from LONG letters on; shorter words
only with two letters swapped ("teh") or written without their vowels, as in chat ("ovr",
"rght"). Anything else is left as it was, so the gate still names it.

The tables' words are read off the tables themselves (every word their patterns and exemplars
spell), so a new row brings its words with it. The English list takes about half a second to
load, so it loads when a word the tables lack first needs it (``load``), or in the background
with the meaning matcher (``start``, the studio); until then misspellings stay as written.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from difflib import SequenceMatcher
from types import ModuleType

from .lazy import LazyLoaded

MIN_LETTERS = 5       # words this long may be one edit off
LONG = 8              # ... and two edits from this many letters on
SHORT_MIN = 3         # a word without vowels this long may be its table word's consonants
# endings a pattern's stem takes ("rais(?:e|ing)", "slow(?:er|ly)?"): the word is the table's
ENDINGS = ("", "s", "es", "ed", "d", "ing", "er", "ers", "ly", "e", "y", "ies", "ied")
VOWELS = re.compile(r"[aeiou]")
TIE = 0.005           # candidates this alike to the word are a tie: none is taken


def _strings(value, seen: set) -> list[str]:
    """Every string a table value holds (rows, tuples, dicts, dataclasses), once."""
    if isinstance(value, str):
        return [value]
    if isinstance(value, re.Pattern):
        return [value.pattern]
    if id(value) in seen or isinstance(value, (int, float, bool, type(None), ModuleType)) or callable(value):
        return []
    seen.add(id(value))
    if isinstance(value, dict):
        return [s for k, v in value.items() for x in (k, v) for s in _strings(x, seen)]
    if isinstance(value, (tuple, list, set, frozenset)):
        return [s for x in value for s in _strings(x, seen)]
    if dataclasses.is_dataclass(value):
        return [s for f in dataclasses.fields(value) for s in _strings(getattr(value, f.name), seen)]
    return []


@functools.cache
def table_words() -> frozenset[str]:
    """The words (and pattern stems) the interpreter's tables spell."""
    from . import detectors, exemplars, interpreter, moods, pace, poses, targets, timing, vocabulary

    seen: set = set()
    modules = (vocabulary, targets, detectors, timing, moods, pace, poses, exemplars, interpreter)
    text = " ".join(s for module in modules
                    for name, value in vars(module).items() if name.isupper()
                    for s in _strings(value, seen))
    return frozenset(re.findall(r"[a-z]{2,}", text))


def closest(word: str, found: set[str]) -> str | None:
    """The one candidate most like ``word`` ("spred": "spread" over "speed"), None on a tie."""
    ranked = sorted(((SequenceMatcher(None, word, w).ratio(), w) for w in found), reverse=True)
    if not ranked or len(ranked) > 1 and ranked[0][0] - ranked[1][0] < TIE:
        return None
    return ranked[0][1]


class Speller(LazyLoaded):
    """Corrects the words the tables lack to the table word they were meant to be."""
    thread_name = "speller"

    def __init__(self):
        super().__init__()
        self._english = None

    def _load(self) -> None:
        from spellchecker import SpellChecker

        self._english = SpellChecker(distance=1)

    @staticmethod
    def in_tables(word: str) -> bool:
        from .vocabulary import STOPWORDS

        return len(word) < SHORT_MIN or not word.isalpha() or word in STOPWORDS or word in table_words()

    @staticmethod
    def is_table_word(word: str) -> bool:
        """A table word, or a table stem with one of its ENDINGS ("rais" + "e")."""
        words = table_words()
        return any(word.endswith(e) and word[:len(word) - len(e)] in words
                   for e in ENDINGS if len(word) > len(e) + 2)

    def is_english(self, word: str) -> bool:
        """A word of the English list (loaded if need be): "pants" or "green" is no typo."""
        self.load()
        return self._english is not None and word in self._english

    def correct(self, word: str, wait: bool = True) -> str | None:
        """The table word ``word`` misspells; None when it is a word, or unclear. The English
        list is loaded when first needed (``wait``), else started in the background."""
        if self.in_tables(word):
            return None
        self.load() if wait else self.start()
        english = self._english
        if not self.ready or english is None or word in english:
            return None
        if len(word) >= MIN_LETTERS:
            found = {w for w in english.edit_distance_1(word) if w in english and self.is_table_word(w)}
            if not found and len(word) >= LONG:
                found = {w for w in english.edit_distance_2(word) if w in english and self.is_table_word(w)}
            return closest(word, found)
        swapped = {word[:i] + word[i + 1] + word[i] + word[i + 2:] for i in range(len(word) - 1)}
        found = {w for w in swapped if self.in_tables(w) and w in english}   # "teh", "adn"
        if found:
            return closest(word, found)
        if VOWELS.search(word[1:]) is None:        # "ovr", "rght": the vowels left out
            found = {w for w in table_words() if len(w) <= len(word) + 3 and w[0] == word[0]
                     and VOWELS.sub("", w) == VOWELS.sub("", word) and w in english}
            return closest(word, found)
        return None

    def correct_text(self, text: str, wait: bool = True) -> tuple[str, list[tuple[str, str]]]:
        """``text`` with its misspelt words replaced, and the (written, read) pairs."""
        fixed: list[tuple[str, str]] = []

        def one(m: re.Match) -> str:
            right = self.correct(m[0], wait)
            if right is None:
                return m[0]
            fixed.append((m[0], right))
            return right

        return re.sub(r"[a-z]+", one, text), fixed


@functools.lru_cache(maxsize=1)
def shared_speller() -> Speller:
    return Speller()
