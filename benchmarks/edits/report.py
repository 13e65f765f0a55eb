"""The edit benchmark's summary and tables: per kind and overall, success, refusals, physics, latency."""

from __future__ import annotations

import numpy as np

# issue 10's targets (benchmarks, not timed tests)
TARGETS = {"success_overall": 0.85, "success_kind": 0.70, "float_p95_cm": 2.0, "skate_ratio": 1.2,
           "penetration_cm": -1.0, "unnamed_cm": 2.0, "ms_draft": 30.0, "ms_refined": 100.0}
KIND_ORDER = ("pose", "raise_lower", "bend", "spread_close", "instead", "only", "other_side", "stop",
              "speed", "anchored", "degree", "contact", "style", "add_remove", "impossible")


def _median(xs):
    xs = [x for x in xs if x is not None]
    return float(np.median(xs)) if xs else None


def _mean(xs):
    xs = [x for x in xs if x is not None]
    return float(np.mean(xs)) if xs else None


def summary_row(records: list[dict]) -> dict:
    """One row of the table over some cases' records."""
    n = len(records)
    phys = [r["physics"] for r in records if r.get("physics")]
    floats = np.concatenate([np.asarray(p["float_cm"], float) for p in phys]) if phys else np.zeros(0)
    w = [p["contacts"] for p in phys if p["contacts"]]
    src = sum(p["skate_src_ms"] * p["contacts"] for p in phys if p["contacts"])
    edit = sum(p["skate_edit_ms"] * p["contacts"] for p in phys if p["contacts"])
    edits = [r for r in records if r["outcome"] in ("pass", "fail")]
    return {
        "runs": n,
        "passed": sum(r["passed"] for r in records),
        "success": sum(r["passed"] for r in records) / n if n else None,
        "success_draft": (sum(r.get("passed_draft", r["passed"]) for r in records) / n) if n else None,
        "refused": sum(r["outcome"] == "refused" for r in records),
        "errors": sum(r["outcome"] in ("error", "case_error") for r in records),
        "passes_on_source": sum(bool(r.get("passes_on_source")) for r in records),
        "float_p95_cm": float(np.percentile(floats, 95)) if len(floats) else None,
        "skate_ratio": edit / src if w and src > 0 else None,
        "penetration_cm": min((p["penetration_cm"] for p in phys), default=None),
        "penetrating_runs": sum(p["penetration_cm"] < -1.0 for p in phys),
        "unnamed_cm": _mean(p["unnamed_cm"] for p in phys),
        "trajectory_cm": _mean(p["trajectory_cm"] for p in phys),
        "ms_draft": _median(r.get("ms_draft") for r in edits),
        "ms_refined": _median(r.get("ms_refined") for r in edits),
    }


def summarize(records: list[dict]) -> dict:
    kinds = [k for k in KIND_ORDER if any(r["kind"] == k for r in records)]
    kinds += sorted({r["kind"] for r in records} - set(kinds))
    rows = {k: summary_row([r for r in records if r["kind"] == k]) for k in kinds}
    rows["all"] = summary_row(records)
    have = [rows[k]["success"] for k in kinds if rows[k]["success"] is not None]
    rows["all"]["success_mean_of_kinds"] = float(np.mean(have)) if have else None
    return {"kinds": kinds, "rows": rows, "targets": TARGETS, "verdict": verdict(rows, kinds)}


def verdict(rows: dict, kinds: list[str]) -> dict:
    """Each target of issue 10, met or not, on these rows."""
    a = rows["all"]

    def ok(v, limit, below=True):
        return None if v is None else (v <= limit if below else v >= limit)

    weakest = min(kinds, key=lambda k: rows[k]["success"] or 0.0) if kinds else None
    return {
        "success_overall": ok(a["success"], TARGETS["success_overall"], below=False),
        "success_every_kind": all(ok(rows[k]["success"], TARGETS["success_kind"], below=False) for k in kinds),
        "weakest_kind": weakest,
        "float_p95": ok(a["float_p95_cm"], TARGETS["float_p95_cm"]),
        "skate": ok(a["skate_ratio"], TARGETS["skate_ratio"]),
        "penetration": ok(-(a["penetration_cm"] or 0.0), -TARGETS["penetration_cm"]),
        "unnamed": ok(a["unnamed_cm"], TARGETS["unnamed_cm"]),
        "ms_draft": ok(a["ms_draft"], TARGETS["ms_draft"]),
        "ms_refined": ok(a["ms_refined"], TARGETS["ms_refined"]),
    }


COLUMNS = ("kind", "runs", "success", "draft", "refused", "errors", "float p95 cm", "skate ×",
           "lowest cm", "unnamed cm", "path cm", "draft ms", "refined ms")


def _fmt(v, kind="f"):
    if v is None:
        return "-"
    return {"pct": f"{100 * v:.1f}%", "f": f"{v:.1f}", "x": f"{v:.2f}", "i": str(v)}[kind]


def row_cells(name: str, r: dict) -> list[str]:
    return [name, _fmt(r["runs"], "i"), _fmt(r["success"], "pct"), _fmt(r["success_draft"], "pct"),
            _fmt(r["refused"], "i"), _fmt(r["errors"], "i"), _fmt(r["float_p95_cm"]), _fmt(r["skate_ratio"], "x"),
            _fmt(r["penetration_cm"]), _fmt(r["unnamed_cm"]), _fmt(r["trajectory_cm"]), _fmt(r["ms_draft"]),
            _fmt(r["ms_refined"])]


def table_lines(summary: dict) -> list[str]:
    """The per-kind table as aligned text."""
    rows = [list(COLUMNS)] + [row_cells(k, summary["rows"][k]) for k in summary["kinds"] + ["all"]]
    widths = [max(len(r[i]) for r in rows) for i in range(len(COLUMNS))]
    return ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
            for r in rows]


def markdown_table(summary: dict) -> list[str]:
    lines = ["| " + " | ".join(COLUMNS) + " |", "| --- |" + " ---: |" * (len(COLUMNS) - 1)]
    for k in summary["kinds"] + ["all"]:
        cells = row_cells(k if k != "all" else "**all**", summary["rows"][k])
        lines.append("| " + " | ".join(cells) + " |")
    return lines
