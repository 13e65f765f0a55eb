"""The edit benchmark's report: verdicts, the machine line, tables as text and markdown."""

from __future__ import annotations

import os
import platform

from benchmarks.plans.cases import CLIP_GROUPS, variant

TIE = 0.005    # rates closer than half a percentage point count as equal


def verdict(all_row: dict) -> dict:
    """Which method is better on adherence and on preservation (vs the source: what the user
    had), and the one to make the default: better on one and no worse (beyond TIE) on the other."""
    def best(key):
        have = {m: s[key] for m, s in all_row.items() if s[key] is not None}
        if not have:
            return None
        top = max(have, key=have.get)
        return top if all(have[top] - v > TIE for m, v in have.items() if m != top) else "tie"
    adherence, preservation = best("adherence"), best("preservation_source")
    wins = {adherence, preservation} - {"tie", None}
    return {"adherence": adherence, "preservation": preservation,
            "default": all_row[wins.pop()]["splice"] if len(wins) == 1 else None}


def completion_verdict(all_row: dict) -> list[dict]:
    """Per splice method run both ways: the "all" row's adherence and preservation (vs source)
    without and with pose completion."""
    out = []
    for s in all_row.values():
        off = variant(s["splice"], False)
        if s["completion"] and off in all_row:
            out.append({"splice": s["splice"], **{
                f"{key}_{mode}": row[key] for mode, row in (("off", all_row[off]), ("on", s))
                for key in ("adherence", "preservation_source")}})
    return out


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                         model)
    except OSError:
        pass
    return f"{os.cpu_count()}-core CPU ({model}), shared with other jobs"


# ---------------------------------------------------------------------------------- reporting

COLUMNS = ("edit type", "splice", "completion", "runs", "refused", "no-op", "completed / run",
           "adherence", "timing", "pres. vs unedited", "pres. vs source", "outside mm",
           "outside pose mm", "ms median", "ms p95")
TEXT_COLUMNS = 3            # left-aligned


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.1f}%"


def _num(v) -> str:
    return "-" if v is None else f"{v:.1f}"


def _row(kind: str, s: dict) -> list[str]:
    return [kind, s["splice"], "on" if s["completion"] else "off", str(s["runs"]),
            str(s["refused"]), str(s["noop"]), _num(s["completed_per_run"]), _pct(s["adherence"]),
            _pct(s["timing"]), _pct(s["preservation_unedited"]), _pct(s["preservation_source"]),
            _num(s["outside_mm"]), _num(s["outside_pose_mm"]), _num(s["time_ms_median"]),
            _num(s["time_ms_p95"])]


def table_rows(report: dict, completion: bool | None = None) -> list[list[str]]:
    """The table's rows (of one completion mode, if given)."""
    return [_row(kind, s) for kind, by in report["table"].items() for s in by.values()
            if completion is None or s["completion"] == completion]


def verdict_lines(report: dict) -> list[str]:
    v = report["verdict"]
    mode = "with" if report.get("completion", [True])[0] else "without"
    lines = [f"better on adherence ({mode} pose completion): {v['adherence']}; on preservation "
             f"(vs source): {v['preservation']}"]
    lines.append(f"make {v['default']} the default splice" if v["default"] else
                 "neither method is better on one without being worse on the other")
    for c in report.get("completion_verdict", []):
        lines.append(f"pose completion ({c['splice']}): adherence {_pct(c['adherence_off'])} → "
                     f"{_pct(c['adherence_on'])}, preservation vs source "
                     f"{_pct(c['preservation_source_off'])} → {_pct(c['preservation_source_on'])}")
    return lines


def report_lines(report: dict) -> list[str]:
    """The table as aligned text, for the terminal."""
    rows = [list(COLUMNS)] + table_rows(report)
    widths = [max(len(r[k]) for r in rows) for k in range(len(COLUMNS))]
    fmt = lambda r: "  ".join(c.ljust(w) if k < TEXT_COLUMNS else c.rjust(w)  # noqa: E731
                              for k, (c, w) in enumerate(zip(r, widths)))
    t = report["targets"]
    return ([f"{report['runs']} runs of {report['cases']} instructions on {report['split']} clips "
             f"({report['refused']} refused); targets: adherence >= {100 * t['adherence']:.0f}%, "
             f"preservation >= {100 * t['preservation']:.0f}%, time <= {t['time_ms']:.0f} ms"]
            + [fmt(rows[0]), fmt(["-" * w for w in widths])] + [fmt(r) for r in rows[1:]]
            + verdict_lines(report))


CAPTIONS = {True: "**With pose completion** (`como edit`'s default):",
            False: "**Without pose completion** (`como edit --no-complete`):"}
NOTES = "## Notes"     # a hand-written section of the markdown that a rerun keeps


def markdown(report: dict, notes: str = "") -> str:
    """docs/PLAN_BENCHMARK.md: how it was run, the table, the verdict, ``notes`` (the previous
    file's NOTES section, if any), what the numbers mean, the cases, the refusals."""
    md = lambda rows: "\n".join("| " + " | ".join(r) + " |" for r in rows)  # noqa: E731
    t = report["targets"]
    head = [list(COLUMNS), ["---"] * TEXT_COLUMNS + ["---:"] * (len(COLUMNS) - TEXT_COLUMNS)]
    clips: dict[str, set] = {}
    for r in report["per_run"]:
        clips.setdefault(r["instruction"], set()).add(r["clip"].rsplit("/", 1)[-1])
    methods = report.get("variants", report["methods"])
    cases = [["instruction", "edit type", "suits", "clips"]
             + [f"adherence {m}" for m in methods] + [f"pres. vs source {m}" for m in methods]]
    cases.append(["---"] * 4 + ["---:"] * (2 * len(methods)))
    for c in report["case_table"]:
        suits = c["suits"] + (f", >= {c['min_steps']} steps" if c["min_steps"] else "")
        used = ", ".join(sorted(clips.get(c["instruction"], ())))
        cases.append([c["instruction"], c["kind"], suits, used]
                     + [_pct(c[m]["adherence"]) for m in methods]
                     + [_pct(c[m]["preservation_source"]) for m in methods])
    refusals = [f"- {r['instruction']!r} on {r['clip']}: {r['reason']}" for r in report["refusals"]]
    from benchmarks.plans import harness as benchmark

    doc = benchmark.__doc__.split("\n\n", 1)[1].strip()
    return "\n".join([
        "# Plan-adherence benchmark (`como bench plans`)", "",
        f"Generated by `{report.get('command', 'como bench plans')}` on {report.get('date', '?')}.",
        "",
        f"- checkpoint: `{report.get('checkpoint', '?')}` (trained "
        f"{report.get('checkpoint_step') or '?'} steps)",
        f"- data: `{report.get('data', '?')}`, split `{report['split']}`, "
        f"{report['clips_per_case']} clips per instruction",
        f"- machine: {report.get('machine', '?')}; {report.get('threads', 1)} torch thread(s)",
        f"- crossfade margin: {report['margin']} frames",
        f"- pose completion: {', '.join('on' if c else 'off' for c in report.get('completion', [True]))}"
        + (f" (pose bank: {report['pose_bank']})" if report.get("pose_bank") else ""), "",
        f"{report['runs']} runs of {report['cases']} instructions; the interpreter refused "
        f"{report['refused']}. Targets: adherence >= {100 * t['adherence']:.0f}%, preservation "
        f">= {100 * t['preservation']:.0f}%, instruction to joints <= {t['time_ms']:.0f} ms.", "",
        *[line for c in report.get("completion", [True])
          for line in (CAPTIONS[c], "", md(head + table_rows(report, c)), "")],
        *[f"- {line}" for line in verdict_lines(report)], "",
        *([notes.strip(), ""] if notes.strip() else []),
        "## What the numbers mean", "", doc, "",
        "## The cases", "", md(cases), "",
        "Clip groups (content labels of the clips a case suits; clips are picked by a hash of "
        "instruction and clip name):", "",
        *[f"- {g}: {', '.join(labels) if labels else 'any clip'}"
          for g, labels in CLIP_GROUPS.items()], "",
        "## Refused", "", *(refusals or ["none"]), "",
    ])


def kept_notes(old_markdown: str) -> str:
    """The NOTES section of an earlier markdown report (up to the next section), or ""."""
    start = old_markdown.find(f"\n{NOTES}")
    if start < 0:
        return ""
    end = old_markdown.find("\n## ", start + len(NOTES) + 1)
    return old_markdown[start:end if end >= 0 else None].strip()
