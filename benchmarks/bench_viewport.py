"""Viewport draw time at 1280x720 through a headless EGL context (llvmpipe on the project VM).

    .venv/bin/python benchmarks/bench_viewport.py [--frames N] [--size 1280x720] [--samples 0 4]

Each frame draws the bundled DeepMimic walk (floor grid, root trail, skeleton; a second row adds
the ghost and a highlight) and calls ctx.finish(), so the time is the real rendering work, not
the command submission. Prints median and p95 ms/frame per configuration.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import moderngl
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from app.viewport import OrbitCamera, SkeletonRenderer, ViewportTarget  # noqa: E402
from como_core.formats import load_motion  # noqa: E402
from como_core.paths import SAMPLES  # noqa: E402
from como_core.skeleton import SMPL22  # noqa: E402


def time_frames(ctx, draw, frames: int) -> np.ndarray:
    for k in range(5):  # warm up: shader compilation, first-use allocations
        draw(k)
    ctx.finish()
    times = []
    for k in range(frames):
        start = time.perf_counter()
        draw(k)
        ctx.finish()
        times.append(time.perf_counter() - start)
    return np.array(times) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--samples", type=int, nargs="+", default=[0, 4])
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))

    ctx = moderngl.create_standalone_context(backend="egl")
    joints = load_motion(SAMPLES / "deepmimic_walk.txt").joints  # (T, 22, 3)
    renderer = SkeletonRenderer(ctx, SMPL22.parents)
    renderer.set_trail(joints[:, 0, [0, 2]])
    camera = OrbitCamera()
    camera.frame(joints, aspect=width / height)
    ghost = joints + np.array([0.4, 0.0, 0.0], np.float32)
    highlight = np.array([p in ("left arm", "left hand") for p in SMPL22.body_part])
    print(f"{ctx.info['GL_RENDERER']}, {width}x{height}, {args.frames} frames of the walk ({len(joints)} poses)")
    for samples in args.samples:
        target = ViewportTarget(ctx, width, height, samples=samples)
        t = len(joints)
        def plain_frame(k, target=target, t=t):
            renderer.render(target, camera, joints[k % t], trail_upto=k % t)

        def full_frame(k, target=target, t=t):
            renderer.render(target, camera, joints[k % t], ghost=ghost[k % t], highlight=highlight, trail_upto=k % t)

        plain = time_frames(ctx, plain_frame, args.frames)
        full = time_frames(ctx, full_frame, args.frames)
        for name, ms in (("skeleton + floor + trail", plain), ("  + ghost + highlight", full)):
            print(f"MSAA {target.samples}x  {name:26s} median {np.median(ms):5.2f} ms  "
                  f"p95 {np.percentile(ms, 95):5.2f} ms  min {ms.min():5.2f} ms")
        target.release()


if __name__ == "__main__":
    main()
