"""The edit benchmark (`como bench edits`): does an edit change what was asked and keep the rest?

Every case of ``CASES`` (an instruction, its edit type, the clips it makes sense on) runs on a few
clips of a dataset split, picked by their content labels (deterministically: the candidates
sorted by a hash of instruction and clip name). Per run: the offline interpreter plans the edit on
the clip's code grid, ``apply_plan`` edits the grid, each splice method of splice.py turns the
edited grid into motion, and the motion is re-parsed with ``encode``. With **pose completion**
on (the interpreter's default), the plan ends its cell edits with ``complete_pose``
(complete.py): each edited step's companion categories, those that share a body part with an
edited one, are taken from the nearest real pose of the pose bank; off, the plan is the same
without that operation.

Each step of the edited grid plays a step of the source (``step_map`` replays the plan's
stretches, inserts and cuts): a cell is **edited** when the edit asked for it (its level after
the plan's other operations, pose completion left out, differs from the source cell it plays, or
its step is new); a **companion** when it is not edited but its category shares a body part with
an edited category of its step (what completion may rewrite); **untouched** otherwise (the body
parts the edit did not touch). A step is **retimed** when a stretch, a pause or a cut made it.
The same cells are edited, companions and untouched with completion on or off. Per edit type,
splice method and completion mode, pooled over the runs' cells and frames:

- **adherence**: the share of edited cells that the re-parse realizes (re-parsed = edited code);
  for speed edits, whose levels do not change, the share of the retimed steps' cells that the
  re-parse matches the edited grid in (``timing``, shown for every type with retimed steps).
- **preservation**: the share of untouched cells that the re-parse leaves as they were, against
  two references: ``vs unedited``, the re-parse of what the same method makes of the unedited
  grid (for "decode" the unedited decode, so that the decoder's own error cancels; "crossfade"
  returns the source itself for an unchanged grid, so for it both references are the source), and
  ``vs source``, the source grid (what the user had).
- **outside mm**: joint error of the frames outside the edited window (from the first edited or
  retimed step to the last) against the source frames they play: global positions (as the user
  sees them; a decoded root drifts, and after an edit the rest of the motion legitimately starts
  where the edit left off), and ``pose``, with each frame's pelvis and heading put on the
  source's (the body alone).
- **time**: instruction to joints (interpret + apply + splice), median and p95 in ms, after one
  warm-up edit per method.
- **refused**: runs the interpreter answered with EditNotUnderstood (once per run, not per
  method); **no-op**: runs whose plan changed no cell and retimed no step; **completed**: the
  companion codes pose completion changed, per run.

The "all" row gives each type's rate the same weight (the mean of the four), so that the
thousands of cells of whole-clip stretches do not drown the few dozen of a raised hand; its
errors and times are over all runs. The verdict compares the methods on the "all" row.
"""

from __future__ import annotations

import hashlib
import os
import platform
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..canonical import facing_directions
from ..codebook import PAPER_CODEBOOK
from ..posecodes import STEP, encode
from .complete import bank_for, companion_mask, forget_completions
from .interpreter import interpret
from .ops import apply_plan, stretched_length
from .plan import EditNotUnderstood, EditPlan
from .splice import DEFAULT_MARGIN, SPLICES, splice

KINDS = ("body part", "speed", "add/remove action", "style/mood")
TARGETS = {"adherence": 0.90, "preservation": 0.95, "time_ms": 100.0}

_WAVE = ("wave-left-hand", "wave-right-hand", "wave-both-hands", "bye", "byebye")
_RAISE = ("raise-up-left-hand", "raise-up-right-hand", "raise-up-both-hands")
_WALK = ("walk", "walk-turn-left", "walk-turn-right", "walk-right", "walk-back")
# Content labels of the clips a case suits; None: any clip.
CLIP_GROUPS: dict[str, tuple[str, ...] | None] = {
    "walk": _WALK, "run": ("run",), "gait": _WALK + ("run",), "wave": _WAVE,
    "wave-left": ("wave-left-hand", "wave-both-hands"), "raise": _RAISE,
    "raise-left": ("raise-up-left-hand",), "raise-right": ("raise-up-right-hand",),
    "arm": _WAVE + _RAISE + ("call", "guide"), "bow": ("bow",), "any": None,
}


@dataclass(frozen=True)
class EditCase:
    instruction: str
    kind: str            # one of KINDS
    suits: str           # a key of CLIP_GROUPS
    min_steps: int = 0   # clips at least this long (time phrases in seconds; 5 steps a second)


C = EditCase
CASES: tuple[EditCase, ...] = (
    # body-part modification
    C("keep both knees deeply bent", "body part", "walk"),
    C("raise the right arm higher", "body part", "arm"),
    C("bend the left elbow more", "body part", "arm"),
    C("spread the feet wider", "body part", "walk"),
    C("straighten the arms", "body part", "wave"),
    C("move the left hand closer to the right shoulder", "body part", "arm"),
    C("put the right hand above the head", "body part", "walk"),
    C("lean forward", "body part", "walk"),
    C("bend the right knee more at the end", "body part", "gait"),
    C("keep the left arm straight", "body part", "wave-left"),
    C("lower the left hand", "body part", "raise-left"),
    C("bend both elbows slightly in the first half", "body part", "arm"),
    C("straighten the legs", "body part", "run"),
    # speed
    C("walk faster at the start", "speed", "walk"),
    C("walk slower at the end", "speed", "walk"),
    C("bend down slower", "speed", "bow"),
    C("twice as fast", "speed", "any"),
    C("3 times slower in the middle", "speed", "any"),
    C("run slightly faster", "speed", "run"),
    C("half speed for the first 2 seconds", "speed", "any", 15),
    C("wave slower", "speed", "wave"),
    C("raise the left hand faster", "speed", "raise-left"),
    C("run faster in the second half", "speed", "run"),
    C("speed up after 2 seconds", "speed", "gait", 15),
    C("slow down halfway", "speed", "arm"),
    C("wave twice as fast", "speed", "wave"),
    # adding or removing an action
    C("raise the left hand at the end", "add/remove action", "walk"),
    C("wave the right hand for 2 seconds", "add/remove action", "walk", 15),
    C("clap in the middle", "add/remove action", "walk"),
    C("jump at the end", "add/remove action", "walk"),
    C("squat at the start", "add/remove action", "wave"),
    C("kick with the right leg in the middle", "add/remove action", "wave"),
    C("wave the left hand halfway", "add/remove action", "raise-right"),
    C("stop waving halfway", "add/remove action", "wave"),
    C("don't wave at the start", "add/remove action", "wave"),
    C("stop walking at the end", "add/remove action", "walk"),
    C("stop moving the left arm after 3 seconds", "add/remove action", "wave-left", 20),
    C("stop raising the right hand halfway", "add/remove action", "raise-right"),
    C("don't move the legs in the first half", "add/remove action", "wave"),
    # style or mood
    C("more energetic", "style/mood", "walk"),
    C("walk tiredly", "style/mood", "walk"),
    C("wave more calmly", "style/mood", "wave"),
    C("walk angrily", "style/mood", "walk"),
    C("walk cautiously", "style/mood", "walk"),
    C("less energetic", "style/mood", "run"),
    C("swing the arms more", "style/mood", "walk"),
    C("wave sadly", "style/mood", "wave"),
    C("more cheerful", "style/mood", "raise"),
    C("move gently", "style/mood", "arm"),
    C("swing the arms less", "style/mood", "walk"),
    C("excited at the end", "style/mood", "any"),
    C("sluggish in the second half", "style/mood", "walk"),
)
del C


def pick_clips(split, case: EditCase, n: int) -> list[int]:
    """Up to n clip indices of the split that suit the case (deterministic)."""
    labels = CLIP_GROUPS[case.suits]
    fits = [i for i, r in enumerate(split.clips) if split.steps[i] >= max(case.min_steps, 2)
            and (labels is None or r.get("content") in labels)]

    def key(i):
        return hashlib.sha1(f"{case.instruction}\0{split.clips[i]['name']}".encode()).digest()
    return sorted(fits, key=key)[:n]


# ---------------------------------------------------------------------------------- scoring
# How each length-changing operation moves steps: (source step per output step, -1 for a new
# one; retimed) → the same after the operation. The others keep every step where it is.

def _stretch(idx, retimed, start, end, factor, **_):
    n = end - start
    m = stretched_length(n, factor)
    src = start + np.minimum(((np.arange(m) + 0.5) * n / m).astype(np.int64), n - 1)  # ops' rule
    return (np.concatenate([idx[:start], idx[src], idx[end:]]),
            np.concatenate([retimed[:start], np.ones(m, bool), retimed[end:]]))


def _insert(idx, retimed, start, steps, **_):
    n = steps if isinstance(steps, (int, np.integer)) else len(steps)
    return (np.concatenate([idx[:start], np.full(n, -1), idx[start:]]),
            np.concatenate([retimed[:start], np.ones(n, bool), retimed[start:]]))


def _delete(idx, retimed, start, end, **_):
    # the step after a cut is retimed: it now follows the step before the cut
    after = np.concatenate([retimed[:start], retimed[end:]])
    after[min(start, len(after) - 1)] = True
    return np.concatenate([idx[:start], idx[end:]]), after


RETIMINGS = {"time_stretch": _stretch, "insert_steps": _insert, "delete_steps": _delete}


def step_map(plan: EditPlan, num_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(L',) the source step each step of the edited grid plays (-1: inserted), and (L',) bool
    whether the plan retimed it (a stretched window, an inserted step, the step after a cut)."""
    idx, retimed = np.arange(num_steps), np.zeros(num_steps, dtype=bool)
    for op in plan.operations:
        if op.name in RETIMINGS:
            idx, retimed = RETIMINGS[op.name](idx, retimed, **op.args)
    return idx, retimed


def _pose(joints: np.ndarray) -> np.ndarray:
    """(T, J, 3) joints with each frame's pelvis at the origin, turned to face +Z."""
    fwd = facing_directions(joints)                                      # (T, 3)
    c, s = fwd[:, 2, None], fwd[:, 0, None]                              # cos, sin of the heading
    d = joints - joints[:, :1]
    x, z = d[..., 0], d[..., 2]
    return np.stack([c * x - s * z, d[..., 1], s * x + c * z], axis=-1)


def asked_grid(grid, plan: EditPlan, codebook=PAPER_CODEBOOK) -> np.ndarray:
    """The grid after the plan's operations other than pose completion: what the user asked."""
    ops = tuple(op for op in plan.operations if op.name != "complete_pose")
    return apply_plan(grid, EditPlan(plan.instruction, plan.window, ops), codebook)


def score_run(source_grid, edited_grid, steps, reparsed, unedited, source_joints, joints,
              asked=None, codebook=PAPER_CODEBOOK) -> dict:
    """Cell and frame counts of one edit through one splice method. ``steps`` is step_map's
    (source step, retimed) pair; ``reparsed`` the parse of ``joints`` (the edited motion);
    ``unedited`` the parse of the method's motion for the unedited grid; ``asked`` the grid the
    edit asked for (asked_grid; the edited grid itself when None)."""
    idx, retimed = steps
    source, edited_grid = np.asarray(source_grid), np.asarray(edited_grid)
    asked = edited_grid if asked is None else np.asarray(asked)
    reparsed, unedited = np.asarray(reparsed), np.asarray(unedited)
    new = idx < 0
    src_idx = np.where(new, 0, idx)
    edited = new[:, None] | (asked != source[src_idx])                  # (L', K) asked to change
    companions = companion_mask(edited, codebook)                        # same body part
    keep = ~edited & ~companions
    timing = retimed[:, None] & np.ones_like(edited)                     # retimed steps' cells
    realized = reparsed == asked                                         # the asked codes
    played = reparsed == edited_grid                                     # the grid decoded
    touched = np.flatnonzero(edited.any(1) | retimed)
    inside = np.zeros(len(idx), bool)
    if len(touched):
        inside[touched[0]:touched[-1] + 1] = True                        # the edited window
    rows = np.flatnonzero(~inside)
    frames = (STEP * rows[:, None] + np.arange(STEP)).ravel()
    src_frames = (STEP * idx[rows][:, None] + np.arange(STEP)).ravel()
    a = np.asarray(joints, np.float64)[frames]                          # (F, J, 3)
    b = np.asarray(source_joints, np.float64)[src_frames]
    err = np.linalg.norm(a - b, axis=-1).mean(-1)                       # (F,) meters
    pose = np.linalg.norm(_pose(a) - _pose(b), axis=-1).mean(-1)
    return {"edited": int(edited.sum()), "realized": int((edited & realized).sum()),
            "retimed": int(timing.sum()), "retimed_realized": int((timing & played).sum()),
            "untouched": int(keep.sum()), "companions": int(companions.sum()),
            "completed": int((edited_grid != asked).sum()),
            "kept_unedited": int((keep & (reparsed == unedited[src_idx])).sum()),
            "kept_source": int((keep & (reparsed == source[src_idx])).sum()),
            "outside_frames": int(len(frames)), "outside_m": float(err.sum()),
            "outside_pose_m": float(pose.sum())}


# Which cells a type's adherence counts: the retimed steps' for speed edits (their levels do not
# change, their timing does), else the cells whose level the plan changed.
ADHERENCE_CELLS = {"speed": ("retimed_realized", "retimed")}
RATES = ("adherence", "timing", "preservation_unedited", "preservation_source")


@dataclass
class Tally:
    """Sums over the runs of one (edit type, method) cell of the table."""
    runs: int = 0
    noop: int = 0
    counts: dict = field(default_factory=dict)
    times_ms: list = field(default_factory=list)

    def add(self, counts: dict, ms: float) -> None:
        self.runs += 1
        self.noop += counts["edited"] + counts["retimed"] == 0
        for k, v in counts.items():
            self.counts[k] = self.counts.get(k, 0) + v
        self.times_ms.append(ms)

    def summary(self, kind: str, refused: int) -> dict:
        c = self.counts

        def ratio(part, whole, scale=1.0):
            return scale * c[part] / c[whole] if c.get(whole) else None

        def mm(key):
            return ratio(key, "outside_frames", 1000.0)

        t = np.asarray(self.times_ms)
        return {"runs": self.runs, "refused": refused, "noop": self.noop,
                "completed_per_run": c.get("completed", 0) / self.runs if self.runs else None,
                "adherence": ratio(*ADHERENCE_CELLS.get(kind, ("realized", "edited"))),
                "timing": ratio("retimed_realized", "retimed"),
                "preservation_unedited": ratio("kept_unedited", "untouched"),
                "preservation_source": ratio("kept_source", "untouched"),
                "outside_mm": mm("outside_m"), "outside_pose_mm": mm("outside_pose_m"),
                "time_ms_median": float(np.median(t)) if len(t) else None,
                "time_ms_p95": float(np.percentile(t, 95)) if len(t) else None,
                **{k: int(c.get(k, 0)) for k in ("edited", "retimed", "untouched", "companions",
                                                 "completed", "outside_frames")}}


def overall(by_kind: list[dict], pooled: dict) -> dict:
    """The "all" row: rates as the mean of the types' (each type counts once, whatever its cell
    count: a whole-clip stretch has hundreds of cells, a raised hand a few dozen); errors, times
    and counts over all runs."""
    out = dict(pooled)
    for key in RATES:
        have = [s[key] for s in by_kind if s[key] is not None]
        out[key] = float(np.mean(have)) if have else None
    return out


# ---------------------------------------------------------------------------------- running

def _timed_edit(instruction, grid, method, decoder, joints, codebook, margin, complete=True):
    forget_completions()                 # each timed edit searches the pose bank afresh
    t = time.perf_counter()
    plan: EditPlan = interpret(instruction, grid, codebook=codebook, complete=complete)
    edited = apply_plan(grid, plan, codebook)
    out = splice(method, decoder, joints, grid, edited, margin=margin)
    return plan, edited, out, 1000 * (time.perf_counter() - t)


def variant(method: str, complete: bool) -> str:
    """The report's key of a splice method and completion mode: "crossfade", "crossfade, no
    completion"."""
    return method if complete else f"{method}, no completion"


def run_benchmark(decoder, split, cases=CASES, clips_per_case: int = 3,
                  methods=tuple(SPLICES), margin: int = DEFAULT_MARGIN, progress=None,
                  completion=(True,)) -> dict:
    """The report (see the module notes) of ``cases`` on a DatasetSplit with a loaded decoder;
    ``completion``: the pose completion modes to run (True: on, False: off), each with every
    splice method."""
    cb = decoder.codebook
    variants = {variant(m, c): (m, c) for c in completion for m in methods}
    tallies = {(k, v): Tally() for k in (*KINDS, "all") for v in variants}
    per_case = {(c.instruction, v): Tally() for c in cases for v in variants}
    refused = dict.fromkeys((*KINDS, "all"), 0)
    runs, refusals, unedited = [], [], {}
    warm = split.clip(0)
    for m, c in variants.values():                             # warm-up: first calls are slower
        _timed_edit("raise the left hand", warm[0], m, decoder, warm[2], cb, margin, c)
    jobs = [(case, i) for case in cases for i in pick_clips(split, case, clips_per_case)]
    for n, (case, i) in enumerate(jobs):
        grid, _, joints = split.clip(i)
        name = split.clips[i]["name"]
        record = {"instruction": case.instruction, "kind": case.kind, "clip": name,
                  "content": split.clips[i].get("content"), "steps": int(len(grid))}
        for v, (m, complete) in variants.items():
            try:
                plan, edited, out, ms = _timed_edit(case.instruction, grid, m, decoder, joints, cb,
                                                    margin, complete)
            except EditNotUnderstood as exc:
                for k in (case.kind, "all"):
                    refused[k] += 1
                refusals.append({**record, "reason": str(exc)})
                record["refused"] = str(exc)
                break
            if (i, m) not in unedited:
                unedited[i, m] = encode(splice(m, decoder, joints, grid, grid, margin=margin), cb)
            counts = score_run(grid, edited, step_map(plan, len(grid)), encode(out, cb),
                               unedited[i, m], joints, out, asked_grid(grid, plan, cb), cb)
            for k in (case.kind, "all"):
                tallies[k, v].add(counts, ms)
            per_case[case.instruction, v].add(counts, ms)
            record.update(window=list(plan.window), steps_after=int(len(edited)))
            record[v] = {**counts, "time_ms": ms, "operations": [op.name for op in plan.operations]}
        runs.append(record)
        if progress:
            progress(n + 1, len(jobs))
    table = {k: {v: {**tallies[k, v].summary(k, refused[k]), "splice": m, "completion": c}
                 for v, (m, c) in variants.items()} for k in KINDS}
    table["all"] = {v: overall([table[k][v] for k in KINDS],
                               {**tallies["all", v].summary("all", refused["all"]),
                                "splice": m, "completion": c})
                    for v, (m, c) in variants.items()}
    first = {v: s for v, s in table["all"].items() if s["completion"] == completion[0]}
    return {"cases": len(cases), "runs": len(runs), "clips_per_case": clips_per_case,
            "split": split.name, "methods": list(methods), "completion": list(completion),
            "variants": list(variants), "margin": margin,
            "refused": refused["all"], "table": table, "verdict": verdict(first),
            "completion_verdict": completion_verdict(table["all"]),
            "targets": TARGETS, "pose_bank": _bank_line(cb) if any(completion) else None,
            "case_table": [{**asdict(c), **{v: per_case[c.instruction, v].summary(c.kind, 0)
                                            for v in variants}} for c in cases],
            "refusals": refusals, "per_run": runs}


def _bank_line(codebook) -> str | None:
    bank = bank_for(codebook)
    return None if bank is None else (f"`assets/posebank.npz`, {len(bank.rows)} rows: "
                                      f"{bank.source}")


def benchmark_edits(checkpoint, data_dir, split: str = "test", clips_per_case: int = 3,
                    margin: int = DEFAULT_MARGIN, threads: int = 1, progress=None,
                    completion=(True,)) -> dict:
    """run_benchmark with a decoder checkpoint and a dataset cache, and where and when it ran."""
    import torch

    from ..models.decoder import load_decoder
    from ..training.dataset import load_split

    before = torch.get_num_threads()
    torch.set_num_threads(max(1, threads))
    try:
        decoder = load_decoder(checkpoint)
        data = load_split(data_dir, split, codebook=decoder.codebook)
        report = run_benchmark(decoder, data, clips_per_case=clips_per_case, margin=margin,
                               progress=progress, completion=tuple(completion))
    finally:
        torch.set_num_threads(before)
    return {"checkpoint": str(checkpoint), "checkpoint_step": _trained_steps(checkpoint),
            "data": str(data_dir), "threads": max(1, threads),
            "date": time.strftime("%Y-%m-%d"), "machine": machine(), **report}


def _trained_steps(checkpoint) -> int | None:
    """The optimizer step a checkpoint was saved at, as its .json records (None if it does not)."""
    import json
    from pathlib import Path

    try:
        return int(json.loads(Path(f"{checkpoint}.json").read_text())["step"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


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
    for v, s in all_row.items():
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
    """docs/EDIT_BENCHMARK.md: how it was run, the table, the verdict, ``notes`` (the previous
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
    doc = __doc__.split("\n\n", 1)[1].strip()
    return "\n".join([
        "# Edit benchmark", "",
        f"Generated by `{report.get('command', 'como bench edits')}` on {report.get('date', '?')}.",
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
