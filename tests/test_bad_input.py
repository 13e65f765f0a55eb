"""Bad input of every kind gives the one documented error, MotionFormatError, naming the file and
(for text formats) the line; never a traceback, NaN joints, or a huge allocation.

Each bad file is a real sample with its text edited, written to tmp_path. Warnings are errors
here: a RuntimeWarning on the way is how a silent NaN starts.
"""

from __future__ import annotations

import gzip
import io
import json
import pickle
import re
import subprocess
import sys
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from app.cli import main as como
from como_core.errors import MotionFormatError
from como_core.formats import load_motion, save_motion
from como_core.formats.bvh import MAX_JOINTS, bvh_positions, dump_bvh, load_bvh, parse_bvh, read_bvh
from como_core.formats.common import UNIT_SCALES, guess_units
from como_core.formats.npz import load_npz
from como_core.skeleton import SMPL22

from support import WAIT_S

pytestmark = pytest.mark.filterwarnings("error")
ROOT = Path(__file__).resolve().parents[1]
WALK_JOINTS, WALK_CHANNELS = 22, 132    # the walk sample: 22 joints of 6 channels


# ---------------------------------------------------------------- helpers


@pytest.fixture(scope="module")
def walk(bandai_samples) -> Path:
    return next(p for p in bandai_samples if "walk" in p.name)


@pytest.fixture(scope="module")
def walk_lines(walk) -> list[str]:
    """The walk sample as lines (line k of the file is walk_lines[k - 1])."""
    return walk.read_text().split("\n")


def line_of(lines: list[str], text: str, start: int = 1) -> int:
    """1-based number of the first line at or after ``start`` whose stripped text is ``text``."""
    return next(n for n, line in enumerate(lines[start - 1:], start) if line.strip() == text)


def motion_at(lines: list[str]) -> int:
    return line_of(lines, "MOTION")


def write(folder: Path, name: str, content: str | bytes | list[str]) -> Path:
    path = folder / name
    if isinstance(content, list):
        content = "\n".join(content)
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


def fails(path: Path, problem: str, line: int | None = None, load=load_motion, **options) -> MotionFormatError:
    """Loading ``path`` raises MotionFormatError naming the file, ``line`` and ``problem`` (a regex)."""
    with pytest.raises(MotionFormatError) as info:
        load(path, **options)
    err = info.value
    assert str(err).startswith(str(path)), str(err)
    assert re.search(problem, err.problem, re.IGNORECASE), str(err)
    if line is not None:
        assert err.line == line, str(err)
        assert str(err).startswith(f"{path}, line {line}: ")
    assert "\n" not in str(err) and len(str(err)) < 1000 + len(str(path))
    return err


def edit(lines: list[str], number: int, old: str, new: str) -> list[str]:
    """A copy with the first ``old`` on line ``number`` (1-based) replaced by ``new``."""
    assert old in lines[number - 1], (number, lines[number - 1])
    out = list(lines)
    out[number - 1] = out[number - 1].replace(old, new, 1)
    return out


# ---------------------------------------------------------------- BVH: structure


def test_truncated_mid_hierarchy(tmp_path, walk_lines):
    cut = line_of(walk_lines, "JOINT UpperArm_R")
    fails(write(tmp_path, "cut.bvh", walk_lines[:cut]), r"file ends inside the hierarchy.*'\{'", cut)
    # cut inside a line: 'OFFSET 12.99' without Y and Z
    offset = cut - 2
    partial = walk_lines[:offset - 1] + [walk_lines[offset - 1][:-20]]
    fails(write(tmp_path, "cut2.bvh", partial), "file ends inside the hierarchy.*OFFSET", offset)


def test_truncated_mid_motion(tmp_path, walk_lines):
    first = motion_at(walk_lines) + 3
    kept = walk_lines[:first + 9]           # 10 of 195 frames
    fails(write(tmp_path, "cut.bvh", kept), "truncated: Frames says 195, the file has 10", first + 9)
    # cut at a byte in the middle of the 11th frame line: the count is what is wrong first
    text = "\n".join(kept) + "\n" + walk_lines[first + 9][:100]
    fails(write(tmp_path, "cut2.bvh", text), "truncated: Frames says 195, the file has 11", first + 10)
    # ... and with Frames corrected, the half line
    lines = edit(text.split("\n"), first - 2, "195", "11")
    fails(write(tmp_path, "cut3.bvh", lines), rf"expected {WALK_CHANNELS} values .* found \d+", first + 10)


def test_wrong_value_count_on_a_frame_line(tmp_path, walk_lines):
    number = motion_at(walk_lines) + 3 + 42
    values = walk_lines[number - 1].split()
    assert len(values) == WALK_CHANNELS
    short = list(walk_lines)
    short[number - 1] = " ".join(values[:-1])
    fails(write(tmp_path, "short.bvh", short), f"expected {WALK_CHANNELS} values.*found {WALK_CHANNELS - 1}", number)
    long = list(walk_lines)
    long[number - 1] = " ".join(values + ["0"])
    fails(write(tmp_path, "long.bvh", long), f"expected {WALK_CHANNELS} values.*found {WALK_CHANNELS + 1}", number)


@pytest.mark.parametrize("count, problem", [
    ("7", "unknown channel 'JOINT'"),        # the 7th name would be the next line's keyword
    ("5", "unexpected 'Yrotation'"),          # one name left over
    ("x", "CHANNELS count must be 0 to 9, found 'x'"),
    ("-3", "CHANNELS count must be 0 to 9, found '-3'"),
    ("10", "CHANNELS count must be 0 to 9"),
    ("²", "CHANNELS count must be 0 to 9"),   # isdigit() but not int()
    ("9" * 5000, "CHANNELS count must be 0 to 9"),  # more digits than int() takes
])
def test_bad_channel_count(tmp_path, walk_lines, count, problem):
    number = line_of(walk_lines, "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                     start=line_of(walk_lines, "JOINT Spine"))
    lines = edit(walk_lines, number, "CHANNELS 6", f"CHANNELS {count}")
    fails(write(tmp_path, "count.bvh", lines), re.escape(problem), number)


@pytest.mark.parametrize("old, new, problem", [
    ("Zrotation", "Wrotation", "unknown channel 'Wrotation'"),
    ("Zrotation", "Zscale", "unknown channel 'Zscale'"),
    ("Zrotation", "Yrotation", "a channel is repeated"),
])
def test_bad_channel_names(tmp_path, walk_lines, old, new, problem):
    number = line_of(walk_lines, "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                     start=line_of(walk_lines, "JOINT Neck"))
    fails(write(tmp_path, "names.bvh", edit(walk_lines, number, old, new)), problem, number)


def test_duplicate_joint_names(tmp_path, walk_lines):
    spine, neck = line_of(walk_lines, "JOINT Spine"), line_of(walk_lines, "JOINT Neck")
    lines = edit(walk_lines, neck, "Neck", "Spine")
    fails(write(tmp_path, "dup.bvh", lines), f"duplicate joint name 'Spine' \\(first on line {spine}\\)", neck)


def test_joint_without_a_name(tmp_path, walk_lines):
    neck = line_of(walk_lines, "JOINT Neck")
    lines = list(walk_lines)
    lines[neck - 1:neck + 1] = ["JOINT {"]   # the '{' moves up, the name is gone
    fails(write(tmp_path, "noname.bvh", lines), "a JOINT without a name", neck)


def test_missing_motion(tmp_path, walk_lines):
    motion = motion_at(walk_lines)
    fails(write(tmp_path, "none.bvh", walk_lines[:motion - 1]), "no MOTION section")
    without_keyword = walk_lines[:motion - 1] + walk_lines[motion:]
    fails(write(tmp_path, "nokw.bvh", without_keyword), "unexpected 'Frames:' after the hierarchy", motion)


def test_unbalanced_braces(tmp_path, walk_lines):
    motion = motion_at(walk_lines)
    closing = motion - 1
    assert walk_lines[closing - 1] == "}"
    fewer = walk_lines[:closing - 1] + walk_lines[closing:]
    fails(write(tmp_path, "fewer.bvh", fewer), r"MOTION comes before the hierarchy is closed.*'\}'", motion - 1)
    more = walk_lines[:closing] + ["}"] + walk_lines[closing:]
    fails(write(tmp_path, "more.bvh", more), r"unexpected '\}' after the hierarchy", closing + 1)
    spine = line_of(walk_lines, "JOINT Spine")
    no_open = walk_lines[:spine] + walk_lines[spine + 1:]
    fails(write(tmp_path, "open.bvh", no_open), r"expected '\{', found 'OFFSET'", spine + 1)


def _chain(depth: int, channels: str = "CHANNELS 0") -> list[str]:
    """``depth`` nested joints (no channels, so the frame lines stay valid) and their braces."""
    opening = [f"JOINT chain_{i}\n{{\nOFFSET 0 1 0\n{channels}" for i in range(depth)]
    return "\n".join(opening).split("\n") + ["}"] * depth


def _hang_chain(lines: list[str], depth: int) -> list[str]:
    """The walk rig with a ``depth``-deep chain in place of the head's End Site."""
    head = line_of(lines, "JOINT Head")
    end_site = line_of(lines, "End Site", start=head)
    assert lines[end_site + 2].strip() == "}"
    return lines[:end_site - 1] + _chain(depth) + lines[end_site + 3:]


def test_hierarchy_nested_5000_deep_fails_cleanly(tmp_path, walk_lines):
    lines = _hang_chain(walk_lines, 5000)
    head = line_of(walk_lines, "JOINT Head")
    before = sum(line.split()[0] in ("ROOT", "JOINT") for line in walk_lines[:head] if line.strip())
    offending = line_of(lines, f"JOINT chain_{MAX_JOINTS - before}")   # the (MAX_JOINTS + 1)th joint
    fails(write(tmp_path, "deep.bvh", lines), f"more than {MAX_JOINTS} joints", offending)


def test_deepest_allowed_hierarchy_reads_writes_and_imports(tmp_path, walk_lines, walk):
    """A chain as deep as MAX_JOINTS allows: parser, FK, writer and import are all iterative."""
    lines = _hang_chain(walk_lines, MAX_JOINTS - WALK_JOINTS)
    path = write(tmp_path, "deep.bvh", lines)
    bvh = read_bvh(path)
    assert len(bvh.joints) == MAX_JOINTS and bvh.joints[-1].parent == MAX_JOINTS - 2
    positions = bvh_positions(bvh)
    assert positions.shape == (195, MAX_JOINTS, 3) and np.isfinite(positions).all()
    again = parse_bvh(dump_bvh(bvh))            # the writer recursed once: RecursionError
    assert again.names == bvh.names and again.parents == bvh.parents
    assert np.allclose(again.motion, bvh.motion, rtol=1e-5, atol=1e-3)
    assert np.allclose(load_bvh(path).joints, load_bvh(walk).joints, atol=1e-6)


# ---------------------------------------------------------------- BVH: header values


def test_zero_frames(tmp_path, walk_lines):
    motion = motion_at(walk_lines)
    lines = walk_lines[:motion] + ["Frames: 0", "Frame Time: 0.0333333"]
    fails(write(tmp_path, "zero.bvh", lines), "zero frames", motion + 1)


@pytest.mark.parametrize("frames", ["999999999999", "9" * 100_000])
def test_absurd_frame_count_fails_fast_without_allocating(tmp_path, walk_lines, frames):
    motion = motion_at(walk_lines)
    lines = edit(walk_lines, motion + 1, "195", frames)
    path = write(tmp_path, "absurd.bvh", lines)
    tracemalloc.start()
    try:
        fails(path, "truncated: Frames says 999999999999|absurdly large|the clip lasts", None)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20, f"peak {peak / 2**20:.0f} MiB"  # the file is 0.24 MB


@pytest.mark.parametrize("frames", ["-5", "12.5", "x", "", "²", "1e3"])
def test_garbage_frame_count(tmp_path, walk_lines, frames):
    motion = motion_at(walk_lines)
    fails(write(tmp_path, "frames.bvh", edit(walk_lines, motion + 1, "195", frames)),
          "Frames must be a whole number", motion + 1)


@pytest.mark.parametrize("value, problem", [
    ("-0.0333333", "out of range"), ("0", "out of range"), ("1e-9", "out of range"),
    ("3600", "out of range"), ("nan", "out of range"), ("inf", "out of range"),
    ("fast", "must be a number, found 'fast'"), ("", "must be a number"), ("0.03 0.03", "must be a number"),
])
def test_bad_frame_time(tmp_path, walk_lines, value, problem):
    number = motion_at(walk_lines) + 2
    fails(write(tmp_path, "ft.bvh", edit(walk_lines, number, "0.0333333", value)), problem, number)


def test_clip_too_long_to_resample(tmp_path, walk_lines):
    """1560 frames of 9.99 s: 4.3 h, 312,000 frames at 20 fps. Refused before any allocation."""
    motion = motion_at(walk_lines)
    frames = walk_lines[motion + 2:motion + 2 + 195] * 8
    lines = walk_lines[:motion] + ["Frames: 1560", "Frame Time: 9.99"] + frames
    fails(write(tmp_path, "long.bvh", lines), r"the clip lasts 4\.3 h .* at most 4 h", motion + 2)


def test_missing_frames_or_frame_time_lines(tmp_path, walk_lines):
    motion = motion_at(walk_lines)
    fails(write(tmp_path, "a.bvh", walk_lines[:motion]), "file ends before 'Frames:'")
    swapped = walk_lines[:motion] + [walk_lines[motion + 1], walk_lines[motion]] + walk_lines[motion + 2:]
    fails(write(tmp_path, "b.bvh", swapped), "expected 'Frames: ...'", motion + 1)


# ---------------------------------------------------------------- BVH: values


@pytest.mark.parametrize("value, problem", [
    ("abc", "'abc' is not a number"), ("1,5", "'1,5' is not a number"), ("-", "'-' is not a number"),
    ("nan", "NaN or infinite"), ("NaN", "NaN or infinite"), ("inf", "NaN or infinite"),
    ("-inf", "NaN or infinite"), ("1e309", "NaN or infinite"),
    ("1e300", "absurdly large"), ("-2e10", "absurdly large"),
])
def test_bad_frame_values(tmp_path, walk_lines, value, problem):
    number = motion_at(walk_lines) + 3 + 100
    words = walk_lines[number - 1].split(" ")
    words[50] = value
    lines = list(walk_lines)
    lines[number - 1] = " ".join(words)
    fails(write(tmp_path, "value.bvh", lines), problem, number)


@pytest.mark.parametrize("value, problem", [
    ("abc", "OFFSET Y must be a number, found 'abc'"), ("nan", "OFFSET Y is not finite"),
    ("inf", "OFFSET Y is not finite"), ("1e12", "OFFSET Y is absurdly large"), ("x" * 10_000, r"found 'x{40}\.\.\.'"),
])
def test_bad_offsets(tmp_path, walk_lines, value, problem):
    number = line_of(walk_lines, "OFFSET 0 93.9241 -3")
    fails(write(tmp_path, "offset.bvh", edit(walk_lines, number, "93.9241", value)), problem, number)


def test_unknown_skeleton(tmp_path, walk_lines):
    # names no scheme knows still map by topology while they say head, hand, foot and the sides
    renamed = [re.sub(r"JOINT (\w+)", r"JOINT bone_\1", line) for line in walk_lines]
    assert load_bvh(write(tmp_path, "renamed.bvh", renamed)).provenance["joint_scheme"] == "names+topology"
    counter = iter(range(1000))
    numbered = [re.sub(r"JOINT (\w+)", lambda m: f"JOINT bone_{next(counter)}", line) for line in walk_lines]
    err = fails(write(tmp_path, "numbered.bvh", numbered), "cannot map the rig onto the body: head, L_ankle")
    assert err.line is None
    assert "bone_0, bone_1" in err.problem and "--joint-map" in err.problem
    long_name = [re.sub(r"JOINT bone_0\s*$", "JOINT " + "x" * 5000, line) for line in numbered]
    fails(write(tmp_path, "long.bvh", long_name), r"cannot map.*x{40}\.\.\., bone_1")  # clipped


def test_zero_offsets_and_zero_length_bones_import_finite(tmp_path, walk_lines, walk):
    reference = load_bvh(walk).joints
    # Bandai joints carry position channels, which replace the OFFSETs: same motion.
    zeroed = [re.sub(r"OFFSET .*", "OFFSET 0 0 0", line) for line in walk_lines]
    assert np.allclose(load_bvh(write(tmp_path, "zero.bvh", zeroed)).joints, reference, atol=1e-6)

    # The left shin of length zero: the knee sits on the hip. Finite, and still a person's shape.
    bvh = read_bvh(walk)
    knee = bvh.names.index("LowerLeg_L")
    start = bvh.channel_starts()[knee]
    motion = bvh.motion.copy()
    motion[:, start:start + 3] = 0.0
    collapsed = write(tmp_path, "knee.bvh", dump_bvh(type(bvh)(bvh.joints, bvh.frame_time, motion, "")))
    joints = load_bvh(collapsed).joints
    assert np.isfinite(joints).all() and joints.shape == reference.shape
    j = SMPL22.index
    assert np.abs(joints[:, j("L_knee")] - joints[:, j("L_hip")]).max() < 1e-6


def test_rig_collapsed_to_a_point(tmp_path, walk_lines):
    """All-zero motion puts every joint at the origin: no unit guess, no NaN; units make it load."""
    first = motion_at(walk_lines) + 3
    zeros = " ".join(["0"] * WALK_CHANNELS)
    lines = walk_lines[:first - 1] + [zeros] * 195
    path = write(tmp_path, "point.bvh", lines)
    fails(path, "cannot guess the units.*pass the units")
    motion = load_motion(path, units="cm")
    assert np.isfinite(motion.joints).all() and np.abs(motion.joints).max() == 0
    assert guess_units(np.zeros((3, 22, 3))) is None
    for scale in (1e-320, 1e-200, 1e-100):   # tiny rigs: a unit or None, and no warning
        assert guess_units(scale * np.arange(22.0)[:, None] * np.ones((3, 22, 3))) in (None, *UNIT_SCALES)


# ---------------------------------------------------------------- BVH: bytes and encodings


def test_empty_and_blank_files(tmp_path):
    fails(write(tmp_path, "empty.bvh", b""), "empty file", 1)
    fails(write(tmp_path, "blank.bvh", "\n \r\n\t\n"), "empty file", 1)


def test_binary_files(tmp_path, walk, walk_lines):
    fails(write(tmp_path, "gz.bvh", gzip.compress(walk.read_bytes(), mtime=0)), "binary data", 1)
    nul = list(walk_lines)
    nul[49] = nul[49][:10] + "\x00\x01\x02" + nul[49][10:]
    fails(write(tmp_path, "nul.bvh", nul), "binary data", 50)
    rng = np.random.default_rng(0)
    fails(write(tmp_path, "noise.bvh", rng.integers(0, 256, 4096, dtype=np.uint8).tobytes()), "binary data")


def test_encodings(tmp_path, walk, walk_lines):
    reference = load_bvh(walk).joints
    text = "\n".join(walk_lines)
    for name, data in [("bom.bvh", "\ufeff".encode() + text.encode()),
                       ("utf16.bvh", text.encode("utf-16")),
                       ("utf16be.bvh", b"\xfe\xff" + text.encode("utf-16-be"))]:
        assert np.allclose(load_bvh(write(tmp_path, name, data)).joints, reference, atol=1e-6), name
    # not UTF-8: a legacy-encoded name still reads (latin-1), a stray byte in the data is named
    latin = text.replace("ROOT joint_Root", "ROOT joint_Hüfte").encode("latin-1")
    assert read_bvh(write(tmp_path, "latin.bvh", latin)).names[0] == "joint_Hüfte"
    number = motion_at(walk_lines) + 10
    lines = [line.encode() for line in walk_lines]
    lines[number - 1] = b"\xff\xfe" + lines[number - 1]
    fails(write(tmp_path, "stray.bvh", b"\n".join(lines)), "'\xff\xfe0' is not a number", number)


# ---------------------------------------------------------------- DeepMimic


@pytest.fixture(scope="module")
def clip(deepmimic_clips) -> Path:
    return next(p for p in deepmimic_clips if p.name == "humanoid3d_walk.txt")


def _frames_edited(clip: Path, change) -> str:
    data = json.loads(clip.read_text())
    change(data)
    return json.dumps(data)


def test_deepmimic_bad_json_names_the_line(tmp_path, clip):
    lines = clip.read_text().split("\n")
    number = 10
    assert lines[number - 1].rstrip().endswith("],")
    lines[number - 1] = lines[number - 1].rstrip()[:-1]   # drop the comma between two frames
    fails(write(tmp_path, "comma.txt", lines), "not valid JSON", number + 1)
    fails(write(tmp_path, "empty.txt", b""), "not valid JSON", 1)
    fails(write(tmp_path, "latin.txt", clip.read_bytes().replace(b'"wrap"', b'"wr\xe4p"')), "not valid JSON")
    fails(write(tmp_path, "deep.txt", "[" * 100_000 + "]" * 100_000), "nested too deeply")
    fails(write(tmp_path, "digits.txt", clip.read_text().replace("[", "[" + "1" * 5000 + ", ", 1)), "not valid JSON")


@pytest.mark.parametrize("change, problem", [
    (lambda d: d.pop("Frames"), "no 'Frames' list"),
    (lambda d: d.__setitem__("Frames", []), "no 'Frames' list"),
    (lambda d: d.__setitem__("Frames", {"0": 1}), "no 'Frames' list"),
    (lambda d: d["Frames"][3].pop(), r"Frames\[3\] must be a list of 44 numbers"),
    (lambda d: d["Frames"][3].append(0.0), r"Frames\[3\] must be a list of 44 numbers"),
    (lambda d: d["Frames"].__setitem__(3, 7), r"Frames\[3\] must be a list of 44 numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, "abc"), r"Frames\[3\] holds values that are not numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, "0.5"), r"Frames\[3\] holds values that are not numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, True), r"Frames\[3\] holds values that are not numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, None), r"Frames\[3\] holds values that are not numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, [1, 2]), r"Frames\[3\] holds values that are not numbers"),
    (lambda d: d["Frames"][3].__setitem__(9, float("nan")), r"Frames\[3\] holds NaN or infinity"),
    (lambda d: d["Frames"][3].__setitem__(1, float("inf")), r"Frames\[3\] holds NaN or infinity"),
    (lambda d: d["Frames"][3].__setitem__(1, 10**400), "integer too large"),
    (lambda d: d["Frames"][3].__setitem__(1, 1e300), r"Frames\[3\] holds an absurdly large value"),
    (lambda d: d["Frames"][0].__setitem__(0, 0.0), r"Frames\[0\] has a frame duration of 0 s"),
    (lambda d: d["Frames"][0].__setitem__(0, -0.03), "frame duration"),
    (lambda d: d["Frames"][0].__setitem__(0, 1e6), "frame duration"),
    (lambda d: d["Frames"][3].__setitem__(slice(4, 8), [0, 0, 0, 0]), r"Frames\[3\] holds a zero quaternion"),
    (lambda d: d["Frames"][3].__setitem__(slice(8, 12), [0, 0, 0, 0]), r"Frames\[3\] holds a zero quaternion"),
])
def test_deepmimic_bad_frames(tmp_path, clip, change, problem):
    fails(write(tmp_path, "bad.txt", _frames_edited(clip, change)), problem)


def test_deepmimic_json_nan_literal(tmp_path, clip):
    text = clip.read_text()
    number = 6
    lines = text.split("\n")
    lines[number - 1] = lines[number - 1].replace("0.0000000000", "NaN", 1)
    fails(write(tmp_path, "nan.txt", lines), r"Frames\[1\] holds NaN or infinity")


# ---------------------------------------------------------------- NPZ and .npy


@pytest.fixture(scope="module")
def walk_motion(walk):
    return load_motion(walk)


def _npz(folder: Path, name: str, **arrays) -> Path:
    path = folder / name
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def _npy(folder: Path, name: str, arr, allow_pickle: bool = False) -> Path:
    path = folder / name
    with open(path, "wb") as fh:
        np.save(fh, arr, allow_pickle=allow_pickle)
    return path


def _with_header(shape: tuple, body: bytes = b"\0" * 64) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f4", "fortran_order": False, "shape": shape})
    return buf.getvalue() + body


def _broken_header(array: np.ndarray) -> bytes:
    """A real .npy whose header lost a ')': numpy's Python 2 fallback raises tokenize.TokenError."""
    buf = io.BytesIO()
    np.save(buf, array)
    raw = buf.getvalue()
    assert raw.count(b"), }") == 1
    return raw.replace(b"), }", b",  }")


def test_npz_not_an_archive(tmp_path, walk, walk_motion):
    fails(write(tmp_path, "text.npz", walk.read_bytes()), "not an NPZ archive")
    fails(write(tmp_path, "empty.npz", b""), "not an NPZ archive")
    fails(write(tmp_path, "pickle.npz", pickle.dumps({"joints": [1, 2, 3]})), "not an NPZ archive")
    save_motion(walk_motion, tmp_path / "good.npz")
    raw = (tmp_path / "good.npz").read_bytes()
    fails(write(tmp_path, "cut.npz", raw[: len(raw) // 2]), "not an NPZ archive")
    broken = bytearray(raw)
    member = broken.find(b"joints.npy") + 200   # inside the compressed joints
    broken[member:member + 8] = b"\xff" * 8
    fails(write(tmp_path, "crc.npz", bytes(broken)),
          "not a readable NPZ|malformed field|not an NPZ|cannot read the array")


def test_npz_missing_and_misshapen_fields(tmp_path, walk_motion):
    joints = walk_motion.joints
    fails(_npz(tmp_path, "nojoints.npz", fps=np.float32(20)), "field 'joints' is missing")
    fails(_npz(tmp_path, "flat.npz", joints=joints[:, :, 0]), r"shape \(T, J, 3\)")
    fails(_npz(tmp_path, "xy.npz", joints=joints[..., :2]), r"shape \(T, J, 3\)")
    fails(_npz(tmp_path, "23.npz", joints=np.zeros((5, 23, 3), np.float32)), "unknown skeleton with 23 joints")
    fails(_npz(tmp_path, "zero.npz", joints=joints[:0]), "zero frames")
    fails(_npz(tmp_path, "fps.npz", joints=joints, fps=np.zeros(3)), "expected one number")
    fails(_npz(tmp_path, "fps0.npz", joints=joints, fps=np.float32(0)), r"fps must be in \[0.1, 1000\]")
    fails(_npz(tmp_path, "feat.npz", joints=joints, features=np.zeros((5, 100), np.float32)), r"expected \(T-1, 263\)")
    fails(_npz(tmp_path, "levels.npz", joints=joints, levels=np.zeros(70, np.int16)), r"\(L, categories\)")
    fails(_npz(tmp_path, "prov.npz", joints=joints, provenance=np.str_("{not json")), "not valid JSON")
    fails(_npz(tmp_path, "prov2.npz", joints=joints, provenance=np.str_("[" * 100_000)), "not valid JSON")
    fails(_npz(tmp_path, "str.npz", joints=joints.astype(str)), "real numbers")
    fails(_npz(tmp_path, "cplx.npz", joints=joints.astype(np.complex64)), "real numbers")


@pytest.mark.parametrize("value, problem", [
    (np.nan, "NaN or infinite"), (np.inf, "NaN or infinite"), (-np.inf, "NaN or infinite"),
    (1e300, "too large for float32"),
])
def test_npz_non_finite_joints(tmp_path, walk_motion, value, problem):
    joints = walk_motion.joints.astype(np.float64)
    joints[7, 3, 1] = value
    fails(_npz(tmp_path, "bad.npz", joints=joints, fps=np.float32(20)), f"{problem}.*frame 7")


def test_npz_non_finite_features_and_float_levels(tmp_path, walk_motion):
    joints = walk_motion.joints
    features = np.zeros((len(joints) - 1, 263), np.float32)
    features[4, 10] = np.nan
    fails(_npz(tmp_path, "feat.npz", joints=joints, features=features), "features hold NaN")
    fails(_npz(tmp_path, "levels.npz", joints=joints, levels=np.full((3, 70), np.nan)), "expected integer")


def test_npz_object_arrays_are_never_unpickled(tmp_path, walk_motion):
    joints = np.empty(walk_motion.joints.shape[:2] + (3,), dtype=object)
    joints[...] = 0.0
    fails(_npz(tmp_path, "objects.npz", joints=joints), "Python objects")
    fails(_npz(tmp_path, "text.npz", joints=walk_motion.joints, text=np.array([{"a": 1}], dtype=object)),
          "Python objects")


def test_npz_header_declaring_a_huge_array(tmp_path):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as archive:
        archive.writestr("joints.npy", _with_header((10**12, 22, 3)))
    path = write(tmp_path, "huge.npz", buf.getvalue())
    err = fails(path, "header declares", load=load_npz)
    assert "[joints]" in err.source


def test_malformed_npy_headers(tmp_path, walk_motion):
    broken = _broken_header(walk_motion.joints)
    fails(write(tmp_path, "header.npy", broken), "malformed .npy header")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as archive:
        archive.writestr("joints.npy", broken)
    fails(write(tmp_path, "header.npz", buf.getvalue()), "malformed .npy header")


def test_npy_wrong_shapes_and_values(tmp_path, walk_motion):
    joints = walk_motion.joints
    fails(_npy(tmp_path, "xy.npy", joints[..., :2]), "neither joints .* nor features")
    fails(_npy(tmp_path, "flat.npy", joints.reshape(len(joints), -1)), "neither joints .* nor features")
    fails(_npy(tmp_path, "zero.npy", joints[:0]), "zero frames")
    bad = joints.copy()
    bad[3, 5, 0] = np.nan
    fails(_npy(tmp_path, "nan.npy", bad), "NaN or infinite.*frame 3")
    feats = np.zeros((10, 263), np.float32)
    feats[2, 7] = np.inf
    fails(_npy(tmp_path, "featinf.npy", feats), "features are empty or hold NaN")
    fails(_npy(tmp_path, "featbig.npy", np.full((10, 263), 1e30, np.float32)), "absurdly large")
    fails(_npy(tmp_path, "cplx.npy", joints.astype(np.complex64)), "real numbers")
    fails(_npy(tmp_path, "bool.npy", joints > 0), "real numbers")


def test_npy_pickles_and_non_arrays(tmp_path, walk, walk_motion):
    objects = np.array([walk_motion.joints, "x"], dtype=object)
    fails(_npy(tmp_path, "objects.npy", objects, allow_pickle=True), "Python objects")
    fails(write(tmp_path, "pickle.npy", pickle.dumps(walk_motion.joints)), r"not a NumPy array \(no .npy header\)")
    fails(write(tmp_path, "text.npy", walk.read_bytes()), "not a NumPy array")
    fails(write(tmp_path, "empty.npy", b""), "not a NumPy array")
    save_motion(walk_motion, tmp_path / "clip.npz")
    fails(write(tmp_path, "zip.npy", (tmp_path / "clip.npz").read_bytes()), "not a NumPy array")
    fails(write(tmp_path, "huge.npy", _with_header((10**12, 22, 3))), r"header declares a \(1000000000000, 22, 3\)")
    fails(write(tmp_path, "cut.npy", _with_header((195, 22, 3))), "header declares")


# ---------------------------------------------------------------- dispatch and the CLI


def test_unknown_extension_and_missing_files(tmp_path, walk):
    fails(write(tmp_path, "walk.fbx", walk.read_bytes()), r"cannot read '\.fbx' files \(supported: .bvh")
    fails(write(tmp_path, "walk", walk.read_bytes()), "cannot read 'extension-less' files")
    fails(tmp_path / "nowhere.bvh", "no such file")
    fails(tmp_path / "nowhere.txt", "no such file")
    (tmp_path / "folder.bvh").mkdir()
    fails(tmp_path / "folder.bvh", "no such file")
    fails(tmp_path / "nowhere.bvh", "cannot read file", load=read_bvh)


def test_cli_reports_one_line_and_exits_2(tmp_path, walk_lines):
    number = motion_at(walk_lines) + 3 + 5
    lines = list(walk_lines)
    lines[number - 1] = lines[number - 1].replace(" ", " nan ", 1)
    bad = write(tmp_path, "BAD.bvh", lines)
    result = subprocess.run([sys.executable, "-m", "app.cli", "info", str(bad)], cwd=ROOT,
                            capture_output=True, text=True, timeout=WAIT_S)
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    assert result.stderr.splitlines() == [f"como: error: {bad}, line {number}: expected {WALK_CHANNELS} values "
                                          f"(the hierarchy's channels), found {WALK_CHANNELS + 1}"]


@pytest.mark.parametrize("name, content", [
    ("empty.bvh", b""),
    ("binary.bvh", bytes(range(256))),
    ("bad.txt", b'{"Frames": [[0.03, 1, 2]]}'),
    ("bad.npz", b"PK not really"),
    ("bad.npy", b"\x93NUMPY garbage"),
    ("bad.fbx", b""),
])
def test_cli_in_process(tmp_path, capsys, name, content):
    path = write(tmp_path, name, content)
    assert como(["info", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.splitlines()
    assert line.startswith(f"como: error: {path}")
