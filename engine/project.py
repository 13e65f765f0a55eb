"""`.como` project files: a document saved whole, versioned, written atomically.

A project is a ZIP archive (stored, not compressed: the arrays are small) holding

- ``project.json``: ``{"format": "como-project", "version": 1, "codebook", "text", "keywords":
  [[part, phrase], ...], "origin", "edits": [labels of the applied commands], "chat": [...],
  "saved_at"}``; since version 2 also ``"goals"`` (the instructions' joint-space goals,
  plan.goal_to_json objects) and ``"parts"`` (the body parts they named); version 1 files read
  with none; since version 3, for a document opened from a BVH file, ``"rig"``: the source rig
  (formats.rig.SourceRig.to_json: hierarchy as one-frame BVH text, frame time, joint mapping,
  units scale and placement), so that a reopened project still exports onto it; older files
  and other sources have none;
- ``source.npy`` (T, 22, 3) float32, the reference motion at 20 fps;
- ``base_grid.npy`` (L0, K) int16, the source's own codes; ``grid.npy`` (L, K) int16, the edited codes;
- ``rig_motion.npy`` (T, C) float64, the source rig's channel values (only with ``"rig"``).

Arrays are read with ``allow_pickle=False``; every field is checked, and a bad file raises
MotionFormatError naming the file and the field. Readers refuse newer versions they do not know.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from como_core.atomic import atomic_path
from como_core.codebook import CODEBOOKS, codebook_named
from como_core.editing.parts import check_parts
from como_core.editing.plan import goal_from_json, goal_to_json
from como_core.errors import MotionFormatError
from como_core.formats.archive import ZIP_ERRORS, open_archive, read_member
from como_core.formats.npy import read_npy
from como_core.formats.rig import source_rig_from_json
from como_core.limits import MAX_JSON_BYTES, MiB, check_duration, max_edited_steps
from como_core.motion import CANONICAL_FPS, check_joints
from como_core.posecodes import sample_indices

from .state import DocState

FORMAT = "como-project"
VERSION = 3
ARRAYS = {"source": np.float32, "base_grid": np.int16, "grid": np.int16}
RIG_MOTION = "rig_motion"   # the source rig's channels, beside the arrays when there is a rig


def _npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return buf.getvalue()


def save_project(path: str | Path, state: DocState, edits: Sequence[str] = (), chat: Sequence[dict] = (),
                 extra: dict | None = None) -> None:
    """Write ``state`` to ``path`` atomically (a failed save leaves the old file as it was)."""
    rig, rig_motion = state.rig.to_json() if state.rig is not None else (None, None)
    meta = {"format": FORMAT, "version": VERSION, "codebook": state.codebook, "text": state.text,
            "keywords": [list(k) for k in state.keywords], "origin": state.origin,
            "edits": list(edits), "chat": list(chat),
            "goals": [goal_to_json(g) for g in state.goals], "parts": list(state.parts),
            "saved_at": time.strftime("%Y-%m-%d %H:%M:%S"), **({"rig": rig} if rig else {}), **(extra or {})}
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED) as z:
        z.writestr("project.json", json.dumps(meta, indent=1))
        for name in ARRAYS:
            z.writestr(f"{name}.npy", _npy(getattr(state, name)))
        if rig_motion is not None:
            z.writestr(f"{RIG_MOTION}.npy", _npy(rig_motion))


def _field(meta: dict, name: str, kind, where: str, default=None):
    value = meta.get(name, default)
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise MotionFormatError(where,
                                f"field '{name}' must be {KIND_NAMES.get(kind, 'valid')}, got {type(value).__name__}")
    return value


KIND_NAMES = {str: "a string", list: "a list", int: "an integer", dict: "an object"}
# A saved chat entry's fields and their types (ChatEntry.to_json)
CHAT_FIELDS = {"instruction": str, "backend": str, "status": str, "plan": str, "error": str}


def _chat(meta: dict, where: str) -> list[dict]:
    chat = _field(meta, "chat", list, where, [])
    for i, entry in enumerate(chat):
        if not isinstance(entry, dict):
            raise MotionFormatError(where, f"field 'chat[{i}]' must be an object, got {type(entry).__name__}")
        for key, kind in CHAT_FIELDS.items():
            _field(entry, key, kind, f"{where} chat[{i}]", "")
        changes = _field(entry, "changes", list, f"{where} chat[{i}]", [])
        if not all(isinstance(c, str) for c in changes):
            raise MotionFormatError(where, f"field 'chat[{i}].changes' must be a list of strings")
    return chat


def _meta(z, where: str) -> dict:
    """project.json, parsed and checked field by field."""
    jwhere = f"{where} [project.json]"
    if z.getinfo("project.json").file_size > MAX_JSON_BYTES:
        raise MotionFormatError(jwhere, f"larger than {MAX_JSON_BYTES // MiB} MiB")
    try:
        meta = json.loads(read_member(z, "project.json", where).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:   # ValueError: bad JSON, or an int of 4300+ digits
        raise MotionFormatError(jwhere, f"not valid JSON: {str(exc)[:200]}") from None
    except RecursionError:
        raise MotionFormatError(jwhere, "not valid JSON: nested too deeply") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise MotionFormatError(jwhere, f"field 'format' must be '{FORMAT}'")
    version = meta.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise MotionFormatError(jwhere, f"field 'version' must be a positive integer, got {str(version)[:40]!r}")
    if version > VERSION:
        raise MotionFormatError(where, f"written by a newer CoMo Studio (project version {version}; "
                                       f"this one reads up to {VERSION})")
    name = _field(meta, "codebook", str, jwhere)
    if name not in CODEBOOKS:
        raise MotionFormatError(jwhere, f"field 'codebook' must be one of {', '.join(CODEBOOKS)}, got {name[:40]!r}")
    keywords = _field(meta, "keywords", list, jwhere)
    if not all(isinstance(k, list) and len(k) == 2 and all(isinstance(s, str) for s in k) for k in keywords):
        raise MotionFormatError(jwhere, "field 'keywords' must be a list of [part, phrase] pairs")
    _field(meta, "text", str, jwhere)
    for key in ("origin", "saved_at"):
        _field(meta, key, str, jwhere, "")
    edits = _field(meta, "edits", list, jwhere, [])
    if not all(isinstance(e, str) for e in edits):
        raise MotionFormatError(jwhere, "field 'edits' must be a list of strings")
    _chat(meta, jwhere)
    for key in ("autosave_pid", "autosave_started"):
        if key in meta:
            _field(meta, key, int, jwhere)
    return meta


def read_project(path: str | Path) -> tuple[DocState, dict]:
    """The state and the metadata (edits, chat, ...) of a project file, every field checked."""
    path = Path(path)
    where = str(path)
    with open_archive(path, where, "a CoMo project (a ZIP archive)") as z:
        names = set(z.namelist())
        missing = [n for n in ["project.json"] + [f"{a}.npy" for a in ARRAYS] if n not in names]
        if missing:
            raise MotionFormatError(where, f"not a CoMo project: missing {', '.join(missing)}")
        meta = _meta(z, where)
        if "rig" in meta and f"{RIG_MOTION}.npy" not in names:
            raise MotionFormatError(where, f"the project has a source rig but no {RIG_MOTION}.npy")
        arrays = {}
        for name in [*ARRAYS, *([RIG_MOTION] if "rig" in meta else [])]:
            info = z.getinfo(f"{name}.npy")
            try:
                with z.open(info) as fh:
                    arrays[name] = read_npy(fh, info.file_size, f"{where} [{name}]")
            except MotionFormatError:
                raise
            except (*ZIP_ERRORS, RuntimeError, ValueError) as exc:
                raise MotionFormatError(f"{where} [{name}]", f"cannot read the member ({str(exc)[:200]})") from None
    cb = codebook_named(meta["codebook"])
    source = check_joints(arrays["source"], f"{where} [source]", num_joints=22)
    problem = check_duration(len(source), CANONICAL_FPS)
    if problem:
        raise MotionFormatError(f"{where} [source]", problem)
    # the source's own codes: one step per STEP frames; edits may change the edited grid's length
    expected = len(sample_indices(len(source)))
    longest = {"base_grid": expected, "grid": max_edited_steps(expected)}
    grids = {}
    for g, most in longest.items():   # lengths before levels: a length is cheap to check
        a = arrays[g]
        if a.ndim != 2 or a.shape[1] != cb.num_categories or len(a) == 0 or not np.issubdtype(a.dtype, np.integer):
            raise MotionFormatError(f"{where} [{g}]", f"must be a non-empty integer (L, {cb.num_categories}) "
                                                      f"grid, got {a.dtype} {a.shape}")
        if g == "base_grid" and len(a) != expected:
            raise MotionFormatError(f"{where} [{g}]", f"{len(a)} steps, but the source's {len(source)} frames "
                                                      f"give {expected}")
        if len(a) > most:
            raise MotionFormatError(f"{where} [{g}]", f"{len(a)} steps; a clip of {expected} steps is edited "
                                                      f"to at most {most}")
        try:
            grids[g] = cb.validate_levels(a)
        except ValueError as exc:
            raise MotionFormatError(f"{where} [{g}]", str(exc)) from None
    goals, parts = _goals_and_parts(meta, f"{where} [project.json]", len(grids["grid"]))
    rig = (source_rig_from_json(meta["rig"], arrays[RIG_MOTION], source, f"{where} [project.json]")
           if "rig" in meta else None)
    state = DocState(source=source, base_grid=grids["base_grid"], grid=grids["grid"], codebook=meta["codebook"],
                     text=meta["text"], keywords=tuple(map(tuple, meta["keywords"])),
                     origin=meta.get("origin", ""), path=str(path), goals=goals, parts=parts, rig=rig)
    return state, meta


def _goals_and_parts(meta: dict, where: str, num_steps: int) -> tuple[tuple, tuple]:
    """The version-2 fields (absent: none), each checked."""
    goals = meta.get("goals", [])
    if not isinstance(goals, list):
        raise MotionFormatError(where, f"field 'goals' must be a list, got {type(goals).__name__}")
    try:
        out = tuple(goal_from_json(g, f"goals[{k}]") for k, g in enumerate(goals))
    except (ValueError, TypeError) as exc:   # TypeError: an unhashable 'type', e.g. a list
        raise MotionFormatError(where, str(exc)) from None
    for k, g in enumerate(out):
        if g.steps[1] > num_steps:
            raise MotionFormatError(where, f"field goals[{k}]: steps {list(g.steps)} run past the grid's {num_steps}")
    parts = meta.get("parts", [])
    if not isinstance(parts, list) or not all(isinstance(p, str) for p in parts):
        raise MotionFormatError(where, "field 'parts' must be a list of body part names")
    try:
        return out, check_parts(parts)
    except ValueError as exc:
        raise MotionFormatError(where, f"field 'parts': {exc}") from None
