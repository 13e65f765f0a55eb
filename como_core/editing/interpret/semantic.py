"""Meaning matching for the offline interpreter: clauses against the intent table's exemplars.

The exemplars (exemplars.py) are embedded once with the MiniLM sentence encoder the project
ships (models/text_encoder.py, offline) and kept on disk in the encoder's embedding cache, so a
later process reads them instead of encoding them again. A clause is embedded at match time (a
few milliseconds for a short phrase on one CPU thread) and scored against every intent: the
cosine similarity to the intent's closest exemplar.

Loading the encoder takes seconds (torch and transformers), so it never happens on a GUI thread:
``shared_matcher().start()`` loads it in the background (the studio does so on its model thread);
the interpreter asks ``ready`` and, until then, reads with the word tables alone and says so in
the plan. The CLI and the benchmarks wait for it (``load()``).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .exemplars import HARMLESS, INTENTS, MEANINGFUL, OUTSIDE, Intent
from .lazy import LazyLoaded

CLAUSE_MIN = 0.50     # a clause is read as the best intent from this cosine similarity on
# A word the tables and the intent leave unexplained carries no edit of its own when the clause
# means the same without it: the clause's embedding barely moves when it is taken out (fillers,
# "today", "the 3 s mark"; a thing or a new motion moves it: "hold a cup" 0.78, "the shirt"
# 0.77), the word alone is near no intent (a motion word is for the tables: "backwards" 0.61 to
# leaning back) and near nothing outside the motion.
SAME_MEANING = 0.88   # the clause without the word, cosine to the clause with it, from here on
WEIGHTLESS_MAX = 0.55  # the word alone: its closest intent below this
OUTSIDE_WORD_MAX = 0.5  # the word alone: its closest thing outside the motion below this
WEIGHTLESS_AT_MOST = 3  # words a clause may leave so (more: the clause says something else)
WORD_MIN = 0.35       # a word the tables lack counts as explained by the intent from here on
HARMLESS_MIN = 0.45   # a word this close to a harmless one (a hedge, a filler) may be set aside ...
HARMLESS_MARGIN = 0.05  # ... when it is this much closer to them than to anything meaningful
RECENT = 256          # query embeddings remembered (the benchmark repeats instructions)


@dataclass(frozen=True)
class Match:
    intent: Intent
    score: float                  # cosine similarity of the clause to its closest exemplar
    exemplar: str                 # that exemplar
    word_scores: dict             # word → similarity to the same intent (words the tables lack)
    outside: dict = field(default_factory=dict)   # word → similarity to the closest OUTSIDE thing

    def explains(self, word: str) -> bool:
        """The intent's own word, or close to it and closer to it than to anything outside
        the motion (an object, a person, a place)."""
        score = self.word_scores.get(word, 0.0)
        return self.says(word) or (score >= WORD_MIN and score > self.outside.get(word, -1.0))

    def says(self, word: str) -> bool:
        """The word is one of the intent's exemplars' own, in another inflection ("tuck" of
        "tucked", "flared" of "flaring", "t" of "a T pose")."""
        return stem(word) in self.intent_words

    @property
    def intent_words(self) -> frozenset[str]:
        return exemplar_stems(self.intent.exemplars)


@functools.cache
def exemplar_stems(exemplars: tuple[str, ...]) -> frozenset[str]:
    return frozenset(stem(w) for e in exemplars for w in re.findall(r"[a-z0-9]+", e.lower()))


def stem(word: str) -> str:
    """A crude English stem, enough to match a word against the exemplars' own: the common
    inflections off (-ing, -ed, -es, -s), a doubled consonant undone."""
    w = word.lower()
    for end in ("ing", "ed", "es", "s"):
        if len(w) > len(end) + 2 and w.endswith(end):
            w = w[:-len(end)]
            if len(w) > 2 and w[-1] == w[-2] and w[-1] not in "aeiouls":
                w = w[:-1]             # "tapped" → "tap", not "call" → "cal"
            break
    return w.rstrip("e") or w


class IntentMatcher(LazyLoaded):
    """The exemplar table embedded; ``match`` scores clauses against it."""
    thread_name = "intent-matcher"

    def __init__(self, intents: tuple[Intent, ...] = INTENTS, encoder=None,
                 outside: tuple[str, ...] = OUTSIDE):
        self.intents = intents
        self.outside_texts = list(outside)
        super().__init__()
        self._encoder = encoder           # a CachedEncoder; None: the default MiniLM one
        self.owner = np.array([i for i, it in enumerate(intents) for _ in it.exemplars])
        self.texts = [e for it in intents for e in it.exemplars]
        self.vectors: np.ndarray | None = None      # (N, D) unit rows, one per exemplar
        self.outside: np.ndarray | None = None      # (M, D) the things outside the motion
        self.harmless_texts, self.meaningful_texts = list(HARMLESS), list(MEANINGFUL)
        self.harmless_vectors: np.ndarray | None = None   # (H, D) fillers and hedges
        self.meaningful_vectors: np.ndarray | None = None  # (K, D) what they are not
        self._recent: dict[str, np.ndarray] = {}    # query text → embedding, oldest first

    def _load(self) -> None:
        """Load the encoder and embed the exemplars."""
        if self._encoder is None:
            from ...models.text_encoder import make_text_encoder

            self._encoder = make_text_encoder()
        self.vectors = self._encoder.encode(self.texts)
        if self.outside_texts:
            self.outside = self._encoder.encode(self.outside_texts)
        self.harmless_vectors = self._encoder.encode(self.harmless_texts)
        self.meaningful_vectors = self._encoder.encode(self.meaningful_texts)
        self._encoder.save()             # the exemplars' embeddings, for the next process
        self._encoder.encoder.encode(["stand still"])   # the model itself, not only the cache

    def embed(self, texts: list[str]) -> np.ndarray:
        """(n, D) embeddings, the ones not seen lately encoded in one batch. Queries go to the
        encoder itself, not its disk cache: instructions are not worth keeping."""
        missing = [t for t in dict.fromkeys(texts) if t not in self._recent]
        if missing:
            for t, v in zip(missing, self._encoder.encoder.encode(missing)):
                self._recent[t] = v
        out = np.stack([self._recent[t] for t in texts])
        # the oldest go only after this call's texts are read (one of them may be the oldest)
        while len(self._recent) > RECENT:
            self._recent.pop(next(iter(self._recent)))
        return out

    def forget(self) -> None:
        """Drop the remembered query embeddings (for timing a fresh instruction)."""
        self._recent.clear()

    def per_intent(self, vectors: np.ndarray) -> np.ndarray:
        """(n, intents): each text's similarity to each intent's closest exemplar."""
        assert self.vectors is not None, "IntentMatcher.load() first"
        sims = vectors @ self.vectors.T                              # (n, N)
        out = np.full((len(vectors), len(self.intents)), -1.0)
        for i in range(len(self.intents)):
            out[:, i] = sims[:, self.owner == i].max(axis=1)
        return out

    def harmless(self, words: Sequence[str]) -> dict[str, float]:
        """Of ``words``, those that say nothing about an edit (exemplars.HARMLESS), with their
        similarity to the closest harmless exemplar."""
        if not words or self.harmless_vectors is None or self.meaningful_vectors is None:
            return {}
        vectors = self.embed(list(words))
        near = (vectors @ self.harmless_vectors.T).max(axis=1)
        rivals = [vectors @ self.meaningful_vectors.T] + ([vectors @ self.outside.T]
                                                          if self.outside is not None else [])
        rival = np.concatenate(rivals, axis=1).max(axis=1)
        return {w: float(h) for w, h, o in zip(words, near, rival)
                if h >= HARMLESS_MIN and h >= o + HARMLESS_MARGIN}

    def weightless(self, clause: str, words: Sequence[str]) -> list[str]:
        """Those of ``words`` (each a word of ``clause``) that carry no edit of their own: the
        clause means the same without each and without all of them (SAME_MEANING), and each
        alone is near no intent and nothing outside the motion, and the clause itself is nearer
        an intent than anything outside the motion."""
        import re

        words = list(dict.fromkeys(words))
        if not words or len(words) > WEIGHTLESS_AT_MOST:
            return []
        without = [" ".join(re.sub(rf"\b{re.escape(w)}\b", " ", clause).split()) for w in words]
        every = clause
        for w in words:
            every = re.sub(rf"\b{re.escape(w)}\b", " ", every)
        vectors = self.embed([clause, *without, " ".join(every.split()) or ".", *words])
        n = len(words)
        same = vectors[1:n + 2] @ vectors[0]
        alone = vectors[n + 2:]
        near_intent = self.per_intent(alone).max(axis=1)
        near_outside = (alone @ self.outside.T).max(axis=1) if self.outside is not None else np.full(n, -1.0)
        # a clause closer to a thing outside the motion than to any intent is about that thing
        # ("add one more person who walks next to him"): none of its words is idle
        if same[n] < SAME_MEANING or (self.outside is not None and float(
                (vectors[0] @ self.outside.T).max()) >= float(self.per_intent(vectors[:1]).max())):
            return []
        return [w for k, w in enumerate(words) if same[k] >= SAME_MEANING
                and near_intent[k] < WEIGHTLESS_MAX and near_outside[k] < OUTSIDE_WORD_MAX]

    def match(self, clause: str, words: Sequence[str] = (), among=None) -> Match:
        """The intent closest to ``clause`` (of those ``among(intent)`` accepts, if given), with
        the similarity of each of ``words`` to that same intent (one encoder call for all)."""
        vectors = self.embed([clause, *words])
        scores = self.per_intent(vectors)                            # (1 + words, intents)
        if among is not None:
            scores[0, [not among(it) for it in self.intents]] = -np.inf
        best = int(np.argmax(scores[0]))
        mine = np.flatnonzero(self.owner == best)
        assert self.vectors is not None                              # per_intent checked it
        exemplar = self.texts[int(mine[np.argmax(self.vectors[mine] @ vectors[0])])]
        intent = self.intents[best]
        known = Match(intent, 0, "", {})
        word_scores = {w: float(scores[1 + k, best]) for k, w in enumerate(words)
                       if not known.says(w)}
        outside = {} if self.outside is None else {
            w: float((vectors[1 + k] @ self.outside.T).max()) for k, w in enumerate(words)
            if not known.says(w)}
        return Match(intent, float(scores[0, best]), exemplar, word_scores, outside)


@functools.lru_cache(maxsize=1)
def shared_matcher() -> IntentMatcher:
    """The process's matcher (the studio, the CLI and the benchmarks share one)."""
    return IntentMatcher()
