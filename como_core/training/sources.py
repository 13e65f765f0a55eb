"""Where training clips come from: Bandai archives, DeepMimic clips, HumanML3D/KIT directories.

Each reader lists ``ClipSpec`` records (what to import and its labels) without importing any
motion; ``dataset.py`` imports them. Every spec carries a **take** identity: all clips cut from
one recording (HumanML3D's mirrored "M" copies and segment sub-clips included) share it, and the
split is decided per take.
"""

from __future__ import annotations

import json
import os
import re
import tarfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..canonical import resample_positions
from ..dataset_cache import SPLITS
from ..errors import MotionFormatError
from ..motion import CANONICAL_FPS
from ..skeleton import KIT21, SMPL22
from .texts import bare_label

ARCHIVE_MARKER = ".como-extracted.json"


@dataclass(frozen=True)
class ClipSpec:
    name: str                          # unique in the dataset: "<source>/<clip>"
    source: str                        # "bandai-2", "deepmimic", "humanml3d:<dir>", "kit:<dir>"
    take: str                          # take identity; one take never spans two splits
    path: str                          # motion file (HumanML3D: the new_joints .npy)
    content: str = ""                  # bare content label, "" when unknown
    style: str = ""                    # bare style label, "" when none
    texts: tuple[str, ...] = ()        # captions the source gives (HumanML3D)
    listed_split: str | None = None    # split named by the source's own lists (HumanML3D)
    features_path: str | None = None   # HumanML3D's new_joint_vecs file, when there is one
    seconds: tuple[float, float] | None = None  # sub-range of a HumanML3D segment caption


# ---------------------------------------------------------------------------------------- Bandai

def archive_source_name(archive: Path) -> str:
    """'bandai-2.tar.xz' -> 'bandai-2'."""
    return re.sub(r"\.(tar(\.(xz|gz|bz2))?|tgz|txz)$", "", archive.name)


def _archive_stamp(archive: Path) -> dict:
    st = archive.stat()
    return {"archive": str(archive.resolve()), "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _wanted(member: tarfile.TarInfo) -> bool:
    parts = Path(member.name).parts
    if member.isdir() or len(parts) < 2 or ".." in parts or member.name.startswith("/"):
        return False
    return (parts[-2] == "data" and parts[-1].endswith((".bvh", ".json"))) or \
        (parts[-2] == "cfg" and parts[-1].endswith(".txt")) or \
        (len(parts) == 2 and parts[-1] in ("LICENSE", "README.md"))


def extract_archive(archive: Path, cache_dir: Path, progress: bool = True) -> Path:
    """Extract the BVH/JSON clips and label files of a Bandai archive into cache_dir/<name>/.

    Skipped when the folder's marker records this archive with the same size and mtime.
    """
    from tqdm import tqdm

    archive = Path(archive)
    target = Path(cache_dir) / archive_source_name(archive)
    marker = target / ARCHIVE_MARKER
    stamp = _archive_stamp(archive)
    if marker.is_file():
        try:
            if json.loads(marker.read_text()) == stamp:
                return target
        except (OSError, json.JSONDecodeError):
            pass
    target.mkdir(parents=True, exist_ok=True)
    marker.unlink(missing_ok=True)
    with tarfile.open(archive) as tar, tqdm(desc=f"extract {archive.name}", unit=" files",
                                            disable=not progress, mininterval=1.0) as bar:
        for member in tar:            # streaming: an .xz archive is read once, front to back
            if _wanted(member) and member.isfile():
                tar.extract(member, target, filter="data")
                bar.update()
    marker.write_text(json.dumps(stamp))
    return target


def _labels(path: Path) -> list[str]:
    return [line.strip() for line in path.read_text().splitlines() if line.strip()]


def bandai_specs(root: Path, source: str) -> list[ClipSpec]:
    """Clips of an extracted Bandai archive; labels from the JSON beside each BVH, looked up in
    cfg/content_label.txt and cfg/style_label.txt (the file name when there is no JSON)."""
    cfg = next(root.glob("*/cfg"), None)
    contents = _labels(cfg / "content_label.txt") if cfg and (cfg / "content_label.txt").is_file() else []
    styles = _labels(cfg / "style_label.txt") if cfg and (cfg / "style_label.txt").is_file() else []
    specs = []
    for bvh in sorted(root.glob("*/data/*.bvh")):
        # dataset-N_<content>_<style>_<take>; content and style use '-' inside, never '_'
        parts = bvh.stem.split("_")
        content, style = (parts[1], parts[2]) if len(parts) >= 4 else (bvh.stem, "")
        meta = bvh.with_suffix(".json")
        if meta.is_file():
            try:
                label = json.loads(meta.read_text())
                content = bare_label(contents[int(label["content"])])
                style = bare_label(styles[int(label["style"])])
            except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
                raise MotionFormatError(meta, f"unreadable label ({exc})") from None
        name = f"{source}/{bvh.stem}"
        specs.append(ClipSpec(name=name, source=source, take=name, path=str(bvh),
                              content=content, style=style))
    return specs


# ------------------------------------------------------------------------------------- DeepMimic

def deepmimic_specs(directory: Path) -> list[ClipSpec]:
    """humanoid3d_<motion>.txt clips; the content label is the file name's motion part."""
    specs = []
    for txt in sorted(Path(directory).glob("*.txt")):
        name = f"deepmimic/{txt.stem}"
        specs.append(ClipSpec(name=name, source="deepmimic", take=name, path=str(txt),
                              content=bare_label(txt.stem)))
    return specs


# ------------------------------------------------------------------------------ HumanML3D / KIT

def _read_list(path: Path) -> list[str]:
    return [line.strip() for line in path.read_text().splitlines() if line.strip()]


def humanml3d_take(clip_id: str) -> str:
    """The take of a HumanML3D/KIT clip id: its mirrored copy 'M012314' belongs to '012314'."""
    return clip_id[1:] if re.fullmatch(r"M\d+", clip_id) else clip_id


def _captions(path: Path) -> dict[tuple[float, float], list[str]]:
    """texts/<id>.txt lines 'caption#tokens#from#to' grouped by (from, to) seconds; (0, 0) is
    the whole clip. Lines without tags count as whole-clip captions."""
    groups: dict[tuple[float, float], list[str]] = {}
    if not path.is_file():
        return groups
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        fields = line.strip().split("#")
        caption = fields[0].strip()
        if not caption:
            continue
        try:
            span = (float(fields[2]), float(fields[3])) if len(fields) >= 4 else (0.0, 0.0)
        except ValueError:
            span = (0.0, 0.0)
        if not all(s == s for s in span):      # NaN tags mean the whole clip too
            span = (0.0, 0.0)
        groups.setdefault(span, []).append(caption)
    return groups


def humanml3d_specs(directory: Path) -> list[ClipSpec]:
    """Clips of a HumanML3D/KIT-ML directory (new_joints/, new_joint_vecs/, texts/, split lists).

    Clip ids come from train/val/test.txt when present (the lists' split is kept as a hint),
    else from new_joints/. A caption with a time span becomes its own sub-clip, as in
    HumanML3D's loaders; it keeps the take of its clip.
    """
    directory = Path(directory)
    joints_dir = directory / "new_joints"
    if not joints_dir.is_dir():
        raise MotionFormatError(directory, "not a HumanML3D/KIT-ML directory (no new_joints/)")
    kit = dataset_skeleton(directory) is KIT21
    source = f"{'kit' if kit else 'humanml3d'}:{directory.resolve().name}"
    listed: dict[str, str] = {}
    for split in SPLITS:
        lst = directory / f"{split}.txt"
        if lst.is_file():
            for clip_id in _read_list(lst):
                listed.setdefault(clip_id, split)
    ids = list(listed) if listed else sorted(p.stem for p in joints_dir.glob("*.npy"))
    specs = []
    for clip_id in ids:
        path = joints_dir / f"{clip_id}.npy"
        if not path.is_file():
            continue                      # HumanML3D's lists name a few clips it never shipped
        vecs = directory / "new_joint_vecs" / f"{clip_id}.npy"
        take = f"{source}/{humanml3d_take(clip_id)}"
        common: dict[str, Any] = dict(source=source, take=take, path=str(path),
                                      listed_split=listed.get(clip_id),
                                      features_path=str(vecs) if vecs.is_file() and not kit else None)
        groups = _captions(directory / "texts" / f"{clip_id}.txt") or {(0.0, 0.0): []}
        for (start, end), captions in sorted(groups.items()):
            whole = start == 0.0 and end == 0.0
            name = f"{source}/{clip_id}" + ("" if whole else f"#{start:g}-{end:g}")
            specs.append(ClipSpec(name=name, texts=tuple(captions),
                                  seconds=None if whole else (start, end), **common))
    return specs


# SMPL-22 joint → KIT-ML joint (HumanML3D's KIT layout); collars and spine2 are interpolated.
KIT_TO_SMPL = {"pelvis": "root", "spine1": "BP", "spine3": "BT", "neck": "BLN", "head": "BUN",
               **{f"{s}_{j}": f"{s}_{k}" for s in "LR" for j, k in
                  (("hip", "hip"), ("knee", "knee"), ("ankle", "ankle"), ("foot", "mtoe"),
                   ("shoulder", "shoulder"), ("elbow", "elbow"), ("wrist", "wrist"))}}
KIT_FPS = 12.5


def kit_to_smpl(joints: np.ndarray, source: str = "KIT-ML clip") -> np.ndarray:
    """(T, 21, 3) KIT-ML joints (any unit, 12.5 fps) → (T', 22, 3) SMPL-22 meters at 20 fps.

    So that the paper's codebook, defined on SMPL-22, can parse KIT-ML motion; the 251-dim KIT
    features are not used (a native KIT dataset would need a KIT codebook).
    """
    from ..formats.common import unit_scale
    from ..formats.retarget import resolve_joint_map, retarget

    _, mapping = resolve_joint_map(list(KIT21.joints), source, KIT_TO_SMPL)
    smpl, _ = retarget(np.asarray(joints, dtype=np.float64), mapping)
    _, scale = unit_scale(None, smpl, source)
    return resample_positions((smpl * scale).astype(np.float32), KIT_FPS, CANONICAL_FPS)


def dataset_skeleton(directory: Path):
    """SMPL22 or KIT21, from the joint count of the folder's first new_joints clip."""
    first = next(iter(sorted((Path(directory) / "new_joints").glob("*.npy"))), None)
    if first is None:
        return SMPL22
    shape = np.load(first, mmap_mode="r", allow_pickle=False).shape
    if len(shape) == 3 and shape[1:] == (KIT21.num_joints, 3):
        return KIT21
    if len(shape) == 3 and shape[1:] == (SMPL22.num_joints, 3):
        return SMPL22
    raise MotionFormatError(first, f"shape {shape} is neither HumanML3D (T, 22, 3) nor KIT-ML "
                                   "(T, 21, 3) joints")


def input_files(bandai: list[Path], deepmimic: Path | None, humanml3d: list[Path]) -> list[Path]:
    """Every file whose size and mtime decide whether a cached build is still valid."""
    files = [Path(a) for a in bandai]
    if deepmimic is not None:
        files += sorted(Path(deepmimic).glob("*.txt"))
    for d in humanml3d:
        d = Path(d)
        files += sorted(p for p in (d / s for s in (f"{x}.txt" for x in SPLITS)) if p.is_file())
        for sub in ("new_joints", "new_joint_vecs", "texts"):
            if (d / sub).is_dir():
                files += sorted((d / sub).iterdir())
    return files


def stat_signature(files: list[Path]) -> list[list]:
    out = []
    for f in files:
        st = os.stat(f)
        out.append([str(Path(f).resolve()), st.st_size, st.st_mtime_ns])
    return out
