"""Autosave and crash recovery.

While the studio runs, a changed document is written every ``interval_s`` seconds to
``<state dir>/autosave/<session id>.como`` (XDG_STATE_HOME, else ~/.local/state, or
$COMO_AUTOSAVE_DIR), on a thread of its own and atomically. A clean exit deletes the file; a file
whose owner process is gone is what a crash left behind, offered for recovery at the next start.
"""

from __future__ import annotations

import json
import os
import threading
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .project import save_project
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


@dataclass(frozen=True)
class Recoverable:
    path: Path
    saved_at: str
    origin: str
    edits: int


def recoverable(folder: Path | None = None) -> list[Recoverable]:
    """Autosaves left by sessions that did not exit cleanly, newest first."""
    folder = folder or autosave_dir()
    found = []
    for path in sorted(folder.glob("*.como"), key=lambda p: p.stat().st_mtime, reverse=True):
        try:
            with zipfile.ZipFile(path) as z:
                meta = json.loads(z.read("project.json"))
        except (OSError, ValueError, KeyError, zipfile.BadZipFile):
            continue                      # half-written or foreign: not offered
        if _alive(int(meta.get("autosave_pid", -1))) and meta.get("autosave_pid") != os.getpid():
            continue                      # another running studio's file
        found.append(Recoverable(path, str(meta.get("saved_at", "")), str(meta.get("origin", "")),
                                 len(meta.get("edits", []))))
    return found


class Autosaver:
    def __init__(self, folder: Path | None = None, interval_s: float = 20.0):
        self.folder = folder or autosave_dir()
        self.interval_s = interval_s
        self.path = self.folder / f"{os.getpid()}-{int(time.time() * 1000)}.como"
        self._saved_version = 0           # version 0: the untouched start needs no autosave
        self._last = time.monotonic()
        self._thread: threading.Thread | None = None
        self.error = ""

    def tick(self, version: int, state: DocState, edits: list[str], chat: list[dict], force: bool = False) -> bool:
        """Start a background write when the document changed and the interval has passed."""
        due = force or time.monotonic() - self._last >= self.interval_s
        if version == self._saved_version or not due or (self._thread and self._thread.is_alive()):
            return False
        self._last = time.monotonic()
        self._thread = threading.Thread(target=self._write, args=(version, state, edits, chat),
                                        name="como-autosave", daemon=True)
        self._thread.start()
        return True

    def wait(self, timeout: float = 10.0) -> None:
        if self._thread:
            self._thread.join(timeout)

    def _write(self, version, state, edits, chat) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            save_project(self.path, state, edits, chat, extra={"autosave_pid": os.getpid()})
            self._saved_version, self.error = version, ""
        except OSError as exc:      # a full disk must not take the editor down; the UI shows it
            self.error = f"autosave failed: {exc}"

    def discard(self) -> None:
        """A clean exit: nothing to recover."""
        self.wait()
        self.path.unlink(missing_ok=True)
