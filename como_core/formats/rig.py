"""What a BVH import keeps so that an edited motion can go back onto the file's own rig, and how
a project file (.como) stores it: the hierarchy as BVH text with one frame, every frame's channel
values as an array (exact, not rounded to text), and the mapping and placement as JSON."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..canonical import uncanonicalize
from ..errors import MotionFormatError
from ..kinematics import resample_times
from ..limits import check_duration, check_rate
from ..motion import CANONICAL_FPS
from ..skeleton import SMPL22
from .bvh import BvhFile, dump_bvh, parse_bvh
from .rig_mapping import RigMapping


@dataclass(frozen=True, eq=False)
class SourceRig:
    bvh: BvhFile                 # the file as parsed: hierarchy, channels, every frame
    mapping: RigMapping          # canonical joint → file joint (or End Site), synthesized ones
    scale: float                 # file units → metres
    yaw: float                   # canonical = R_y(-yaw) (scale · file positions − offset)
    offset: np.ndarray           # (3,) metres
    joints: np.ndarray           # (T, 22, 3) the canonical motion as imported (its fps)
    fps: float                   # the import's frame rate (20)

    def to_file(self, canonical: np.ndarray) -> np.ndarray:
        """Canonical joints (metres, placed) → positions in the file's space and units."""
        return uncanonicalize(canonical, self.yaw, self.offset) / self.scale

    def describe(self) -> list[str]:
        """'Hips → pelvis' lines in canonical joint order (for `como info`)."""
        names = self.bvh.names
        order = {c: k for k, c in enumerate(SMPL22.joints)}
        pairs = sorted([(names[j], c) for c, j in self.mapping.joints.items()] +
                       [(f"End Site of {names[j]}", c) for c, j in self.mapping.end_sites.items()],
                       key=lambda p: order[p[1]])
        return [f"{name} → {canon}" for name, canon in pairs]

    def to_json(self) -> tuple[dict, np.ndarray]:
        """(the JSON object a project stores, the (T, C) float64 channel values beside it)."""
        bvh = self.bvh
        names = {"joints": self.mapping.joints, "end_sites": self.mapping.end_sites}
        return ({"hierarchy": dump_bvh(BvhFile(bvh.joints, bvh.frame_time, bvh.motion[:1], bvh.source)),
                 "frame_time": float(bvh.frame_time), "source": bvh.source,
                 **{k: {c: int(j) for c, j in v.items()} for k, v in names.items()},
                 "method": self.mapping.method, "synthesized": list(self.mapping.synthesized),
                 "scale": float(self.scale), "yaw": float(self.yaw),
                 "offset": [float(v) for v in self.offset]},
                np.asarray(bvh.motion, dtype=np.float64))


def _number(meta: dict, key: str, where: str) -> float:
    value = meta.get(key)
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not np.isfinite(value):
        raise MotionFormatError(where, f"field 'rig.{key}' must be a finite number, got {str(value)[:40]!r}")
    return float(value)


def _joint_table(meta: dict, key: str, bvh: BvhFile, where: str) -> dict[str, int]:
    table = meta.get(key)
    if not isinstance(table, dict):
        raise MotionFormatError(where, f"field 'rig.{key}' must be an object")
    for canon, j in table.items():
        if canon not in SMPL22.joints:
            raise MotionFormatError(where, f"field 'rig.{key}': {canon[:40]!r} is not a canonical joint")
        if type(j) is not int or not 0 <= j < len(bvh.joints):
            raise MotionFormatError(where, f"field 'rig.{key}.{canon}' must be a joint index of the "
                                           f"hierarchy (0..{len(bvh.joints) - 1}), got {str(j)[:40]!r}")
        if key == "end_sites" and bvh.joints[j].end_site is None:
            raise MotionFormatError(where, f"field 'rig.{key}.{canon}': joint {bvh.names[j]!r} has no End Site")
    return dict(table)


def source_rig_from_json(meta: object, motion: np.ndarray, joints: np.ndarray, where: str) -> SourceRig:
    """The SourceRig a project stored (``to_json``), every field checked; ``joints`` is the
    project's source motion (canonical, 20 fps), which the rig's frames must span."""
    if not isinstance(meta, dict):
        raise MotionFormatError(where, f"field 'rig' must be an object, got {type(meta).__name__}")
    text, source = meta.get("hierarchy"), meta.get("source", "")
    if not isinstance(text, str) or not isinstance(source, str):
        raise MotionFormatError(where, "fields 'rig.hierarchy' and 'rig.source' must be strings")
    frame_time = _number(meta, "frame_time", where)
    problem = check_rate(1.0 / frame_time) if frame_time > 0 else "the frame time must be positive"
    if problem:
        raise MotionFormatError(where, f"field 'rig.frame_time': {problem}")
    shape = parse_bvh(text, f"{where} [rig.hierarchy]")
    channels = sum(len(j.channels) for j in shape.joints)
    if (motion.ndim != 2 or motion.shape[1] != channels or len(motion) == 0
            or not np.issubdtype(motion.dtype, np.floating) or not np.isfinite(motion).all()):
        raise MotionFormatError(f"{where} [rig_motion]", f"must be finite (T, {channels}) channel values "
                                                         f"for the hierarchy, got {motion.dtype} {motion.shape}")
    problem = check_duration(len(motion), 1.0 / frame_time)
    if problem:
        raise MotionFormatError(f"{where} [rig_motion]", problem)
    spans = len(resample_times(len(motion), 1.0 / frame_time, CANONICAL_FPS))
    if spans != len(joints):
        raise MotionFormatError(f"{where} [rig_motion]", f"{len(motion)} frames at {1 / frame_time:g} fps give "
                                                         f"{spans} at 20 fps, the source has {len(joints)}")
    bvh = BvhFile(shape.joints, frame_time, motion.astype(np.float64), source)
    found, ends = _joint_table(meta, "joints", bvh, where), _joint_table(meta, "end_sites", bvh, where)
    method, synthesized = meta.get("method"), meta.get("synthesized")
    if not isinstance(method, str) or not isinstance(synthesized, list) or not all(
            isinstance(c, str) and c in SMPL22.joints for c in synthesized):
        raise MotionFormatError(where, "fields 'rig.method' (a string) and 'rig.synthesized' "
                                       "(canonical joint names) are malformed")
    if "pelvis" not in found:
        raise MotionFormatError(where, "field 'rig.joints' maps no pelvis")
    offset = meta.get("offset")
    if not isinstance(offset, list) or len(offset) != 3:
        raise MotionFormatError(where, "field 'rig.offset' must be 3 numbers")
    offset = np.array([_number({"offset": v}, "offset", where) for v in offset])
    scale = _number(meta, "scale", where)
    if scale <= 0:
        raise MotionFormatError(where, f"field 'rig.scale' must be positive, got {scale:g}")
    return SourceRig(bvh, RigMapping(found, method, list(synthesized), ends), scale,
                     _number(meta, "yaw", where), offset, np.asarray(joints), CANONICAL_FPS)
