"""The 3D view: the skeleton at the playhead, the source's ghost, the root trail, the transport."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from app.viewport import OrbitCamera, SkeletonRenderer, ViewportTarget
from como_core.skeleton import SMPL22
from como_core.units import CANONICAL_FPS

from .ui_state import UIState

TRANSPORT_H = 34.0
FOLLOW_TRAVEL = 1.0       # meters the root travels before the camera follows it from the start


class ViewportPanel:
    def __init__(self, gl, session):
        self.session = session
        self.target = ViewportTarget(gl, 640, 360)
        self.renderer = SkeletonRenderer(gl, SMPL22.parents)
        self.camera = OrbitCamera()
        self._trail_of = None                # the display array the trail was made from
        self._framed_origin = None           # the document the camera was fitted to
        self.image_rect = (0.0, 0.0, 0.0, 0.0)
        self._drawn = None                   # what the target holds now

    def joint_mask(self, category: int | None) -> np.ndarray | None:
        """The skeleton joints a timeline row is about (for the hover highlight)."""
        if category is None:
            return None
        names = self.session.codebook.categories[category].joints
        return np.array([j in names for j in SMPL22.joints])

    def draw(self, ui: UIState) -> None:
        s = self.session
        motion = s.display
        n = len(motion)
        avail = imgui.get_content_region_avail()
        w, h = int(max(avail.x, 16)), int(max(avail.y - TRANSPORT_H, 16))
        self.target.resize(w, h)
        if self._framed_origin is not s.state.source:      # a new document: fit it in view
            # by its source, not the display: a document that arrives with edits (a project, a
            # recovered autosave) shows the previous document's motion until its re-synthesis
            # lands, and the camera was fitted to that (for the empty start, a point: zoomed in)
            # the figure at its start, at the size of its poses (the whole path made it a speck);
            # a clip that travels is followed (double-click still frames the whole clip)
            travel = self.camera.frame_figure(s.state.source, self.target.aspect)
            ui.follow = ui.follow or travel > FOLLOW_TRAVEL
            self._framed_origin = s.state.source
        if self._trail_of is not motion:
            self.renderer.set_trail(motion[:, 0, [0, 2]])
            self._trail_of = motion
        f = int(np.clip(round(ui.frame), 0, n - 1))
        pose = motion[f]
        if ui.follow:
            self.camera.follow(pose[0])
        source = s.state.source
        ghost = source[min(f, len(source) - 1)] if ui.ghost and motion is not source else None
        hover = ui.hover[0] if ui.hover else None
        # draw the scene only when something in it changed: at 60 UI frames per second a 20 fps
        # motion changes every third frame, and an idle scene not at all
        key = (id(motion), f, ghost is not None, hover, ui.trail, w, h, self.camera.state_key())
        empty = float(np.ptp(motion)) < 1e-6          # the placeholder before anything is open
        if key != self._drawn:
            if empty:
                self.target.fbo.clear(*self.renderer.style.background, 1.0)
                self.renderer.ctx.screen.use()
            else:
                self.renderer.render(self.target, self.camera, pose, ghost=ghost, highlight=self.joint_mask(hover),
                                     trail_upto=f if ui.trail else None, show_floor=True)
            self._drawn = key
        p = imgui.get_cursor_screen_pos()
        self.image_rect = (p.x, p.y, float(w), float(h))
        imgui.image(imgui.ImTextureRef(self.target.texture.glo), imgui.ImVec2(w, h),
                    imgui.ImVec2(0, 1), imgui.ImVec2(1, 0))
        if empty:
            hint = "Open a motion (Ctrl+O, or drop a file here) or generate one in the chat panel"
            size = imgui.calc_text_size(hint)
            imgui.get_window_draw_list().add_text(imgui.ImVec2(p.x + (w - size.x) / 2, p.y + (h - size.y) / 2),
                                                  imgui.IM_COL32(200, 200, 210, 255), hint)
        self._mouse(h)
        self._transport(ui, n)

    def _mouse(self, h: int) -> None:
        if not imgui.is_item_hovered():
            return
        io = imgui.get_io()
        d = io.mouse_delta
        if imgui.is_mouse_down(imgui.MouseButton_.left) and not io.key_shift:
            self.camera.orbit(d.x, d.y)
        elif imgui.is_mouse_down(imgui.MouseButton_.right) or imgui.is_mouse_down(imgui.MouseButton_.middle) or (
                imgui.is_mouse_down(imgui.MouseButton_.left) and io.key_shift):
            self.camera.pan(d.x, d.y, h)
        if io.mouse_wheel:
            self.camera.zoom(io.mouse_wheel)
        if imgui.is_mouse_double_clicked(imgui.MouseButton_.left):
            self.camera.frame(self.session.display, self.target.aspect)

    def _transport(self, ui: UIState, n: int) -> None:
        if imgui.button("Pause" if ui.playing else "Play", imgui.ImVec2(60, 0)):
            ui.playing = not ui.playing
        imgui.same_line()
        imgui.set_next_item_width(max(80.0, imgui.get_content_region_avail().x - 420))
        changed, f = imgui.slider_int("##frame", int(round(ui.frame)), 0, max(0, n - 1),
                                      f"frame %d / {n - 1}  ({ui.frame / CANONICAL_FPS:.2f} s)")
        if changed:
            ui.frame, ui.playing = float(f), False
        imgui.same_line()
        imgui.set_next_item_width(90)
        _, ui.speed = imgui.slider_float("speed", ui.speed, 0.1, 2.0, "%.2fx")
        for label, field in (("loop", "loop"), ("follow", "follow"), ("ghost", "ghost"), ("trail", "trail")):
            imgui.same_line()
            _, value = imgui.checkbox(label, getattr(ui, field))
            setattr(ui, field, value)

    def advance(self, ui: UIState, dt: float) -> None:
        """Move the playhead by the frame time (20 fps motion, at the chosen speed)."""
        n = len(self.session.display)
        if not ui.playing or ui.scrubbing or n < 2:
            ui.frame = float(np.clip(ui.frame, 0, max(0, n - 1)))
            return
        ui.frame += dt * CANONICAL_FPS * ui.speed
        if ui.frame > n - 1:
            ui.frame = ui.frame % n if ui.loop else float(n - 1)
            ui.playing = ui.playing and ui.loop
