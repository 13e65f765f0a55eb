"""The offscreen framebuffer the viewport draws into, and PNG export of what it holds."""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np
from PIL import Image


class ViewportTarget:
    """A colour texture + depth buffer of a given size, optionally multisampled.

    With ``samples`` > 0 the scene is drawn into multisample renderbuffers and resolved into
    ``texture`` by ``resolve()`` (the renderer calls it); otherwise it is drawn into ``texture``
    directly. ``texture`` is recreated by a real resize, so read ``texture.glo`` every frame.
    """

    def __init__(self, ctx: moderngl.Context, width: int, height: int, samples: int = 0):
        self.ctx = ctx
        self.samples = min(int(samples), ctx.max_samples) if samples > 0 else 0
        self.size = (0, 0)
        self._owned: list = []
        self.resize(width, height)

    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    def resize(self, width: int, height: int) -> None:
        size = (max(1, int(width)), max(1, int(height)))
        if size == self.size:
            return  # called every UI frame with the panel size: must cost nothing when unchanged
        self.release()
        ctx, s = self.ctx, self.samples
        self.texture = ctx.texture(size, 4)
        self.texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        if s:
            color = ctx.renderbuffer(size, 4, samples=s)
            depth = ctx.depth_renderbuffer(size, samples=s)
            self.fbo = ctx.framebuffer([color], depth)
            self.resolve_fbo = ctx.framebuffer([self.texture])
            self._owned = [self.texture, color, depth, self.fbo, self.resolve_fbo]
        else:
            depth = ctx.depth_renderbuffer(size)
            self.fbo = self.resolve_fbo = ctx.framebuffer([self.texture], depth)
            self._owned = [self.texture, depth, self.fbo]
        self.size = size

    def resolve(self) -> None:
        if self.samples:
            self.ctx.copy_framebuffer(self.resolve_fbo, self.fbo)

    def read_rgb(self) -> np.ndarray:
        """(H, W, 3) uint8, top row first (as shown on screen; GL stores the bottom row first)."""
        w, h = self.size
        data = self.resolve_fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1].copy()

    def release(self) -> None:
        for obj in self._owned:
            obj.release()
        self._owned = []


def save_png(rgb: np.ndarray, path) -> None:
    """Write an (H, W, 3) uint8 image, top row first (``ViewportTarget.read_rgb`` already flipped
    GL's bottom-up rows, so no flip happens here)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB").save(path)
