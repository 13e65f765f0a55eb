"""The editing session: one open document, its history, and the work running behind it.

Everything the studio does is a call here (open, paint, instruct, generate, undo, save,
export), so all of it runs and is tested without a screen. ``Session`` is a façade: reading and
writing files is document.py, the worker queues background.py, the chat log chat.py, the
changes themselves commands.py. Slow work (model loads, decoding, generation, LLM calls) runs
on worker threads; ``poll()``, called once per UI frame, brings the results in on the caller's
thread, so the document only ever changes there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from como_core.codebook import codebook_named
from como_core.generation_options import DEFAULT_GUIDANCE, check_keyword
from como_core.keyword_states import clip_keywords
from como_core.limits import max_edited_steps
from como_core.motion import Motion

from .autosave import Autosaver
from .background import BackgroundWork
from .chat import ChatEntry, ChatLog, llm_plan_job, offline_plan, saved_entries
from .commands import ApplyEdit, Command
from .document import (
    OpenedDocument,
    document_motion,
    export_motion,
    export_path,
    is_project,
    open_document,
    project_path,
    save_document,
)
from .history import History
from .models import ModelHub
from .project import read_project
from .resynth import RefinePool, Resynthesizer, synthesize
from .state import DocState, empty_state


@dataclass(frozen=True)
class Notice:
    level: str                        # "info" | "error"
    text: str
    at: float = field(default_factory=time.monotonic)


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
        self.jobs = BackgroundWork()
        self.chat_log = ChatLog()
        self.notices: list[Notice] = []
        self.clipboard: tuple[np.ndarray, tuple[int, ...] | None] | None = None
        self.llm = None                   # an LLMConfig when edits go to an LLM endpoint
        self.autosave = autosave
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
    def chat(self) -> list[ChatEntry]:
        return self.chat_log.entries

    @property
    def dirty(self) -> bool:
        """Changed since it was opened or saved (undoing back to that point makes it clean)."""
        return self.state is not self._saved

    @property
    def busy(self) -> list[str]:
        """What runs in the background, for the busy indicator."""
        out = self.jobs.running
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

    def run(self, command: Command) -> DocState:
        """Apply a command (commands.py); ValueError leaves the document unchanged."""
        new = command.apply(self.state)
        most = max_edited_steps(len(new.base_grid))
        if len(new.grid) > most:   # the project could not be opened again (engine/project.py)
            raise ValueError(f"the edit would make the clip {len(new.grid)} steps long; a clip of "
                             f"{len(new.base_grid)} steps is edited to at most {most}")
        self._push(command.label(self.state), new)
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

    def read(self, path: str | Path) -> OpenedDocument:
        """A file as a new document (raises MotionFormatError; nothing changes)."""
        if not is_project(path):
            self.hub.wait_for_torch()
        return open_document(path, self.hub.codebook_name)

    def open(self, path: str | Path) -> DocState:
        """Open a motion or a project as the document (undoable; a bad file changes nothing)."""
        self._take(f"open {Path(path).name}", self.read(path))
        return self.state

    def _take(self, label: str, opened: OpenedDocument) -> None:
        """Make a read file the document: everything was checked before this first change."""
        self._push(label, opened.state)
        self._saved = self.state
        self.chat_log = ChatLog(saved_entries(opened.chat))

    def open_async(self, path: str | Path) -> None:
        """open() with the reading on the worker thread (a long BVH does not stall the UI);
        a bad file becomes an error notice and the document stays as it was."""
        self.jobs.submit("opening", lambda: self.read(path),
                         lambda opened: self._take(f"open {Path(path).name}", opened),
                         lambda exc: self.notices.append(Notice("error", str(exc))), kind="files")

    def save(self, path: str | Path | None = None) -> Path:
        """Save the project (.como) atomically; without a path, where it was saved before."""
        path = project_path(self.state, path)
        self.history.replace_current(save_document(path, self.state, self.history.labels(),
                                                   self.chat_log.to_json()))
        self._saved = self.state
        self.notices.append(Notice("info", f"saved {path}"))
        return path

    def motion(self) -> Motion:
        """The motion on screen as a Motion (decoded now if the worker has not caught up)."""
        s = self.state
        current = self.display_version == self.version and self.display_final
        joints = (self.display if current
                  else synthesize(self.hub.decoder(), s, self.resynth.refine_edits, self.refine_pool))
        return document_motion(s, joints, self.history.labels())

    def export(self, path: str | Path, rig: str | None = None) -> Path:
        """The current motion as BVH, NPZ (with its levels) or HumanML3D .npy, atomically
        (document.export_motion: ``rig`` "source" or "smpl" for BVH)."""
        target = export_path(path)                  # a bad name is refused before anything decodes
        export_motion(self.motion(), target, rig)
        self.notices.append(Notice("info", f"exported {target}"))
        return target

    # -- instructions and generation -----------------------------------------------------------

    def instruct(self, instruction: str, selection: tuple[int, int] | None = None,
                 complete: bool = True) -> ChatEntry:
        """An edit by instruction: offline at once, or through the LLM endpoint in the background."""
        entry = self.chat_log.add(instruction, self.llm.model if self.llm else "offline")
        if self.llm is None:
            try:
                plan = offline_plan(entry.instruction, self.state.grid, selection, self.codebook, complete)
            except ValueError as exc:
                entry.record_failure(exc)
                return entry
            self._apply_plan(entry, plan)
            return entry
        work = llm_plan_job(self.llm, entry.instruction, self.state.grid, selection, self.codebook,
                            self.jobs.cancelled("llm"))
        self.jobs.submit("asking the LLM", work, lambda plan: self._apply_plan(entry, plan),
                         lambda exc: entry.record_failure(exc), kind="llm")
        return entry

    def _apply_plan(self, entry: ChatEntry, plan) -> None:
        before = self.state.grid
        try:
            after = self.run(ApplyEdit(plan)).grid
        except ValueError as exc:
            entry.record_failure(exc)
            return
        entry.record_applied(plan, before, after, self.serial, self.codebook)

    def undo_entry(self, entry: ChatEntry) -> None:
        """Take back one chat edit: an undo when it is the latest, else its cells restored where
        later edits left them as it set them."""
        at = self.history.index_of(entry.serial)
        if not self.applied(entry) or at is None:
            raise ValueError("this edit is not in the document")
        if entry.serial == self.serial:
            self.undo()
            return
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
            from como_core.generation import generate_motions

            models = self.hub.generation()
            motion = generate_motions(models, text, keywords, seconds=seconds, seed=seed,
                                      guidance=guidance)[0]
            grid, joints = np.asarray(motion.levels), motion.joints      # levels: always set
            return DocState(source=joints, base_grid=grid, grid=grid, codebook=self.hub.codebook_name,
                            text=text, keywords=tuple(keywords.items()), origin=f"generated: {text}")

        self.jobs.submit("generating", work, lambda state: self._push(f"generate: {text}", state),
                         lambda exc: self.notices.append(Notice("error", f"generation failed: {exc}")),
                         kind="generation")

    def suggest_keywords(self) -> dict[str, str]:
        """Per-part phrases read from the current grid: the body-part states it shows, in the
        words the generator was trained on."""
        return {p: w for p, w in clip_keywords(self.state.grid, codebook=self.codebook).items() if w}

    def recover(self, path: str | Path) -> DocState:
        """Open an autosave a crashed session left; the file goes once this session has its own."""
        state, meta = read_project(path)
        chat = saved_entries(meta.get("chat", []))
        self._push("recover autosave", state.with_(path=""))
        self.chat_log = ChatLog(chat)
        if self.autosave is not None:
            self.autosave.supersede(Path(path))
        return self.state

    # -- the worker side -----------------------------------------------------------------------

    def poll(self) -> bool:
        """Bring finished background work in; returns True when the motion on screen changed."""
        changed = self.jobs.bring_in()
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
            self.autosave.tick(self.version, self.state, self.history.labels(), self.chat_log.to_json())
        return changed

    def wait(self, timeout: float = 60.0) -> None:
        """Block until background work is done and brought in (tests, screenshots)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.resynth.wait_idle(max(0.0, end - time.monotonic()))
            self.poll()
            if (not self.jobs.running and not self.resynth.busy
                    and self.display_version == self.version and self.display_final):
                return
            time.sleep(0.005)
        raise TimeoutError(f"background work still running after {timeout} s: {', '.join(self.busy)}")

    def close(self) -> None:
        """A clean exit: cancel what runs (nothing waits for a stalled request), drop the autosave."""
        self.jobs.close()
        self.resynth.stop()
        self.hub.shutdown()
        if self.autosave is not None:
            self.autosave.discard()
