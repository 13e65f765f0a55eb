"""The refusal gate, measured: which instructions the offline interpreter refuses, and on which
words, on a tuning split or on the gate's own practice set (benchmarks/edits/practice_gate.jsonl:
phrasings wrapped the way users type them, each on a dev case's clip and checks, plus wrapped
impossible ones).

    .venv/bin/python benchmarks/bench_gate.py --split practice [--judge]
    .venv/bin/python benchmarks/bench_gate.py --split dev3 [--kind K ...]

Plans only by default (fast: no decoding): per kind, the edit cases refused (wrong refusals) and
the impossible cases refused (right ones), then every wrong refusal with the words it named and
every impossible case that was edited. ``--judge`` also runs the edits that were planned through
the benchmark's harness (decoder, checks on the output joints) and prints their success.
Dev splits and the practice set only: this reads no test case.
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.edits.cases import HERE, load_cases, load_clip, validate_case  # noqa: E402
from benchmarks.edits.harness import BenchConfig, Editor, _selection, run_case  # noqa: E402
from como_core.editing.plan import EditNotUnderstood  # noqa: E402
from como_core.posecodes import encode  # noqa: E402

PRACTICE = HERE / "practice_gate.jsonl"
SPLITS = ("practice", "dev", "dev2", "dev3")


def practice_cases() -> list[dict]:
    cases = []
    for n, line in enumerate(PRACTICE.read_text().splitlines(), 1):
        if line.strip():
            case = json.loads(line)
            validate_case(case, f"{PRACTICE.name}:{n}")
            cases.append({**case, "split": "practice"})
    return cases


def named_words(reason: str) -> list[str]:
    """The words a refusal says it did not understand."""
    m = re.search(r"not understood: (.*?)(?: \(the meaning|;|$)", reason)
    return re.findall(r"'([^']+)'", m[1]) if m else []


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--split", choices=SPLITS, default="practice")
    ap.add_argument("--kind", action="append", default=[])
    ap.add_argument("--judge", action="store_true", help="also judge the planned edits on output joints")
    ap.add_argument("--json", help="write the records here")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    cases = practice_cases() if args.split == "practice" else load_cases(args.split)
    cases = [c for c in cases if not args.kind or c["kind"] in args.kind]
    editor = Editor(BenchConfig(split="dev"))
    records = []
    for case in cases:
        joints = load_clip(case["clip"])
        grid = encode(joints, codebook=editor.codebook)
        try:
            editor.plan(case["instruction"], grid, _selection(case, len(grid)))
            rec = {"outcome": "planned"}
        except EditNotUnderstood as exc:
            rec = {"outcome": "refused", "reason": str(exc), "words": named_words(str(exc))}
        except ValueError as exc:
            rec = {"outcome": "error", "reason": f"{type(exc).__name__}: {exc}"}
        if args.judge and rec["outcome"] == "planned" and case["expect"] == "edit":
            rec["passed"] = run_case(editor, case)["passed"]
        records.append({**{k: case[k] for k in ("id", "kind", "instruction", "expect")}, **rec})
    by_kind: dict = collections.defaultdict(lambda: [0, 0, 0, 0])    # cases, refused, judged, passed
    for r in records:
        row = by_kind[r["kind"]]
        row[0] += 1
        row[1] += r["outcome"] == "refused"
        row[2] += "passed" in r
        row[3] += r.get("passed", False)
    print(f"{'kind':<13} cases refused" + ("  passed (of planned)" if args.judge else ""))
    for kind, (n, refused, judged, passed) in sorted(by_kind.items()):
        print(f"{kind:<13} {n:>5} {refused:>7}" + (f"  {passed:>3} of {judged}" if args.judge else ""))
    edits = [r for r in records if r["expect"] == "edit"]
    wrong = [r for r in edits if r["outcome"] == "refused"]
    impossible = [r for r in records if r["expect"] == "refuse"]
    print(f"\nwrong refusals: {len(wrong)} of {len(edits)} edit cases; impossible refused: "
          f"{sum(r['outcome'] == 'refused' for r in impossible)} of {len(impossible)}")
    if args.judge:
        print(f"edit cases passed: {sum(r.get('passed', False) for r in edits)} of {len(edits)}")
    for r in wrong:
        print(f"  refused {r['id']}: {r['instruction']!r}: {r['words'] or r['reason'][-120:]}")
    for r in impossible:
        if r["outcome"] != "refused":
            print(f"  EDITED impossible {r['id']}: {r['instruction']!r}")
    for r in records:
        if r["outcome"] == "error":
            print(f"  error {r['id']}: {r['reason']}")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
