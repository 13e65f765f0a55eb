"""An engineer's practice phrasings through the edit benchmark's harness, judged on output joints.

Practice files are case files in the benchmark's format (benchmarks/edits/cases.py) that an
engineer writes in voices unlike their own *before* tuning a kind, to measure whether a fix holds
for phrasings nobody tuned on. They live next to the tests (tests/fixtures/edits/practice_*.jsonl);
this script runs one or more of them and prints the benchmark's per-kind table, with each failing
case's instruction and plan (``--fails``).

    .venv/bin/python benchmarks/bench_practice.py tests/fixtures/edits/practice_space.jsonl [--kind K] [--fails]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.edits.cases import validate_case  # noqa: E402
from benchmarks.edits.harness import BenchConfig, Editor, run_case  # noqa: E402
from benchmarks.edits.report import summarize, table_lines  # noqa: E402


def load_practice(path: Path) -> list[dict]:
    cases = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if line.strip():
            case = json.loads(line)
            validate_case(case, f"{path.name}:{n}")
            cases.append({**case, "split": path.stem})
    return cases


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", type=Path)
    p.add_argument("--kind", action="append", default=[], help="only this kind (repeatable)")
    p.add_argument("--fails", action="store_true", help="print each failing case and its plan")
    p.add_argument("--json", type=Path, help="write every record here")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    cases = [c for f in args.files for c in load_practice(f) if not args.kind or c["kind"] in args.kind]
    editor = Editor(BenchConfig(split="practice"))
    records = [run_case(editor, c) for c in cases]
    for r in records:
        if args.fails and not r["passed"]:
            print(f"FAIL {r['id']} [{r['outcome']}] {r['instruction']!r}")
            for line in r.get("plan", [r.get("reason", "")]):
                print("     ", line)
            for chk in r.get("checks", []):
                print(f"      {'ok ' if chk['ok'] else 'BAD'} {chk['type']} {chk['value']:.3f}")
    print("\n".join(table_lines(summarize(records))))
    if args.json:
        args.json.write_text(json.dumps(records, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
