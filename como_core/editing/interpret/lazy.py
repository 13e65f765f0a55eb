"""A resource the interpreter loads once, when first needed: blocking (``load``, the CLI and the
benchmarks) or in a background thread (``start``, the studio), asking ``ready`` meanwhile. A load
that fails leaves the interpreter on its word tables, and ``state`` says why."""

from __future__ import annotations

import threading


class LazyLoaded:
    thread_name = "loader"

    def __init__(self):
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self.state = "not loaded"         # "loading", "ready", "failed: why"

    @property
    def ready(self) -> bool:
        return self.state == "ready"

    def _load(self) -> None:
        raise NotImplementedError

    def load(self):
        """Load (blocking; once)."""
        with self._lock:
            if self.state == "ready" or self.state.startswith("failed"):
                return self
            self.state = "loading"
            try:
                self._load()
                self.state = "ready"
            except Exception as exc:             # a package or model missing: tables only
                self.state = f"failed: {type(exc).__name__}: {exc}"
        return self

    def start(self) -> None:
        """Load in a background thread (idempotent)."""
        with self._lock:
            if self._thread is not None or self.state != "not loaded":
                return
            # a daemon, like the studio's model loading: quitting never waits for it (a process
            # that ends mid-load may abort in torch's teardown; tests load it synchronously)
            self._thread = threading.Thread(target=self.load, name=self.thread_name, daemon=True)
            self._thread.start()
