"""Studio frame rate and start-up, in a real window (Xvfb + Mesa llvmpipe when there is no display).

    .venv/bin/python benchmarks/bench_studio.py [--size 1280x720] [--frames 300]

Starts `como-studio --script` on the bundled sample and measures, in the studio's own loop:
start (process spawn) to first frame, to models ready; UI frame times while playing, and while
playing with the re-synthesis worker kept busy (a paint every 10 frames); instruction → new
motion on screen for offline edits. Prints a table and writes JSON (--json).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCRIPT = r'''
import json, time
import numpy as np
from engine.commands import Paint

def stats(ts):
    ts = np.asarray(ts) * 1000
    return {"median_ms": float(np.median(ts)), "p95_ms": float(np.percentile(ts, 95)), "max_ms": float(ts.max()),
            "frames": int(len(ts))}

def phase(studio, driver, n, every=None, until=None):
    studio.frame_times.clear()
    walls, last = [], time.perf_counter()
    decoded = 0
    for k in range(n):
        if until is not None and until():
            break
        if every and k % every == 0:
            cat = 18 + (k // every) % 4
            studio.session.run(Paint(category=cat, start=10, end=30, level=(k // every) % 3))
        v = studio.session.display_version
        yield
        decoded += studio.session.display_version != v
        now = time.perf_counter()
        walls.append(now - last)
        last = now
    out = stats(studio.frame_times)
    out["fps"] = float(1.0 / np.median(walls))
    out["fps_mean"] = float(len(walls) / sum(walls))
    out["frames_over_50ms"] = int((np.asarray(studio.frame_times) > 0.05).sum())
    out["resyntheses_shown"] = decoded
    return out

def run(studio, driver):
    yield                                    # the first frame
    report = {"first_frame_at": studio.first_frame_at, "first_frame_after_init_s": studio.first_frame_s}
    studio.ui.playing = True
    generator_ready = lambda: studio.session.hub.status()["generator"] == "ready"
    report["playing_while_models_load"] = yield from phase(studio, driver, 5000, until=generator_ready)
    report["ready_after_first_frame_s"] = time.time() - studio.first_frame_at
    yield from driver.wait_ready(120)
    report["playing"] = yield from phase(studio, driver, N)
    report["playing_and_resynthesizing"] = yield from phase(studio, driver, N, every=10)
    lat, refined = [], []
    for text in ["raise the left hand at the end", "bend both knees more at the start",
                 "raise the right hand in the middle", "walk slower at the start", "mirror the motion"] * 2:
        studio.session.undo() if studio.session.history.labels()[-1].startswith("edit") else None
        yield
        t0 = time.perf_counter()
        entry = studio.session.instruct(text)
        while studio.session.display_version != studio.session.version:
            yield
        yield
        lat.append(time.perf_counter() - t0)
        while not studio.session.display_final:
            yield
        yield
        refined.append(time.perf_counter() - t0)
    report["instruction_to_screen"] = stats(lat)
    report["instruction_to_refined"] = stats(refined)
    Path(OUT).write_text(json.dumps(report, indent=1))
'''


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--size", default="1280x720")
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--json", help="write the measurements here")
    p.add_argument("--max-fps", type=float, default=60.0, help="the studio's frame pacing (0: uncapped)")
    args = p.parse_args()
    from app.studio.automation import VirtualDisplay

    xvfb = None
    if not os.environ.get("DISPLAY"):
        if shutil.which("Xvfb") is None:
            raise SystemExit("no DISPLAY and no Xvfb: apt-get install xvfb")
        xvfb = VirtualDisplay()
        xvfb.__enter__()
    env = dict(os.environ)
    tmp = Path(tempfile.mkdtemp())
    out = tmp / "report.json"
    script = tmp / "bench_script.py"
    script.write_text(f"from pathlib import Path\nN = {args.frames}\nOUT = {str(out)!r}\n" + SCRIPT)
    env["COMO_AUTOSAVE_DIR"] = str(tmp / "autosave")
    studio = Path(sys.executable).parent / "como-studio"
    try:
        spawned = time.time()
        subprocess.run([str(studio), "--script", str(script), "--size", args.size, "--max-fps", str(args.max_fps)],
                       env=env, check=True, timeout=600)
    finally:
        if xvfb:
            xvfb.__exit__(None, None, None)
    r = json.loads(out.read_text())
    r["start_to_first_frame_s"] = r["first_frame_at"] - spawned
    r["size"], r["display"], r["max_fps"] = args.size, "Xvfb" if xvfb else env["DISPLAY"], args.max_fps
    print(f"studio at {args.size} ({r['display']}, Mesa llvmpipe): start to first frame "
          f"{r['start_to_first_frame_s']:.2f} s, all models (decoder, generator, text encoder) ready "
          f"{r['ready_after_first_frame_s']:.2f} s later")
    print(f"{'phase':28s} {'fps':>6s} {'frame median':>13s} {'p95':>7s} {'max':>7s} {'>50 ms':>7s} "
          f"{'decodes shown':>14s}")
    for name in ("playing_while_models_load", "playing", "playing_and_resynthesizing"):
        ph = r[name]
        print(f"{name:28s} {ph['fps']:6.1f} {ph['median_ms']:10.1f} ms {ph['p95_ms']:5.1f} ms {ph['max_ms']:5.1f} ms "
              f"{ph['frames_over_50ms']:7d} {ph['resyntheses_shown']:14d}")
    lat, ref = r["instruction_to_screen"], r["instruction_to_refined"]
    print(f"instruction → new motion on screen (offline, {lat['frames']} edits): median {lat['median_ms']:.0f} ms, "
          f"max {lat['max_ms']:.0f} ms; → refined motion: median {ref['median_ms']:.0f} ms, max {ref['max_ms']:.0f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps(r, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
