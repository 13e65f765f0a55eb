"""The bounds on what an input file may hold, defined once (README, "Limits").

Every reader checks these before it allocates for what a file declares, so a small hostile file
(a decompression bomb, a header promising 10**12 frames, an fps of 1e-300) is refused at once
with a clear message instead of exhausting memory. They are far above any real clip.
"""

from __future__ import annotations

MiB = 2**20

MAX_DURATION_S = 4 * 3600          # any clip: frames / fps; resampling a longer one could exhaust memory
MIN_FPS, MAX_FPS = 0.1, 1000.0     # any clip's frame rate (a BVH Frame Time of 10 s .. 1 ms)
MAX_BVH_BYTES = 64 * MiB           # a BVH costs about 3 times its size while parsed; refusing the worst takes seconds
MAX_JSON_BYTES = 64 * MiB          # DeepMimic clips; a project's project.json
MAX_MEMBER_BYTES = 320 * MiB       # one array in an NPZ or project, uncompressed (4 h of features at 20 fps: 303 MB)
MAX_ARCHIVE_BYTES = 512 * MiB      # all of an NPZ's or project's members together, uncompressed
MAX_MEMBERS = 256                  # members of an NPZ or project archive
MAX_NPY_HEADER_BYTES = 10_000      # numpy's own cap, checked before numpy reads a declared header whole
MAX_GRID_STEPS = MAX_DURATION_S * 5  # a code grid: 5 steps per second of 20-fps motion
EDIT_GROWTH, EDIT_EXTRA_STEPS = 4, 300  # edits may make a clip 4 times as long plus a minute


def max_edited_steps(base_steps: int) -> int:
    """The longest an edited grid may grow from a clip of ``base_steps`` steps: decoding it costs
    memory in proportion, so a project cannot ask for hours of motion from a few seconds."""
    return min(MAX_GRID_STEPS, EDIT_GROWTH * base_steps + EDIT_EXTRA_STEPS)


def check_rate(fps: float) -> str | None:
    """Why ``fps`` is not a frame rate a clip may have, or None when it is."""
    if not MIN_FPS <= fps <= MAX_FPS:   # NaN compares False: refused too
        return f"fps must be in [{MIN_FPS:g}, {MAX_FPS:g}], got {fps:g}"
    return None


def check_duration(frames: int, fps: float) -> str | None:
    """Why ``frames`` at ``fps`` is too long a clip, or None when it is not."""
    if frames / fps > MAX_DURATION_S:
        return (f"the clip lasts {frames / fps / 3600:.1f} h ({frames} frames at {fps:g} fps); "
                f"at most {MAX_DURATION_S // 3600} h are supported")
    return None
