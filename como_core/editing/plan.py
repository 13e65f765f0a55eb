"""An edit plan: what an instruction changes, as data that every editor path shares.

The offline interpreter and the three-step LLM protocol both answer an instruction with an
``EditPlan``; the GUI, the CLI and the benchmark apply it with ``apply_plan`` (in ops.py) and
show ``describe()`` to the user. Steps are code steps (5 per second), windows are [start, end).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Operation:
    """One edit operation by name with its arguments, e.g. Operation("set_codes", {...}).

    ``name`` is an entry of ops.py's operation table (set_codes, shift_levels, scale_range,
    time_stretch, insert_steps, delete_steps, paste_steps, mirror_window, complete_pose); ``args``
    are its keyword arguments besides the grid.
    """

    name: str
    args: dict


@dataclass(frozen=True)
class EditPlan:
    instruction: str
    window: tuple[int, int]                 # code steps [start, end) the edit is about
    operations: tuple[Operation, ...]       # applied in order
    summary: tuple[str, ...] = ()           # the change in words, one line per operation
    backend: str = "offline"                # "offline" or the LLM model that answered
    transcript: tuple[dict, ...] = field(default=(), compare=False)  # LLM messages, if any

    def describe(self) -> str:
        head = f"{self.instruction!r}: steps {self.window[0]}-{self.window[1]} ({self.backend})"
        return "\n".join([head] + [f"  - {line}" for line in self.summary])


class EditNotUnderstood(ValueError):
    """The instruction could not be turned into a plan; nothing was changed."""
