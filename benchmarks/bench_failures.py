"""How fast bad situations end: the timings the tests used to assert on the clock.

    .venv/bin/python benchmarks/bench_failures.py

- an LLM endpoint that never answers, with a 0.5 s timeout → LLMTimeout (target ≤ 2 s);
- an LLM port nobody listens on → LLMUnreachable (target ≤ 3 s);
- a BVH whose Frames line says 999999999999 → MotionFormatError (target ≤ 2 s, no allocation);
- `build_dataset` on unchanged inputs → reused cache (target ≤ 1 s).
The tests check the outcome (one request, the error, the reused flag); this script the time.
"""

from __future__ import annotations

import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))                     # the loopback LLM server of the tests
from benchmarks.common import shared_data  # noqa: E402
from como_core.editing.llm.client import ChatClient, LLMConfig, LLMTimeout, LLMUnreachable  # noqa: E402
from como_core.errors import MotionFormatError  # noqa: E402
from como_core.formats import load_motion  # noqa: E402

from llm_server import ScriptedLLM, Slow  # noqa: E402

MESSAGES = [{"role": "user", "content": "raise the left hand"}]


def seconds_until(error: type[Exception], fn) -> float:
    start = time.perf_counter()
    try:
        fn()
    except error:
        return time.perf_counter() - start
    raise AssertionError(f"expected {error.__name__}")


def llm_timeout() -> float:
    with ScriptedLLM([Slow(600.0, "{}")]) as llm:
        client = ChatClient(LLMConfig(llm.base_url, "m", api_key="sk-bench", timeout=0.5))
        return seconds_until(LLMTimeout, lambda: client.complete(MESSAGES))


def llm_unreachable() -> float:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    client = ChatClient(LLMConfig(f"http://127.0.0.1:{port}/v1", "m", api_key="sk-bench"))
    return seconds_until(LLMUnreachable, lambda: client.complete(MESSAGES))


def absurd_frames(folder: Path) -> float:
    walk = shared_data() / "samples" / "dataset-1_walk_normal_001.bvh"
    lines = walk.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if line.startswith("Frames:"))
    lines[n] = "Frames: 999999999999"
    path = folder / "absurd.bvh"
    path.write_text("\n".join(lines))
    load_motion(walk)                                      # imports and first-call costs out of the way
    return min(seconds_until(MotionFormatError, lambda: load_motion(path)) for _ in range(3))


def dataset_reuse(folder: Path) -> float:
    from como_core.training.dataset import BuildInputs, build_dataset

    clips = folder / "dm"
    clips.mkdir()
    for f in sorted((shared_data() / "deepmimic").glob("humanoid3d_*.txt"))[:3]:
        shutil.copy(f, clips / f.name)
    inputs = BuildInputs(deepmimic=clips)
    build_dataset(folder / "ds", inputs, progress=False)
    start = time.perf_counter()
    assert build_dataset(folder / "ds", inputs, progress=False)["reused"]
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rows = [("LLM never answers (timeout 0.5 s) → LLMTimeout", llm_timeout(), 2.0),
                ("LLM port closed → LLMUnreachable", llm_unreachable(), 3.0),
                ("BVH 'Frames: 999999999999' → MotionFormatError", absurd_frames(Path(tmp)), 2.0),
                ("dataset build on unchanged inputs → reused", dataset_reuse(Path(tmp)), 1.0)]
    for what, took, target in rows:
        print(f"{what:52s} {took * 1e3:8.1f} ms   (target <= {target:g} s)")


if __name__ == "__main__":
    main()
