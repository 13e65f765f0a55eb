"""Document I/O: a file read into a document, a document saved, exported or shown as a Motion.

``open_document`` is the one way a motion or a project becomes a ``DocState``: the studio's
session and `como edit` both read through it, so both accept the same files, refuse the same
ones with the same words, and take an earlier edit's levels the same way. Nothing here keeps
state; the session owns the document and its history.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from como_core.canonical import resample_positions
from como_core.codebook import codebook_named
from como_core.errors import MotionFormatError
from como_core.formats import load_motion, save_motion
from como_core.motion import CANONICAL_FPS, Motion
from como_core.posecodes import encode, sample_indices

from .project import read_project, save_project
from .resynth import rigid_source_bones
from .state import DocState

PROJECT = ".como"
OPENABLE = (".bvh", ".npz", ".npy", ".txt", ".json", PROJECT)
EXPORTABLE = (".bvh", ".npz", ".npy")


@dataclass(frozen=True)
class OpenedDocument:
    """What ``open_document`` read: the document, the motion file as it was (None for a
    project), a project's saved chat entries (ChatEntry.to_json objects) and notes for the user
    (e.g. levels for another codebook, parsed again)."""
    state: DocState
    motion: Motion | None = None
    chat: tuple[dict, ...] = ()
    notes: tuple[str, ...] = ()
    edits: tuple[str, ...] = ()          # a project's history labels (its provenance)


def is_project(path: str | Path) -> bool:
    return Path(path).suffix.lower() == PROJECT


def open_document(path: str | Path, codebook: str, *, joint_map: dict[str, str] | None = None,
                  units: str | None = None) -> OpenedDocument:
    """A motion file or a project as a document in ``codebook`` (a codebook_named() name).
    A motion's own levels (an earlier edit's NPZ) are its grid when they are for that codebook,
    else it is parsed again; ``joint_map`` and ``units`` are the BVH reader's. Raises
    MotionFormatError naming the file and the problem."""
    path = Path(path)
    if path.suffix.lower() not in OPENABLE:
        raise MotionFormatError(path, f"cannot open {path.suffix or 'files without an extension'} "
                                      f"(open {', '.join(OPENABLE)})")
    if is_project(path):
        state, meta = read_project(path)
        if state.codebook != codebook:
            raise MotionFormatError(path, f"the project uses the '{state.codebook}' codebook; the loaded "
                                          f"decoder reads '{codebook}'")
        return OpenedDocument(state, chat=tuple(c for c in meta.get("chat", []) if isinstance(c, dict)),
                              edits=tuple(meta.get("edits", ())))
    motion = load_motion(path, joint_map=joint_map, units=units)
    if motion.skeleton.name != "smpl22":
        raise MotionFormatError(path, f"CoMo edits SMPL-22 motions, this is {motion.skeleton.name}")
    book = codebook_named(codebook)
    joints = resample_positions(motion.joints, motion.fps, CANONICAL_FPS)
    grid = None
    notes: tuple[str, ...] = ()
    if motion.levels is not None and motion.levels.shape[-1] == book.num_categories:
        try:
            grid = book.validate_levels(motion.levels)
        except ValueError as exc:
            raise MotionFormatError(f"{path} [levels]", str(exc)) from None
        expected = len(sample_indices(len(joints)))
        if len(grid) != expected:
            raise MotionFormatError(f"{path} [levels]", f"{len(grid)} steps, but the motion's {len(joints)} "
                                                        f"frames at {CANONICAL_FPS:g} fps give {expected}")
    elif motion.levels is not None:
        notes = (f"{path} holds {motion.levels.shape[-1]}-category levels, the decoder reads "
                 f"{book.num_categories}: the motion is parsed again",)
    if grid is None:
        grid = encode(joints, codebook=book)
    state = DocState(source=joints, base_grid=grid, grid=grid, codebook=codebook, text=motion.text,
                     origin=str(path), rig=motion.rig)
    return OpenedDocument(state, motion, notes=notes)


def project_path(state: DocState, path: str | Path | None = None) -> Path:
    """Where a save goes: ``path``, else where the document was saved before; always .como."""
    path = Path(path or state.path or "")
    if not str(path) or path.name == "":
        raise ValueError("the document has no project file yet: choose where to save it")
    if path.suffix.lower() != PROJECT:
        path = path.with_suffix(path.suffix + PROJECT) if path.suffix else path.with_suffix(PROJECT)
    return path


def save_document(path: Path, state: DocState, edits: Sequence[str], chat: Sequence[dict]) -> DocState:
    """Write the project atomically; the state as saved (its ``path`` set)."""
    state = state.with_(path=str(path))
    save_project(path, state, edits, chat)
    return state


def document_motion(state: DocState, joints: np.ndarray, edits: Sequence[str]) -> Motion:
    """The document with the joints it shows as a Motion (levels, text, provenance, source rig)."""
    rig = None
    if state.rig is not None:    # the shown source: what same-rig export leaves untouched
        rig = replace(state.rig, joints=rigid_source_bones(state.source, state.source))
    return Motion(joints=np.asarray(joints, np.float32), fps=CANONICAL_FPS, text=state.text,
                  source=state.origin, source_format="edited", levels=np.asarray(state.grid),
                  provenance={"format": "como-studio", "origin": state.origin, "edits": list(edits)},
                  rig=rig)


def export_path(path: str | Path) -> Path:
    """``path`` when it names a format a document exports to, else MotionFormatError."""
    path = Path(path)
    if path.suffix.lower() not in EXPORTABLE:
        raise MotionFormatError(path, f"export to {', '.join(EXPORTABLE)}")
    return path


def export_motion(motion: Motion, path: str | Path, rig: str | None = None) -> Path:
    """A motion as BVH, NPZ (with its levels) or HumanML3D .npy, atomically. BVH: ``rig="source"``
    onto the opened BVH's own hierarchy (the default when there is one), ``"smpl"`` SMPL-22."""
    path = export_path(path)
    if rig == "source" and motion.rig is None:
        raise MotionFormatError(path, "no source rig to export onto (the document was not "
                                      "opened from a BVH file): export on the SMPL rig")
    save_motion(motion, path, **({"rig": rig} if path.suffix.lower() == ".bvh" else {}))
    return path
