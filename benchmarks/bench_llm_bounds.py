"""What a hostile LLM server costs the client, bounded (ours) against the plain openai client.

    .venv/bin/python benchmarks/bench_llm_bounds.py

On a loopback server (tests/llm_server.py):
- a gzip/deflate bomb (zeros compressed ~1000:1, made as it is read): the client runs in a child
  whose address space is capped at 1.5 GiB; reported: how it ended, its peak RSS, seconds;
- a drip (one body byte every 2 s) against a 10 s timeout: seconds until the request ends.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from test_llm_http import drip, gzip_bomb  # noqa: E402

from llm_server import ScriptedLLM  # noqa: E402

CHILD = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (1536 << 20, 1536 << 20))
    import openai
    from como_core.editing.llm.client import ChatClient, LLMConfig
    hi = [{"role": "user", "content": "hi"}]
    try:
        if sys.argv[2] == "ours":
            ChatClient(LLMConfig(sys.argv[1], "m", timeout=120, max_retries=0)).complete(hi)
        else:
            openai.OpenAI(base_url=sys.argv[1], api_key="x", max_retries=0,
                          timeout=120).chat.completions.create(model="m", messages=hi)
        print("ended: answered")
    except BaseException as e:
        print("ended:", type(e).__name__, str(e)[-70:])
    # VmHWM: this process's own peak (ru_maxrss would count the parent's pages at the fork)
    hwm = next(l for l in open("/proc/self/status") if l.startswith("VmHWM"))
    print("peak RSS MB:", int(hwm.split()[1]) // 1024)
""")


def main() -> None:
    env = {"PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    for encoding in ("gzip", "deflate"):
        for client in ("ours", "openai"):
            with ScriptedLLM([gzip_bomb(encoding)]) as llm:
                t0 = time.monotonic()
                out = subprocess.run([sys.executable, "-c", CHILD, llm.base_url, client],
                                     capture_output=True, text=True, timeout=600, env=env)
                lines = " | ".join(out.stdout.split("\n")).strip(" |")
                print(f"{encoding} bomb, {client:>6} client: {lines} "
                      f"({time.monotonic() - t0:.1f} s, child start included)", flush=True)
    from como_core.editing.llm.client import ChatClient, LLMConfig, LLMTimeout
    with ScriptedLLM([drip(False, 2.0)]) as llm:
        t0 = time.monotonic()
        try:
            ChatClient(LLMConfig(llm.base_url, "m", timeout=10, max_retries=0)).complete(
                [{"role": "user", "content": "hi"}])
        except LLMTimeout as e:
            print(f"drip, 1 byte / 2 s, timeout 10 s: ended after {time.monotonic() - t0:.1f} s"
                  f" ({e})")


if __name__ == "__main__":
    main()
