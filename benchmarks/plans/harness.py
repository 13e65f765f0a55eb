"""The plan-adherence benchmark (`como bench plans`): does an edit change what was asked and keep the rest?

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

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from benchmarks.plans.cases import CASES, KINDS, TARGETS, pick_clips, variant
from benchmarks.plans.report import completion_verdict, machine, verdict
from como_core.canonical import facing_directions
from como_core.codebook import PAPER_CODEBOOK
from como_core.editing.grid.ops import apply_plan, stretched_length
from como_core.editing.grid.posebank import bank_for, companion_mask, forget_completions
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion.splice import DEFAULT_MARGIN, SPLICES, splice
from como_core.editing.plan import EditNotUnderstood, EditPlan
from como_core.eval.metrics import frame_errors
from como_core.posecodes import STEP, encode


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
    err = frame_errors(a, b)                                            # (F,) meters
    pose = frame_errors(_pose(a), _pose(b))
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
    out = splice(method, decoder, joints, grid, edited, margin=margin, goals=plan.goals, parts=plan.parts)
    return plan, edited, out, 1000 * (time.perf_counter() - t)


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
    return None if bank is None else (f"`como_core/assets/posebank.npz`, {len(bank.rows)} rows: "
                                      f"{bank.source}")


def benchmark_edits(checkpoint, data_dir, split: str = "test", clips_per_case: int = 3,
                    margin: int = DEFAULT_MARGIN, threads: int = 1, progress=None,
                    completion=(True,)) -> dict:
    """run_benchmark with a decoder checkpoint and a dataset cache, and where and when it ran."""
    import torch

    from como_core.dataset_cache import load_split
    from como_core.models.decoder import load_decoder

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
