"""The chat log: the instructions typed in the chat panel, what became of each, and the way an
instruction becomes an edit plan (the offline interpreter at once, or an LLM endpoint on a
background queue).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from como_core.codebook import Codebook

from .jobs import CancellableChat


@dataclass
class ChatEntry:
    """One instruction in the chat panel and what became of it."""
    instruction: str
    backend: str
    status: str = "pending"           # pending → applied | failed; "saved": read from a project
    plan: str = ""                    # EditPlan.describe()
    changes: list[str] = field(default_factory=list)
    error: str = ""
    serial: int = -1                  # the history entry it made
    seconds: float = 0.0              # instruction → plan applied
    transcript: tuple = ()
    started: float = field(default_factory=time.perf_counter, repr=False, compare=False)

    def to_json(self) -> dict:
        return {"instruction": self.instruction, "backend": self.backend, "status": self.status,
                "plan": self.plan, "changes": self.changes, "error": self.error}

    def record_applied(self, plan, before: np.ndarray, after: np.ndarray, serial: int,
                       codebook: Codebook) -> None:
        """``plan`` changed the grid ``before`` into ``after`` (history entry ``serial``)."""
        from como_core.editing.interpret.describe import category_changes, describe_change

        self.status, self.plan, self.serial = "applied", plan.describe(), serial
        self.transcript = plan.transcript
        self.changes = (category_changes(before, after, codebook) if before.shape == after.shape
                        else [describe_change(before, after, codebook)])
        self.seconds = time.perf_counter() - self.started

    def record_failure(self, exc: BaseException) -> None:
        self.status, self.error = "failed", str(exc) or type(exc).__name__


def saved_entries(saved: Iterable[dict]) -> list[ChatEntry]:
    """A project's saved chat (to_json objects) as entries shown with the status "saved"."""
    return [ChatEntry(c.get("instruction", ""), c.get("backend", ""), status="saved",
                      plan=c.get("plan", ""), changes=list(c.get("changes", [])))
            for c in saved if isinstance(c, dict)]


class ChatLog:
    """The entries in the order they were typed; each ends applied or failed."""

    def __init__(self, entries: Iterable[ChatEntry] = ()):
        self.entries: list[ChatEntry] = list(entries)

    def add(self, instruction: str, backend: str) -> ChatEntry:
        entry = ChatEntry(instruction.strip(), backend)
        self.entries.append(entry)
        return entry

    def to_json(self) -> list[dict]:
        return [e.to_json() for e in self.entries]


def offline_plan(instruction: str, grid: np.ndarray, selection: tuple[int, int] | None,
                 codebook: Codebook, complete: bool = True):
    """The built-in interpreter's plan, at once (ValueError when it does not understand)."""
    from como_core.editing.interpret.interpreter import interpret

    return interpret(instruction, grid, selection, codebook=codebook, complete=complete,
                     wait=False)   # never load the encoder here


def llm_plan_job(config, instruction: str, grid: np.ndarray, selection: tuple[int, int] | None,
                 codebook: Codebook, cancelled: threading.Event) -> Callable[[], object]:
    """The work of asking an LLM endpoint (``config``: an LLMConfig) for the plan, to run on a
    background queue; it stops at its next question once ``cancelled`` is set."""
    from como_core.editing.llm.client import ChatClient
    from como_core.editing.llm.protocol import plan_with_llm

    client = CancellableChat(ChatClient(config), cancelled)
    return lambda: plan_with_llm(instruction, grid, client, window=selection, codebook=codebook,
                                 deadline=config.deadline)
