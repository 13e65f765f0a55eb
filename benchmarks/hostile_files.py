"""Hostile files made on demand (decompression bombs, lying headers, damaged archives), and a
runner that reads them in a process whose address space is capped.

Shared by tests/test_hostile_inputs.py (one test per class) and benchmarks/fuzz_inputs.py
(``--hostile``: the time and peak memory of each refusal). Bombs are honest: a member's stated
size is what it really inflates to, so only a reader that checks sizes before reading passes.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

from como_core.limits import MAX_ARCHIVE_BYTES, MAX_BVH_BYTES, MAX_JSON_BYTES, MAX_MEMBER_BYTES, MiB
from como_core.paths import REFERENCE_SAMPLE

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = REFERENCE_SAMPLE
NUMPY_CAP = 500 * MiB        # readers that import numpy and scipy only (about 215 MB mapped at start)


ATTACK = """
import json, resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, ({cap}, {cap}))
sys.path.insert(0, {root!r})
from como_core.errors import MotionFormatError
from como_core.formats import load_motion
from engine.project import read_project
for call in {calls!r}:
    start = time.perf_counter()
    try:
        eval(call)
        out = {{"accepted": True}}
    except MotionFormatError as exc:
        out = {{"error": str(exc), "source": exc.source}}
    out["seconds"] = time.perf_counter() - start
    # VmHWM, not ru_maxrss: Linux carries the parent's peak over fork and exec into ru_maxrss
    hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")]
    out["peak_mib"] = (int(hwm[0].split()[1]) / 1024 if hwm
                       else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    print(json.dumps(out), flush=True)
"""


def attack(*calls: str, cap: int = NUMPY_CAP) -> list[dict]:
    """Run each call (a Python expression, e.g. load_motion('x.npz')) in one process limited to
    ``cap`` bytes of address space; what each gave (a MemoryError or any other crash fails here).
    ``peak_mib`` is the process's peak so far, so it bounds every call before it too."""
    code = ATTACK.format(cap=cap, root=str(ROOT), calls=list(calls))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    outs = [json.loads(line) for line in result.stdout.strip().splitlines()]
    assert len(outs) == len(calls), result.stdout
    return outs


def npy_header(shape: tuple, descr: str = "<f4", version: tuple = (1, 0)) -> bytes:
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": False, "shape": shape}
    writer = np.lib.format.write_array_header_1_0 if version == (1, 0) else np.lib.format.write_array_header_2_0
    writer(buf, header)
    return buf.getvalue()


def deflated_zeros(z: zipfile.ZipFile, name: str, header: bytes, size: int) -> None:
    """A member of ``size`` bytes: the header, then zeros, streamed (never held in memory)."""
    chunk = bytes(16 * MiB)
    with z.open(name, "w", force_zip64=True) as fh:
        fh.write(header)
        left = size - len(header)
        while left > 0:
            fh.write(chunk[:min(left, len(chunk))])
            left -= len(chunk)


def bomb_archive(path: Path, members: dict[str, int]) -> Path:
    """An archive whose members (name → bytes) are float32 arrays of zeros, deflated."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, size in members.items():
            header = npy_header(((size - 128) // 264, 22, 3))
            deflated_zeros(z, name, header, len(header) + (size - 128) // 264 * 264)
    return path


def real_project(path: Path) -> Path:
    """A valid project of the bundled sample, written by the project writer."""
    from como_core.codebook import codebook_named
    from como_core.posecodes import encode
    from engine.project import save_project
    from engine.state import DocState

    joints = np.load(SAMPLE)
    grid = encode(joints, codebook=codebook_named("trajectory"))
    save_project(path, DocState(source=joints, base_grid=grid, grid=grid, codebook="trajectory", text="walk"))
    return path


def rewrite_project(src: Path, dst: Path, meta=None, arrays: dict | None = None, raw: dict | None = None) -> Path:
    """``src`` with project.json changed by ``meta(dict)``, arrays replaced, or members as raw bytes."""
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    if meta is not None:
        m = json.loads(members["project.json"])
        meta(m)
        members["project.json"] = json.dumps(m).encode()
    for name, array in (arrays or {}).items():
        buf = io.BytesIO()
        np.save(buf, array)
        members[f"{name}.npy"] = buf.getvalue()
    members.update(raw or {})
    with zipfile.ZipFile(dst, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return dst


def _central_entry(raw: bytes, name: str) -> int:
    """Offset of the central-directory entry naming ``name``."""
    at = raw.find(b"PK\x01\x02")
    while at >= 0:
        n = int.from_bytes(raw[at + 28:at + 30], "little")
        if raw[at + 46:at + 46 + n] == name.encode():
            return at
        at = raw.find(b"PK\x01\x02", at + 4)
    raise AssertionError(f"no central entry for {name}")


def patch_member(path: Path, name: str, flag_bits: int = 0, method: int | None = None,
                 stated_size: int | None = None) -> Path:
    """Set a member's flag bits or compression method (in both of its headers), or the
    uncompressed size its central-directory entry states."""
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        local = z.getinfo(name).header_offset
    central = _central_entry(raw, name)
    for offset, flags_at, method_at in ((local, 6, 8), (central, 8, 10)):
        raw[offset + flags_at] |= flag_bits
        if method is not None:
            raw[offset + method_at:offset + method_at + 2] = method.to_bytes(2, "little")
    if stated_size is not None:
        raw[central + 24:central + 28] = stated_size.to_bytes(4, "little")
    path.write_bytes(bytes(raw))
    return path


def project_with(project: Path, path: Path, name: str, header: bytes, size: int) -> Path:
    """``project`` with member ``name`` replaced by ``header`` and zeros, ``size`` bytes in all."""
    with zipfile.ZipFile(project) as p, zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as out:
        for member in p.namelist():
            if member != name:
                out.writestr(member, p.read(member))
        deflated_zeros(out, name, header, size)
    return path




def _bvh_over_cap(folder: Path, project: Path) -> Path:
    path = folder / "huge.bvh"
    with open(path, "wb") as fh:              # sparse: the size is real, the disk blocks are not
        fh.write(b"HIERARCHY\n")
        fh.truncate(MAX_BVH_BYTES + MiB)
    return path


def _bvh_bad_last_line(folder: Path, project: Path) -> Path:
    """The walk sample's frames repeated to just under the size cap, the last line one value too many:
    the worst case for a refusal (every line is read before the bad one)."""
    from benchmarks.common import default_walk_path

    lines = default_walk_path().read_text().split("\n")
    m = lines.index("MOTION")
    frames = [line for line in lines[m + 3:] if line.strip()]
    body = frames * ((MAX_BVH_BYTES - MiB) // sum(len(f) + 1 for f in frames))
    body[-1] += " 0"
    path = folder / "bad_last_line.bvh"
    path.write_text("\n".join(lines[:m + 1] + [f"Frames: {len(body)}", lines[m + 2]] + body) + "\n")
    return path


def _fps(value: float):
    def make(folder: Path, project: Path) -> Path:
        np.savez(folder / "fps.npz", joints=np.load(SAMPLE), fps=np.float64(value))
        return folder / "fps.npz"
    return make


def _long_grid(folder: Path, project: Path) -> Path:
    with zipfile.ZipFile(project) as z:
        width = np.load(io.BytesIO(z.read("grid.npy"))).shape[1]
    return rewrite_project(project, folder / "grid.como", arrays={"grid": np.zeros((100_000, width), np.int16)})


def _nested(folder: Path, project: Path) -> Path:
    return rewrite_project(project, folder / "nested.como", raw={"project.json": b"[" * 100_000})


def _source_bomb(folder: Path, project: Path) -> Path:
    frames = (MAX_MEMBER_BYTES + 64 * MiB) // 264
    header = npy_header((frames, 22, 3))
    return project_with(project, folder / "source.como", "source.npy", header, len(header) + frames * 264)


# name → (what it is, make(folder, project) → path, reader): the classes of issue 13 at full size
HOSTILE = {
    "npz-member-bomb": ("NPZ member inflating to 384 MiB", lambda f, p: bomb_archive(
        f / "bomb.npz", {"joints.npy": MAX_MEMBER_BYTES + 64 * MiB}), "load_motion"),
    "npz-total-bomb": ("NPZ, two members of 319 MiB", lambda f, p: bomb_archive(
        f / "bombs.npz",
        {f"m{k}.npy": MAX_MEMBER_BYTES - MiB for k in range(MAX_ARCHIVE_BYTES // (MAX_MEMBER_BYTES - MiB) + 1)}),
        "load_motion"),
    "npz-lying-size": ("NPZ member stating 4 KiB, inflating to 200 MiB", lambda f, p: patch_member(
        bomb_archive(f / "liar.npz", {"joints.npy": 200 * MiB}), "joints.npy", stated_size=4096), "load_motion"),
    "como-source-bomb": (".como source.npy inflating to 384 MiB", _source_bomb, "read_project"),
    "como-json-bomb": (".como project.json inflating to 65 MiB", lambda f, p: project_with(
        p, f / "json.como", "project.json", b'{"format": "como-project", "pad": "', MAX_JSON_BYTES + MiB),
        "read_project"),
    "npz-fps-1e-300": ("NPZ with fps 1e-300", _fps(1e-300), "load_motion"),
    "npz-fps-0.001": ("NPZ with fps 0.001", _fps(0.001), "load_motion"),
    "como-100k-grid": (".como, 100,000-step grid on a 170-frame clip", _long_grid, "read_project"),
    "bvh-over-cap": ("BVH over the size cap (sparse)", _bvh_over_cap, "load_motion"),
    "bvh-bad-last-line": ("BVH just under the cap, its last line one value long", _bvh_bad_last_line, "load_motion"),
    "como-nested-json": (".como, project.json nested 100,000 deep", _nested, "read_project"),
}
