"""Undo and redo over immutable document states.

Each entry is the state after a command and the command's label; undo moves back one entry.
Keeping whole states rather than inverse operations makes undo exact by construction: the
states share unchanged arrays, so an entry costs only what its command changed.
"""

from __future__ import annotations

from dataclasses import dataclass

from .state import DocState


@dataclass(frozen=True)
class Entry:
    label: str
    state: DocState
    serial: int = 0             # unique per command, kept when the state is replaced (Save As)


class History:
    def __init__(self, initial: DocState, label: str = "start", limit: int = 10_000):
        self.entries: list[Entry] = [Entry(label, initial, 0)]
        self.position = 0              # index of the current entry
        self.limit = limit             # oldest entries are dropped beyond this
        self._serial = 0

    @property
    def current(self) -> DocState:
        return self.entries[self.position].state

    def push(self, label: str, state: DocState) -> None:
        """A new state after the current one; anything that was undone is discarded."""
        del self.entries[self.position + 1:]
        self._serial += 1
        self.entries.append(Entry(label, state, self._serial))
        if len(self.entries) > self.limit:
            del self.entries[0]
        self.position = len(self.entries) - 1

    def replace_current(self, state: DocState) -> None:
        """Change the current state without an undo step (e.g. the project path after Save As)."""
        old = self.entries[self.position]
        self.entries[self.position] = Entry(old.label, state, old.serial)

    @property
    def serial(self) -> int:
        """The current entry's serial number."""
        return self.entries[self.position].serial

    def index_of(self, serial: int) -> int | None:
        """Where the entry with this serial is, if it is still in the history."""
        return next((i for i, e in enumerate(self.entries) if e.serial == serial), None)

    @property
    def can_undo(self) -> bool:
        return self.position > 0

    @property
    def can_redo(self) -> bool:
        return self.position < len(self.entries) - 1

    def undo(self) -> str | None:
        """Step back; returns the label undone, or None at the start."""
        if not self.can_undo:
            return None
        self.position -= 1
        return self.entries[self.position + 1].label

    def redo(self) -> str | None:
        if not self.can_redo:
            return None
        self.position += 1
        return self.entries[self.position].label

    def labels(self) -> list[str]:
        """Labels of the commands applied up to now (the edit history a project saves)."""
        return [e.label for e in self.entries[1:self.position + 1]]

    def undo_label(self) -> str | None:
        return self.entries[self.position].label if self.can_undo else None

    def redo_label(self) -> str | None:
        return self.entries[self.position + 1].label if self.can_redo else None
