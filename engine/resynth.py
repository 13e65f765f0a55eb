"""Background re-synthesis: the motion for the latest grid, decoded off the UI thread.

Requests carry the document version they were made for. A burst of requests (a drag, undo held
down) is debounced to the last one; a result whose version is no longer current is dropped by
the session, so the motion on screen never goes back to an older grid.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool, ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from como_core.editing.motion.splice import changed_steps, refine_spliced, splice, with_source_tail
from como_core.kinematics import bone_lengths, with_bone_lengths
from como_core.skeleton import SMPL22

from .state import DocState


@dataclass(frozen=True)
class Result:
    version: int
    joints: np.ndarray | None       # (4L + tail, 22, 3) float32; None when it failed
    error: str = ""
    final: bool = True              # False: the crossfade draft, a refined motion follows


def draft(decoder, state: DocState) -> np.ndarray:
    """The source where the grid is unchanged, decoded elsewhere (crossfaded, the parts the
    instructions did not name held, the root's goals met), with the source's bone lengths (so
    the viewport and a BVH export show the same figure)."""
    joints = splice("crossfade", decoder, state.source, state.base_grid, state.grid,
                    goals=state.goals, parts=state.parts)
    return rigid_source_bones(state.source, joints)


def with_tail(state: DocState, joints: np.ndarray) -> np.ndarray:
    """``joints`` (whole code steps) with the source's last 1-3 frames that no whole step holds,
    when the edit ends before the clip does: as ``como edit`` keeps them, so the studio shows and
    exports every frame of the source that the edit did not touch."""
    q = changed_steps(state.base_grid, state.grid)[1]
    return with_source_tail(joints, state.source, state.base_grid, state.grid, len(state.base_grid) - q)


def rigid_source_bones(source: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """``joints`` with every bone at the source's median length; of the source itself, what an
    unedited document shows (a same-rig export compares the shown motion with it)."""
    parents = SMPL22.parents
    return with_bone_lengths(joints, parents, bone_lengths(source, parents))


def _refine_job(joints: np.ndarray, source: np.ndarray, base_grid: np.ndarray, grid: np.ndarray,
                codebook: str, goals: tuple, parts: tuple) -> np.ndarray:
    return refine_spliced(joints, source, base_grid, grid, codebook, goals=goals, parts=parts)


def refined(decoder, state: DocState, joints: np.ndarray, pool: RefinePool | None = None) -> np.ndarray:
    """A draft with its edited steps moved until the parser reads their codes and the goals
    hold (refine.py); in ``pool``'s process when given."""
    p, q = changed_steps(state.base_grid, state.grid)
    L = len(state.grid)
    if len(state.base_grid) == L and p + q >= L and not state.goals:
        return joints
    args = (joints, state.source, np.asarray(state.base_grid), np.asarray(state.grid), state.codebook,
            state.goals, state.parts)
    return pool.run(*args) if pool is not None else _refine_job(*args)


def _child_init() -> None:
    import torch

    torch.set_num_threads(1)
    lower_priority()


class RefinePool:
    """Refinement in a process of its own. Its optimizer loop is many small torch calls that
    hold the GIL; in a thread they stall the UI thread's every OpenGL call (ctypes releases and
    re-takes the GIL), giving 100 ms frames. A process shares no GIL."""

    def __init__(self):
        self._pool: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()
        self.restarts = 0               # how often a dead process was replaced (the busy bar, tests)

    def start(self) -> ProcessPoolExecutor:
        """The process (started now if it was not running)."""
        with self._lock:
            if self._pool is None:
                import multiprocessing

                self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=_child_init)
                self._pool.submit(_warm_up)               # import torch there now, not on first use
            return self._pool

    def run(self, *args) -> np.ndarray:
        """Refine in the process; when it has died (killed, out of memory), start a new one and
        try the job once more there."""
        for attempt in (1, 2):
            pool = self.start()
            try:
                return pool.submit(_refine_job, *args).result()
            except BrokenProcessPool:
                self._replace(pool)
                if attempt == 2:
                    raise
        raise AssertionError("unreachable")

    def _replace(self, broken: ProcessPoolExecutor) -> None:
        with self._lock:
            if self._pool is broken:        # another thread may have replaced it already
                broken.shutdown(wait=False, cancel_futures=True)
                self._pool = None
                self.restarts += 1

    def pid(self) -> int | None:
        """The refinement process's id, once it runs (tests kill it)."""
        with self._lock:
            procs = list(getattr(self._pool, "_processes", {}) or {})
        return procs[0] if procs else None

    def shutdown(self) -> None:
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            # concurrent.futures joins a pool's manager thread at exit, which waits for the job
            # in hand: end the process so that quitting never waits for a refinement.
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)


def _warm_up() -> None:
    import como_core.editing.motion.refine  # noqa: F401


def synthesize(decoder, state: DocState, refine_edits: bool = True, pool: RefinePool | None = None) -> np.ndarray:
    """The motion a state shows (refined in ``pool``'s process when given)."""
    joints = draft(decoder, state)
    return with_tail(state, refined(decoder, state, joints, pool) if refine_edits else joints)


def lower_priority(niceness: int = 5) -> None:
    """Make the calling worker thread yield the CPU to the UI thread (and to Mesa's render
    threads) on a busy machine; Linux keeps a nice value per thread."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), niceness)
    except (AttributeError, OSError):
        pass                       # not Linux, or not allowed: same priority, still correct


class Resynthesizer:
    def __init__(self, decoder: Callable[[], object], refine_edits: bool = True, debounce_s: float = 0.005,
                 pool: RefinePool | None = None):
        self._decoder = decoder              # returns the decoder, waiting for it if it is loading
        self.refine_edits = refine_edits     # post the crossfade draft, then the refined motion
        self.pool = pool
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
        if self.pool is not None:
            self.pool.shutdown()

    def _run(self) -> None:
        lower_priority()
        while True:
            with self._cond:
                while self._pending is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                self._busy = True
            time.sleep(self.debounce_s)                 # let a burst settle on its last request
            with self._cond:
                pending, self._pending = self._pending, None
            assert pending is not None          # only this thread clears it
            version, state = pending
            try:
                decoder = self._decoder()
                joints = draft(decoder, state)
                self._post(Result(version, with_tail(state, joints), final=not self.refine_edits),
                           done=not self.refine_edits)
                if self.refine_edits:
                    with self._cond:
                        newer = self._pending is not None
                    if not newer:                 # a newer grid is waiting: its draft comes first
                        self._post(Result(version, with_tail(state, refined(decoder, state, joints, self.pool))))
                    else:
                        self._post(None)
            except Exception as exc:   # a failed decode must not kill the worker; the UI shows it
                self._post(Result(version, None, error=f"{type(exc).__name__}: {exc}"))

    def _post(self, result: Result | None, done: bool = True) -> None:
        with self._cond:
            if result is not None:
                self._results.append(result)
            if done:
                self._busy = False
            self._cond.notify_all()
