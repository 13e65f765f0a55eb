"""Offline fuzzing of every reader: BVH, NPZ, HumanML3D .npy, DeepMimic and .como projects.

    nice .venv/bin/python benchmarks/fuzz_inputs.py [--cases 100000] [--seed 13] [--formats bvh,npz,...]
    .venv/bin/python benchmarks/fuzz_inputs.py --replay npz:4711 --seed 13     # one case again
    .venv/bin/python benchmarks/fuzz_inputs.py --hostile      # full-size bombs: time and peak memory

Each case is a file made from a real seed file by mutation (bytes, text, JSON, arrays, archive
headers) or generated from scratch, then read with ``load_motion`` / ``read_project``. A case
passes when the reader accepts it with finite joints of the right shape, or refuses it with
MotionFormatError naming the file on one line. Anything else fails: another exception, a numpy
warning (how NaN joints start), or a MemoryError. The run is one process whose address space is
capped (``--memory-mb``, default 500), so a case that would take more memory fails as a
MemoryError rather than passing; rejection times are recorded per case.

Case ``k`` of a format is built from ``random.Random(f"{seed}:{format}:{k}")`` alone: any case
replays on its own. The figures go to docs/BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import io
import json
import random
import resource
import sys
import tempfile
import time
import traceback
import warnings
import zipfile
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.common import shared_data  # noqa: E402
from como_core.errors import MotionFormatError  # noqa: E402
from como_core.paths import REFERENCE_SAMPLE  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = REFERENCE_SAMPLE
FORMATS = ("bvh", "npz", "npy", "deepmimic", "como")
SUFFIX = {"bvh": ".bvh", "npz": ".npz", "npy": ".npy", "deepmimic": ".txt", "como": ".como"}

# ---------------------------------------------------------------- the seed files


@dataclass
class Seeds:
    bvh: list[str]                      # the walk sample's lines, cut to 10 frames
    joints: np.ndarray                  # (T, 22, 3) the HumanML3D sample
    npz: dict[str, np.ndarray]          # what save_npz writes for it
    deepmimic: dict                     # a DeepMimic clip cut to 12 frames
    project: dict[str, bytes]           # the members of a saved project
    raw: dict[str, bytes] = field(default_factory=dict)   # each format's seed file as bytes


def load_seeds() -> Seeds:
    from como_core.codebook import codebook_named
    from como_core.editing.plan import JointGoal, RootGoal
    from como_core.formats.npz import save_npz
    from como_core.motion import Motion
    from como_core.posecodes import encode
    from engine.project import save_project
    from engine.state import DocState

    data = shared_data()
    lines = (data / "samples" / "dataset-1_walk_normal_001.bvh").read_text().split("\n")
    m = lines.index("MOTION")
    bvh = lines[:m] + ["MOTION", "Frames: 10", lines[m + 2]] + lines[m + 3:m + 13]
    joints = np.load(SAMPLE)[:60]
    dm = json.loads((data / "deepmimic" / "humanoid3d_walk.txt").read_text())
    dm["Frames"] = dm["Frames"][:12]
    with tempfile.TemporaryDirectory() as tmp:
        cb = codebook_named("trajectory")
        grid = encode(joints, codebook=cb)
        save_npz(Motion(joints=joints, fps=20.0, text="a walk", levels=encode(joints)), Path(tmp) / "s.npz")
        with np.load(Path(tmp) / "s.npz") as z:
            npz = {k: z[k] for k in z.files}
        goals = (JointGoal("R_wrist", "spine3", (2, 8), 0.08, (0.0, 0.0, 0.2)), RootGoal((0, 4), max_speed=0.1))
        save_project(Path(tmp) / "s.como", DocState(source=joints, base_grid=grid, grid=grid, codebook="trajectory",
                                                     text="a walk", keywords=(("left arm", "waves"),),
                                                     goals=goals, parts=("right arm", "trajectory")),
                     ["open", "paint"], [{"instruction": "raise it", "backend": "offline", "status": "applied",
                                          "plan": "p", "changes": ["c"], "error": ""}])
        with zipfile.ZipFile(Path(tmp) / "s.como") as z:
            project = {n: z.read(n) for n in z.namelist()}
        raw = {"npz": (Path(tmp) / "s.npz").read_bytes(), "como": (Path(tmp) / "s.como").read_bytes()}
    buf = io.BytesIO()
    np.save(buf, joints)
    raw.update(bvh="\n".join(bvh).encode(), npy=buf.getvalue(), deepmimic=json.dumps(dm).encode())
    return Seeds(bvh, joints, npz, dm, project, raw)


# ---------------------------------------------------------------- mutations shared by all formats

INTERESTING = [b"\x00", b"\xff", b"\x7f", b"\x80", b"\xff\xff\xff\xff", b"\x00\x00\x00\x80",
               b"\xff\xff\xff\x7f", b"9" * 40, b"nan", b"-1", b"1e309", b"[", b"{", b"\n", b"\r", b"PK"]
NUMBERS = ["0", "-0", "1", "-1", "3", "1e-320", "1e-9", "0.001", "9.99", "10", "1e9", "-1e9", "1e10", "1e30",
           "1e300", "1e309", "-1e309", "nan", "inf", "-inf", "9" * 5000, "1_0", "0x10", "", "-", "1e", "²", "١"]
TOKENS = ["{", "}", "JOINT", "ROOT", "End", "Site", "CHANNELS", "OFFSET", "MOTION", "HIERARCHY", "Frames:",
          "Frame", "Time:", "Xposition", "Zrotation", "Wrotation", "Hips", "x" * 3000, "\t", "\x0b", "\ufeff"]


def mutate_bytes(rng: random.Random, raw: bytes, ops: int | None = None) -> bytes:
    data = bytearray(raw)
    for _ in range(ops or rng.choice([1, 1, 2, 3, 5, 8])):
        at = rng.randrange(len(data) + 1)
        op = rng.random()
        if op < 0.3 and at < len(data):
            data[at] ^= 1 << rng.randrange(8)
        elif op < 0.45 and at < len(data):
            data[at] = rng.randrange(256)
        elif op < 0.6:
            del data[at:at + rng.choice([1, 2, 4, 16, 256])]
        elif op < 0.75:
            data[at:at] = bytes(rng.randrange(256) for _ in range(rng.choice([1, 2, 4, 16])))
        elif op < 0.85:
            data[at:at + 4] = rng.choice(INTERESTING)
        elif op < 0.93 and len(data) > 8:
            a = rng.randrange(len(data))
            data[at:at] = data[a:a + rng.choice([8, 64, 512])]
        else:
            data = data[:at]
    return bytes(data)


def mutate_array(rng: random.Random, a: np.ndarray) -> np.ndarray:
    """An array with its dtype, shape or values changed the way a broken exporter would."""
    a = np.array(a)
    op = rng.randrange(9)
    if op == 0 and a.size:
        flat = a.astype(np.float64).ravel() if a.dtype.kind in "fiub" else None
        if flat is not None:
            flat[rng.randrange(flat.size)] = rng.choice([np.nan, np.inf, -np.inf, 1e30, -1e300, 1e38, 0.0])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return flat.reshape(a.shape).astype(a.dtype if a.dtype.kind == "f" else np.float64)
    if op == 1:
        return a.astype(rng.choice([np.int8, np.uint8, np.int64, np.float16, np.float64, np.complex64, bool, "U4",
                                    "S2", "V8"]))
    if op == 2 and a.ndim:
        return a[:rng.randrange(a.shape[0] + 1)]
    if op == 3:
        return a.reshape(-1) if a.ndim != 1 else a[None]
    if op == 4 and a.ndim >= 2:
        return np.swapaxes(a, 0, -1)
    if op == 5:
        return np.zeros(tuple(rng.choice([0, 1, 2, 3, 21, 22, 70, 74, 263]) for _ in range(rng.randrange(4))),
                        rng.choice([np.float32, np.int16, np.float64]))
    if op == 6 and a.dtype.kind in "iu" and a.size:
        b = a.astype(np.int64).ravel()
        b[rng.randrange(b.size)] = rng.choice([-1, 99, 2**31, -2**40])
        return b.reshape(a.shape).astype(rng.choice([np.int16, np.int64, np.int32]))
    if op == 7:
        return np.array(rng.choice(["", "x" * 100, "{", "[1, 2]", '{"a": ' * 50, "\x00", json.dumps({"k": [1]})]))
    if op == 8 and a.size:
        return np.repeat(a, rng.choice([2, 5]), axis=0) if a.ndim else a
    return a


def npy_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    return buf.getvalue()


def mutate_npy_header(rng: random.Random, raw: bytes) -> bytes:
    """Edit the header's dict text (shape, descr, order) or its length field."""
    end = raw.find(b"\n", 10)
    if end < 0:
        return mutate_bytes(rng, raw)
    header = raw[10:end].decode("latin-1")
    op = rng.randrange(6)
    if op == 0:
        shape = rng.choice(['10**12, ', '-5, ', '0, ', '1e3, ', '9' * 5000 + ', ', '(((, '])
        header = header.replace("'shape': (", f"'shape': ({shape}", 1)
    elif op == 1:
        descr = rng.choice(['|O', '<c16', '>f4', '|V0', '<U9', 'zz', '[(', '<f'])
        header = header.replace("'descr': '", f"'descr': '{descr}'#", 1)
    elif op == 2:
        header = header.replace("False", rng.choice(["True", "1", "None", "'x'"]), 1)
    elif op == 3:
        header = rng.choice(["", "{", "[" * 3000, "{'descr': '<f4'}", header * 2])
    elif op == 4:
        return raw[:8] + rng.choice([b"\xff\xff", b"\x00\x00", b"\x01\x00"]) + raw[10:]
    else:
        return raw[:6] + rng.choice([b"\x02\x00", b"\x03\x00", b"\x09\x09", b"\x00\x00"]) + raw[8:]
    return (raw[:8] + len(header.encode("latin-1") + b"\n").to_bytes(2, "little") + header.encode("latin-1") + b"\n"
            + raw[end + 1:])


def zip_of(members: dict[str, bytes], rng: random.Random) -> bytes:
    buf = io.BytesIO()
    method = rng.choice([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2])
    with zipfile.ZipFile(buf, "w", method) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buf.getvalue()


def mutate_zip_headers(rng: random.Random, raw: bytes) -> bytes:
    """Flags (encryption), methods and stated sizes of members, in the local or central headers."""
    data = bytearray(raw)
    sigs = [(b"PK\x03\x04", 6, 8, 22), (b"PK\x01\x02", 8, 10, 24)]
    sig, flags, method, size = rng.choice(sigs)
    hits, at = [], data.find(sig)
    while at >= 0:
        hits.append(at)
        at = data.find(sig, at + 4)
    if not hits:
        return mutate_bytes(rng, raw)
    at = rng.choice(hits)
    op = rng.randrange(4)
    if op == 0:
        data[at + flags] |= rng.choice([1, 8, 64])
    elif op == 1:
        data[at + method:at + method + 2] = rng.choice([1, 6, 9, 14, 99, 0xFFFF]).to_bytes(2, "little")
    elif op == 2:
        data[at + size:at + size + 4] = rng.choice([0, 7, 2**31, 2**32 - 1]).to_bytes(4, "little")
    else:
        data[at + size - 4:at + size] = rng.randrange(2**32).to_bytes(4, "little")   # compressed size
    return bytes(data)


def mutate_json(rng: random.Random, value, depth: int = 0):
    """A JSON value with one node replaced, removed or retyped."""
    if isinstance(value, dict) and value and rng.random() < 0.8:
        key = rng.choice(list(value))
        out = dict(value)
        if rng.random() < 0.15:
            del out[key]
        else:
            out[key] = mutate_json(rng, value[key], depth + 1)
        return out
    if isinstance(value, list) and value and rng.random() < 0.8:
        out = list(value)
        i = rng.randrange(len(out))
        op = rng.random()
        if op < 0.15:
            del out[i]
        elif op < 0.25:
            out.insert(i, out[i])
        else:
            out[i] = mutate_json(rng, out[i], depth + 1)
        return out
    return rng.choice([None, True, False, 0, -1, 1.5, 1e308, 10**30, "", "x", "nan", [], {}, [[[]]],
                       {"a": None}, [1] * 71, 0.0, 1e-300, -1e300, 10.0, 0.0333, 2**63])


def json_text(rng: random.Random, value) -> bytes:
    text = json.dumps(value, allow_nan=True)
    if rng.random() < 0.1:
        text = text.replace("1.0", rng.choice(["NaN", "Infinity", "1e999", "-Infinity"]), 1)
    if rng.random() < 0.05:
        text = "[" * rng.choice([100, 5000, 100_000]) + text
    return text.encode()


# ---------------------------------------------------------------- one case per format


def case_bvh(rng: random.Random, seeds: Seeds) -> bytes:
    kind = rng.random()
    if kind < 0.15:
        return mutate_bytes(rng, seeds.raw["bvh"])
    if kind < 0.25:
        return generated_bvh(rng)
    lines = list(seeds.bvh)
    motion = lines.index("MOTION")
    for _ in range(rng.choice([1, 1, 2, 3])):
        region = rng.choice([(0, motion), (motion, motion + 3), (motion + 3, len(lines))])
        i = rng.randrange(*region) if region[0] < min(region[1], len(lines)) else 0
        i = min(i, len(lines) - 1)
        op = rng.randrange(7)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            words = lines[i].split(" ")
            words[rng.randrange(len(words))] = rng.choice(TOKENS + NUMBERS)
            lines[i] = " ".join(words)
        elif op == 3 and i >= motion + 3:
            words = lines[i].split()
            for _ in range(rng.choice([1, 3, 20])):
                words[rng.randrange(len(words))] = (rng.choice(NUMBERS[:20]) if rng.random() < 0.5
                                                    else repr(rng.uniform(-1e4, 1e4)))
            lines[i] = " ".join(words)
        elif op == 4:
            lines[motion + 1] = f"Frames: {rng.choice(['0', '1', '9', '10', '11', '999999999999', '-1', 'x', '1.5'])}"
        elif op == 5:
            frame_time = rng.choice(['0', '1e-6', '0.001', '0.0333333', '9.99', '10', '11', 'nan', '1e300', 'x'])
            lines[motion + 2] = f"Frame Time: {frame_time}"
        else:
            j, k = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[j], lines[k] = lines[k], lines[j]
    raw = "\n".join(lines).encode()
    return mutate_bytes(rng, raw, 1) if rng.random() < 0.1 else raw


def generated_bvh(rng: random.Random) -> bytes:
    """A random hierarchy (1 to 40 joints, random channels) with random frames."""
    n = rng.randrange(1, 41)
    out, channels = ["HIERARCHY"], 0
    names = [rng.choice(["Hips", "Spine", "Chest", "Neck", "Head", "LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg",
                         "LeftFoot", "RightFoot", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm",
                         "LeftHand", "RightHand", "J"]) + str(k) * (k > 17) for k in range(n)]
    depth = 0
    for k, name in enumerate(names):
        out.append(f"{'ROOT' if k == 0 else 'JOINT'} {name}")
        out.append("{")
        out.append("OFFSET " + " ".join(f"{rng.uniform(-30, 30):.3f}" for _ in range(3)))
        chans = rng.choice([["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"],
                            ["Zrotation", "Xrotation", "Yrotation"], ["Yrotation"], []])
        out.append(f"CHANNELS {len(chans)} {' '.join(chans)}")
        channels += len(chans)
        depth += 1
        while depth > 1 and rng.random() < 0.4:
            out.append("}")
            depth -= 1
    out += ["}"] * depth
    frames = rng.randrange(1, 20)
    out += ["MOTION", f"Frames: {frames}", f"Frame Time: {rng.choice([0.0333333, 0.008333, 0.1, 1.0])}"]
    out += [" ".join(f"{rng.uniform(-180, 180):.4f}" for _ in range(channels)) for _ in range(frames)]
    return "\n".join(out).encode()


def case_npz(rng: random.Random, seeds: Seeds) -> bytes:
    kind = rng.random()
    if kind < 0.12:
        return mutate_bytes(rng, seeds.raw["npz"])
    if kind < 0.22:
        return mutate_zip_headers(rng, seeds.raw["npz"])
    arrays = dict(seeds.npz)
    for _ in range(rng.choice([1, 1, 2, 3])):
        key = rng.choice(list(arrays) + ["extra"])
        op = rng.random()
        if op < 0.15 and key in arrays:
            del arrays[key]
        elif op < 0.3:
            arrays[key] = np.array(rng.choice([0.001, 1e-300, 0.0, -20.0, 1e6, np.nan, 0.1, 1000.0, 12.5]))
        elif op < 0.4 and key in ("provenance", "text", "skeleton", "source_format"):
            arrays[key] = np.str_(rng.choice(["[" * 10_000, '{"a": 1', "kit21", "smpl22", "null", "[]", "9" * 5000,
                                              json.dumps({"x": [1] * 100})]))
        else:
            arrays[key] = mutate_array(rng, arrays.get(key, seeds.joints))
    members = {f"{k}.npy": npy_bytes(v) for k, v in arrays.items()}
    if rng.random() < 0.15:
        name = rng.choice(list(members) or ["joints.npy"])
        members[name] = mutate_npy_header(rng, members.get(name, npy_bytes(seeds.joints)))
    raw = zip_of(members, rng)
    return mutate_zip_headers(rng, raw) if rng.random() < 0.05 else raw


def case_npy(rng: random.Random, seeds: Seeds) -> bytes:
    kind = rng.random()
    if kind < 0.25:
        return mutate_bytes(rng, seeds.raw["npy"])
    if kind < 0.5:
        return mutate_npy_header(rng, seeds.raw["npy"])
    a = seeds.joints
    if rng.random() < 0.3:
        from como_core.features import joints_to_features

        a = joints_to_features(seeds.joints)
    for _ in range(rng.choice([1, 1, 2])):
        a = mutate_array(rng, a)
    return npy_bytes(a)


def case_deepmimic(rng: random.Random, seeds: Seeds) -> bytes:
    kind = rng.random()
    if kind < 0.2:
        return mutate_bytes(rng, seeds.raw["deepmimic"])
    data = json.loads(json.dumps(seeds.deepmimic))
    if kind < 0.35:      # generated: random frames of the right width
        width = 45
        data["Frames"] = [[rng.choice([0.0333, 0.001, 10.0, rng.uniform(1e-3, 1)])]
                          + [rng.uniform(-3, 3) for _ in range(width - 1)] for _ in range(rng.randrange(1, 30))]
        return json.dumps(data).encode()
    for _ in range(rng.choice([1, 1, 2, 4])):
        data = mutate_json(rng, data)
    return json_text(rng, data)


def case_como(rng: random.Random, seeds: Seeds) -> bytes:
    kind = rng.random()
    if kind < 0.1:
        return mutate_bytes(rng, seeds.raw["como"])
    if kind < 0.2:
        return mutate_zip_headers(rng, seeds.raw["como"])
    members = dict(seeds.project)
    for _ in range(rng.choice([1, 1, 2])):
        op = rng.random()
        if op < 0.45:
            meta = json.loads(members["project.json"])
            for _ in range(rng.choice([1, 1, 2, 3])):
                meta = mutate_json(rng, meta)
            members["project.json"] = json_text(rng, meta)
        elif op < 0.8:
            name = rng.choice(["source.npy", "base_grid.npy", "grid.npy"])
            a = np.load(io.BytesIO(members[name]))
            members[name] = npy_bytes(mutate_array(rng, a))
        elif op < 0.9:
            name = rng.choice(["source.npy", "base_grid.npy", "grid.npy"])
            members[name] = mutate_npy_header(rng, members[name])
        else:
            del members[rng.choice(list(members))]
    return zip_of(members, rng)


CASES = {"bvh": case_bvh, "npz": case_npz, "npy": case_npy, "deepmimic": case_deepmimic, "como": case_como}


# ---------------------------------------------------------------- running cases


@dataclass
class Outcome:
    kind: str                 # accepted | refused | failed
    seconds: float
    detail: str = ""


def read(fmt: str, path: Path):
    from como_core.formats import load_motion
    from engine.project import read_project

    if fmt == "como":
        state, _ = read_project(path)
        return state.source
    return load_motion(path).joints


def run_case(fmt: str, index: int, seed: int, seeds: Seeds, folder: Path) -> Outcome:
    rng = random.Random(f"{seed}:{fmt}:{index}")
    path = folder / f"case{SUFFIX[fmt]}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # casts while making a case are the point
        try:
            raw = CASES[fmt](rng, seeds)
        except Exception:  # noqa: BLE001  (a mutation numpy cannot make, e.g. reloading a broken header)
            raw = mutate_bytes(rng, seeds.raw[fmt])
    path.write_bytes(raw)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            joints = read(fmt, path)
    except MotionFormatError as exc:
        seconds = time.perf_counter() - start
        message = str(exc)
        if not message.startswith(str(path)) or "\n" in message:
            return Outcome("failed", seconds, f"badly formed message: {message[:200]!r}")
        return Outcome("refused", seconds)
    except BaseException as exc:  # noqa: BLE001  (everything else is what the fuzzer looks for)
        if isinstance(exc, KeyboardInterrupt):
            raise
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return Outcome("failed", time.perf_counter() - start,
                       f"{type(exc).__name__} at {Path(tb.filename).name}:{tb.lineno}: {str(exc)[:160]}")
    seconds = time.perf_counter() - start
    j = np.asarray(joints)
    if not (j.dtype == np.float32 and j.ndim == 3 and j.shape[-1] == 3 and len(j) and np.isfinite(j).all()):
        return Outcome("failed", seconds, f"accepted bad joints {j.dtype} {j.shape}")
    return Outcome("accepted", seconds)


def run(cases: int, seed: int, formats: tuple[str, ...], progress: bool = True) -> dict:
    """Run ``cases`` cases split evenly over ``formats``; the summary per format."""
    seeds = load_seeds()
    per = {f: cases // len(formats) + (k < cases % len(formats)) for k, f in enumerate(formats)}
    summary = {}
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in formats:
            counts, failures, slowest, total = Counter(), [], (0.0, -1), 0.0
            start = time.perf_counter()
            for k in range(per[fmt]):
                out = run_case(fmt, k, seed, seeds, Path(tmp))
                counts[out.kind] += 1
                total += out.seconds
                if out.kind == "failed":
                    failures.append((k, out.detail))
                if out.kind == "refused" and out.seconds > slowest[0]:
                    slowest = (out.seconds, k)
                if progress and (k + 1) % 2000 == 0:
                    print(f"  {fmt}: {k + 1}/{per[fmt]} ({dict(counts)})", file=sys.stderr, flush=True)
            summary[fmt] = {"cases": per[fmt], "accepted": counts["accepted"], "refused": counts["refused"],
                            "failed": counts["failed"], "failures": failures[:20],
                            "slowest_refusal_s": round(slowest[0], 4), "slowest_refusal_case": slowest[1],
                            "mean_case_ms": round(1000 * total / max(1, per[fmt]), 3),
                            "wall_s": round(time.perf_counter() - start, 1)}
    summary["peak_rss_mib"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    return summary


def hostile() -> list[str]:
    """The full-size attacks of benchmarks/hostile_files.py, each read in a fresh process under
    the 500 MB address-space cap: what it gave, how long the refusal took, the peak RSS."""
    from benchmarks.hostile_files import HOSTILE, attack, real_project

    lines = ["| attack | file size | result | refusal time | peak RSS (process) |", "|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        project = real_project(Path(tmp) / "seed.como")
        for name, (what, make, reader) in HOSTILE.items():
            folder = Path(tmp) / name
            folder.mkdir()
            path = make(folder, project)
            (out,) = attack(f"{reader}({str(path)!r})")
            result = "accepted (!)" if out.get("accepted") else "refused: " + out["error"].split(": ", 1)[1][:70]
            lines.append(f"| {what} | {path.stat().st_size / 2**20:.2f} MiB | {result} | "
                         f"{out['seconds'] * 1000:.1f} ms | {out['peak_mib']:.0f} MiB |")
            for p in folder.iterdir():
                p.unlink()
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cases", type=int, default=100_000, help="cases in all, split evenly over the formats")
    p.add_argument("--seed", type=int, default=13)
    p.add_argument("--formats", default=",".join(FORMATS))
    p.add_argument("--memory-mb", type=int, default=500, help="address-space cap of this process (0: none)")
    p.add_argument("--replay", metavar="FORMAT:INDEX", help="run one case and show what it gave")
    p.add_argument("--json", help="write the summary here too")
    p.add_argument("--hostile", action="store_true", help="time the full-size attacks (bombs) instead")
    args = p.parse_args()
    if args.hostile:
        print("\n".join(hostile()))
        return 0
    if args.memory_mb:
        cap = args.memory_mb * 2**20
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    if args.replay:
        fmt, index = args.replay.split(":")
        with tempfile.TemporaryDirectory() as tmp:
            out = run_case(fmt, int(index), args.seed, load_seeds(), Path(tmp))
        print(out)
        return 0 if out.kind != "failed" else 1
    formats = tuple(args.formats.split(","))
    summary = run(args.cases, args.seed, formats)
    lines = [f"fuzz_inputs: {args.cases} cases, seed {args.seed}, address space capped at {args.memory_mb} MB",
             "| format | cases | accepted | refused (own error) | failed | slowest refusal | mean per case |",
             "|---|---|---|---|---|---|---|"]
    for fmt in formats:
        s = summary[fmt]
        lines.append(f"| {fmt} | {s['cases']} | {s['accepted']} | {s['refused']} | {s['failed']} | "
                     f"{s['slowest_refusal_s'] * 1000:.0f} ms (case {s['slowest_refusal_case']}) | "
                     f"{s['mean_case_ms']:.1f} ms |")
    lines.append(f"peak RSS {summary['peak_rss_mib']} MiB")
    print("\n".join(lines))
    for fmt in formats:
        for k, detail in summary[fmt]["failures"]:
            print(f"FAILED {fmt}:{k}: {detail}")
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1) + "\n")
    return 0 if all(summary[f]["failed"] == 0 for f in formats) else 1


if __name__ == "__main__":
    sys.exit(main())
