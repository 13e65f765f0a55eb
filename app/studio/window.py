"""The native window: glfw, an OpenGL 3.3 core context shared by moderngl and imgui's renderer."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import glfw
import imgui_bundle  # noqa: E402
import moderngl
import numpy as np
from imgui_bundle import imgui

FONT = Path(imgui_bundle.__file__).resolve().parent / "assets" / "fonts" / "Roboto" / "Roboto-Regular.ttf"


BACKGROUND = (0.075, 0.075, 0.085, 1.0)


class WindowError(RuntimeError):
    pass


class Window:
    def __init__(self, width: int, height: int, title: str = "CoMo Studio", visible: bool = True):
        with warnings.catch_warnings():         # glfw warns, then fails; the error below says more
            warnings.simplefilter("ignore", glfw.GLFWError)
            ok = glfw.init()
        if not ok:
            display = os.environ.get("DISPLAY", "")
            raise WindowError(f"cannot open a window: glfw found no display (DISPLAY={display!r}); "
                              f"on a headless machine run it under Xvfb (xvfb-run -s '-screen 0 1920x1080x24' ...)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.VISIBLE, visible)
        self.handle = glfw.create_window(width, height, title, None, None)
        self.title = title
        if not self.handle:
            glfw.terminate()
            raise WindowError("cannot create an OpenGL 3.3 core window (is a GL driver installed? "
                              "apt-get install libgl1-mesa-dri libglx-mesa0)")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(0)       # the studio paces itself; vsync would hide slow frames in timings
        from imgui_bundle.python_backends.glfw_backend import GlfwRenderer

        imgui.create_context()
        io = imgui.get_io()
        io.config_flags |= imgui.ConfigFlags_.docking_enable
        io.set_ini_filename(None)   # the layout is declared in code (app.py), the same every start
        if FONT.is_file():
            io.fonts.add_font_from_file_ttf(str(FONT), 15.0)
        self.renderer = GlfwRenderer(self.handle)
        self.gl = moderngl.create_context()
        self.dropped: list[str] = []
        glfw.set_drop_callback(self.handle, lambda _w, paths: self.dropped.extend(paths))

    def set_title(self, title: str) -> None:
        if title != self.title:               # an X round trip: only when it changed
            glfw.set_window_title(self.handle, title)
            self.title = title

    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.handle))

    def close(self, value: bool = True) -> None:
        glfw.set_window_should_close(self.handle, value)

    def begin_frame(self) -> None:
        glfw.poll_events()
        self.renderer.process_inputs()
        imgui.new_frame()

    def end_frame(self, capture: bool = False) -> np.ndarray | None:
        """Render the UI; with ``capture`` the finished frame's pixels (H, W, 3), top row first."""
        imgui.render()
        w, h = glfw.get_framebuffer_size(self.handle)
        self.gl.screen.use()
        self.gl.viewport = (0, 0, w, h)
        self.gl.clear(*BACKGROUND)              # the docked panels' background (app.py)
        self.renderer.render(imgui.get_draw_data())
        pixels = self._read_back(w, h) if capture else None
        glfw.swap_buffers(self.handle)
        return pixels

    @staticmethod
    def _read_back(w: int, h: int) -> np.ndarray:
        # PyOpenGL, not ctx.screen.read(): moderngl's read leaves a GL error the renderer trips on
        from OpenGL import GL as gl

        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        data = gl.glReadPixels(0, 0, w, h, gl.GL_RGB, gl.GL_UNSIGNED_BYTE)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def shutdown(self) -> None:
        self.renderer.shutdown()
        glfw.destroy_window(self.handle)
        glfw.terminate()
