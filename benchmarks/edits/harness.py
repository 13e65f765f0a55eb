"""The edit benchmark's harness: every case through the editor as `como edit` runs it, judged on
the output joints.

Per case: load the clip (canonical, 20 fps), parse its grid, plan the instruction (the offline
interpreter, or an OpenAI-compatible endpoint with ``llm``), apply the plan, synthesize the draft
(crossfade) and the refined motion (the default splice, refine) with the decoder, then run the
case's checks (checks.py) on both and the physics metrics (physics.py) on the refined motion.
Times: instruction to draft and instruction to refined joints, in-process, after one warm-up.
A refusal (EditNotUnderstood) passes only a case marked ``expect: refuse``; any other outcome of
such a case (an edit) fails it.
"""

from __future__ import annotations

import argparse
import inspect
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from .cases import load_cases, load_clip
from .checks import CaseError, Pair, run_check
from .physics import physics

DRAFT, REFINED = "crossfade", "refine"


@dataclass(frozen=True)
class BenchConfig:
    split: str = "test"                      # test, dev, dev2, dev3 or all
    kinds: tuple[str, ...] = ()              # only these kinds (empty: all)
    decoder: str | None = None               # checkpoint stem (None: the embedded default)
    margin: int = 6                          # crossfade frames at each seam, as `como edit`
    threads: int = 1                         # torch CPU threads
    llm: str | None = None                   # OpenAI-compatible base URL (None: offline interpreter)
    model: str | None = None                 # the endpoint's model
    ids: tuple[str, ...] = field(default=())  # only these case ids (tests, debugging)
    timing_repeats: int = 1                  # time each edit this often, keep the fastest (a busy machine)


class Editor:
    """The editing path of `como edit`: plan (offline or LLM), apply, splice."""

    def __init__(self, cfg: BenchConfig):
        from app.commands.editing import _decoder_codebook, decoder_path
        from como_core.models.decoder import load_decoder

        self.cfg = cfg
        self.checkpoint = decoder_path(argparse.Namespace(decoder=cfg.decoder))
        self.codebook = _decoder_codebook(self.checkpoint)
        self.decoder = load_decoder(self.checkpoint)

    def plan(self, instruction: str, grid, selection):
        from app.commands.editing import _plan_edit

        args = argparse.Namespace(instruction=instruction, llm=self.cfg.llm, model=self.cfg.model,
                                  no_complete=False)
        return _plan_edit(args, grid, selection, self.codebook)

    def synthesize(self, method: str, joints, grid, edited, plan):
        from como_core.editing.motion.splice import splice

        # refinement that reads the plan's goals and parts takes it as ``plan=``; older splices do not
        extra = {"plan": plan} if "plan" in inspect.signature(splice).parameters else {}
        return splice(method, self.decoder, joints, grid, edited, margin=self.cfg.margin, **extra)

    def edit(self, instruction: str, joints, grid, selection, repeats: int = 1) -> dict:
        """Plan + apply + draft, and plan + apply + refined, each timed from the instruction
        (the fastest of ``repeats`` runs: the others lost time to other jobs, not to the edit).

        An LLM is asked once per case and its plan reused for both (its answers vary from one
        asking to the next, and each takes seconds to minutes); its time is counted in both."""
        from como_core.editing.grid.ops import apply_plan

        out, asked = {}, None
        for method in (DRAFT, REFINED):
            best = float("inf")
            for _ in range(max(1, repeats)):
                _forget_completions()
                t = time.perf_counter()
                if asked is None:
                    plan = self.plan(instruction, grid, selection)
                    plan_ms = 1000 * (time.perf_counter() - t)
                    if self.cfg.llm:
                        asked = plan, plan_ms
                else:
                    plan, plan_ms = asked
                    t -= plan_ms / 1000          # the reused plan's asking time still counts
                edited = apply_plan(grid, plan, self.codebook)
                motion = self.synthesize(method, joints, grid, edited, plan)
                best = min(best, 1000 * (time.perf_counter() - t))
            out[method] = (motion, best)
        out["plan"], out["ms_plan"] = plan, plan_ms
        return out


def _forget_completions() -> None:
    """Each timed edit searches the pose bank afresh (the interpreter caches completions)."""
    try:
        from como_core.editing.grid.posebank import forget_completions
    except ImportError:
        return
    forget_completions()


def _selection(case: dict, num_steps: int):
    if "frames" not in case:
        return None
    from app.commands.editing import _frames_to_steps

    a, b = case["frames"]
    return _frames_to_steps(f"{a}:{b}", num_steps)


def run_case(editor: Editor, case: dict) -> dict:
    """One case's record: outcome (pass, fail, refused, error), checks, physics, times."""
    from como_core.editing.plan import EditNotUnderstood
    from como_core.posecodes import encode

    rec = {k: case[k] for k in ("id", "kind", "split", "clip", "instruction", "expect")}
    joints = load_clip(case["clip"])
    grid = encode(joints, codebook=editor.codebook)
    t = time.perf_counter()
    try:
        result = editor.edit(case["instruction"], joints, grid, _selection(case, len(grid)),
                             editor.cfg.timing_repeats)
    except Exception as exc:                  # EditNotUnderstood is a ValueError
        spent = {"ms_plan": 1000 * (time.perf_counter() - t)}    # the time it took to give up
        if isinstance(exc, EditNotUnderstood):
            return {**rec, **spent, "outcome": "refused", "passed": case["expect"] == "refuse",
                    "reason": str(exc)}
        # the CLI's "the edit failed" (or an editor crash, its "internal error"): a fail, said
        # why, and the benchmark goes on to the next case
        where = "" if isinstance(exc, (ValueError, OSError)) else "internal "
        return {**rec, **spent, "outcome": "error", "passed": False,
                "reason": f"{where}{type(exc).__name__}: {exc}"}
    plan = result["plan"]
    rec.update(plan=plan.describe().splitlines(), parts_planned=list(getattr(plan, "parts", ())),
               ms_plan=result["ms_plan"], ms_draft=result[DRAFT][1], ms_refined=result[REFINED][1])
    if case["expect"] == "refuse":
        motion = result[REFINED][0]
        rec["physics"] = physics(Pair(joints, motion), case["parts"])
        return {**rec, "outcome": "fail", "passed": False, "reason": "edited an impossible instruction"}
    try:
        checks = {}
        for method in (DRAFT, REFINED):
            pair = Pair(joints, result[method][0])
            checks[method] = [run_check(pair, c) for c in case["checks"]]
        source_pair = Pair(joints, joints)
        on_source = all(run_check(source_pair, c)[0] for c in case["checks"])
    except CaseError as exc:
        return {**rec, "outcome": "case_error", "passed": False, "reason": str(exc)}
    passed = all(ok for ok, _ in checks[REFINED])
    rec.update(outcome="pass" if passed else "fail", passed=passed,
               passed_draft=all(ok for ok, _ in checks[DRAFT]), passes_on_source=on_source,
               checks=[{"type": c["type"], "ok": ok, "value": v}
                       for c, (ok, v) in zip(case["checks"], checks[REFINED])],
               physics=physics(Pair(joints, result[REFINED][0]), case["parts"]))
    return rec


def select_cases(cfg: BenchConfig) -> list[dict]:
    cases = load_cases(cfg.split)
    if cfg.kinds:
        known = {c["kind"] for c in cases}
        unknown = sorted(set(cfg.kinds) - known)
        if unknown:
            raise ValueError(f"--kind {', '.join(unknown)}: no such kind (known: {', '.join(sorted(known))})")
        cases = [c for c in cases if c["kind"] in cfg.kinds]
    if cfg.ids:
        cases = [c for c in cases if c["id"] in cfg.ids]
    return cases


def run_benchmark(cfg: BenchConfig, progress: bool = True) -> dict:
    """All selected cases: per-case records and the per-kind summary (report.py)."""
    import torch
    from tqdm import tqdm

    from .report import summarize

    cases = select_cases(cfg)
    load_before = os.getloadavg()
    before = torch.get_num_threads()
    torch.set_num_threads(max(1, cfg.threads))
    try:
        editor = Editor(cfg)
        warm = load_clip(cases[0]["clip"]) if cases else None
        if warm is not None and not cfg.llm:   # first calls are slower (lazy imports, allocations)
            from como_core.posecodes import encode
            try:
                editor.edit("raise the left hand", warm, encode(warm, codebook=editor.codebook), None)
            except ValueError:
                pass
        records = [run_case(editor, c) for c in tqdm(cases, desc="edit cases", unit=" case",
                                                      disable=not progress, mininterval=1.0)]
    finally:
        torch.set_num_threads(before)
    decoder = Path(editor.checkpoint)
    if decoder.is_absolute() and decoder.is_relative_to(Path.cwd()):
        decoder = decoder.relative_to(Path.cwd())            # as the report names it
    return {"config": {"split": cfg.split, "kinds": list(cfg.kinds), "decoder": str(decoder),
                       "margin": cfg.margin, "threads": cfg.threads, "timing_repeats": cfg.timing_repeats,
                       "backend": cfg.llm and f"{cfg.llm} {cfg.model}"
                       or "offline", "splice": REFINED, "draft": DRAFT,
                       # the 1-minute load average before and after: the latencies depend on it
                       "load_average": [round(load_before[0], 1), round(os.getloadavg()[0], 1)]},
            "date": time.strftime("%Y-%m-%d"), "summary": summarize(records), "cases": records}
