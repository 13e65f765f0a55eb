"""Driving the studio without a person: screenshots for the docs, scripted input for the tests.

Scripted input goes in through imgui's IO event queue, the same calls the glfw backend makes
for real mouse and keyboard events, so a script exercises every widget's real input path.
A script is a Python file with ``def run(studio, driver):`` written as a generator: each
``yield`` lets one frame draw (``yield from driver.frames(n)`` lets n).
"""

from __future__ import annotations

import runpy
import time
from pathlib import Path

from imgui_bundle import imgui

from app.viewport import save_png


class Driver:
    def __init__(self, studio):
        self.studio = studio
        self.shots: dict[str, Path] = {}

    @property
    def io(self):
        return imgui.get_io()

    def frames(self, n: int = 1):
        for _ in range(n):
            yield

    def wait_ready(self, timeout: float = 60.0):
        """Frames until the studio is idle (models loaded, motion decoded)."""
        end = time.monotonic() + timeout
        while not self.studio.ready():
            if time.monotonic() > end:
                raise TimeoutError(f"the studio was still busy after {timeout} s: {self.studio.session.busy}")
            yield
        yield from self.frames(2)

    def move(self, x: float, y: float):
        self.io.add_mouse_pos_event(float(x), float(y))
        yield

    def click(self, x: float, y: float, button: int = 0):
        yield from self.move(x, y)
        self.io.add_mouse_button_event(button, True)
        yield
        self.io.add_mouse_button_event(button, False)
        yield
        yield

    def drag(self, start, end, button: int = 0, steps: int = 6, shift: bool = False):
        if shift:
            self.io.add_key_event(imgui.Key.mod_shift, True)
        yield from self.move(*start)
        self.io.add_mouse_button_event(button, True)
        yield
        for k in range(1, steps + 1):
            t = k / steps
            yield from self.move(start[0] + (end[0] - start[0]) * t, start[1] + (end[1] - start[1]) * t)
        self.io.add_mouse_button_event(button, False)
        yield
        if shift:
            self.io.add_key_event(imgui.Key.mod_shift, False)
        yield

    def key(self, key: str, ctrl: bool = False, shift: bool = False):
        mods = [m for m, on in ((imgui.Key.mod_ctrl, ctrl), (imgui.Key.mod_shift, shift)) if on]
        for m in mods:
            self.io.add_key_event(m, True)
        k = getattr(imgui.Key, key)
        self.io.add_key_event(k, True)
        yield
        self.io.add_key_event(k, False)
        for m in mods:
            self.io.add_key_event(m, False)
        yield

    def type(self, text: str):
        self.io.add_input_characters_utf8(text)
        yield

    def screenshot(self, path: str | Path):
        """Save the next frame's pixels as PNG."""
        path = Path(path)
        self.studio.capture_next = path
        yield
        yield
        self.shots[path.stem] = path


def run_script(studio, script: str | Path, exit_when_done: bool = True) -> None:
    """Run a script's ``run(studio, driver)`` generator one frame per step, then close."""
    run = runpy.run_path(str(script))["run"]
    driver = Driver(studio)
    steps = run(studio, driver)
    try:
        while not studio.window.should_close:
            try:
                next(steps)
            except StopIteration:
                break
            _frame(studio)
    finally:
        if exit_when_done:
            studio.close()


def _frame(studio) -> None:
    path = getattr(studio, "capture_next", None)
    pixels = studio.frame(capture=path is not None)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_png(pixels, path)
        studio.capture_next = None


def screenshot(studio, path: str | Path, timeout: float = 60.0) -> Path:
    """Render until the scene is ready, save one frame, close."""
    end = time.monotonic() + timeout
    try:
        while not studio.ready():
            if time.monotonic() > end:
                raise TimeoutError(f"not ready after {timeout} s: {studio.session.busy}")
            studio.frame()
        for _ in range(3):                  # let the layout settle on the final document
            studio.frame()
        pixels = studio.frame(capture=True)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        save_png(pixels, path)
    finally:
        studio.close()
    return Path(path)


class VirtualDisplay:
    """An Xvfb screen for tests and benchmarks: ``with VirtualDisplay() as name: ...`` sets
    $DISPLAY for the block. Picks a free display number itself (Xvfb's -displayfd proved
    unreliable under pytest) and waits for the server's socket."""

    def __init__(self, size: str = "1920x1080x24", first: int = 90):
        self.size, self.first = size, first
        self.proc = None
        self._old = None

    def __enter__(self) -> str:
        import os
        import shutil
        import subprocess

        if shutil.which("Xvfb") is None:
            raise FileNotFoundError("Xvfb is not installed (apt-get install xvfb libgl1-mesa-dri libglx-mesa0)")
        for n in range(self.first, self.first + 100):
            sock = Path(f"/tmp/.X11-unix/X{n}")
            if Path(f"/tmp/.X{n}-lock").exists() or sock.exists():
                continue
            self.proc = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", self.size, "-nolisten", "tcp", "-noreset"],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            end = time.monotonic() + 15
            while time.monotonic() < end and self.proc.poll() is None and not sock.exists():
                time.sleep(0.02)
            if sock.exists() and self.proc.poll() is None:
                self._old = os.environ.get("DISPLAY")
                os.environ["DISPLAY"] = f":{n}"
                return f":{n}"
            self.proc.kill()
        raise RuntimeError(f"could not start Xvfb on any display :{self.first}-:{self.first + 99}")

    def __exit__(self, *exc) -> None:
        import os

        if self.proc is not None:
            self.proc.terminate()
            self.proc.wait(10)
        if self._old is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = self._old
