"""What the interface remembers between frames (the document itself lives in the engine)."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from como_core.atomic import write_text_atomic
from como_core.generation_options import DEFAULT_GUIDANCE
from como_core.skeleton import KEYWORD_PARTS

MAX_RECENT = 10


@dataclass
class Selection:
    """A rectangle of the timeline: categories × code steps [start, end)."""
    categories: tuple[int, ...]
    start: int
    end: int

    @property
    def steps(self) -> tuple[int, int]:
        return self.start, self.end


@dataclass
class FileDialog:
    mode: str                      # "open" | "save" | "export"
    folder: str
    name: str = ""
    extensions: tuple[str, ...] = ()
    source_rig: bool = True        # BVH export: onto the opened BVH's own rig (when it has one)


@dataclass
class UIState:
    frame: float = 0.0             # playhead in 20 fps frames (float: smooth at any speed)
    playing: bool = True
    loop: bool = True
    speed: float = 1.0
    follow: bool = False
    ghost: bool = True
    trail: bool = True
    cell_w: float = 12.0           # timeline zoom: pixels per code step
    first_step: int = 0            # timeline horizontal scroll
    collapsed: set[str] = field(default_factory=set)
    selection: Selection | None = None
    hover: tuple[int, int] | None = None          # (category, step) under the mouse
    drag: tuple[int, int, bool] | None = None     # (row, step, selecting) while a button is held
    picker: tuple[int, int, int] | None = None    # (category, start, end) waiting for a code
    scrubbing: bool = False
    instruction: str = ""
    history_index: int = -1        # Up/Down in the instruction box walks earlier instructions
    use_selection: bool = True
    backend: int = 0               # 0: offline interpreter, 1: the configured LLM
    prompt: str = ""
    seconds: float = 6.0
    auto_length: bool = True      # the generator's length for the text (else ``seconds``)
    guidance: float = DEFAULT_GUIDANCE
    seed: int = 0
    keywords: dict[str, str] = field(default_factory=lambda: {p: "" for p in KEYWORD_PARTS})
    dialog: FileDialog | None = None
    errors: list[str] = field(default_factory=list)   # shown one by one in a modal
    notices_seen: int = 0
    recent: list[str] = field(default_factory=list)
    fps: float = 0.0
    layout_done: bool = False
    rects: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)  # see mark()
    quit_requested: bool = False


def mark(ui: UIState, name: str) -> None:
    """Remember where the last widget was drawn (x0, y0, x1, y1), so scripts and tests can
    click it like a user would."""
    from imgui_bundle import imgui

    a, b = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    ui.rects[name] = (a.x, a.y, b.x, b.y)


def center(rect: tuple[float, float, float, float]) -> tuple[float, float]:
    return (rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2


def config_file() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config"
    return Path(base) / "como" / "studio.json"


def load_recent() -> list[str]:
    try:
        data = json.loads(config_file().read_text())
        return [str(p) for p in data.get("recent", []) if isinstance(p, str)][:MAX_RECENT]
    except (OSError, ValueError, AttributeError):
        return []


def remember(ui: UIState, path: str | Path) -> None:
    """Put a file at the top of the recent list and keep the list on disk."""
    path = str(Path(path).resolve())
    ui.recent = [path] + [p for p in ui.recent if p != path][:MAX_RECENT - 1]
    try:
        config_file().parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(config_file(), json.dumps({"recent": ui.recent}, indent=1))
    except OSError:
        pass                       # a read-only home must not stop the editor
