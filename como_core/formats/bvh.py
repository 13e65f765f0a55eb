"""BVH reading: text → ``BvhFile`` (exactly what the file said) → world joint positions.

The parser is strict and names the line of every problem: hierarchy syntax, channel names and
counts, duplicate joints, frame counts, non-numbers, non-finite and absurdly large values, binary
data. It expects files from the wild: CRLF or CR line ends, UTF-8 or UTF-16 byte-order marks,
names with spaces, childless joints, 0- to 6-channel joints, any rotation order. The writer
(``bvh_writer.py``) mirrors it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import NoReturn

import numpy as np

from ..canonical import placement
from ..errors import MotionFormatError
from ..kinematics import blend_local, euler_to_quat, forward_kinematics, resample_pairs
from ..limits import MAX_BVH_BYTES, MAX_DURATION_S, MAX_FPS, MIN_FPS, MiB
from ..motion import CANONICAL_FPS, Motion
from .common import MAX_ABS_VALUE, finish_import, unit_scale
from .retarget import map_rig, retarget

MAX_JOINTS = 1024           # far beyond any real rig; stops pathological files early
ROWS_PER_BLOCK = 4096       # frame lines converted to numbers at a time
AXES = {"x": 0, "y": 1, "z": 2}
CHANNEL_KINDS = ("position", "rotation")


@dataclass(frozen=True)
class BvhJoint:
    name: str
    parent: int                     # index into BvhFile.joints, -1 for the root
    offset: np.ndarray              # (3,) rest offset from the parent, file units
    channels: tuple[str, ...]       # as written, e.g. ("Xposition", ..., "Zrotation", ...)
    end_site: np.ndarray | None     # (3,) End Site offset, if the joint has one
    line: int                       # line of its ROOT/JOINT keyword

    @property
    def rotation_order(self) -> str:
        """Rotation axes in channel order, upper case (intrinsic), e.g. 'ZXY'."""
        return "".join(c[0].upper() for c in self.channels if c[1:].lower() == "rotation")


@dataclass(frozen=True)
class BvhFile:
    joints: tuple[BvhJoint, ...]
    frame_time: float
    motion: np.ndarray              # (T, C) channel values, file units and degrees
    source: str

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def parents(self) -> list[int]:
        return [j.parent for j in self.joints]

    def channel_starts(self) -> np.ndarray:
        counts = [len(j.channels) for j in self.joints]
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)


# ---------------------------------------------------------------- parsing


def read_bvh(path: str | Path) -> BvhFile:
    # the text is handed over, not kept here: parse_bvh drops it once it has the lines
    return parse_bvh(_read_text(Path(path)), str(path))


def _read_text(path: Path) -> str:
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_BVH_BYTES:   # parsing costs a few times the size: refused before reading
                raise MotionFormatError(path, f"the file is {size / MiB:.0f} MiB; BVH files up to "
                                              f"{MAX_BVH_BYTES // MiB} MiB are read")
            return _decode(fh.read())
    except OSError as exc:
        raise MotionFormatError(path, f"cannot read file ({exc.strerror or exc})") from None


def _decode(raw: bytes) -> str:
    """UTF-8 with or without a BOM (which would glue itself to 'HIERARCHY'), UTF-16 with a BOM
    (Windows tools write it), else latin-1: names in legacy encodings; numbers are ASCII anyway."""
    try:
        return raw.decode("utf-16" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def parse_bvh(text: str, source: str = "<bvh>") -> BvhFile:
    binary = "\x00" in text
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    del text                # the lines hold it all: one copy fewer while the frames are read
    if binary:  # no text holds NUL; said here, not as a garbage token further on
        line = next(n for n, content in enumerate(lines, 1) if "\x00" in content)
        raise MotionFormatError(source, "binary data (a NUL byte): not a BVH text file", line)
    joints, motion_line = _parse_hierarchy(lines, source)
    frame_time, motion = _parse_motion(lines, motion_line, joints, source)
    return BvhFile(tuple(joints), frame_time, motion, source)


class _Tokens:
    """Whitespace tokens with their 1-based line numbers; JOINT/ROOT names keep their spaces."""

    def __init__(self, lines: list[str], source: str):
        self.source = source
        self.items: list[tuple[str, int]] = []
        self.motion_line = None
        for number, line in enumerate(lines, 1):
            words = line.split()
            if not words:
                continue
            if words[0].upper() == "MOTION":
                self.motion_line = number
                break
            if words[0].upper() in ("ROOT", "JOINT") and len(words) > 1:
                brace = words[-1] == "{"
                name = " ".join(words[1:-1] if brace else words[1:])
                self.items += [(words[0].upper(), number), (name, number)]
                if brace:
                    self.items.append(("{", number))
            else:
                self.items += [(w, number) for w in words]
        self.pos = 0

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            if self.motion_line is not None:  # "file ends" would point at the wrong place
                raise MotionFormatError(self.source, f"MOTION comes before the hierarchy is closed "
                                                     f"(expected {what}; unbalanced braces?)", self.motion_line)
            last = self.items[-1][1] if self.items else 1
            raise MotionFormatError(self.source, f"file ends inside the hierarchy, expected {what}", last)
        self.pos += 1
        return self.items[self.pos - 1]

    def expect(self, word: str) -> int:
        token, line = self.next(f"'{word}'")
        if token.upper() != word.upper():
            raise MotionFormatError(self.source, f"expected '{word}', found '{_shown(token)}'", line)
        return line

    def number(self, what: str) -> float:
        token, line = self.next(what)
        try:
            value = float(token)
        except ValueError:
            raise MotionFormatError(self.source, f"{what} must be a number, found '{_shown(token)}'", line) from None
        if not np.isfinite(value):
            raise MotionFormatError(self.source, f"{what} is not finite ('{_shown(token)}')", line)
        if abs(value) > MAX_ABS_VALUE:
            raise MotionFormatError(self.source, f"{what} is absurdly large ('{_shown(token)}')", line)
        return value

    def offset(self) -> np.ndarray:
        return np.array([self.number(f"OFFSET {axis}") for axis in "XYZ"])


def _shown(token: str) -> str:
    """A token as quoted in a message: a megabyte of garbage must not become the message."""
    return token if len(token) <= 40 else token[:40] + "..."


def _parse_channels(tokens: _Tokens) -> tuple[str, ...]:
    token, line = tokens.next("the channel count")
    # isascii: '²'.isdigit() holds but int('²') fails; the length: int() refuses 4300+ digits.
    if not (token.isascii() and token.isdigit() and len(token) <= 2 and int(token) <= 9):
        raise MotionFormatError(tokens.source, f"CHANNELS count must be 0 to 9, found '{_shown(token)}'", line)
    names = tuple(tokens.next("a channel name")[0] for _ in range(int(token)))
    for name in names:
        if len(name) < 2 or name[0].lower() not in AXES or name[1:].lower() not in CHANNEL_KINDS:
            raise MotionFormatError(tokens.source,
                                    f"unknown channel '{_shown(name)}' (expected e.g. Xposition, Zrotation)", line)
    if len({n.lower() for n in names}) != len(names):
        raise MotionFormatError(tokens.source, f"a channel is repeated in {' '.join(names)}", line)
    return names


def _parse_hierarchy(lines: list[str], source: str) -> tuple[list[BvhJoint], int]:
    tokens = _Tokens(lines, source)
    if not tokens.items:
        raise MotionFormatError(source, "empty file or no HIERARCHY section", 1)
    tokens.expect("HIERARCHY")
    kind, line = tokens.next("ROOT")
    if kind != "ROOT":
        raise MotionFormatError(source, f"expected ROOT, found '{_shown(kind)}'", line)

    joints: list[dict] = []
    seen: dict[str, int] = {}
    stack: list[int] = []           # open joints; -2 marks an open End Site
    pending: tuple[str, int] | None = ("ROOT", line)
    while True:
        if pending is not None:     # a ROOT/JOINT keyword was read: its name and '{' follow
            kind, line = pending
            name, _ = tokens.next("a joint name")
            if not name:  # 'JOINT {': the writer could not give it back
                raise MotionFormatError(source, f"a {kind} without a name", line)
            if name in seen:
                raise MotionFormatError(
                    source, f"duplicate joint name '{_shown(name)}' (first on line {joints[seen[name]]['line']})", line)
            if len(joints) >= MAX_JOINTS:
                raise MotionFormatError(source, f"more than {MAX_JOINTS} joints", line)
            tokens.expect("{")
            seen[name] = len(joints)
            parent = stack[-1] if stack else -1
            joints.append(dict(name=name, parent=parent, offset=None, channels=None, end_site=None, line=line))
            stack.append(len(joints) - 1)
            pending = None
        if not stack:
            break
        token, line = tokens.next("a joint section or '}'")
        word = token.upper()
        current = stack[-1]
        if word == "OFFSET":
            value = tokens.offset()
            if current == -2:
                joints[stack[-2]]["end_site"] = value
            elif joints[current]["offset"] is not None:
                raise MotionFormatError(source, f"joint '{joints[current]['name']}' has two OFFSET lines", line)
            else:
                joints[current]["offset"] = value
        elif word == "CHANNELS":
            if current == -2:
                raise MotionFormatError(source, "an End Site cannot have CHANNELS", line)
            if joints[current]["channels"] is not None:
                raise MotionFormatError(source, f"joint '{joints[current]['name']}' has two CHANNELS lines", line)
            joints[current]["channels"] = _parse_channels(tokens)
        elif word == "JOINT":
            if current == -2:
                raise MotionFormatError(source, "an End Site cannot have child joints", line)
            pending = ("JOINT", line)
        elif word == "END":
            if current == -2:
                raise MotionFormatError(source, "nested End Site", line)
            tokens.expect("Site")
            tokens.expect("{")
            stack.append(-2)
        elif word == "}":
            closed = stack.pop()
            if closed >= 0:
                joint = joints[closed]
                if joint["offset"] is None:
                    raise MotionFormatError(source, f"joint '{joint['name']}' has no OFFSET", joint["line"])
                if joint["channels"] is None:
                    joint["channels"] = ()
        elif word == "ROOT":
            raise MotionFormatError(source, "a second ROOT is not supported", line)
        else:
            raise MotionFormatError(source, f"unexpected '{_shown(token)}' in the hierarchy", line)

    if tokens.pos < len(tokens.items):
        token, line = tokens.items[tokens.pos]
        raise MotionFormatError(source, f"unexpected '{_shown(token)}' after the hierarchy", line)
    if tokens.motion_line is None:
        raise MotionFormatError(source, "no MOTION section", len(lines))
    return [BvhJoint(**j) for j in joints], tokens.motion_line


def _header_value(lines: list[str], index: int, key: str, source: str) -> str:
    """Value of a 'Frames:' / 'Frame Time:' line at (0-based) index, checked for its key."""
    if index >= len(lines):
        raise MotionFormatError(source, f"file ends before '{key}'", len(lines))
    line = lines[index].strip()
    if not line.lower().startswith(key.lower()):
        raise MotionFormatError(source, f"expected '{key} ...', found '{line[:40]}'", index + 1)
    return line[len(key):].strip()


def _parse_motion(lines: list[str], motion_line: int, joints: list[BvhJoint], source: str):
    index = motion_line            # 0-based index of the line after MOTION
    while index < len(lines) and not lines[index].strip():
        index += 1
    frames_text = _header_value(lines, index, "Frames:", source)
    if not (frames_text.isascii() and frames_text.isdigit()):  # '²'.isdigit() holds, int('²') fails
        raise MotionFormatError(source, f"Frames must be a whole number, found '{_shown(frames_text)}'", index + 1)
    if len(frames_text.lstrip("0")) > 15:  # int() refuses 4300+ digits; no file holds 10**15 frames
        raise MotionFormatError(source, f"Frames {_shown(frames_text)} is absurdly large", index + 1)
    num_frames = int(frames_text)
    if num_frames == 0:
        raise MotionFormatError(source, "the motion has zero frames", index + 1)
    time_text = _header_value(lines, index + 1, "Frame Time:", source)
    try:
        frame_time = float(time_text)
    except ValueError:
        raise MotionFormatError(source, f"Frame Time must be a number, found '{_shown(time_text)}'",
                                index + 2) from None
    if not (np.isfinite(frame_time) and 1 / MAX_FPS <= frame_time <= 1 / MIN_FPS):
        raise MotionFormatError(source, f"Frame Time {_shown(time_text)} is out of range "
                                        f"({1 / MAX_FPS:g} to {1 / MIN_FPS:g} s)", index + 2)

    if num_frames * frame_time > MAX_DURATION_S:   # before anything is allocated for the frames
        raise MotionFormatError(source, f"the clip lasts {num_frames * frame_time / 3600:.1f} h (Frames × Frame Time); "
                                        f"at most {MAX_DURATION_S // 3600} h are supported", index + 2)

    first = index + 2              # 0-based index of the first data line
    rows = [(n, line) for n, line in enumerate(lines[first:], first + 1) if line.strip()]
    num_channels = sum(len(j.channels) for j in joints)
    # Checked before any allocation: a declared count is never trusted for sizing.
    if len(rows) < num_frames:
        last = rows[-1][0] if rows else first
        raise MotionFormatError(source, f"truncated: Frames says {num_frames}, the file has {len(rows)} frame lines",
                                last)
    if len(rows) > num_frames:
        raise MotionFormatError(source, f"Frames says {num_frames}, but there are more frame lines",
                                rows[num_frames][0])
    motion = _frame_values(rows, num_frames, num_channels, source)
    bad = ~np.isfinite(motion)
    if bad.any():
        frame = int(np.argwhere(bad)[0][0])
        raise MotionFormatError(source, "NaN or infinite channel value", rows[frame][0])
    huge = np.abs(motion) > MAX_ABS_VALUE
    if huge.any():
        frame, column = np.argwhere(huge)[0]
        raise MotionFormatError(source, f"absurdly large channel value {motion[frame, column]:g}", rows[frame][0])
    return frame_time, motion


def _frame_values(rows: list[tuple[int, str]], num_frames: int, num_channels: int, source: str) -> np.ndarray:
    """(num_frames, num_channels) values of the frame lines, read block by block into one array:
    numpy's C reader first (fast); where it refuses a block, the checked reader names the line,
    or takes what Python's float() takes and numpy does not ('1_0', non-ASCII digits)."""
    motion = np.empty((num_frames, num_channels))
    for at in range(0, num_frames, ROWS_PER_BLOCK):
        block = rows[at:at + ROWS_PER_BLOCK]
        try:
            values = np.loadtxt([line for _, line in block], dtype=np.float64, comments=None, ndmin=2)
        except ValueError:
            values = None
        if values is None or values.shape != (len(block), num_channels):
            values = _checked_values(block, num_channels, source)
        motion[at:at + len(block)] = values
    return motion


def _checked_values(block: list[tuple[int, str]], num_channels: int, source: str) -> np.ndarray:
    words = [(number, line.split()) for number, line in block]
    for number, values in words:
        if len(values) != num_channels:
            raise MotionFormatError(
                source, f"expected {num_channels} values (the hierarchy's channels), found {len(values)}", number)
    try:
        return np.array(list(chain.from_iterable(w for _, w in words)),
                        dtype=np.float64).reshape(len(block), num_channels)
    except ValueError:
        _raise_first_non_number(words, source)


def _raise_first_non_number(rows, source) -> NoReturn:
    for number, words in rows:
        for word in words:
            try:
                float(word)
            except ValueError:
                raise MotionFormatError(source, f"'{_shown(word)}' is not a number", number) from None
    raise MotionFormatError(source, "unreadable frame values", rows[0][0])


def dump_bvh(bvh: BvhFile) -> str:
    """The parser's mirror: a BvhFile back to BVH text (same joints, channels and values)."""
    out = ["HIERARCHY"]
    children: dict[int, list[int]] = {}
    for i, joint in enumerate(bvh.joints):
        children.setdefault(joint.parent, []).append(i)

    # Depth first with an explicit stack, like the parser: a chain of MAX_JOINTS joints is deeper
    # than Python's recursion limit. Entries are (joint, depth) to open, or the text that closes
    # a joint once its children are written.
    stack: list[tuple[int, int] | str] = [(0, 0)]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        i, depth = item
        joint, pad = bvh.joints[i], "  " * depth
        out.append(f"{pad}{'ROOT' if joint.parent < 0 else 'JOINT'} {joint.name}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET " + " ".join(f"{v:.6g}" for v in joint.offset))
        out.append(f"{pad}  CHANNELS {len(joint.channels)} " + " ".join(joint.channels))
        end = [] if joint.end_site is None else [
            f"{pad}  End Site", pad + "  {", f"{pad}    OFFSET " + " ".join(f"{v:.6g}" for v in joint.end_site),
            pad + "  }"]
        stack.append("\n".join(end + [pad + "}"]))
        stack.extend((child, depth + 1) for child in reversed(children.get(i, [])))
    out += ["MOTION", f"Frames: {len(bvh.motion)}", f"Frame Time: {bvh.frame_time:.8g}"]
    out += [" ".join(f"{v:.6g}" for v in row) for row in bvh.motion]
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- kinematics


def local_transforms(bvh: BvhFile) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame local rotations (T, J, 4) scalar-last and translations (T, J, 3), file units.

    A joint's position channels, where present, replace its OFFSET (the common convention; Bandai
    files repeat the OFFSET there and carry the root translation on Hips).
    """
    num_frames = len(bvh.motion)
    quats = np.empty((num_frames, len(bvh.joints), 4))
    quats[:] = (0.0, 0.0, 0.0, 1.0)
    trans = np.empty((num_frames, len(bvh.joints), 3))
    by_order: dict[str, tuple[list[int], list[list[int]]]] = {}   # order → (joints, their columns)
    for j, (joint, start) in enumerate(zip(bvh.joints, bvh.channel_starts())):
        trans[:, j] = joint.offset
        rot_cols = []
        for k, name in enumerate(joint.channels):
            if name[1:].lower() == "position":
                trans[:, j, AXES[name[0].lower()]] = bvh.motion[:, start + k]
            else:
                rot_cols.append(start + k)
        if rot_cols:
            group = by_order.setdefault(joint.rotation_order, ([], []))
            group[0].append(j)
            group[1].append(rot_cols)
    for order, (joints, cols) in by_order.items():   # one call per rotation order, not per joint
        quats[:, joints] = euler_to_quat(order, bvh.motion[:, np.array(cols)])
    return quats, trans


def bvh_positions(bvh: BvhFile, fps: float | None = None,
                  end_sites: list[int] | None = None) -> np.ndarray:
    """World positions (T, J, 3) of every joint in file units, resampled to ``fps`` if given;
    with ``end_sites`` (joint indices), those joints' End Site positions appended."""
    if fps is not None and abs(bvh.fps - fps) > 1e-6 and len(bvh.motion) > 1:
        # only the source frames the output frames blend: a 120 fps clip read at 20 fps needs a third
        i0, w = resample_pairs(len(bvh.motion), bvh.fps, fps)
        needed, where = np.unique(np.concatenate([i0, i0 + 1]), return_inverse=True)
        quats, trans = local_transforms(BvhFile(bvh.joints, bvh.frame_time, bvh.motion[needed], bvh.source))
        quats, trans = blend_local(quats, trans, where[:len(i0)], where[len(i0):], w)
    else:
        quats, trans = local_transforms(bvh)
    tips = []
    for j in end_sites or []:
        tip = bvh.joints[j].end_site
        if tip is None:
            raise ValueError(f"joint '{bvh.joints[j].name}' has no End Site")
        tips.append((j, tip))
    return forward_kinematics(bvh.parents, quats, trans, tips)


# ---------------------------------------------------------------- import as canonical motion


def load_bvh(path: str | Path, joint_map: dict[str, str] | None = None, units: str | None = None,
             fps: float = CANONICAL_FPS, canonical: bool = True) -> Motion:
    """Read a BVH file as a canonical SMPL-22 motion (meters, Y up, ``fps``); the motion keeps
    the file and the mapping (``Motion.rig``) for exporting back onto the same rig."""
    from .rig import SourceRig

    bvh = read_bvh(path)
    names = bvh.names
    has_end = [j.end_site is not None for j in bvh.joints]
    # frame 0 gives the sides where names do not
    mapping = map_rig(names, bvh.parents, bvh_positions(_first_frame(bvh))[0], bvh.source,
                      joint_map, has_end)
    wanted = sorted(set(mapping.end_sites.values()))
    positions = bvh_positions(bvh, fps, wanted)
    tip = {j: positions[:, len(names) + k] for k, j in enumerate(wanted)}
    joints, filled = retarget(positions, mapping.joints,
                              {c: tip[j] for c, j in mapping.end_sites.items()})
    units, scale = unit_scale(units, joints, bvh.source)
    provenance = {"format": "bvh", "joint_scheme": mapping.method, "filled_joints": filled,
                  "units": units, "source_fps": round(bvh.fps, 4), "source_frames": len(bvh.motion)}
    motion = finish_import(joints * scale, bvh.source, "bvh", provenance, canonical, fps)
    yaw, offset = placement(joints * scale) if canonical else (0.0, np.zeros(3))
    rig = SourceRig(bvh, mapping, scale, yaw, offset, motion.joints, fps)
    return motion.with_(rig=rig)


def _first_frame(bvh: BvhFile) -> BvhFile:
    return BvhFile(bvh.joints, bvh.frame_time, bvh.motion[:1], bvh.source)
