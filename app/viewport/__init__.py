"""The 3D viewport: an offscreen, headless-testable moderngl renderer the studio shows as an image.

Nothing here imports glfw or imgui; it needs only a ``moderngl.Context``.
"""

from app.viewport.camera import OrbitCamera
from app.viewport.renderer import SkeletonRenderer, ViewportStyle
from app.viewport.target import ViewportTarget, save_png

__all__ = ["OrbitCamera", "SkeletonRenderer", "ViewportStyle", "ViewportTarget", "save_png"]
