"""Background work of a session: one job queue per kind (jobs.py), the results brought in on
the caller's thread.

A job's ``work`` runs on its kind's worker thread; ``done(result)`` or ``failed(exc)`` runs in
``bring_in()``, which the session calls from ``poll()`` on the UI thread, so the document only
ever changes there. A stalled LLM call then holds up neither a file load nor a generation.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any

from .jobs import JobQueue

KINDS = ("llm", "files", "generation")


class BackgroundWork:
    def __init__(self, kinds: tuple[str, ...] = KINDS):
        self._queues = {kind: JobQueue(kind) for kind in kinds}
        self._done: queue.Queue[tuple[str, Callable[[Any], object], Any]] = queue.Queue()
        self._running: dict[str, int] = {}    # job name → how many run or wait (the busy list)

    def submit(self, name: str, work: Callable[[], Any], done: Callable[[Any], object],
               failed: Callable[[BaseException], object], kind: str) -> None:
        """Run ``work`` on the ``kind`` queue; ``done(result)`` or ``failed(exc)`` in bring_in()."""
        self._running[name] = self._running.get(name, 0) + 1

        def job():
            try:
                self._done.put((name, done, work()))
            except Exception as exc:    # reported on the UI thread, never lost in the worker
                self._done.put((name, failed, exc))
        self._queues[kind].submit(job)

    def cancelled(self, kind: str) -> threading.Event:
        """Set once the ``kind`` queue closes (a long job checks it between its steps)."""
        return self._queues[kind].cancelled

    def bring_in(self) -> bool:
        """Run the callbacks of the jobs that finished; whether there were any."""
        brought = False
        while True:
            try:
                name, callback, value = self._done.get_nowait()
            except queue.Empty:
                return brought
            self._running[name] -= 1
            callback(value)
            brought = True

    @property
    def running(self) -> list[str]:
        """The names of the jobs that run, wait, or have results not yet brought in."""
        return [name for name, n in self._running.items() if n]

    def close(self) -> None:
        """Cancel: running jobs are told, waiting ones never start (jobs.JobQueue.close)."""
        for q in self._queues.values():
            q.close()
