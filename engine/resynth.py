"""Background re-synthesis: the motion for the latest grid, decoded off the UI thread.

Requests carry the document version they were made for. A burst of requests (a drag, undo held
down) is debounced to the last one; a result whose version is no longer current is dropped by
the session, so the motion on screen never goes back to an older grid.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from como_core.editing.splice import splice
from como_core.kinematics import bone_lengths, with_bone_lengths
from como_core.skeleton import SMPL22

from .state import DocState


@dataclass(frozen=True)
class Result:
    version: int
    joints: np.ndarray | None       # (4L, 22, 3) float32; None when it failed
    error: str = ""
    seconds: float = 0.0            # decode + splice time


def synthesize(decoder, state: DocState, method: str = "crossfade") -> np.ndarray:
    """The motion a state shows: its source where the grid is unchanged, decoded elsewhere,
    with the source's bone lengths (so the viewport and a BVH export show the same figure)."""
    joints = splice(method, decoder, state.source, state.base_grid, state.grid)
    parents = SMPL22.parents
    return with_bone_lengths(joints, parents, bone_lengths(state.source, parents))


class Resynthesizer:
    def __init__(self, decoder: Callable[[], object], method: str = "crossfade", debounce_s: float = 0.005):
        self._decoder = decoder              # returns the decoder, waiting for it if it is loading
        self.method = method
        self.debounce_s = debounce_s
        self._cond = threading.Condition()
        self._pending: tuple[int, DocState] | None = None
        self._results: list[Result] = []
        self._busy = False
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="como-resynth", daemon=True)
        self._thread.start()

    def request(self, version: int, state: DocState) -> None:
        with self._cond:
            self._pending = (version, state)           # replaces any older request
            self._cond.notify()

    @property
    def busy(self) -> bool:
        with self._cond:
            return self._busy or self._pending is not None

    def take(self) -> list[Result]:
        with self._cond:
            out, self._results = self._results, []
            return out

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until nothing is pending (tests, screenshots, the CLI)."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._busy or self._pending is not None:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def stop(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                self._busy = True
            time.sleep(self.debounce_s)                 # let a burst settle on its last request
            with self._cond:
                version, state = self._pending
                self._pending = None
            t = time.perf_counter()
            try:
                result = Result(version, synthesize(self._decoder(), state, self.method),
                                seconds=time.perf_counter() - t)
            except Exception as exc:   # a failed decode must not kill the worker; the UI shows it
                result = Result(version, None, error=f"{type(exc).__name__}: {exc}")
            with self._cond:
                self._results.append(result)
                self._busy = False
                self._cond.notify_all()
