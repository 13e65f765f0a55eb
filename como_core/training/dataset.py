"""The training dataset: import every clip once, keep a compact cache, serve training windows.

``build_dataset`` imports the Bandai archives (extracted once into a cache folder), the DeepMimic
clips and any HumanML3D/KIT-layout directory, and writes, per split, the concatenated arrays of
all its clips plus an index:

    <out>/manifest.json        what was built from what (input sizes/mtimes), counts, timings
    <out>/<split>.safetensors  features (N, 263) f32, joints (N, 22, 3) f32, levels (S, 70) i8,
                               clip_frame_start / clip_frames / clip_step_start / clip_steps (C,)
    <out>/<split>.json         one record per clip: name, source, take, labels, texts, keywords
    <out>/Mean.npy, Std.npy    of the training features (and their mirror images), HumanML3D-style
                               (of all clips when a set has no training clip)

A clip is brought to one body (features.uniform_skeleton onto HumanML3D's bone lengths; HumanML3D
clips already have it; KIT-ML clips are first mapped onto SMPL-22 by joint names and resampled to
20 fps, see sources.kit_to_smpl), placed canonically, cut to L = (T - 1) // 4 whole code steps, and stored
as 4L feature rows, 4L joint frames and L level rows, so that step i covers rows 4i..4i+3. The
joints are those the features decode to (floor at the lowest joint, as in HumanML3D): the frame
decoded motion is compared with, and the grid is parsed from them.

**Splits, by take.** A take is one recording: a Bandai or DeepMimic file, or a HumanML3D clip id
with its mirrored "M" copy and its segment sub-clips. Its split is
``sha1(take) mod 100``: 0-79 train, 80-84 val, 85-99 test (about 80/5/15 of the takes). For a
HumanML3D/KIT directory with train/val/test.txt the lists decide instead (the benchmark's split),
by the list that names the take's own id; so a take still never lands in two splits.

**Texts.** Labelled clips get template paraphrases of their content and style (texts.py; test
clips use templates no training clip sees); HumanML3D clips keep their captions. **Keywords**:
captions.keywords of the clip's own code grid per body part, plus the style's mood.

The build is skipped when the manifest records the same inputs (path, size, mtime) and options.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import paths
from ..atomic import atomic_path, write_text_atomic
from ..canonical import canonicalize
from ..captions import keywords
from ..dataset_cache import (  # noqa: F401  (the readers, re-exported: the cache's one home)
    SPLITS,
    DatasetSplit,
    default_data_dir,
    extended_levels,
    load_split,
    load_stats,
    read_manifest,
    with_codebook,
)
from ..errors import MotionFormatError
from ..features import (
    feature_blocks,
    features_to_joints,
    joints_to_features,
    reference_bone_lengths,
    uniform_skeleton,
)
from ..mirroring import mirror_features
from ..posecodes import STEP, encode
from ..skeleton import KIT21, SMPL22
from ..units import CANONICAL_FPS
from .sources import (
    KIT_FPS,
    ClipSpec,
    archive_source_name,
    bandai_specs,
    deepmimic_specs,
    extract_archive,
    humanml3d_specs,
    input_files,
    kit_to_smpl,
    stat_signature,
)
from .texts import clip_texts, mood

BUILD_VERSION = 1            # bump when the cache layout or its contents change
MIN_STEPS = 2                # shorter clips (under 0.4 s) are left out
SPLIT_CUTS = (80, 85)        # sha1(take) mod 100: below 80 train, below 85 val, else test
HUMANML3D_FPS = 20.0


def split_of_take(take: str) -> str:
    """The split a take lands in by hashing (see the module docstring)."""
    bucket = int.from_bytes(hashlib.sha1(take.encode()).digest()[:4], "big") % 100
    return "train" if bucket < SPLIT_CUTS[0] else "val" if bucket < SPLIT_CUTS[1] else "test"


def assign_splits(specs: list[ClipSpec]) -> dict[str, str]:
    """Take -> split. Listed HumanML3D takes follow the list naming the take's own id (else the
    first list naming one of its clips); all others are hashed."""
    listed: dict[str, str] = {}
    for s in specs:
        if s.listed_split is None:
            continue
        clip_id = s.name.rsplit("/", 1)[-1].split("#")[0]
        if clip_id == s.take.rsplit("/", 1)[-1]:
            listed[s.take] = s.listed_split          # the take's own id decides
        else:
            listed.setdefault(s.take, s.listed_split)
    return {s.take: listed.get(s.take) or split_of_take(s.take) for s in specs}


# ---------------------------------------------------------------------------------- one clip

@dataclass
class ClipData:
    record: dict                       # everything but the arrays (goes to <split>.json)
    joints: np.ndarray                 # (4L, 22, 3) float32
    features: np.ndarray               # (4L, 263) float32
    levels: np.ndarray                 # (L, 70) int8


def _load_joints(spec: ClipSpec, bones: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 22, 3) joints on the common body and (T', 263) features, T' in {T, T - 1}."""
    if spec.source.startswith(("humanml3d:", "kit:")):
        joints = np.load(spec.path, allow_pickle=False).astype(np.float32)
        kit = spec.source.startswith("kit:")
        want = KIT21 if kit else SMPL22
        if joints.ndim != 3 or joints.shape[1:] != (want.num_joints, 3):
            raise MotionFormatError(spec.path, f"expected {want.name} joints (T, {want.num_joints}, 3), "
                                               f"got shape {joints.shape}")
        features = (np.load(spec.features_path, allow_pickle=False).astype(np.float32)
                    if spec.features_path else None)
        if spec.seconds is not None:
            fps = KIT_FPS if kit else HUMANML3D_FPS
            a, b = (int(round(s * fps)) for s in spec.seconds)
            joints = joints[a:b]
            features = features[a:b] if features is not None else None
        if kit:   # onto SMPL-22 at 20 fps, then the same body as every other clip
            joints = canonicalize(uniform_skeleton(kit_to_smpl(joints, spec.path), bones))
        if features is None or len(features) < 1:
            features = _features(joints)
        return joints, features
    from ..formats import load_motion

    motion = load_motion(spec.path)                                 # canonical, 20 fps
    joints = canonicalize(uniform_skeleton(motion.joints, bones))   # one body for all clips
    return joints, _features(joints)


def _features(joints: np.ndarray) -> np.ndarray:
    return joints_to_features(joints) if len(joints) >= 2 else np.zeros((0, 263), np.float32)


def import_clip(spec: ClipSpec, split: str, bones: np.ndarray) -> ClipData | str:
    """One clip → its arrays and record, or the reason it is left out."""
    try:
        joints, features = _load_joints(spec, bones)
    except (MotionFormatError, ValueError, OSError) as exc:
        return f"unreadable: {exc}"
    steps = min(len(features), len(joints)) // STEP
    if steps < MIN_STEPS:
        return f"too short ({len(joints)} frames)"
    if not (np.isfinite(features).all() and np.isfinite(joints).all()):
        return "non-finite values"
    features = features[:STEP * steps]
    # The joints the features decode to: HumanML3D's placement (floor at the lowest joint, frame 0
    # at the origin facing +Z), which is what decoded motion is compared with and re-parsed in.
    joints = features_to_joints(features)                            # (4L, 22, 3)
    levels = encode(joints)                                          # (L, 70)
    kw = keywords(levels)
    kw["mood"] = mood(spec.style)
    texts = list(spec.texts) or clip_texts(spec.content, spec.style or None, spec.name,
                                           test=split == "test")
    record = {"name": spec.name, "source": spec.source, "take": spec.take, "split": split,
              "path": spec.path, "content": spec.content, "style": spec.style,
              "texts": texts, "keywords": kw, "frames": int(len(joints)), "steps": int(steps)}
    return ClipData(record, joints.astype(np.float32), features.astype(np.float32),
                    levels.astype(np.int8))


def _import_job(job):
    return import_clip(*job)


# ---------------------------------------------------------------------------------- the build

def mean_std(features: np.ndarray, skeleton=SMPL22) -> tuple[np.ndarray, np.ndarray]:
    """HumanML3D's normalization statistics over features and their mirror images: per-feature
    mean; per-block std (each block's average std, the root split into its angular velocity,
    XZ velocity and height), so that the loss weighs blocks, not single numbers."""
    both = np.concatenate([features, mirror_features(features, skeleton)]).astype(np.float64)
    mean, std = both.mean(0), both.std(0)
    b = feature_blocks(skeleton)
    for sl in (slice(0, 1), slice(1, 3), slice(3, 4), b.positions, b.rotations, b.velocities,
               b.contacts):
        std[sl] = std[sl].mean()
    return mean.astype(np.float32), std.astype(np.float32)


def _write_split(out: Path, split: str, clips: list[ClipData]) -> dict:
    from safetensors.numpy import save_file

    frames = np.array([c.features.shape[0] for c in clips], dtype=np.int64)
    steps = np.array([c.levels.shape[0] for c in clips], dtype=np.int64)
    frame_start = np.concatenate([[0], np.cumsum(frames)[:-1]]).astype(np.int64)
    step_start = np.concatenate([[0], np.cumsum(steps)[:-1]]).astype(np.int64)
    empty = lambda *shape: np.zeros(shape, np.float32)   # noqa: E731  (a split may be empty)
    tensors = {
        "features": np.concatenate([c.features for c in clips]) if clips else empty(0, 263),
        "joints": np.concatenate([c.joints for c in clips]) if clips else empty(0, 22, 3),
        "levels": np.concatenate([c.levels for c in clips]) if clips else np.zeros((0, 70), np.int8),
        "clip_frame_start": frame_start, "clip_frames": frames,
        "clip_step_start": step_start, "clip_steps": steps,
    }
    with atomic_path(out / f"{split}.safetensors") as tmp:
        save_file({k: np.ascontiguousarray(v) for k, v in tensors.items()}, tmp)
    write_text_atomic(out / f"{split}.json", json.dumps([c.record for c in clips], indent=0))
    by_source: dict[str, dict] = {}
    for c in clips:
        s = by_source.setdefault(c.record["source"], {"clips": 0, "frames": 0})
        s["clips"] += 1
        s["frames"] += c.record["frames"]
    return {"clips": len(clips), "takes": len({c.record["take"] for c in clips}),
            "frames": int(frames.sum()), "steps": int(steps.sum()),
            "seconds": round(float(frames.sum()) / CANONICAL_FPS, 1), "by_source": by_source}


@dataclass
class BuildInputs:
    bandai: list[Path] = field(default_factory=list)     # Bandai .tar.xz archives
    deepmimic: Path | None = None                        # folder of humanoid3d_*.txt
    humanml3d: list[Path] = field(default_factory=list)  # HumanML3D/KIT-layout folders
    cache_dir: Path | None = None                        # where archives are extracted

    @classmethod
    def shared_defaults(cls, shared: Path | None = None) -> BuildInputs:
        """The Bandai archives and DeepMimic clips of the shared data folder."""
        shared = paths.shared_data(shared)
        if shared is None:
            return cls()
        dm = shared / "deepmimic"
        return cls(bandai=sorted((shared / "bandai").glob("*.tar.xz")),
                   deepmimic=dm if dm.is_dir() else None)


def _signature(inputs: BuildInputs) -> dict:
    files = input_files(inputs.bandai, inputs.deepmimic, inputs.humanml3d)
    return {"version": BUILD_VERSION, "min_steps": MIN_STEPS, "split_cuts": list(SPLIT_CUTS),
            "bandai": [str(Path(a).resolve()) for a in inputs.bandai],
            "deepmimic": str(Path(inputs.deepmimic).resolve()) if inputs.deepmimic else None,
            "humanml3d": [str(Path(d).resolve()) for d in inputs.humanml3d],
            "files": stat_signature(files)}


def _cache_is_current(out: Path, signature: dict) -> dict | None:
    try:
        manifest = read_manifest(out)
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    needed = [f"{s}.{ext}" for s in SPLITS for ext in ("safetensors", "json")] + ["Mean.npy", "Std.npy"]
    if manifest.get("signature") != signature or not all((out / n).is_file() for n in needed):
        return None
    return manifest


def build_dataset(out_dir: str | Path, inputs: BuildInputs, force: bool = False,
                  workers: int = 1, progress: bool = True, log=print) -> dict:
    """Build (or reuse) the dataset cache in out_dir; returns the manifest, with "reused"."""
    from tqdm import tqdm

    out = Path(out_dir)
    signature = _signature(inputs)
    current = None if force else _cache_is_current(out, signature)
    if current is not None:
        return {**current, "reused": True}
    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    (out / "manifest.json").unlink(missing_ok=True)     # an interrupted build is never "current"

    specs: list[ClipSpec] = []
    cache = Path(inputs.cache_dir or paths.cache_dir() / "bandai")
    for archive in inputs.bandai:
        root = extract_archive(Path(archive), cache, progress)
        specs += bandai_specs(root, archive_source_name(Path(archive)))
    if inputs.deepmimic is not None:
        specs += deepmimic_specs(Path(inputs.deepmimic))
    for d in inputs.humanml3d:
        specs += humanml3d_specs(Path(d))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise ValueError(f"two inputs give the clip {dup!r} (the same folder twice?)")
    listed = time.perf_counter()

    splits = assign_splits(specs)
    bones = reference_bone_lengths()
    jobs = [(s, splits[s.take], bones) for s in specs]
    results: list[ClipData | str] = []
    bar = tqdm(total=len(jobs), desc="import clips", unit=" clips", disable=not progress,
               mininterval=0.5)
    if workers > 1 and len(jobs) > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(workers) as pool:
            for r in pool.imap(_import_job, jobs, chunksize=8):
                results.append(r)
                bar.update()
    else:
        for job in jobs:
            results.append(_import_job(job))
            bar.update()
    bar.close()
    imported = time.perf_counter()

    skipped = [{"name": s.name, "reason": r} for s, r in zip(specs, results) if isinstance(r, str)]
    by_split = {k: [r for r in results if isinstance(r, ClipData) and r.record["split"] == k]
                for k in SPLITS}
    stats = {k: _write_split(out, k, clips) for k, clips in by_split.items()}
    # a set without training clips (an evaluation-only folder) still gets statistics: of all clips
    stats_from = "train" if by_split["train"] else "all"
    stats_clips = by_split["train"] or [c for clips in by_split.values() for c in clips]
    if not stats_clips:
        raise ValueError("no clips: the inputs are empty or every clip was left out "
                         f"({skipped[0]['name']}: {skipped[0]['reason']})" if skipped else
                         "no clips: the inputs are empty")
    mean, std = mean_std(np.concatenate([c.features for c in stats_clips]))
    for name, arr in (("Mean.npy", mean), ("Std.npy", std)):
        with atomic_path(out / name) as tmp, open(tmp, "wb") as fh:
            np.save(fh, arr)
    seconds = time.perf_counter() - start
    manifest = {
        "signature": signature, "built_at": time.strftime("%Y-%m-%d %H:%M:%S"),
        "build_seconds": round(seconds, 2),
        "phase_seconds": {"list_and_extract": round(listed - start, 2),
                          "import": round(imported - listed, 2),
                          "write": round(seconds - (imported - start), 2)},
        "workers": workers, "splits": stats, "skipped": skipped, "stats_from": stats_from,
        "split_rule": "sha1(take) mod 100: <80 train, <85 val, else test; HumanML3D lists win",
    }
    write_text_atomic(out / "manifest.json", json.dumps(manifest, indent=1))
    for line in ([f"left out {len(skipped)} clips"] if skipped else []):
        log(line)
    return {**manifest, "reused": False}


def describe(manifest: dict) -> list[str]:
    """Lines for the CLI: clips / takes / frames per split and source, build time."""
    lines = []
    for split, s in manifest["splits"].items():
        lines.append(f"{split:<5} {s['clips']:>5} clips {s['takes']:>5} takes {s['frames']:>8} "
                     f"frames ({s['seconds'] / 60:.1f} min) {s['steps']:>7} code steps")
        for source, t in sorted(s["by_source"].items()):
            lines.append(f"        {source:<22} {t['clips']:>5} clips {t['frames']:>8} frames")
    verb = "reused (inputs unchanged; built" if manifest.get("reused") else "built"
    lines.append(f"{verb} in {manifest['build_seconds']:.1f} s"
                 + (")" if manifest.get("reused") else f" {manifest['phase_seconds']}")
                 + (f"; left out {len(manifest['skipped'])} clips" if manifest["skipped"] else ""))
    return lines

