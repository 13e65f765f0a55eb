"""The studio: one glfw window, a docked layout of the viewport, the timeline and the chat."""

from __future__ import annotations

import time
from pathlib import Path

from imgui_bundle import imgui

from engine import Session
from engine.autosave import Autosaver, scan

from . import dialogs
from .actions import handle_shortcuts
from .chat_panel import ChatPanel
from .timeline import Timeline
from .ui_state import UIState, load_recent, remember
from .viewport_panel import ViewportPanel
from .window import Window

WINDOWS = ("Viewport", "Timeline", "Chat")


def llm_settings():
    """The user's LLM endpoint, if configured; a broken config is reported, not fatal."""
    try:
        from como_core.editing.llm.client import load_config

        return load_config(), ""
    except Exception as exc:      # any config problem: stay offline and say why
        return None, f"LLM config: {exc}"


class Studio:
    def __init__(self, path: str | Path | None, size: tuple[int, int] = (1600, 900), visible: bool = True,
                 session: Session | None = None, autosave: bool = True, recover: bool = True,
                 max_fps: float = 60.0):
        t0 = time.perf_counter()
        self.window = Window(*size, visible=visible)
        # models start loading after the first frame: torch's import holds the GIL for seconds
        self.session = session or Session(autosave=Autosaver() if autosave else None, start_models=False)
        self.ui = UIState(recent=load_recent())
        self.viewport = ViewportPanel(self.window.gl, self.session)
        self.timeline = Timeline(self.session)
        self.chat = ChatPanel(self.session, *llm_settings())
        self.to_recover, skipped = scan() if recover and autosave else ([], [])
        self.ui.errors += skipped           # a bad autosave is told about, never fatal
        if path is not None:           # read now, so the first frame shows it (tens of ms)
            try:
                self.session.open(path)
                remember(self.ui, path)
            except (ValueError, OSError) as exc:   # MotionFormatError is a ValueError
                self.ui.errors.append(str(exc))
        self.started = t0
        self.max_fps = max_fps          # frames are paced to this; the CPU left over goes to the workers
        self.first_frame_s: float | None = None
        self.frame_times: list[float] = []
        self._last = time.perf_counter()

    # -- one UI frame ---------------------------------------------------------------------------

    def frame(self, capture: bool = False):
        t = time.perf_counter()
        dt, self._last = t - self._last, t
        w = self.window
        w.begin_frame()
        for path in w.dropped:                      # drag-and-drop onto the window
            dialogs.open_file(self.session, self.ui, path)
        w.dropped.clear()
        self.session.poll()
        self.viewport.advance(self.ui, dt)
        dialogs.menu_bar(self.session, self.ui)
        self._layout()
        for name, panel in zip(WINDOWS, (self.viewport, self.timeline, self.chat)):
            # Docked panels draw no background of their own: the frame's clear (window.py) paints
            # the same color for free, while under llvmpipe every full-window layer of blended
            # texels costs several milliseconds (docs/BENCHMARKS.md, studio).
            if imgui.begin(name, None, imgui.WindowFlags_.no_background)[0]:
                panel.draw(self.ui)
            imgui.end()
        handle_shortcuts(self.session, self.ui)
        dialogs.file_dialog(self.session, self.ui)
        dialogs.error_modal(self.session, self.ui)
        if not self.ui.errors:          # one modal at a time: opening a second would close the first
            self.to_recover = dialogs.recovery_modal(self.session, self.ui, self.to_recover)
        if self.ui.quit_requested:
            w.close()
        w.set_title(f"{dialogs.document_title(self.session)} - CoMo Studio")   # the task bar's name
        pixels = w.end_frame(capture)
        spent = time.perf_counter() - t
        self.frame_times.append(spent)
        if self.first_frame_s is not None:   # the first frame's dt runs from __init__: it read 10000 fps
            self.ui.fps = 0.9 * self.ui.fps + 0.1 / max(dt, 1e-4) if self.ui.fps else 1 / max(dt, 1e-4)
        if self.max_fps:
            time.sleep(max(0.0, t + 1.0 / self.max_fps - time.perf_counter()))
        if self.first_frame_s is None:
            self.first_frame_s = time.perf_counter() - self.started
            self.first_frame_at = time.time()          # wall clock, for start-up benchmarks
            self.session.start_models()
        return pixels

    def _layout(self) -> None:
        """The docked layout, declared once: viewport top left, timeline below, chat on the right."""
        vp = imgui.get_main_viewport()
        # The dock space and its nodes draw no background either (see frame()): every pixel is a
        # panel's, and the clear color is their background.
        imgui.push_style_color(imgui.Col_.window_bg, imgui.ImVec4(0, 0, 0, 0))
        imgui.push_style_color(imgui.Col_.docking_empty_bg, imgui.ImVec4(0, 0, 0, 0))
        dock = imgui.dock_space_over_viewport(0, vp, imgui.DockNodeFlags_.passthru_central_node)
        imgui.pop_style_color(2)
        if self.ui.layout_done:
            return
        self.ui.layout_done = True
        internal = imgui.internal
        internal.dock_builder_remove_node(dock)
        internal.dock_builder_add_node(dock, internal.DockNodeFlagsPrivate_.dock_space)
        internal.dock_builder_set_node_size(dock, vp.work_size)
        _, right, left = internal.dock_builder_split_node_py(dock, imgui.Dir.right, 0.27)
        _, bottom, top = internal.dock_builder_split_node_py(left, imgui.Dir.down, 0.45)
        internal.dock_builder_dock_window("Viewport", top)
        internal.dock_builder_dock_window("Timeline", bottom)
        internal.dock_builder_dock_window("Chat", right)
        internal.dock_builder_finish(dock)

    def ready(self) -> bool:
        """Nothing loading or decoding and the document on screen (for screenshots and tests)."""
        s = self.session
        return (not s.busy and s.display_version == s.version and s.hub.status()["decoder"] == "ready"
                and len(self.frame_times) > 3)

    def run(self) -> None:
        while not self.window.should_close:
            self.frame()
        self.close()

    def close(self) -> None:
        self.session.close()
        self.viewport.target.release()
        self.window.shutdown()
