"""An orbit camera for the viewport: yaw/pitch/distance around a target, y up.

Angles are radians. yaw = 0 looks from +Z (the body's front) towards -Z; positive yaw swings the
eye towards +X (the body's left), so the default three-quarter view is from the front-left.
Matrices are numpy row-major float32 (``clip = projection @ view @ [x, y, z, 1]``); the renderer
transposes them for GLSL's column-major uniforms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

ORBIT_RAD_PER_PIXEL = 0.008    # a 400-pixel drag turns the view about 180 degrees
PITCH_RANGE = (math.radians(-15.0), math.radians(85.0))  # never quite overhead (lookAt flips)
DISTANCE_RANGE = (0.3, 200.0)  # meters; closer clips the near plane, farther loses the grid
ZOOM_PER_STEP = 0.88           # one wheel notch moves 12 % closer


@dataclass
class OrbitCamera:
    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.9, 0.0]))  # (3,) look-at
    distance: float = 4.0      # eye to target, meters
    yaw: float = math.radians(40.0)    # around +Y; 0 = eye on +Z
    pitch: float = math.radians(14.0)  # elevation of the eye above the target's horizon
    fov_deg: float = 40.0      # vertical field of view

    def __post_init__(self) -> None:
        self.target = np.asarray(self.target, dtype=np.float64).copy()

    def state_key(self) -> tuple:
        """Everything the view depends on, to tell whether a redraw is needed."""
        return (*np.round(self.target, 6), self.distance, self.yaw, self.pitch, self.fov_deg)

    # -- interaction -----------------------------------------------------------------------
    def orbit(self, dx_pixels: float, dy_pixels: float) -> None:
        """Mouse drag: dragging right swings the scene right (eye left); dragging down looks from higher."""
        self.yaw -= dx_pixels * ORBIT_RAD_PER_PIXEL
        self.pitch = float(np.clip(self.pitch + dy_pixels * ORBIT_RAD_PER_PIXEL, *PITCH_RANGE))

    def pan(self, dx_pixels: float, dy_pixels: float, viewport_height: float) -> None:
        """Move the target in the view plane so the point under the cursor follows the mouse."""
        meters_per_pixel = 2.0 * self.distance * math.tan(math.radians(self.fov_deg) / 2) / max(viewport_height, 1)
        right, up, _ = self._basis()
        self.target = self.target - right * dx_pixels * meters_per_pixel + up * dy_pixels * meters_per_pixel

    def zoom(self, wheel_steps: float) -> None:
        """Positive steps (wheel up) move closer; multiplicative so it feels the same at any range."""
        self.distance = float(np.clip(self.distance * ZOOM_PER_STEP ** wheel_steps, *DISTANCE_RANGE))

    def frame(self, joints_over_time: np.ndarray, aspect: float = 16 / 9, margin: float = 1.1) -> None:
        """Fit every joint of every frame ((T, J, 3) or (J, 3)) in view, keeping yaw and pitch.

        Aims at the centre of the clip's bounding box and takes the smallest distance at which all
        eight box corners project inside the view shrunk by ``margin``: for a corner at (x, y)
        across and z towards the eye, x * f / aspect / (d - z) <= 1 / margin, likewise for y.
        """
        pts = np.asarray(joints_over_time, dtype=np.float64).reshape(-1, 3)
        lo, hi = pts.min(0), pts.max(0)
        self.target = (lo + hi) / 2
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        right, up, back = self._basis()
        rel = corners - self.target                                           # (8, 3)
        f = 1.0 / math.tan(math.radians(self.fov_deg) / 2)
        across = np.maximum(np.abs(rel @ right) * f / aspect, np.abs(rel @ up) * f)
        need = rel @ back + margin * np.maximum(across, 0.1)
        self.distance = float(np.clip(need.max(), *DISTANCE_RANGE))

    def frame_figure(self, joints_over_time: np.ndarray, aspect: float = 16 / 9,
                     margin: float = 1.15) -> float:
        """Fit the figure rather than its path: its first pose, as tall as it gets over the clip
        (a jump, a crouch), framed where it starts. Returns how far the root travels over the
        clip (horizontally, meters), so that the caller can follow it."""
        j = np.asarray(joints_over_time, dtype=np.float64).reshape(-1, *np.shape(joints_over_time)[-2:])
        first = j[0]
        heights = [[first[0, 0], y, first[0, 2]] for y in (j[..., 1].min(), j[..., 1].max())]
        self.frame(np.concatenate([first, heights]), aspect, margin)
        path = j[:, 0, [0, 2]]
        return float(np.linalg.norm(path.max(0) - path.min(0)))

    def follow(self, point: np.ndarray, smoothing: float = 0.15) -> None:
        """Follow-camera step, called once per UI frame: ease the target's x/z towards the point.

        Only the horizontal position follows: tracking the root's height would bob the whole view
        with every step of a walk.
        """
        p = np.asarray(point, dtype=np.float64)
        self.target[[0, 2]] += (p[[0, 2]] - self.target[[0, 2]]) * smoothing

    # -- matrices --------------------------------------------------------------------------
    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        offset = np.array([cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)])
        return self.target + self.distance * offset

    def _basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) of the view in world space; back points from the target to the eye."""
        back = self.eye() - self.target
        back /= np.linalg.norm(back)
        right = np.cross([0.0, 1.0, 0.0], back)
        right /= np.linalg.norm(right)
        return right, np.cross(back, right), back

    def view(self) -> np.ndarray:
        right, up, back = self._basis()
        eye = self.eye()
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = right, up, back
        m[:3, 3] = -m[:3, :3] @ eye
        return m.astype(np.float32)

    def near_far(self) -> tuple[float, float]:
        # Near scales with distance so depth precision follows the zoom (the trail sits 2 mm
        # above the floor); far keeps a 40 m grid in view from any distance allowed.
        return max(0.02, self.distance * 0.02), self.distance + 100.0

    def projection(self, aspect: float) -> np.ndarray:
        near, far = self.near_far()
        f = 1.0 / math.tan(math.radians(self.fov_deg) / 2)
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = f / aspect, f
        m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        m[3, 2] = -1.0
        return m.astype(np.float32)
