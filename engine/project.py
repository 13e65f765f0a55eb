"""`.como` project files: a document saved whole, versioned, written atomically.

A project is a ZIP archive (stored, not compressed: the arrays are small) holding

- ``project.json``: ``{"format": "como-project", "version": 1, "codebook", "text", "keywords":
  [[part, phrase], ...], "origin", "edits": [labels of the applied commands], "chat": [...],
  "saved_at"}``; since version 2 also ``"goals"`` (the instructions' joint-space goals,
  plan.goal_to_json objects) and ``"parts"`` (the body parts they named); version 1 files read
  with none;
- ``source.npy`` (T, 22, 3) float32, the reference motion at 20 fps;
- ``base_grid.npy`` (L0, K) int16, the source's own codes; ``grid.npy`` (L, K) int16, the edited codes.

Arrays are read with ``allow_pickle=False``; every field is checked, and a bad file raises
MotionFormatError naming the file and the field. Readers refuse newer versions they do not know.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from pathlib import Path

import numpy as np

from como_core.atomic import atomic_path
from como_core.codebook import CODEBOOKS, codebook_named
from como_core.editing.parts import check_parts
from como_core.editing.plan import goal_from_json, goal_to_json
from como_core.errors import MotionFormatError
from como_core.motion import check_joints

from .state import DocState

FORMAT = "como-project"
VERSION = 2
ARRAYS = {"source": np.float32, "base_grid": np.int16, "grid": np.int16}


def _npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return buf.getvalue()


def save_project(path: str | Path, state: DocState, edits: list[str] = (), chat: list[dict] = (),
                 extra: dict | None = None) -> None:
    """Write ``state`` to ``path`` atomically (a failed save leaves the old file as it was)."""
    meta = {"format": FORMAT, "version": VERSION, "codebook": state.codebook, "text": state.text,
            "keywords": [list(k) for k in state.keywords], "origin": state.origin,
            "edits": list(edits), "chat": list(chat),
            "goals": [goal_to_json(g) for g in state.goals], "parts": list(state.parts),
            "saved_at": time.strftime("%Y-%m-%d %H:%M:%S"), **(extra or {})}
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED) as z:
        z.writestr("project.json", json.dumps(meta, indent=1))
        for name in ARRAYS:
            z.writestr(f"{name}.npy", _npy(getattr(state, name)))


def _field(meta: dict, name: str, kind, where: str):
    value = meta.get(name)
    if not isinstance(value, kind):
        raise MotionFormatError(where, f"field '{name}' must be {kind.__name__ if isinstance(kind, type) else 'valid'}, got {type(value).__name__}")
    return value


def read_project(path: str | Path) -> tuple[DocState, dict]:
    """The state and the metadata (edits, chat, ...) of a project file."""
    path = Path(path)
    where = str(path)
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            missing = [n for n in ["project.json"] + [f"{a}.npy" for a in ARRAYS] if n not in names]
            if missing:
                raise MotionFormatError(where, f"not a CoMo project: missing {', '.join(missing)}")
            meta = json.loads(z.read("project.json").decode("utf-8"))
            arrays = {}
            for name in ARRAYS:
                try:
                    arrays[name] = np.load(io.BytesIO(z.read(f"{name}.npy")), allow_pickle=False)
                except ValueError as exc:
                    raise MotionFormatError(f"{where} [{name}]", f"not a plain array ({exc})") from None
    except (zipfile.BadZipFile, OSError) as exc:
        raise MotionFormatError(where, f"not a CoMo project (a ZIP archive): {exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MotionFormatError(f"{where} [project.json]", f"not valid JSON: {exc}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise MotionFormatError(f"{where} [project.json]", f"field 'format' must be '{FORMAT}'")
    version = meta.get("version")
    if not isinstance(version, int) or version < 1:
        raise MotionFormatError(f"{where} [project.json]", f"field 'version' must be a positive integer, got {version!r}")
    if version > VERSION:
        raise MotionFormatError(where, f"written by a newer CoMo Studio (project version {version}; "
                                       f"this one reads up to {VERSION})")
    jwhere = f"{where} [project.json]"
    name = _field(meta, "codebook", str, jwhere)
    if name not in CODEBOOKS:
        raise MotionFormatError(jwhere, f"field 'codebook' must be one of {', '.join(CODEBOOKS)}, got {name!r}")
    cb = codebook_named(name)
    keywords = _field(meta, "keywords", list, jwhere)
    if not all(isinstance(k, list) and len(k) == 2 and all(isinstance(s, str) for s in k) for k in keywords):
        raise MotionFormatError(jwhere, "field 'keywords' must be a list of [part, phrase] pairs")
    source = check_joints(arrays["source"], f"{where} [source]", num_joints=22)
    grids = {}
    for g in ("base_grid", "grid"):
        a = arrays[g]
        if a.ndim != 2 or a.shape[1] != cb.num_categories or len(a) == 0 or not np.issubdtype(a.dtype, np.integer):
            raise MotionFormatError(f"{where} [{g}]", f"must be a non-empty integer (L, {cb.num_categories}) "
                                                      f"grid, got {a.dtype} {a.shape}")
        try:
            grids[g] = cb.validate_levels(a)
        except ValueError as exc:
            raise MotionFormatError(f"{where} [{g}]", str(exc)) from None
    goals, parts = _goals_and_parts(meta, jwhere, len(grids["grid"]))
    state = DocState(source=source, base_grid=grids["base_grid"], grid=grids["grid"], codebook=name,
                     text=_field(meta, "text", str, jwhere), keywords=tuple(map(tuple, keywords)),
                     origin=str(meta.get("origin", "")), path=str(path), goals=goals, parts=parts)
    return state, meta


def _goals_and_parts(meta: dict, where: str, num_steps: int) -> tuple[tuple, tuple]:
    """The version-2 fields (absent: none), each checked."""
    goals = meta.get("goals", [])
    if not isinstance(goals, list):
        raise MotionFormatError(where, f"field 'goals' must be a list, got {type(goals).__name__}")
    try:
        out = tuple(goal_from_json(g, f"goals[{k}]") for k, g in enumerate(goals))
    except ValueError as exc:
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
