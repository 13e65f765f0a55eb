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
import threading
from dataclasses import dataclass

import numpy as np

from .exemplars import INTENTS, Intent

CLAUSE_MIN = 0.50     # a clause is read as the best intent from this cosine similarity on
WORD_MIN = 0.45       # a word the tables lack counts as explained by the intent from here on
OVERRIDE_MIN = 0.6    # an intent of another kind than the anchors' replaces theirs from here on


@dataclass(frozen=True)
class Match:
    intent: Intent
    score: float                  # cosine similarity of the clause to its closest exemplar
    exemplar: str                 # that exemplar
    word_scores: dict             # word → similarity to the same intent (words the tables lack)

    def explains(self, word: str) -> bool:
        return word in self.intent_words or self.word_scores.get(word, 0.0) >= WORD_MIN

    @property
    def intent_words(self) -> frozenset[str]:
        return frozenset(w for e in self.intent.exemplars for w in e.split())


class IntentMatcher:
    """The exemplar table embedded; ``match`` scores clauses against it."""

    def __init__(self, intents: tuple[Intent, ...] = INTENTS, encoder=None):
        self.intents = intents
        self._encoder = encoder           # a CachedEncoder; None: the default MiniLM one
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self.state = "not loaded"         # "loading", "ready", "failed: why"
        self.owner = np.array([i for i, it in enumerate(intents) for _ in it.exemplars])
        self.texts = [e for it in intents for e in it.exemplars]
        self.vectors: np.ndarray | None = None      # (N, D) unit rows, one per exemplar

    @property
    def ready(self) -> bool:
        return self.state == "ready"

    def load(self) -> "IntentMatcher":
        """Load the encoder and embed the exemplars (blocking; once)."""
        with self._lock:
            if self.state in ("ready",) or self.state.startswith("failed"):
                return self
            self.state = "loading"
            try:
                if self._encoder is None:
                    from ..models.text_encoder import make_text_encoder

                    self._encoder = make_text_encoder()
                self.vectors = self._encoder.encode(self.texts)
                self._encoder.save()             # the exemplars' embeddings, for the next process
                self._embed.cache_clear()
                self.state = "ready"
            except Exception as exc:             # no torch / transformers / model: tables only
                self.state = f"failed: {type(exc).__name__}: {exc}"
        return self

    def start(self) -> None:
        """Load in a background thread (idempotent)."""
        with self._lock:
            if self._thread is not None or self.state != "not loaded":
                return
            self._thread = threading.Thread(target=self.load, name="intent-matcher", daemon=True)
            self._thread.start()

    @functools.lru_cache(maxsize=512)
    def _embed(self, text: str) -> np.ndarray:
        # queries go to the encoder itself, not its disk cache: instructions are not worth keeping
        return self._encoder.encoder.encode([text])[0]

    def scores(self, text: str) -> np.ndarray:
        """(intents,) the similarity of ``text`` to each intent's closest exemplar."""
        sims = self.vectors @ self._embed(text)                      # (N,)
        out = np.full(len(self.intents), -1.0)
        np.maximum.at(out, self.owner, sims)
        return out

    def match(self, clause: str, words: list[str] = (), kinds: tuple[str, ...] | None = None
              ) -> Match:
        """The intent closest to ``clause`` (among ``kinds`` if given), with the similarity of
        each of ``words`` to that same intent."""
        s = self.scores(clause)
        if kinds is not None:
            s = np.where([it.kind in kinds for it in self.intents], s, -1.0)
        best = int(np.argmax(s))
        mine = self.owner == best
        sims = self.vectors[mine] @ self._embed(clause)
        exemplar = np.asarray(self.texts, dtype=object)[mine][int(np.argmax(sims))]
        intent = self.intents[best]
        word_scores = {w: float(self.scores(w)[best]) for w in words
                       if w not in Match(intent, 0, "", {}).intent_words}
        return Match(intent, float(s[best]), str(exemplar), word_scores)


@functools.lru_cache(maxsize=1)
def shared_matcher() -> IntentMatcher:
    """The process's matcher (the studio, the CLI and the benchmarks share one)."""
    return IntentMatcher()
