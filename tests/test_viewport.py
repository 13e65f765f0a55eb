"""The 3D viewport renderer, headless through EGL (llvmpipe here): real poses, pixels checked.

Screenshots land in tests/artifacts/ (ignored by git) for a human look.
"""

from __future__ import annotations

import math
from pathlib import Path

import moderngl
import numpy as np
import pytest
from PIL import Image

from app.viewport import OrbitCamera, SkeletonRenderer, ViewportTarget, save_png
from como_core.formats import load_motion
from como_core.paths import SAMPLES
from como_core.skeleton import SMPL22

from support import need_gui

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "tests" / "artifacts"
W, H = 640, 360
FRAME = 12  # mid-stride: arms and legs apart


@pytest.fixture(scope="module")
def ctx():
    try:
        context = moderngl.create_standalone_context(backend="egl")
    except Exception as exc:  # no EGL / no Mesa on this machine
        need_gui(f"no headless OpenGL: EGL context creation failed ({exc})")
    yield context
    context.release()


@pytest.fixture(scope="module")
def walk() -> np.ndarray:
    return load_motion(SAMPLES / "deepmimic_walk.txt").joints.astype(np.float32)


@pytest.fixture(scope="module")
def renderer(ctx, walk):
    r = SkeletonRenderer(ctx, SMPL22.parents)
    r.set_trail(walk[:, 0, [0, 2]])
    return r


@pytest.fixture()
def target(ctx):
    t = ViewportTarget(ctx, W, H)
    yield t
    t.release()


def framed(walk, aspect=W / H) -> OrbitCamera:
    camera = OrbitCamera()
    camera.frame(walk, aspect=aspect)
    return camera


def project(camera: OrbitCamera, points: np.ndarray, width=W, height=H):
    """(N, 3) world points -> ((N, 2) NDC, (N,) clip w, (N, 2) integer pixel (col, row) top-down)."""
    p = np.c_[np.asarray(points, np.float64).reshape(-1, 3), np.ones(len(points))]
    clip = p @ (camera.projection(width / height).astype(np.float64) @ camera.view().astype(np.float64)).T
    ndc = clip[:, :2] / clip[:, 3:4]
    col = ((ndc[:, 0] + 1) / 2 * width).astype(int)
    row = ((1 - ndc[:, 1]) / 2 * height).astype(int)
    return ndc, clip[:, 3], np.stack([col, row], axis=1)


def background(renderer) -> np.ndarray:
    return np.round(np.array(renderer.style.background) * 255)


def differs_from_background(img, pixel, renderer, tol=30) -> bool:
    col, row = pixel
    patch = img[row - 1:row + 2, col - 1:col + 2].astype(float)  # 3x3: the pixel centre is not exact
    return bool(np.abs(patch - background(renderer)).sum(axis=2).max() > tol)


def test_real_pose_draws_the_skeleton_where_it_projects(renderer, target, walk):
    camera = framed(walk)
    pose = walk[FRAME]
    renderer.render(target, camera, pose, trail_upto=FRAME)
    img = target.read_rgb()
    save_png(img, ARTIFACTS / "viewport_walk.png")
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    _, w, pix = project(camera, pose)
    assert (w > 0).all()
    head, root = SMPL22.index("head"), SMPL22.index("pelvis")
    assert pix[head, 1] < pix[root, 1], "head must be above the root in the image (row 0 is the top)"
    for j in (head, root, SMPL22.index("L_knee"), SMPL22.index("R_knee"), SMPL22.index("L_wrist")):
        assert differs_from_background(img, pix[j], renderer), SMPL22.joints[j]
    # Side colours: left (+X) joints are blue, right joints red, the head near white.
    col, row = pix[SMPL22.index("L_wrist")]
    r, g, b = img[row, col].astype(int)
    assert b > r + 40, (r, g, b)
    col, row = pix[SMPL22.index("R_wrist")]
    r, g, b = img[row, col].astype(int)
    assert r > b + 40, (r, g, b)
    col, row = pix[head]
    assert img[row, col].min() > 120
    # Shaded, not flat: the head sphere spans a range of brightness.
    col, row = pix[head]
    head_patch = img[row - 8:row + 9, col - 8:col + 9].astype(float).sum(axis=2)
    assert head_patch.max() - head_patch.min() > 60


def spread(pixels: np.ndarray) -> float:
    """Largest per-channel standard deviation of a block of pixels."""
    return float(pixels.reshape(-1, 3).astype(float).std(axis=0).max())


def test_floor_grid_draws_lines(renderer, target, walk):
    camera = framed(walk)
    lower_left = (slice(H // 2, H), slice(0, W // 4))  # floor only, away from the figure
    renderer.render(target, camera, walk[FRAME], show_floor=True)
    with_floor = target.read_rgb()[lower_left].astype(float)
    renderer.render(target, camera, walk[FRAME], show_floor=False)
    without = target.read_rgb()
    save_png(without, ARTIFACTS / "viewport_no_floor.png")
    assert spread(with_floor) > 3.0            # grid lines against the floor
    assert spread(without[lower_left]) < 0.5   # just the clear colour
    # Lines are brighter than the floor between them, and the upper rows (far away) fade out.
    assert (with_floor.max(axis=2) - background(renderer).max() > 20).mean() > 0.01
    renderer.render(target, camera, walk[FRAME], show_floor=True)
    assert spread(target.read_rgb()[:H // 8]) < 0.5


def test_ghost_changes_pixels_only_when_given(renderer, target, walk):
    camera = framed(walk)
    renderer.render(target, camera, walk[FRAME])
    plain = target.read_rgb()
    ghost = walk[FRAME] + np.array([0.45, 0.0, 0.0], np.float32)  # the source motion, beside it
    renderer.render(target, camera, walk[FRAME], ghost=ghost)
    with_ghost = target.read_rgb()
    save_png(with_ghost, ARTIFACTS / "viewport_ghost.png")
    renderer.render(target, camera, walk[FRAME])
    again = target.read_rgb()
    assert np.array_equal(plain, again)
    changed = np.abs(with_ghost.astype(int) - plain).sum(axis=2) > 10
    assert changed.sum() > 500
    # Semi-transparent: at the ghost's head the background still shows through it.
    _, _, pix = project(camera, ghost)
    col, row = pix[SMPL22.index("head")]
    g = with_ghost[row, col].astype(int)
    assert 0 < g.mean() - plain[row, col].mean() < 110, g


def test_highlight_recolours_the_masked_joints(renderer, target, walk):
    camera = framed(walk)
    mask = np.array([part in ("left arm", "left hand") for part in SMPL22.body_part])
    renderer.render(target, camera, walk[FRAME])
    plain = target.read_rgb()
    renderer.render(target, camera, walk[FRAME], highlight=mask)
    lit = target.read_rgb()
    save_png(lit, ARTIFACTS / "viewport_highlight.png")
    _, _, pix = project(camera, walk[FRAME])
    for name in ("L_elbow", "L_wrist"):
        col, row = pix[SMPL22.index(name)]
        before, after = plain[row, col].astype(int), lit[row, col].astype(int)
        assert before[2] > before[0] and after[0] > after[2] + 60, (name, before, after)  # blue -> yellow
    col, row = pix[SMPL22.index("R_wrist")]  # outside the mask: unchanged
    assert np.array_equal(plain[row, col], lit[row, col])


def test_orbit_changes_the_image(renderer, target, walk):
    camera = framed(walk)
    renderer.render(target, camera, walk[FRAME])
    before = target.read_rgb()
    camera.orbit(200, -40)
    renderer.render(target, camera, walk[FRAME])
    after = target.read_rgb()
    save_png(after, ARTIFACTS / "viewport_orbit.png")
    assert (np.abs(after.astype(int) - before).sum(axis=2) > 10).mean() > 0.02


@pytest.mark.parametrize("yaw_deg, pitch_deg, aspect", [(40, 14, W / H), (-120, 60, 1.0), (200, -10, 0.5)])
def test_frame_puts_the_whole_clip_in_view(walk, yaw_deg, pitch_deg, aspect):
    camera = OrbitCamera(yaw=math.radians(yaw_deg), pitch=math.radians(pitch_deg))
    camera.frame(walk, aspect=aspect)
    ndc, w, _ = project(camera, walk.reshape(-1, 3), width=int(360 * aspect), height=360)
    assert (w > 0).all()
    assert np.abs(ndc).max() <= 1.0
    assert np.abs(ndc).max() > 0.4  # and it is not lost in the distance


def test_resize(renderer, ctx, walk):
    target = ViewportTarget(ctx, W, H)
    texture = target.texture
    target.resize(W, H)
    assert target.texture is texture  # unchanged size: no reallocation
    target.resize(320, 480)
    assert target.texture is not texture and target.texture.size == (320, 480)
    camera = framed(walk, aspect=320 / 480)
    renderer.render(target, camera, walk[FRAME])
    img = target.read_rgb()
    save_png(img, ARTIFACTS / "viewport_resized.png")
    assert img.shape == (480, 320, 3)
    _, _, pix = project(camera, walk[FRAME], width=320, height=480)
    assert differs_from_background(img, pix[SMPL22.index("pelvis")], renderer)
    target.resize(0, -5)  # a collapsed panel must not crash
    assert target.size == (1, 1)
    target.release()


def test_msaa_matches_the_plain_image(renderer, ctx, walk):
    camera = framed(walk)
    plain_target, msaa_target = ViewportTarget(ctx, W, H), ViewportTarget(ctx, W, H, samples=4)
    renderer.render(plain_target, camera, walk[FRAME], trail_upto=FRAME)
    renderer.render(msaa_target, camera, walk[FRAME], trail_upto=FRAME)
    plain, smooth = plain_target.read_rgb(), msaa_target.read_rgb()
    save_png(smooth, ARTIFACTS / "viewport_walk_msaa.png")
    assert msaa_target.samples == min(4, ctx.max_samples)
    diff = np.abs(plain.astype(int) - smooth)
    assert diff.mean() < 2.0 and diff.max() > 0  # the same picture, with softened edges
    plain_target.release()
    msaa_target.release()


def test_trail_marks_the_done_part(renderer, target, walk):
    camera = framed(walk)
    renderer.render(target, camera, walk[FRAME], trail_upto=len(walk) - 1)
    img = target.read_rgb()
    start = np.array([[walk[0, 0, 0], 0.0, walk[0, 0, 2]]])
    _, _, pix = project(camera, start)
    col, row = pix[0]
    patch = img[row - 2:row + 3, col - 2:col + 3].reshape(-1, 3).astype(int)
    assert (patch[:, 1] - patch[:, 0] > 60).any(), patch  # the teal trail colour
    renderer.set_trail(None)
    renderer.render(target, camera, walk[FRAME])
    patch = target.read_rgb()[row - 2:row + 3, col - 2:col + 3].reshape(-1, 3).astype(int)
    assert not (patch[:, 1] - patch[:, 0] > 60).any()
    renderer.set_trail(walk[:, 0, [0, 2]])


def test_camera_controls():
    camera = OrbitCamera()
    for _ in range(50):
        camera.orbit(0, 100)
    assert math.degrees(camera.pitch) <= 85.0 + 1e-9
    camera.zoom(1000)
    assert camera.distance >= 0.3
    camera = OrbitCamera()
    d = camera.distance
    camera.zoom(1)
    assert camera.distance < d
    before = camera.target.copy()
    camera.pan(100, 0, viewport_height=720)
    moved = camera.target - before
    forward = camera.target - camera.eye()
    assert np.linalg.norm(moved) > 0 and abs(moved @ forward) < 1e-9 and abs(moved[1]) < 1e-9
    camera = OrbitCamera()
    height = camera.target[1]
    for _ in range(60):
        camera.follow(np.array([3.0, 0.2, -2.0]))
    assert np.allclose(camera.target[[0, 2]], [3.0, -2.0], atol=1e-3) and camera.target[1] == height
    view = camera.view()
    assert np.allclose(view[:3, :3] @ view[:3, :3].T, np.eye(3), atol=1e-5)
    eye_in_view = view @ np.r_[camera.eye(), 1.0]
    assert np.allclose(eye_in_view[:3], 0, atol=1e-4)


def test_save_png_keeps_the_top_row_on_top(tmp_path):
    img = np.zeros((4, 6, 3), np.uint8)
    img[0] = (255, 0, 0)
    save_png(img, tmp_path / "a.png")
    back = np.asarray(Image.open(tmp_path / "a.png"))
    assert np.array_equal(back, img)


def test_frame_figure_fits_the_first_pose_closer_than_the_whole_path(walk):
    """At open the studio frames the figure, not its path (a walk made it a speck)."""
    whole, figure = framed(walk), OrbitCamera()
    travel = figure.frame_figure(walk, aspect=W / H)
    assert travel > 1.0 and figure.distance < whole.distance
    ndc, w, _ = project(figure, walk[0])
    assert (w > 0).all() and (np.abs(ndc) <= 1).all()                 # the first pose in view
    ys = ndc[:, 1]
    assert ys.max() - ys.min() > 0.8                                   # and not a speck: > 40 % tall
