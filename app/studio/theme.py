"""Colors of the timeline: a level's place within its category, on a perceptual ramp."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

# viridis at 6 stops: dark for the category's first code, yellow for its last
_RAMP = np.array([[68, 1, 84], [65, 68, 135], [42, 120, 142], [34, 168, 132], [122, 209, 81],
                  [253, 231, 37]], dtype=np.float64) / 255.0
IGNORED = imgui.IM_COL32(46, 46, 52, 255)
GRID_BG = imgui.IM_COL32(30, 30, 34, 255)
HEADER_BG = imgui.IM_COL32(52, 54, 62, 255)
TEXT = imgui.IM_COL32(220, 220, 225, 255)
DIM_TEXT = imgui.IM_COL32(150, 150, 160, 255)
PLAYHEAD = imgui.IM_COL32(255, 90, 70, 255)
CHANGED = imgui.IM_COL32(255, 214, 10, 255)
SELECTION = imgui.IM_COL32(90, 160, 255, 70)
SELECTION_EDGE = imgui.IM_COL32(120, 180, 255, 230)
PAINT = imgui.IM_COL32(255, 255, 255, 90)
HOVER = imgui.IM_COL32(255, 255, 255, 160)


def level_color(fraction: float) -> int:
    x = float(np.clip(fraction, 0.0, 1.0)) * (len(_RAMP) - 1)
    i = min(int(x), len(_RAMP) - 2)
    r, g, b = _RAMP[i] + (_RAMP[i + 1] - _RAMP[i]) * (x - i)
    return imgui.IM_COL32(int(r * 255), int(g * 255), int(b * 255), 255)


def category_palette(codebook) -> list[list[int]]:
    """Per category, the color of each level (ignored levels grey)."""
    out = []
    for c in codebook.categories:
        n = max(c.size - 1, 1)
        out.append([IGNORED if c.is_ignored(k) else level_color(k / n) for k in range(c.size)])
    return out
