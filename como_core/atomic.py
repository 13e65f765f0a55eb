"""Atomic file writes: write beside the target, then rename, so a failed save loses nothing.

The temporary file is created with mode 0666 and the process umask applied by the kernel (as
for any new file; the umask is never changed, which would race with other threads), or gets the
target's own mode when it replaces one. It is fsynced before the rename and the folder after, so
a power cut leaves the old file or the new one. Its name carries the writer's PID: a save finds
what killed writers left beside its target and removes it.
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
from contextlib import contextmanager
from pathlib import Path


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def _writer_pid(name: str, target: str) -> int | None:
    """The PID in a temporary file's name made for ``target``, None when it is not one."""
    prefix = f".{target}."
    if not (name.startswith(prefix) and name.endswith(".tmp")):
        return None
    pid = name[len(prefix):-len(".tmp")].split("-", 1)[0]
    return int(pid) if pid.isascii() and pid.isdigit() else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def clean_leftovers(path: Path) -> list[Path]:
    """Remove the temporary files of saves to ``path`` whose writer is no longer running."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        pid = _writer_pid(entry.name, path.name)
        if pid is not None and pid != os.getpid() and pid > 0 and not _alive(pid):
            try:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
            except OSError:
                pass                # another save cleaned it first
    return removed


def _fsync(path: str | Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    except OSError:
        if not directory:           # some file systems cannot sync a folder; the file is what counts
            raise
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path in the target's folder; on success it replaces ``path``."""
    path = Path(path)
    folder = path.parent
    # OSErrors, as an open() would raise, with a message that says what is wrong
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "cannot write: it is a folder", str(path))
    if not folder.is_dir():
        raise FileNotFoundError(errno.ENOENT, f"cannot write: the folder {folder} does not exist", str(path))
    clean_leftovers(path)
    try:
        mode = stat.S_IMODE(path.stat().st_mode)   # a replaced file keeps its mode
    except OSError:
        mode = None
    tmp = _temp_name(path)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        yield str(tmp)
        if mode is not None:
            os.chmod(tmp, mode)
        _fsync(tmp)
        os.replace(tmp, path)
        _fsync(folder, directory=True)
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
