"""Fuzzing the BVH importer: a mutated real file either imports as finite SMPL-22 joints or raises
MotionFormatError (naming the file, with a line number inside it). Anything else is a bug: an
IndexError, a RecursionError, a MemoryError, or a numpy warning (warnings are errors here, since
an overflow or an invalid value on the way is how NaN joints start).

The seed file is the walk sample cut to its first 10 frames, so one example takes milliseconds.
derandomize=True: the same examples on every run, in CI too.
"""

from __future__ import annotations

import random
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from como_core.errors import MotionFormatError
from como_core.formats.bvh import dump_bvh, load_bvh, parse_bvh, read_bvh

FRAMES = 10
FUZZ = settings(max_examples=2000, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])

# Tokens a mutation may put in place of another: numbers good and bad, structure, keywords,
# nothing, very long strings, non-ASCII (digits that isdigit() accepts but int() refuses, too).
TOKENS = ["0", "1", "-1", "3", "6", "7", "-3", "10", "0.0333333", "93.9241", "-0", "1e309", "-1e309",
          "1e308", "1e300", "1e10", "1e-320", "nan", "NaN", "inf", "-inf", "-", "+", ".", "e5", "1,5",
          "{", "}", "{}", "JOINT", "ROOT", "End", "Site", "CHANNELS", "OFFSET", "MOTION", "HIERARCHY",
          "Frames:", "Frame", "Time:", "Xposition", "Yrotation", "Zrotation", "Wrotation", "Hips", "Spine",
          "Hand_L", "", " ", "x" * 5000, "9" * 5000, "²", "١٢", "Hüfte", "日本語", "\u00a0", "\ufeff",
          "\t", "\r", "\n", "\x0b", "\x1c"]
# Values a frame line or an OFFSET may get: mostly numbers that import, some that must not.
VALUES = ["0", "-0", "1", "-1", "90", "-180", "720", "1e-5", "1e-320", "123456789", "1e9", "-1e9",
          "1e10", "1e300", "1e309", "nan", "inf", "-inf", "0x10", "1_0", "١", "", "--1", "1e"]
LINES = ["", "{", "}", "End Site", "JOINT extra", "ROOT second", "OFFSET 0 0 0", "OFFSET 1 2",
         "CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 0", "MOTION", "HIERARCHY",
         "Frames: 10", "Frame Time: 0.0333333"]
FRAME_COUNTS = ["0", "1", "9", "10", "11", "999999999999", "9" * 5000, "-1", "x", "", "1.5", "²", "010"]
FRAME_TIMES = ["0", "-0.03", "1e-6", "1e-5", "0.0000101", "0.0333333", "9.99", "10", "1e308", "nan",
               "inf", "x", "", "0.03 0.03", "1e-320"]
KEYWORDS = ("HIERARCHY", "ROOT", "JOINT", "End", "Site", "OFFSET", "CHANNELS", "MOTION", "Frames:",
            "Frame Time:")


@pytest.fixture(scope="module")
def seed_lines(bandai_samples) -> list[str]:
    """The walk sample with its first FRAMES frames only."""
    walk = next(p for p in bandai_samples if "walk" in p.name)
    lines = walk.read_text().split("\n")
    motion = lines.index("MOTION")
    return lines[:motion] + ["MOTION", f"Frames: {FRAMES}", lines[motion + 2]] + lines[motion + 3:motion + 3 + FRAMES]


@pytest.fixture(scope="module")
def target(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz") / "mutant.bvh"


# ---------------------------------------------------------------- mutations


# Hypothesis draws what each edit is; where it lands comes from a Random seeded by a drawn
# integer. st.integers favours 0 (the "simplest" value), which would spend a third of the examples
# on line 1 or byte 0, where every edit just breaks 'HIERARCHY'.


def _index(draw, rng: random.Random, lines: list[str]) -> int:
    """A line index, in the hierarchy, the MOTION header or the frames (each a third of the
    time): a uniform index would land in the 130-line hierarchy nearly always."""
    motion = next((i for i, line in enumerate(lines) if line.strip().upper() == "MOTION"), len(lines))
    regions = [(0, motion), (motion, min(motion + 3, len(lines))), (motion + 3, len(lines))]
    start, stop = draw(st.sampled_from([r for r in regions if r[0] < r[1]] or [(0, 1)]))
    return rng.randrange(start, stop)


def delete_line(draw, rng, lines):
    if lines:
        del lines[_index(draw, rng, lines)]


def duplicate_line(draw, rng, lines):
    if lines:
        i = _index(draw, rng, lines)
        lines.insert(i, lines[i])


def swap_lines(draw, rng, lines):
    if lines:
        i, j = _index(draw, rng, lines), _index(draw, rng, lines)
        lines[i], lines[j] = lines[j], lines[i]


def insert_line(draw, rng, lines):
    lines.insert(_index(draw, rng, lines), draw(st.sampled_from(LINES)))


def replace_token(draw, rng, lines):
    if not lines:
        return
    i = _index(draw, rng, lines)
    words = lines[i].split(" ")
    k = rng.randrange(len(words))
    words[k] = draw(st.sampled_from(TOKENS) | st.text(max_size=8))
    lines[i] = " ".join(words)


def replace_value(draw, rng, lines):
    """A number on a frame or OFFSET line becomes another value: reaches the kinematics."""
    rows = [i for i, line in enumerate(lines) if line.strip()[:1].isdigit() or line.strip()[:1] == "-"
            or line.strip().startswith("OFFSET")]
    if rows:
        i = draw(st.sampled_from(rows))
        words = lines[i].split()
        k = rng.randrange(len(words))
        words[k] = draw(st.sampled_from(VALUES) | st.floats(-1e4, 1e4).map(repr) | st.floats().map(repr))
        lines[i] = " ".join(words)


def _set_header(lines, key: str, value: str):
    for i, line in enumerate(lines):
        if line.startswith(key):
            lines[i] = f"{key} {value}"
            return


def set_frames(draw, rng, lines):
    _set_header(lines, "Frames:", draw(st.sampled_from(FRAME_COUNTS)))


def set_frame_time(draw, rng, lines):
    _set_header(lines, "Frame Time:", draw(st.sampled_from(FRAME_TIMES)))


def flip_case(draw, rng, lines):
    keyword = draw(st.sampled_from(KEYWORDS))
    hits = [i for i, line in enumerate(lines) if keyword in line]
    if hits:
        i = draw(st.sampled_from(hits))
        change = draw(st.sampled_from([str.lower, str.upper, str.swapcase]))
        lines[i] = lines[i].replace(keyword, change(keyword), 1)


LINE_MUTATIONS = (delete_line, duplicate_line, swap_lines, insert_line, replace_token, replace_token,
                  replace_value, replace_value, replace_value, set_frames, set_frame_time, flip_case)


@st.composite
def mutants(draw, seed: list[str]) -> bytes:
    lines = list(seed)
    rng = random.Random(draw(st.integers(0, 2**32 - 1)))
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 2, 3, 4]))):  # few: most single edits break the parse
        draw(st.sampled_from(LINE_MUTATIONS))(draw, rng, lines)
    raw = "\n".join(lines).encode("utf-8")
    byte_op = draw(st.sampled_from(["none", "none", "truncate", "insert", "flip"]))
    at = rng.randrange(len(raw) + 1)
    if byte_op == "truncate":
        raw = raw[:at]
    elif byte_op == "insert":
        raw = raw[:at] + draw(st.binary(min_size=1, max_size=16)) + raw[at:]
    elif byte_op == "flip" and at < len(raw):
        raw = raw[:at] + bytes([raw[at] ^ draw(st.integers(1, 255))]) + raw[at + 1:]
    return raw


@st.composite
def value_mutants(draw, seed: list[str]) -> bytes:
    """The seed with only its numbers changed: every example reaches the kinematics, retargeting,
    unit guess and canonical placement, with extreme but finite values."""
    lines = list(seed)
    rng = random.Random(draw(st.integers(0, 2**32 - 1)))
    motion = lines.index("MOTION")
    number = st.sampled_from(["0", "-0", "1e-320", "1e-9", "360", "1e9", "-1e9", "999999999.9"]) | st.floats(
        -1e9, 1e9).map(repr)
    if draw(st.booleans()):   # a few scattered values
        for _ in range(draw(st.integers(1, 20))):
            i = rng.randrange(motion + 3, len(lines))
            words = lines[i].split()
            words[rng.randrange(len(words))] = draw(number)
            lines[i] = " ".join(words)
    if draw(st.booleans()):   # one value everywhere in a frame (0: the rig collapses to a point)
        i = rng.randrange(motion + 3, len(lines))
        lines[i] = " ".join([draw(number)] * len(lines[i].split()))
    if draw(st.booleans()):   # a joint's columns all set: zero-length bones, spinning joints
        column = 6 * rng.randrange(len(lines[motion + 3].split()) // 6)
        value = draw(number)
        for i in range(motion + 3, len(lines)):
            words = lines[i].split()
            words[column:column + 6] = [value] * 6
            lines[i] = " ".join(words)
    if draw(st.booleans()):   # the rest pose too (Bandai's position channels override it)
        lines = ["OFFSET 0 0 0" if line.strip().startswith("OFFSET") else line for line in lines]
    if draw(st.booleans()):
        lines[motion + 2] = f"Frame Time: {draw(st.floats(1.1e-5, 9.99)):.8g}"
    return "\n".join(lines).encode()


# ---------------------------------------------------------------- the property


def import_or_refuse(path: Path, raw: bytes) -> None:
    """Import ``raw``: finite SMPL-22 joints, or a MotionFormatError that names file and line."""
    path.write_bytes(raw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            bvh = read_bvh(path)
            # the writer mirrors the parser: whatever parses, round-trips
            again = parse_bvh(dump_bvh(bvh))
            assert again.names == bvh.names and again.parents == bvh.parents
            assert [j.channels for j in again.joints] == [j.channels for j in bvh.joints]
            assert np.allclose(again.motion, bvh.motion, rtol=1e-5, atol=1e-5)
            motion = load_bvh(path)
        except MotionFormatError as exc:
            message = str(exc)
            assert message.startswith(str(path)), message
            assert "\n" not in message and len(message) < 2000 + len(str(path)), message[:300]
            assert exc.line is None or 1 <= exc.line <= raw.count(b"\n") + raw.count(b"\r") + 1, message
            return
    assert motion.joints.dtype == np.float32 and motion.joints.ndim == 3
    assert motion.joints.shape[0] >= 1 and motion.joints.shape[1:] == (22, 3)
    assert np.isfinite(motion.joints).all()


def test_seed_imports(seed_lines, target):
    import_or_refuse(target, "\n".join(seed_lines).encode())
    assert load_bvh(target).num_frames == 7  # 10 frames at 30 fps → 20 fps


@FUZZ
@given(data=st.data())
def test_mutated_bvh_imports_or_fails_cleanly(seed_lines, target, data):
    import_or_refuse(target, data.draw(mutants(seed_lines), label="mutant"))


@settings(FUZZ, max_examples=500)
@given(data=st.data())
def test_extreme_values_import_or_fail_cleanly(seed_lines, target, data):
    import_or_refuse(target, data.draw(value_mutants(seed_lines), label="mutant"))


@settings(FUZZ, max_examples=300)
@given(raw=st.binary(max_size=2048) | st.builds(lambda tail: b"HIERARCHY\nROOT Hips\n{\n" + tail,
                                                  st.binary(max_size=512)))
def test_random_bytes_fail_cleanly(target, raw):
    import_or_refuse(target, raw)


def test_random_byte_flips(seed_lines, target):
    """Plain seeded random fuzzing (no hypothesis): flip, drop or insert a few bytes anywhere."""
    seed = "\n".join(seed_lines).encode()
    rng = random.Random(20240611)
    for _ in range(300):
        raw = bytearray(seed)
        for _ in range(rng.randint(1, 8)):
            at = rng.randrange(len(raw))
            kind = rng.random()
            if kind < 0.5:
                raw[at] = rng.randrange(256)
            elif kind < 0.75:
                del raw[at]
            else:
                raw[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
        import_or_refuse(target, bytes(raw))
