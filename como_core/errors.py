"""The one exception type that importers and exporters raise for bad input."""

from __future__ import annotations


class MotionFormatError(ValueError):
    """A file or array could not be read as motion.

    The message always names the source (file path or field) and, for text formats, the line,
    so that a user can find and fix the problem without a traceback.
    """

    def __init__(self, source: str, problem: str, line: int | None = None):
        self.source = str(source)
        self.problem = " ".join(problem.splitlines())   # one line, even quoting another library's error
        self.line = line
        where = f"{self.source}, line {line}" if line is not None else self.source
        super().__init__(f"{where}: {self.problem}")


class CheckpointError(ValueError):
    """A checkpoint is missing, unreadable, or does not match what loads it."""
