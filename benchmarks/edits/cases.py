"""The benchmark's cases: reading and validating cases_{test,dev,dev2,dev3}.jsonl, resolving their clips.

One JSON object per line: ``id``, ``kind``, ``phrasing`` (the phrasing group: a phrasing is in one
split only), ``clip``, ``instruction``, ``parts`` (the body parts the instruction names, plus
"trajectory"), ``checks`` (rows of checks.CHECKS), ``expect`` ("edit", or "refuse" for
instructions that are impossible on purpose), optional ``frames`` ([A, B) at 20 fps: the user's own
selection, as ``como edit --frames``) and optional ``note`` (a fix made after the cases were
committed).

A clip is a Bandai take name (``dataset-2_walk_active_001``, read from the shared data's archives,
extracted once into the como cache), a path relative to the shared data folder
(``deepmimic/humanoid3d_kick.txt``), or a path relative to the repository or to the ``como_core``
package (``assets/samples/...``).
"""

from __future__ import annotations

import json
from functools import cache, lru_cache
from pathlib import Path

import numpy as np

from .body import PARTS
from .checks import CHECKS

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
# dev2, dev3: later tuning splits, each written by engineers who had not read the interpreter.
SPLITS = ("test", "dev", "dev2", "dev3")
EXPECT = ("edit", "refuse")
REQUIRED = {"id": str, "kind": str, "phrasing": str, "clip": str, "instruction": str, "parts": list,
            "checks": list, "expect": str}


def case_file(split: str) -> Path:
    return HERE / f"cases_{split}.jsonl"


def validate_case(case: dict, where: str) -> None:
    """Raise ValueError naming the file line and the field when a case is malformed."""
    for key, typ in REQUIRED.items():
        if not isinstance(case.get(key), typ):
            raise ValueError(f"{where}: field {key!r} must be a {typ.__name__}")
    if case["expect"] not in EXPECT:
        raise ValueError(f"{where}: expect must be one of {EXPECT}, got {case['expect']!r}")
    for p in case["parts"]:
        if p not in PARTS and p != "trajectory":
            raise ValueError(f"{where}: unknown body part {p!r} in parts")
    for i, chk in enumerate(case["checks"]):
        if not isinstance(chk, dict) or chk.get("type") not in CHECKS:
            kind = chk.get("type") if isinstance(chk, dict) else chk
            raise ValueError(f"{where}: checks[{i}] has an unknown type {kind!r}")
        if "window" not in chk:
            raise ValueError(f"{where}: checks[{i}] has no window")
    if case["expect"] == "edit" and not case["checks"]:
        raise ValueError(f"{where}: a case expecting an edit needs at least one check")
    if "frames" in case:
        f = case["frames"]
        if not (isinstance(f, list) and len(f) == 2 and all(isinstance(x, int) for x in f) and 0 <= f[0] < f[1]):
            raise ValueError(f"{where}: frames must be [A, B] with 0 <= A < B")


def load_cases(split: str) -> list[dict]:
    """The cases of one split ("test", "dev", "dev2", "dev3") or of all of them ("all"), validated."""
    if split == "all":
        return [c for s in SPLITS if case_file(s).is_file() for c in load_cases(s)]
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r} ({', '.join(SPLITS)}, all)")
    path = case_file(split)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the edit benchmark's cases are not there (run from a checkout of the "
                                "repository: they live in benchmarks/edits/)")
    cases = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path.name}:{n}"
        try:
            case = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{where}: not JSON ({exc.msg})") from None
        validate_case(case, where)
        case["split"] = split
        cases.append(case)
    return cases


@cache
def _bandai_root(dataset: str) -> Path | None:
    from como_core.paths import cache_dir, shared_data
    from como_core.training.sources import extract_archive

    shared = shared_data()
    archive = shared / "bandai" / f"bandai-{dataset}.tar.xz" if shared else None
    if archive is None or not archive.is_file():
        return None
    return extract_archive(archive, cache_dir() / "bandai", progress=False)


def clip_path(clip: str) -> Path:
    """The file a case's clip names (see the module docstring)."""
    from como_core.paths import ASSETS, shared_data

    if clip.startswith("dataset-") and "/" not in clip:
        root = _bandai_root(clip.split("_")[0].split("-")[1])
        found = next(root.glob(f"*/data/{clip}.bvh"), None) if root else None
        if found is None:
            raise FileNotFoundError(f"clip {clip}: no Bandai take of that name in the shared data")
        return found
    shared = shared_data()
    for base in ([shared] if shared else []) + [REPO, ASSETS.parent]:   # assets/...: package data
        if (base / clip).is_file():
            return base / clip
    raise FileNotFoundError(f"clip {clip}: not in the shared data or the repository")


@lru_cache(maxsize=64)
def _load(path: str) -> np.ndarray:
    from como_core.canonical import resample_positions
    from como_core.formats import load_motion
    from como_core.motion import CANONICAL_FPS

    motion = load_motion(path)
    return resample_positions(motion.joints, motion.fps, CANONICAL_FPS).astype(np.float32)


def load_clip(clip: str) -> np.ndarray:
    """(T, 22, 3) canonical joints at 20 fps, as `como edit` reads the file."""
    return _load(str(clip_path(clip)))
