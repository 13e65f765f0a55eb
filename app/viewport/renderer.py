"""Draws one frame of the viewport: floor grid, root trail, shaded skeleton, ghost skeleton.

Two instanced draws per skeleton (21 capsule bones, 22 sphere joints) from one shader program; per
frame only the 43 instances' endpoints and colours are uploaded (1.7 kB).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import moderngl
import numpy as np

from app.viewport import meshes, shaders
from app.viewport.camera import OrbitCamera
from app.viewport.target import ViewportTarget
from como_core.skeleton import SMPL22

INSTANCE_FORMAT = "3f 3f 1f 3f/i"
INSTANCE_ATTRIBUTES = ("i_a", "i_b", "i_radius", "i_color")

RGB = tuple[float, float, float]


@dataclass
class ViewportStyle:
    background: RGB = (0.125, 0.133, 0.150)   # also the floor: the grid fades into it
    grid_minor: RGB = (0.215, 0.226, 0.248)
    grid_major: RGB = (0.275, 0.290, 0.320)
    axis_x: RGB = (0.52, 0.28, 0.28)      # the x axis line (z = 0), muted red as in DCC tools
    axis_z: RGB = (0.26, 0.36, 0.55)      # the z axis line (x = 0), muted blue
    center: RGB = (0.88, 0.87, 0.84)      # spine, neck, head, pelvis
    left: RGB = (0.30, 0.62, 0.98)        # the body's left (+X) side
    right: RGB = (0.98, 0.42, 0.34)       # the body's right side
    highlight: RGB = (1.00, 0.86, 0.15)   # joints in the highlight mask
    ghost: RGB = (0.80, 0.82, 0.86)
    ghost_alpha: float = 0.33
    trail_done: RGB = (0.35, 0.85, 0.78)  # root trail up to the current frame
    trail_rest: RGB = (0.30, 0.36, 0.40)
    trail_width: float = 0.04             # meters
    ambient: float = 0.30
    key: float = 0.85
    rim: float = 0.22
    bone_radius: float = 0.032            # meters; the torso's bones are drawn 1.5x thicker
    joint_radius: float = 0.043
    head_radius: float = 0.095
    sphere_subdivisions: int = 1          # icosphere: 1 = 80 faces, 2 = 320 faces
    capsule_sections: int = 8             # around the bone axis
    capsule_rings: int = 4                # along the capsule's profile


# llvmpipe rasterizes lines at ~10 ns per covered pixel (100 screen-wide lines: 1.2 ms), so the
# grid is kept to what its fade leaves visible: a disc of 1 m lines, 25 cm lines only near the centre.
GRID_HALF_EXTENT = 10     # meters: radius of the 1 m grid around the (snapped) camera target
MINOR_HALF_EXTENT = 2.5   # meters: radius of the 25 cm grid (they fade out at 2 m from the target,
                          # and the disc's centre is snapped up to 0.5 m away from it)


def grid_lines(st: ViewportStyle) -> np.ndarray:
    """(2N, 6) float32 line endpoints (x, z, rgb, reach) of the 1 m and 25 cm grid, clipped to discs."""
    rows = []
    for step, radius, color, reach in ((1.0, GRID_HALF_EXTENT, st.grid_major, 0.0),
                                       (0.25, MINOR_HALF_EXTENT, st.grid_minor, 2.0)):
        for k in range(-int(radius / step) + 1, int(radius / step)):
            c = k * step
            if step < 1 and c == round(c):
                continue  # a major line is already there
            h = np.sqrt(radius ** 2 - c ** 2)
            rows += [(c, -h, *color, reach), (c, h, *color, reach), (-h, c, *color, reach), (h, c, *color, reach)]
    return np.array(rows, np.float32)


def axis_lines(st: ViewportStyle) -> np.ndarray:
    h = GRID_HALF_EXTENT
    return np.array([(-h, 0, *st.axis_x, 0.0), (h, 0, *st.axis_x, 0.0),
                     (0, -h, *st.axis_z, 0.0), (0, h, *st.axis_z, 0.0)], np.float32)


def _linear(srgb) -> np.ndarray:
    """sRGB to the shader's linear space (gamma 2, see shaders.SKELETON_FS)."""
    return np.square(np.asarray(srgb, np.float32))


def _side(name: str) -> int:
    """-1 right, +1 left, 0 centre, from the L_/R_ naming of como_core.skeleton."""
    return 1 if name.startswith("L_") else -1 if name.startswith("R_") else 0


class _SkeletonDraw:
    """Instance buffers and vertex arrays for one skeleton (the pose, or the ghost)."""

    def __init__(self, ctx, prog, bone_mesh, joint_mesh, n_bones: int, n_joints: int):
        self.bones = ctx.buffer(reserve=n_bones * 40, dynamic=True)
        self.joints = ctx.buffer(reserve=n_joints * 40, dynamic=True)
        self.vaos = [
            ctx.vertex_array(prog, [(vbo, meshes.VERTEX_FORMAT, *meshes.VERTEX_ATTRIBUTES),
                                    (inst, INSTANCE_FORMAT, *INSTANCE_ATTRIBUTES)], index_buffer=ibo)
            for (vbo, ibo), inst in ((bone_mesh, self.bones), (joint_mesh, self.joints))]
        self.counts = (n_bones, n_joints)

    def upload(self, bones: np.ndarray, joints: np.ndarray) -> None:
        self.bones.write(bones.tobytes())
        self.joints.write(joints.tobytes())

    def render(self) -> None:
        for vao, n in zip(self.vaos, self.counts):
            vao.render(moderngl.TRIANGLES, instances=n)


class SkeletonRenderer:
    def __init__(self, ctx: moderngl.Context, parents: Sequence[int],
                 joint_names: Sequence[str] | None = None, style: ViewportStyle | None = None):
        self.ctx = ctx
        self.style = style or ViewportStyle()
        st = self.style
        parents = np.asarray(parents, dtype=np.int64)
        if joint_names is None:
            joint_names = SMPL22.joints if len(parents) == SMPL22.num_joints else [""] * len(parents)
        n = len(parents)
        self.bone_child = np.flatnonzero(parents >= 0)                      # (B,)
        self.bone_parent = parents[self.bone_child]                         # (B,)
        self.head = list(joint_names).index("head") if "head" in joint_names else -1
        self.head_parent = int(parents[self.head]) if self.head >= 0 else -1

        sides = np.array([_side(nm) for nm in joint_names])                 # (J,) -1 / 0 / +1
        palette = {0: st.center, 1: st.left, -1: st.right}
        self.joint_color = _linear([palette[int(sd)] for sd in sides])      # (J, 3)
        # A bone takes its child's side, so the hip bones (pelvis → L_hip) read as part of the leg.
        self.bone_color = self.joint_color[self.bone_child]                                # (B, 3)
        bone_r = np.where(sides[self.bone_child] == 0, st.bone_radius * 1.5, st.bone_radius)
        joint_r = np.full(n, st.joint_radius)
        # A joint is never thinner than the bones it joins. The spine's inner joints (centre, not
        # root or head) get radius 0: the round caps of their bones already meet there, and any
        # sphere near the bone radius pokes through the low-poly caps as a row of beads.
        np.maximum.at(joint_r, self.bone_child, bone_r * 1.04)
        np.maximum.at(joint_r, self.bone_parent, bone_r * 1.04)
        joint_r[(sides == 0) & (parents >= 0) & (np.arange(n) != self.head)] = 0.0
        if self.head >= 0:
            joint_r[self.head] = st.head_radius

        # Instance rows (a 3, b 3, radius 1, colour 3); radii are fixed, the rest refilled per frame.
        self._bones = np.zeros((len(self.bone_child), 10), np.float32)
        self._bones[:, 6] = bone_r
        self._joints = np.zeros((n, 10), np.float32)
        self._joints[:, 6] = joint_r

        self.skeleton_prog = ctx.program(vertex_shader=shaders.SKELETON_VS, fragment_shader=shaders.SKELETON_FS)
        self.grid_prog = ctx.program(vertex_shader=shaders.GRID_VS, fragment_shader=shaders.GRID_FS)
        self.decal_prog = ctx.program(vertex_shader=shaders.DECAL_VS, fragment_shader=shaders.DECAL_FS)
        self.trail_prog = ctx.program(vertex_shader=shaders.TRAIL_VS, fragment_shader=shaders.TRAIL_FS)

        def upload(mesh):
            vertices, indices = mesh
            return ctx.buffer(vertices.tobytes()), ctx.buffer(indices.tobytes())

        bone_mesh = upload(meshes.capsule(st.capsule_sections, st.capsule_rings))
        joint_mesh = upload(meshes.sphere(st.sphere_subdivisions))
        self.pose_draw = _SkeletonDraw(ctx, self.skeleton_prog, bone_mesh, joint_mesh, len(self.bone_child), n)
        self.ghost_draw = _SkeletonDraw(ctx, self.skeleton_prog, bone_mesh, joint_mesh, len(self.bone_child), n)

        grid_format = ("2f 3f 1f", "in_xz", "in_color", "in_reach")
        self.grid_vao, self.axes_vao = (
            ctx.vertex_array(self.grid_prog, [(ctx.buffer(lines.tobytes()), *grid_format)])
            for lines in (grid_lines(st), axis_lines(st)))
        quad = np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32)
        self.decal_vao = ctx.vertex_array(self.decal_prog, [(ctx.buffer(quad.tobytes()), "2f", "in_pos")])
        self.trail_vao = None
        self.trail_frames = 0
        self._set_static_uniforms()

    def _set_static_uniforms(self) -> None:
        st, sk = self.style, self.skeleton_prog
        light = np.array([-0.45, 0.65, 0.62])
        sk["u_light"].value = tuple(light / np.linalg.norm(light))
        sk["u_ambient"].value, sk["u_key"].value, sk["u_rim"].value = st.ambient, st.key, st.rim
        sk["u_flat_color"].value = tuple(_linear(st.ghost))
        self.trail_prog["u_done"].value, self.trail_prog["u_rest"].value = st.trail_done, st.trail_rest

    # -- per clip --------------------------------------------------------------------------
    def set_trail(self, root_xz_over_time: np.ndarray | None) -> None:
        """Build the root trail ribbon ((T, 2) floor positions of the root) once per clip; None clears it."""
        if self.trail_vao is not None:
            self.trail_vao.release()
            self._trail_buffer.release()
            self.trail_vao = None
        self.trail_frames = 0
        if root_xz_over_time is None or len(root_xz_over_time) < 2:
            return
        p = np.asarray(root_xz_over_time, np.float64)                       # (T, 2)
        tangent = np.gradient(p, axis=0)
        length = np.linalg.norm(tangent, axis=1, keepdims=True)
        # Standing still gives zero tangents: borrow the last real direction, else +x.
        tangent = np.where(length > 1e-9, tangent / np.maximum(length, 1e-9), [1.0, 0.0])
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1) * (self.style.trail_width / 2)
        frames = np.arange(len(p), dtype=np.float64)
        rows = np.empty((len(p), 2, 4))                                    # (T, side, xz+frame+side)
        for k, side in enumerate((-1.0, 1.0)):
            rows[:, k, :2] = p + side * normal
            rows[:, k, 2] = frames
            rows[:, k, 3] = side
        self._trail_buffer = self.ctx.buffer(rows.astype(np.float32).tobytes())
        self.trail_vao = self.ctx.vertex_array(
            self.trail_prog, [(self._trail_buffer, "2f 1f 1f", "in_xz", "in_frame", "in_side")])
        self._trail_xz = p
        self.trail_frames = len(p)

    # -- per frame -------------------------------------------------------------------------
    def _fill(self, pose: np.ndarray, bone_color: np.ndarray, joint_color: np.ndarray) -> None:
        self._bones[:, 0:3] = pose[self.bone_parent]
        self._bones[:, 3:6] = pose[self.bone_child]
        self._bones[:, 7:10] = bone_color
        self._joints[:, 0:3] = pose
        self._joints[:, 3:6] = pose
        if self.head >= 0:  # the head joint sits at the skull's base: stretch its sphere upwards along the neck
            self._joints[self.head, 3:6] = pose[self.head] + 0.6 * (pose[self.head] - pose[self.head_parent])
        self._joints[:, 7:10] = joint_color

    def _decal(self, view_t, proj_t, place, color, ring=0.0) -> None:
        dp = self.decal_prog
        dp["u_view"].write(view_t)
        dp["u_proj"].write(proj_t)
        dp["u_place"].value = tuple(float(v) for v in place)
        dp["u_color"].value = color
        dp["u_ring"].value = ring
        self.decal_vao.render(moderngl.TRIANGLE_STRIP)

    def _draw_floor(self, camera: OrbitCamera, view_t: bytes, proj_t: bytes, pose: np.ndarray) -> None:
        gp = self.grid_prog
        gp["u_view"].write(view_t)
        gp["u_proj"].write(proj_t)
        gp["u_focus"].value = (float(camera.target[0]), float(camera.target[2]))
        gp["u_fade"].value = float(np.clip(camera.distance * 2.5, 5.0, GRID_HALF_EXTENT))
        gp["u_origin"].value = (float(np.round(camera.target[0])), float(np.round(camera.target[2])))
        self.grid_vao.render(moderngl.LINES)
        gp["u_origin"].value = (0.0, 0.0)
        self.axes_vao.render(moderngl.LINES)
        self._decal(view_t, proj_t, (pose[0, 0], pose[0, 2], 0.5), (0.0, 0.0, 0.0))

    def render(self, target: ViewportTarget, camera: OrbitCamera, pose: np.ndarray,
               ghost: np.ndarray | None = None, highlight: np.ndarray | None = None,
               trail_upto: int | None = None, show_floor: bool = True) -> None:
        """Draw one frame into ``target``; pose/ghost are (J, 3) meters, highlight a (J,) bool mask,
        trail_upto the current frame index into the trail (None: the whole trail in one colour)."""
        ctx, st = self.ctx, self.style
        pose = np.asarray(pose, np.float32)
        view, proj = camera.view(), camera.projection(target.aspect)
        view_t, proj_t = view.T.tobytes(), proj.T.tobytes()  # GLSL wants column-major
        target.fbo.use()
        target.fbo.clear(*st.background, 1.0, depth=1.0)

        ctx.enable_only(moderngl.BLEND)  # the floor layers lie on y = 0: painter's order, no depth
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        if show_floor:
            self._draw_floor(camera, view_t, proj_t, pose)
        if self.trail_vao is not None:
            tr = self.trail_prog
            tr["u_view"].write(view_t)
            tr["u_proj"].write(proj_t)
            tr["u_upto"].value = float(self.trail_frames if trail_upto is None else trail_upto)
            self.trail_vao.render(moderngl.TRIANGLE_STRIP)
            if trail_upto is not None:  # ring on the trail at the current frame
                x, z = self._trail_xz[min(max(int(trail_upto), 0), self.trail_frames - 1)]
                self._decal(view_t, proj_t, (x, z, 0.12), st.trail_done, ring=0.75)

        sk = self.skeleton_prog
        sk["u_view"].write(view_t)
        sk["u_proj"].write(proj_t)
        sk["u_up"].value = tuple(float(v) for v in view[:3, 1])
        sk["u_flat"].value, sk["u_alpha"].value = 0.0, 1.0
        joint_color, bone_color = self.joint_color, self.bone_color
        if highlight is not None:
            mask = np.asarray(highlight, bool)
            accent = _linear(st.highlight)
            joint_color = np.where(mask[:, None], accent, joint_color)
            bone_color = np.where(mask[self.bone_child][:, None], accent, bone_color)
        self._fill(pose, bone_color, joint_color)
        self.pose_draw.upload(self._bones, self._joints)
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.pose_draw.render()

        if ghost is not None:
            # Depth first, then colour with LEQUAL: only the ghost's front-most surface is blended,
            # so its overlapping bones and joints do not stack into darker patches.
            self._fill(np.asarray(ghost, np.float32), self.bone_color, self.joint_color)
            self.ghost_draw.upload(self._bones, self._joints)
            sk["u_flat"].value, sk["u_alpha"].value = 1.0, st.ghost_alpha
            # The depth-only pass blends with (ZERO, ONE) instead of a colour mask: changing the
            # mask means rebinding the framebuffer, which makes llvmpipe flush and reload its tiles.
            ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            ctx.blend_func = moderngl.ZERO, moderngl.ONE
            self.ghost_draw.render()
            ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
            ctx.depth_func = "<="
            self.ghost_draw.render()
            ctx.depth_func = "<"

        ctx.enable_only(moderngl.NOTHING)  # leave no state behind for the UI renderer
        target.resolve()
        if ctx.screen is not None:  # hand the window's framebuffer back to the UI renderer
            ctx.screen.use()
