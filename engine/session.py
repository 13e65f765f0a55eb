"""The editing session: one open document, its history, and the work running behind it.

Everything the studio does is a call here (open, paint, instruct, generate, undo, save,
export), so all of it runs and is tested without a screen. Slow work (model loads, decoding,
generation, LLM calls) runs on worker threads; ``poll()``, called once per UI frame, brings the
results in on the caller's thread, so the document only ever changes there.
"""

from __future__ import annotations

import queue
import string
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from como_core.codebook import codebook_named
from como_core.generation_options import DEFAULT_GUIDANCE, check_keyword
from como_core.limits import max_edited_steps
from como_core.motion import CANONICAL_FPS, Motion

from . import commands
from .autosave import Autosaver
from .history import History
from .jobs import CancellableChat, JobQueue
from .models import ModelHub
from .project import read_project, save_project
from .resynth import RefinePool, Resynthesizer, rigid_source_bones, synthesize
from .state import DocState, empty_state

OPENABLE = (".bvh", ".npz", ".npy", ".txt", ".json", ".como")
JOB_KINDS = ("llm", "files", "generation")
EXPORTABLE = (".bvh", ".npz", ".npy")


@dataclass
class ChatEntry:
    """One instruction in the chat panel and what became of it."""
    instruction: str
    backend: str
    status: str = "pending"           # pending → applied | failed
    plan: str = ""                    # EditPlan.describe()
    changes: list[str] = field(default_factory=list)
    error: str = ""
    serial: int = -1                  # the history entry it made
    seconds: float = 0.0              # instruction → plan applied
    transcript: tuple = ()

    def to_json(self) -> dict:
        return {"instruction": self.instruction, "backend": self.backend, "status": self.status,
                "plan": self.plan, "changes": self.changes, "error": self.error}


@dataclass(frozen=True)
class Notice:
    level: str                        # "info" | "error"
    text: str
    at: float = field(default_factory=time.monotonic)


class _Formatter(string.Formatter):
    def get_value(self, key, args, kwargs):
        return kwargs.get(key, "?")


class Session:
    def __init__(self, model_dir: str | Path | None = None, *, autosave: Autosaver | None = None,
                 refine_edits: bool = True, refine_process: bool = True, start_models: bool = True,
                 threads: int = 1):
        self.hub = ModelHub(model_dir, threads=threads)
        self.codebook = codebook_named(self.hub.codebook_name)
        self.history = History(empty_state(self.hub.codebook_name, self.codebook.num_categories), "new")
        self._saved = self.history.current
        self.version = 0                  # increments on every change of the current state
        self.display = self.state.source  # the motion on screen (source spliced with the decoded edits)
        self.display_version = 0
        self.display_final = True         # False while a refined motion is still coming
        self.refine_pool = RefinePool() if refine_edits and refine_process else None
        self.resynth = Resynthesizer(self.hub.decoder, refine_edits, pool=self.refine_pool)
        # one queue per kind of work: a stalled LLM call never holds up a file load or generation
        self._queues = {kind: JobQueue(kind) for kind in JOB_KINDS}
        self._done: queue.Queue = queue.Queue()
        self._running: dict[str, int] = {}
        self.chat: list[ChatEntry] = []
        self.notices: list[Notice] = []
        self.clipboard: tuple[np.ndarray, tuple[int, ...] | None] | None = None
        self.llm = None                   # an LLMConfig when edits go to an LLM endpoint
        self.autosave = autosave
        self._recovered: list[Path] = []
        if start_models:
            self.start_models()

    def start_models(self) -> None:
        """Load the models (and start the refinement process) in the background."""
        self.hub.start()
        if self.refine_pool is not None:
            self.refine_pool.start()

    # -- the document --------------------------------------------------------------------------

    @property
    def state(self) -> DocState:
        return self.history.current

    @property
    def dirty(self) -> bool:
        """Changed since it was opened or saved (undoing back to that point makes it clean)."""
        return self.state is not self._saved

    @property
    def busy(self) -> list[str]:
        """What runs in the background, for the busy indicator."""
        out = [name for name, n in self._running.items() if n]
        if self.resynth.busy or self.display_version != self.version:
            out.append("re-synthesizing")
        elif not self.display_final:
            out.append("refining")
        status = self.hub.status()
        out += [f"loading {part}" for part, s in status.items() if s == "loading"]
        return out

    def _push(self, label: str, state: DocState) -> None:
        self.history.push(label, state)
        self._changed()

    def _changed(self) -> None:
        self.version += 1
        s = self.state
        if s.grid.shape == s.base_grid.shape and np.array_equal(s.grid, s.base_grid):
            self.display, self.display_version = s.source, self.version   # nothing to decode
            self.display_final = True
        else:
            self.resynth.request(self.version, s)

    def run(self, name: str, **args) -> DocState:
        """Apply a command of commands.COMMANDS; ValueError leaves the document unchanged."""
        fn, label = commands.COMMANDS[name]
        new = fn(self.state, **args)
        most = max_edited_steps(len(new.base_grid))
        if len(new.grid) > most:   # the project could not be opened again (engine/project.py)
            raise ValueError(f"the edit would make the clip {len(new.grid)} steps long; a clip of "
                             f"{len(new.base_grid)} steps is edited to at most {most}")
        context = dict(args)
        if "category" in args:
            context["category_name"] = self.codebook.categories[int(args["category"])].name
        if args.get("categories") is not None:
            context["n_categories"] = len(set(args["categories"]))
        if "plan" in args:
            context["instruction"] = args["plan"].instruction
        self._push(_Formatter().format(label, **context), new)
        return new

    def undo(self) -> str | None:
        label = self.history.undo()
        if label is not None:
            self._changed()
        return label

    def redo(self) -> str | None:
        label = self.history.redo()
        if label is not None:
            self._changed()
        return label

    @property
    def serial(self) -> int:
        return self.history.serial

    def applied(self, entry: ChatEntry) -> bool:
        """Whether a chat entry's edit is in the document now (not undone)."""
        at = self.history.index_of(entry.serial)
        return entry.status == "applied" and at is not None and at <= self.history.position

    # -- files ---------------------------------------------------------------------------------

    def read(self, path: str | Path) -> tuple[DocState, dict]:
        """A file as a new document state (raises MotionFormatError; nothing changes)."""
        from como_core.canonical import resample_positions
        from como_core.errors import MotionFormatError
        from como_core.formats import load_motion
        from como_core.posecodes import encode, sample_indices

        path = Path(path)
        if path.suffix.lower() not in OPENABLE:
            raise MotionFormatError(path, f"cannot open {path.suffix or 'files without an extension'} "
                                          f"(open {', '.join(OPENABLE)})")
        if path.suffix.lower() == ".como":
            state, meta = read_project(path)
            if state.codebook != self.hub.codebook_name:
                raise MotionFormatError(path, f"the project uses the '{state.codebook}' codebook; the loaded "
                                              f"decoder reads '{self.hub.codebook_name}'")
            return state, meta
        self.hub.wait_for_torch()
        motion = load_motion(path)
        if motion.skeleton.name != "smpl22":
            raise MotionFormatError(path, f"the studio edits SMPL-22 motions, this is {motion.skeleton.name}")
        joints = resample_positions(motion.joints, motion.fps, CANONICAL_FPS)
        grid = None
        if motion.levels is not None and motion.levels.shape[-1] == self.codebook.num_categories:
            try:
                grid = self.codebook.validate_levels(motion.levels)
            except ValueError as exc:
                raise MotionFormatError(f"{path} [levels]", str(exc)) from None
            expected = len(sample_indices(len(joints)))
            if len(grid) != expected:
                raise MotionFormatError(f"{path} [levels]", f"{len(grid)} steps, but the motion's {len(joints)} "
                                                            f"frames at 20 fps give {expected}")
        if grid is None:
            grid = encode(joints, codebook=self.codebook)
        return DocState(source=joints, base_grid=grid, grid=grid, codebook=self.hub.codebook_name,
                        text=motion.text, origin=str(path), rig=motion.rig), {}

    def open(self, path: str | Path) -> DocState:
        """Open a motion or a project as the document (undoable; a bad file changes nothing)."""
        state, meta = self.read(path)
        self._take(f"open {Path(path).name}", state, self._saved_chat(meta))
        return self.state

    def _take(self, label: str, state: DocState, chat: list) -> None:
        """Make a read file the document: everything was checked before this first change."""
        self._push(label, state)
        self._saved = self.state
        self.chat = chat

    def open_async(self, path: str | Path) -> None:
        """open() with the reading on the worker thread (a long BVH does not stall the UI);
        a bad file becomes an error notice and the document stays as it was."""
        def work():
            state, meta = self.read(path)
            return state, self._saved_chat(meta)

        self._submit("opening", work, lambda result: self._take(f"open {Path(path).name}", *result),
                     lambda exc: self.notices.append(Notice("error", str(exc))), kind="files")

    @staticmethod
    def _saved_chat(meta: dict) -> list[ChatEntry]:
        return [ChatEntry(c.get("instruction", ""), c.get("backend", ""), status="saved",
                          plan=c.get("plan", ""), changes=list(c.get("changes", [])))
                for c in meta.get("chat", []) if isinstance(c, dict)]

    def save(self, path: str | Path | None = None) -> Path:
        """Save the project (.como) atomically; without a path, where it was saved before."""
        path = Path(path or self.state.path or "")
        if not str(path) or path.name == "":
            raise ValueError("the document has no project file yet: choose where to save it")
        if path.suffix.lower() != ".como":
            path = path.with_suffix(path.suffix + ".como") if path.suffix else path.with_suffix(".como")
        state = self.state.with_(path=str(path))
        save_project(path, state, self.history.labels(), [c.to_json() for c in self.chat])
        self.history.replace_current(state)
        self._saved = self.state
        self.notices.append(Notice("info", f"saved {path}"))
        return path

    def motion(self) -> Motion:
        """The motion on screen as a Motion (decoded now if the worker has not caught up)."""
        s = self.state
        current = self.display_version == self.version and self.display_final
        joints = (self.display if current
                  else synthesize(self.hub.decoder(), s, self.resynth.refine_edits, self.refine_pool))
        rig = None
        if s.rig is not None:    # the shown source: what same-rig export leaves untouched
            rig = replace(s.rig, joints=rigid_source_bones(s.source, s.source))
        return Motion(joints=np.asarray(joints, np.float32), fps=CANONICAL_FPS, text=s.text,
                      source=s.origin, source_format="edited", levels=np.asarray(s.grid),
                      provenance={"format": "como-studio", "origin": s.origin, "edits": self.history.labels()},
                      rig=rig)

    def export(self, path: str | Path, rig: str | None = None) -> Path:
        """The current motion as BVH, NPZ (with its levels) or HumanML3D .npy, atomically.
        BVH: ``rig="source"`` onto the opened BVH's own hierarchy (the default when there is
        one), ``"smpl"`` the SMPL-22 hierarchy."""
        from como_core.errors import MotionFormatError
        from como_core.formats import save_motion

        path = Path(path)
        if path.suffix.lower() not in EXPORTABLE:
            raise MotionFormatError(path, f"export to {', '.join(EXPORTABLE)}")
        motion = self.motion()
        if rig == "source" and motion.rig is None:
            raise MotionFormatError(path, "no source rig to export onto (the document was not "
                                          "opened from a BVH file): export on the SMPL rig")
        save_motion(motion, path, **({"rig": rig} if path.suffix.lower() == ".bvh" else {}))
        self.notices.append(Notice("info", f"exported {path}"))
        return path

    # -- instructions and generation -----------------------------------------------------------

    def instruct(self, instruction: str, selection: tuple[int, int] | None = None,
                 complete: bool = True) -> ChatEntry:
        """An edit by instruction: offline at once, or through the LLM endpoint in the background."""
        backend = self.llm.model if self.llm else "offline"
        entry = ChatEntry(instruction.strip(), backend)
        self.chat.append(entry)
        started = time.perf_counter()
        if self.llm is None:
            from como_core.editing.interpret.interpreter import interpret

            try:
                plan = interpret(entry.instruction, self.state.grid, selection, codebook=self.codebook,
                                 complete=complete, wait=False)   # never load the encoder here
            except ValueError as exc:
                entry.status, entry.error = "failed", str(exc)
                return entry
            self._apply_plan(entry, plan, started)
            return entry

        from como_core.editing.llm.client import ChatClient
        from como_core.editing.llm.protocol import plan_with_llm

        config, grid = self.llm, self.state.grid
        client = CancellableChat(ChatClient(config), self._queues["llm"].cancelled)
        self._submit("asking the LLM",
                     lambda: plan_with_llm(entry.instruction, grid, client, window=selection,
                                           codebook=self.codebook, deadline=config.deadline),
                     lambda plan: self._apply_plan(entry, plan, started),
                     lambda exc: self._fail(entry, exc), kind="llm")
        return entry

    def _apply_plan(self, entry: ChatEntry, plan, started: float) -> None:
        from como_core.editing.interpret.describe import category_changes, describe_change

        before = self.state.grid
        try:
            after = self.run("apply_edit", plan=plan).grid
        except ValueError as exc:
            return self._fail(entry, exc)
        entry.status, entry.plan, entry.serial = "applied", plan.describe(), self.serial
        entry.transcript = plan.transcript
        entry.changes = (category_changes(before, after, self.codebook) if before.shape == after.shape
                         else [describe_change(before, after, self.codebook)])
        entry.seconds = time.perf_counter() - started

    def _fail(self, entry: ChatEntry, exc: BaseException) -> None:
        entry.status, entry.error = "failed", str(exc) or type(exc).__name__

    def undo_entry(self, entry: ChatEntry) -> None:
        """Take back one chat edit: an undo when it is the latest, else its cells restored where
        later edits left them as it set them."""
        if not self.applied(entry):
            raise ValueError("this edit is not in the document")
        if entry.serial == self.serial:
            self.undo()
            return
        at = self.history.index_of(entry.serial)
        before, after = self.history.entries[at - 1].state.grid, self.history.entries[at].state.grid
        now = self.state.grid
        if not before.shape == after.shape == now.shape:
            raise ValueError("this edit or a later one changed the clip's length: undo the later edits first")
        mask = (before != after) & (now == after)
        self._push(f"revert: {entry.instruction}",
                   self.state.with_(grid=np.where(mask, before, now), changed=mask))

    def generate(self, text: str, keywords: dict[str, str] | None = None, seconds: float | None = None,
                 seed: int | None = 0, guidance: float = DEFAULT_GUIDANCE) -> None:
        """A new clip from text and per-part keywords (background; undoable when it lands);
        ValueError for an empty text or a bad keyword (over-long, unknown part)."""
        text = text.strip()
        if not text:
            raise ValueError("type what the motion should be, e.g. \"a person walks forward and waves\"")
        keywords = dict(check_keyword(p, w) for p, w in (keywords or {}).items() if w and w.strip())

        def work() -> DocState:
            from como_core.generation import generate_grids

            models = self.hub.generation()
            grid = generate_grids(models, text, keywords, seconds=seconds, seed=seed,
                                  guidance=guidance)[0]
            joints = models.decoder.decode_levels(grid)
            return DocState(source=joints, base_grid=grid, grid=grid, codebook=self.hub.codebook_name,
                            text=text, keywords=tuple(keywords.items()), origin=f"generated: {text}")

        self._submit("generating", work, lambda state: self._push(f"generate: {text}", state),
                     lambda exc: self.notices.append(Notice("error", f"generation failed: {exc}")),
                     kind="generation")

    def suggest_keywords(self) -> dict[str, str]:
        """Per-part phrases read from the current grid: the body-part states it shows, in the
        words the generator was trained on."""
        from como_core.keyword_states import clip_keywords

        return {p: w for p, w in clip_keywords(self.state.grid, codebook=self.codebook).items() if w}

    def recover(self, path: str | Path) -> DocState:
        """Open an autosave a crashed session left; the file goes once this session has its own."""
        state, meta = read_project(path)
        chat = self._saved_chat(meta)
        self._push("recover autosave", state.with_(path=""))
        self.chat = chat
        self._recovered.append(Path(path))
        return self.state

    # -- the worker side -----------------------------------------------------------------------

    def _submit(self, name: str, work: Callable, done: Callable, failed: Callable, kind: str) -> None:
        """Run ``work`` on the ``kind`` queue; ``done(result)`` or ``failed(exc)`` runs in poll()."""
        self._running[name] = self._running.get(name, 0) + 1

        def job():
            try:
                self._done.put((name, done, work()))
            except Exception as exc:    # reported on the UI thread, never lost in the worker
                self._done.put((name, failed, exc))
        self._queues[kind].submit(job)

    def poll(self) -> bool:
        """Bring finished background work in; returns True when the motion on screen changed."""
        changed = False
        while True:
            try:
                name, callback, value = self._done.get_nowait()
            except queue.Empty:
                break
            self._running[name] -= 1
            callback(value)
            changed = True
        for result in self.resynth.take():
            if result.version != self.version:
                continue                          # made for a grid that is no longer current
            if result.joints is None:
                self.notices.append(Notice("error", f"re-synthesis failed: {result.error}"))
            else:
                self.display, self.display_version = result.joints, result.version
                self.display_final = result.final
                changed = True
        if self.autosave is not None:
            self.autosave.tick(self.version, self.state, self.history.labels(), [c.to_json() for c in self.chat])
            if self._recovered and self.autosave._saved_version:
                for p in self._recovered:
                    p.unlink(missing_ok=True)
                self._recovered.clear()
        return changed

    def wait(self, timeout: float = 60.0) -> None:
        """Block until background work is done and brought in (tests, screenshots)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.resynth.wait_idle(max(0.0, end - time.monotonic()))
            self.poll()
            if (not any(self._running.values()) and not self.resynth.busy
                    and self.display_version == self.version and self.display_final):
                return
            time.sleep(0.005)
        raise TimeoutError(f"background work still running after {timeout} s: {', '.join(self.busy)}")

    def close(self) -> None:
        """A clean exit: cancel what runs (nothing waits for a stalled request), drop the autosave."""
        for q in self._queues.values():
            q.close()
        self.resynth.stop()
        self.hub.shutdown()
        if self.autosave is not None:
            self.autosave.discard()
