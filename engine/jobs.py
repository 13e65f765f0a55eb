"""Background job queues: one worker thread per kind of work (LLM calls, file loads, generation,
model loading).

A stalled LLM request then delays only the next LLM request, never opening a file or generating
a clip. Workers are daemon threads, and closing a queue drops what waits in it, so quitting never
waits on a request that hangs: the process exits while the thread is still blocked in its socket.
"""

from __future__ import annotations

import queue
import threading
from concurrent.futures import Future
from typing import Callable

from .resynth import lower_priority


class Cancelled(Exception):
    """The session closed before or while the job ran."""


class JobQueue:
    def __init__(self, name: str):
        self.name = name
        self.cancelled = threading.Event()    # set by close(); long jobs check it between steps
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._futures: list[Future] = []
        self._thread = threading.Thread(target=self._run, name=f"como-{name}", daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        if self.cancelled.is_set():
            raise Cancelled(f"the {self.name} queue is closed")
        self._queue.put(job)

    def submit_future(self, fn: Callable[[], object]) -> Future:
        """``fn()`` on this queue as a Future; cancelled if the queue closes before it starts."""
        future: Future = Future()

        def job():
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn())
                except BaseException as exc:  # noqa: BLE001  (handed to whoever waits on the future)
                    future.set_exception(exc)
        self._futures.append(future)
        self.submit(job)
        return future

    def close(self) -> None:
        """Cancel: the job running is told (``cancelled``), the waiting ones never start."""
        self.cancelled.set()
        self._queue.put(None)
        for future in self._futures:
            future.cancel()                   # a waiter on one that never ran is not left hanging

    def join(self, timeout: float | None = None) -> bool:
        """Whether the worker has stopped within ``timeout`` (tests)."""
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def _run(self) -> None:
        lower_priority()
        while True:
            job = self._queue.get()
            if job is None or self.cancelled.is_set():
                return
            job()


class CancellableChat:
    """A chat backend that refuses new requests once ``cancelled`` is set, so a multi-step
    LLM protocol stops at its next question when the studio closes."""

    def __init__(self, client, cancelled: threading.Event):
        self._client = client
        self._cancelled = cancelled

    def __getattr__(self, name: str):
        return getattr(self._client, name)   # model, config, ...: the client's own

    def complete(self, messages: list[dict], **options) -> str:
        """The client's complete() (schema, max_tokens, deadline pass through), unless cancelled."""
        if self._cancelled.is_set():
            raise Cancelled("the session closed")
        return self._client.complete(messages, **options)
