"""Autosave and crash recovery.

While the studio runs, a changed document is written every ``interval_s`` seconds to
``<state dir>/autosave/<session id>.como`` (XDG_STATE_HOME, else ~/.local/state, or
$COMO_AUTOSAVE_DIR), on a thread of its own and atomically. A clean exit deletes the file; a file
whose owner process is gone is what a crash left behind, offered for recovery at the next start.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from como_core.errors import MotionFormatError

from .project import read_project, save_project
from .state import DocState


def autosave_dir() -> Path:
    if os.environ.get("COMO_AUTOSAVE_DIR"):
        return Path(os.environ["COMO_AUTOSAVE_DIR"])
    base = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(base) / "como" / "autosave"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def process_start(pid: int) -> int | None:
    """When process ``pid`` started (clock ticks since boot), or None where /proc cannot say.
    Stored beside the PID, it tells the owner from a later process that got the same PID."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return int(stat.rsplit(")", 1)[1].split()[19])   # field 22; the name in () may hold spaces
    except (OSError, ValueError, IndexError):
        return None


def owner_running(meta: dict) -> bool:
    """Whether the studio that wrote an autosave still runs (then the file is not offered)."""
    pid = meta.get("autosave_pid")
    if not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
        return False                     # -1 or 0 would ask about a whole process group
    if pid == os.getpid() or not _alive(pid):
        return False
    started = meta.get("autosave_started")
    return started is None or process_start(pid) in (None, started)


@dataclass(frozen=True)
class Recoverable:
    path: Path
    saved_at: str
    origin: str
    edits: int


def scan(folder: Path | None = None) -> tuple[list[Recoverable], list[str]]:
    """Autosaves left by sessions that did not exit cleanly, newest first, and what was wrong
    with the ones that cannot be read (moved aside to ``*.unreadable``, so they are told once)."""
    folder = folder or autosave_dir()
    found, problems = [], []
    try:
        paths = sorted(folder.glob("*.como"), key=_mtime, reverse=True)
    except OSError as exc:
        return [], [f"autosave folder {folder}: {exc}"]
    for path in paths:
        try:
            _, meta = read_project(path)
        except MotionFormatError as exc:
            aside = path.with_name(path.name + ".unreadable")
            try:
                path.replace(aside)
            except OSError:
                aside = path
            problems.append(f"an autosave could not be read and was skipped (kept as {aside}): {exc}")
            continue
        if owner_running(meta):
            continue                      # another running studio's file
        found.append(Recoverable(path, meta.get("saved_at", ""), meta.get("origin", ""),
                                 len(meta.get("edits", []))))
    return found, problems


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


def recoverable(folder: Path | None = None) -> list[Recoverable]:
    """Autosaves left by sessions that did not exit cleanly, newest first."""
    return scan(folder)[0]


class Autosaver:
    def __init__(self, folder: Path | None = None, interval_s: float = 20.0):
        self.folder = folder or autosave_dir()
        self.interval_s = interval_s
        self.path = self.folder / f"{os.getpid()}-{int(time.time() * 1000)}.como"
        self._saved_version = 0           # version 0: the untouched start needs no autosave
        self._last = time.monotonic()
        self._thread: threading.Thread | None = None
        self._superseded: list[Path] = []  # crashed sessions' autosaves, deleted once this one holds them
        self.error = ""
        self._owner = {"autosave_pid": os.getpid(), **({"autosave_started": started}
                                                       if (started := process_start(os.getpid())) is not None else {})}

    def tick(self, version: int, state: DocState, edits: list[str], chat: list[dict], force: bool = False) -> bool:
        """Start a background write when the document changed and the interval has passed."""
        due = force or time.monotonic() - self._last >= self.interval_s
        if version == self._saved_version or not due or (self._thread and self._thread.is_alive()):
            return False
        self._last = time.monotonic()
        superseded, self._superseded = self._superseded, []
        self._thread = threading.Thread(target=self._write, args=(version, state, edits, chat, superseded),
                                        name="como-autosave", daemon=True)
        self._thread.start()
        return True

    def supersede(self, path: Path) -> None:
        """A crashed session's autosave whose document this session took over (recovered): it is
        deleted once this session's own autosave, written after this call, holds that document."""
        self._superseded.append(path)

    def wait(self, timeout: float = 10.0) -> None:
        if self._thread:
            self._thread.join(timeout)

    def _write(self, version: int, state: DocState, edits: list[str], chat: list[dict],
               superseded: list[Path]) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            save_project(self.path, state, edits, chat, extra=self._owner)
            self._saved_version, self.error = version, ""
        except OSError as exc:      # a full disk must not take the editor down; the UI shows it
            self.error = f"autosave failed: {exc}"
            self._superseded[:0] = superseded        # kept until a write succeeds
            return
        for path in superseded:
            path.unlink(missing_ok=True)

    def discard(self) -> None:
        """A clean exit: nothing to recover."""
        self.wait()
        self.path.unlink(missing_ok=True)
