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
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .exemplars import HARMLESS, INTENTS, MEANINGFUL, OUTSIDE, Intent
from .lazy import LazyLoaded

CLAUSE_MIN = 0.50     # a clause is read as the best intent from this cosine similarity on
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
        return word in self.intent_words or (score >= WORD_MIN and score > self.outside.get(word, -1.0))

    @property
    def intent_words(self) -> frozenset[str]:
        return frozenset(w for e in self.intent.exemplars for w in e.split())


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
        known = Match(intent, 0, "", {}).intent_words
        word_scores = {w: float(scores[1 + k, best]) for k, w in enumerate(words)
                       if w not in known}
        outside = {} if self.outside is None else {
            w: float((vectors[1 + k] @ self.outside.T).max()) for k, w in enumerate(words)
            if w not in known}
        return Match(intent, float(scores[0, best]), exemplar, word_scores, outside)


@functools.lru_cache(maxsize=1)
def shared_matcher() -> IntentMatcher:
    """The process's matcher (the studio, the CLI and the benchmarks share one)."""
    return IntentMatcher()
