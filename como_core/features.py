"""HumanML3D's per-frame motion features, both directions, for any Skeleton (SMPL22 263, KIT21 251).

A clip of T joint frames gives T-1 feature rows (row t also looks at frame t+1). Row layout:

    root (4)          angular velocity about Y (arcsin of the delta quaternion's y, a half-angle),
                      XZ velocity in the root's facing frame, root height
    positions         (J-1)*3 joint positions relative to the root XZ, in the facing frame
    rotations         (J-1)*6 joint rotations from HumanML3D-style IK, 6D (two matrix columns)
    velocities        J*3 frame-to-frame world displacement, rotated into the facing frame
    contacts (4)      left two then right two foot joints, 1 where the squared step < threshold

Decoding only needs the root block and the positions block; the rest is redundant on purpose
(the networks learn better with it). Quaternions here are w-first (w, x, y, z).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .canonical import canonicalize
from .errors import MotionFormatError
from .motion import check_joints
from .paths import REFERENCE_SAMPLE
from .skeleton import SMPL22, Skeleton

if TYPE_CHECKING:
    import torch

FORWARD_SMOOTHING = 20.0   # frames; sigma of the Gaussian over the facing direction used by IK
STD_EPS = 1e-8             # std entries below this count as zero (the feature is constant)


@dataclass(frozen=True)
class FeatureBlocks:
    root: slice        # 4: angular velocity, XZ velocity, height
    positions: slice   # (J-1)*3 root-relative positions
    rotations: slice   # (J-1)*6 6D joint rotations
    velocities: slice  # J*3 local joint velocities
    contacts: slice    # 4 foot contacts
    dim: int           # total row width


def feature_blocks(skeleton: Skeleton = SMPL22) -> FeatureBlocks:
    """Where each block sits in a feature row of this skeleton."""
    j = skeleton.num_joints
    sizes = (4, (j - 1) * 3, (j - 1) * 6, j * 3, 4)
    ends = np.cumsum(sizes)
    root, positions, rotations, velocities, contacts = (slice(int(e - s), int(e)) for s, e in zip(sizes, ends))
    return FeatureBlocks(root, positions, rotations, velocities, contacts, dim=int(ends[-1]))


# ---------------------------------------------------------------- quaternions (numpy, broadcasting)

def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def _qinv(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _qbetween(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The shortest-arc rotation taking direction u onto direction v (..., 3) -> (..., 4)."""
    w = np.sqrt((u * u).sum(-1) * (v * v).sum(-1)) + (u * v).sum(-1)
    q = np.concatenate([w[..., None], np.cross(u, v)], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    # u and v opposite (or v zero): no unique arc; take the half turn about an axis perpendicular
    # to u, which for a heading (u on the ground plane) is the vertical one.
    least = np.eye(3)[np.argmin(np.abs(u), axis=-1)]
    half_turn = np.concatenate([np.zeros_like(w)[..., None], _unit(np.cross(u, least))], axis=-1)
    return np.where(norm > 1e-12, q / np.maximum(norm, 1e-12), half_turn)


def _quat_to_6d(q: np.ndarray) -> np.ndarray:
    """(..., 4) -> (..., 6): the first two columns of the rotation matrix, column after column."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    col0 = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)
    col1 = np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], axis=-1)
    return np.concatenate([col0, col1], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


# ---------------------------------------------------------------- encoding

def _ik_forward(joints: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(T, 3) the forward HumanML3D's IK used: its hip term has the opposite sign to the shoulder
    term (the IK unpacks the face joints as l_hip, r_hip, ...), and across is made unit length
    before the cross product. The shoulders are wider than the hips, so it still points roughly
    forward; the released features were made this way, so the heading must be too."""
    r_hip, l_hip, r_sh, l_sh = skeleton.face_joints
    across = _unit((joints[:, l_hip] - joints[:, r_hip]) + (joints[:, r_sh] - joints[:, l_sh]))
    return np.cross(np.array([0.0, 1.0, 0.0]), across)


def canonical_placement(joints: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(T, J, 3) float64: lowest joint of the clip on y = 0, frame-0 root XZ at the origin,
    frame 0 facing +Z. Unlike canonical.canonicalize, the floor is the lowest of *all* joints,
    as HumanML3D measured it."""
    return canonicalize(joints, skeleton, floor="all", dtype=np.float64)


def _inverse_kinematics(pos: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(T, J, 3) -> (T, J, 4) HumanML3D-style joint quaternions; index 0 is the root's heading.

    The root turns the smoothed forward direction onto +Z (world -> facing frame). Each other
    joint holds the rotation of the bone ending at it: the local part of the shortest arc from
    its rest direction (skeleton.raw_offsets) to the bone. As in HumanML3D, every chain starts
    from the root's rotation, also the arm chains that branch off the spine.
    """
    from scipy.ndimage import gaussian_filter1d  # here: decoding (generate, the studio) never needs it

    fwd = _unit(gaussian_filter1d(_ik_forward(pos, skeleton), FORWARD_SMOOTHING, axis=0,
                                   mode="nearest"))
    root = _qbetween(fwd, np.broadcast_to([0.0, 0.0, 1.0], fwd.shape))   # (T, 4)
    # HumanML3D pins frame 0 to identity, so decoding (which starts at heading 0) returns the
    # placed clip itself; the first angular velocity then carries all of frame 1's heading.
    root[0] = (1.0, 0.0, 0.0, 0.0)
    quats = np.zeros(pos.shape[:2] + (4,))
    quats[..., 0] = 1.0
    quats[:, 0] = root
    for chain in skeleton.chains:
        parent_rot = root
        for parent, child in zip(chain[:-1], chain[1:]):
            rest = np.broadcast_to(skeleton.raw_offsets[child], (len(pos), 3))
            arc = _qbetween(rest, _unit(pos[:, child] - pos[:, parent]))     # (T, 4) global
            quats[:, child] = _qmul(_qinv(parent_rot), arc)
            parent_rot = arc
    return quats


def joints_to_features(joints: np.ndarray, skeleton: Skeleton = SMPL22,
                       contact_threshold: float = 0.002) -> np.ndarray:
    """(T, J, 3) joint positions -> (T-1, D) HumanML3D features, float32."""
    joints = check_joints(joints, "joints", skeleton.num_joints)
    if len(joints) < 2:
        raise MotionFormatError("joints", "features need at least 2 frames")
    pos = canonical_placement(joints, skeleton)                      # (T, J, 3)
    quats = _inverse_kinematics(pos, skeleton)                      # (T, J, 4)
    heading = quats[:, 0]                                           # (T, 4) world -> facing

    turn = _qmul(heading[1:], _qinv(heading[:-1]))                  # (T-1, 4) pure Y rotations
    # The shortest-arc heading flips quaternion sign when the body passes facing -Z; take each
    # turn with w >= 0 so its y is the short way round. HumanML3D skips this (its released
    # features get such a frame's turn backwards); on clips that never face -Z it is a no-op.
    turn = np.where(turn[:, :1] < 0, -turn, turn)
    ang_vel = np.arcsin(np.clip(turn[:, 2], -1.0, 1.0))             # (T-1,) half-angles
    # The root step into frame t+1 is expressed in frame t+1's facing frame (decoder mirrors it).
    root_vel = _qrot(heading[1:], pos[1:, 0] - pos[:-1, 0])[:, [0, 2]]  # (T-1, 2)
    root_y = pos[:-1, 0, 1]                                         # (T-1,)

    rel = pos.copy()
    rel[..., [0, 2]] -= pos[:, :1, [0, 2]]                          # height stays absolute
    rel = _qrot(heading[:, None], rel)[:, 1:]                       # (T, J-1, 3)
    rot6d = _quat_to_6d(quats[:, 1:])                               # (T, J-1, 6)
    local_vel = _qrot(heading[:-1, None], pos[1:] - pos[:-1])       # (T-1, J, 3)

    feet = list(skeleton.feet[0]) + list(skeleton.feet[1])
    step2 = ((pos[1:, feet] - pos[:-1, feet]) ** 2).sum(-1)          # (T-1, 4)
    contacts = (step2 < contact_threshold).astype(np.float64)

    n = len(pos) - 1
    out = np.concatenate([ang_vel[:, None], root_vel, root_y[:, None],
                          rel[:-1].reshape(n, -1), rot6d[:-1].reshape(n, -1),
                          local_vel.reshape(n, -1), contacts], axis=-1)
    return out.astype(np.float32)


# ---------------------------------------------------------------- decoding

def _split_root(features, skeleton: Skeleton):
    blocks = feature_blocks(skeleton)
    if features.shape[-2] == 0:
        raise MotionFormatError("features", "no feature rows to decode")
    if features.shape[-1] != blocks.dim:
        raise MotionFormatError("features", f"{skeleton.name} rows have {blocks.dim} values, "
                                f"got {features.shape[-1]}")
    rel = features[..., blocks.positions]
    return features[..., 0], features[..., 1:3], features[..., 3], rel


def features_to_joints(features: np.ndarray, skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(N, D) features -> (N, J, 3) float32 joints: integrate the root, add relative positions."""
    f = np.asarray(features, dtype=np.float64)
    if f.ndim != 2:
        raise MotionFormatError("features", f"expected (N, D) features, got shape {f.shape}")
    ang_vel, vel_xz, root_y, rel = _split_root(f, skeleton)
    n = len(f)
    # heading of frame t: sum of the turns of rows < t; a half-angle, so the yaw is twice it
    yaw = 2.0 * np.concatenate([[0.0], np.cumsum(ang_vel[:-1])])            # (N,)
    cos, sin = np.cos(yaw), np.sin(yaw)
    # undo the world -> facing rotation about Y; the step from row t-1 lands in frame t
    step_x = cos[1:] * vel_xz[:-1, 0] - sin[1:] * vel_xz[:-1, 1]            # (N-1,)
    step_z = sin[1:] * vel_xz[:-1, 0] + cos[1:] * vel_xz[:-1, 1]
    root = np.stack([np.concatenate([[0.0], np.cumsum(step_x)]), root_y,
                     np.concatenate([[0.0], np.cumsum(step_z)])], axis=-1)  # (N, 3)

    rel = rel.reshape(n, -1, 3)                                              # (N, J-1, 3)
    c, s = cos[:, None], sin[:, None]
    body = np.stack([c * rel[..., 0] - s * rel[..., 2] + root[:, :1],
                     rel[..., 1],
                     s * rel[..., 0] + c * rel[..., 2] + root[:, 2:]], axis=-1)
    return np.concatenate([root[:, None], body], axis=1).astype(np.float32)


def features_to_joints_torch(features: torch.Tensor, skeleton: Skeleton = SMPL22) -> torch.Tensor:
    """Differentiable features_to_joints: (B, N, D) -> (B, N, J, 3), or (N, D) -> (N, J, 3)."""
    import torch  # lazily: the CLI and importers should not pay torch's start-up

    if features.dim() not in (2, 3):
        raise MotionFormatError("features", "expected (N, D) or (B, N, D), "
                                f"got {tuple(features.shape)}")
    single = features.dim() == 2
    f = features[None] if single else features                              # (B, N, D)
    ang_vel, vel_xz, root_y, rel = _split_root(f, skeleton)
    zero = torch.zeros_like(ang_vel[:, :1])
    yaw = 2.0 * torch.cat([zero, torch.cumsum(ang_vel[:, :-1], dim=1)], dim=1)  # (B, N)
    cos, sin = torch.cos(yaw), torch.sin(yaw)
    step_x = cos[:, 1:] * vel_xz[:, :-1, 0] - sin[:, 1:] * vel_xz[:, :-1, 1]     # (B, N-1)
    step_z = sin[:, 1:] * vel_xz[:, :-1, 0] + cos[:, 1:] * vel_xz[:, :-1, 1]
    root_x = torch.cat([zero, torch.cumsum(step_x, dim=1)], dim=1)               # (B, N)
    root_z = torch.cat([zero, torch.cumsum(step_z, dim=1)], dim=1)
    root = torch.stack([root_x, root_y, root_z], dim=-1)                         # (B, N, 3)

    rel = rel.reshape(*rel.shape[:2], -1, 3)                                     # (B, N, J-1, 3)
    c, s = cos[..., None], sin[..., None]
    body = torch.stack([c * rel[..., 0] - s * rel[..., 2] + root_x[..., None],
                        rel[..., 1],
                        s * rel[..., 0] + c * rel[..., 2] + root_z[..., None]], dim=-1)
    out = torch.cat([root[:, :, None], body], dim=2)                            # (B, N, J, 3)
    return out[0] if single else out


# ---------------------------------------------------------------- normalization

def _guard_std(std):
    if type(std).__module__.startswith("torch"):
        import torch

        return torch.where(std.abs() < STD_EPS, torch.ones_like(std), std)
    return np.where(np.abs(std) < STD_EPS, 1.0, std).astype(np.asarray(std).dtype)


def normalize(features, mean, std):
    """(features - mean) / std; constant features (std ~ 0) are only centred. numpy or torch."""
    return (features - mean) / _guard_std(std)


def denormalize(features, mean, std):
    """Inverse of normalize."""
    return features * _guard_std(std) + mean


def _load_vector(path: Path, dim: int | None) -> np.ndarray:
    if not path.is_file():
        raise MotionFormatError(path, "file not found")
    try:
        arr = np.load(path, allow_pickle=False)
    except Exception as exc:  # numpy raises several types for a broken .npy
        raise MotionFormatError(path, f"not a readable .npy array ({exc})") from exc
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.number) or (dim and arr.shape[0] != dim):
        want = f"({dim},)" if dim else "a 1-D array"
        raise MotionFormatError(path, f"expected {want} numbers, got shape {arr.shape} {arr.dtype}")
    if not np.isfinite(arr).all():
        raise MotionFormatError(path, f"holds NaN or infinite values (first at index "
                                f"{int(np.argwhere(~np.isfinite(arr))[0][0])})")
    return arr.astype(np.float32)


def load_mean_std(directory, skeleton: Skeleton | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read Mean.npy and Std.npy from a directory; (D,) float32 each, checked against each other
    and, when given, the skeleton's feature size."""
    directory = Path(directory)
    dim = skeleton.feature_dim if skeleton is not None else None
    mean = _load_vector(directory / "Mean.npy", dim)
    std = _load_vector(directory / "Std.npy", dim or len(mean))
    if (std < 0).any():
        raise MotionFormatError(directory / "Std.npy", "holds negative standard deviations")
    return mean, std


# ---------------------------------------------------------------- one body for all data

def _leg_bones(skeleton: Skeleton) -> list[int]:
    """Indices (into skeleton.bones()) of thigh and shin: the bones of the left-foot chain whose
    rest direction points down. Their summed length is the leg length used to scale the root."""
    chain = next(c for c in skeleton.chains if skeleton.feet[0][0] in c)
    children = [c for _, c in skeleton.bones()]
    return [children.index(j) for j in chain[1:] if skeleton.raw_offsets[j][1] < -0.5]


def uniform_skeleton(joints: np.ndarray, target_lengths: np.ndarray,
                     skeleton: Skeleton = SMPL22) -> np.ndarray:
    """(T, J, 3) -> (T, J, 3): every bone set to target_lengths ((J-1,), skeleton.bones() order)
    keeping its direction; the root path scales by the leg-length ratio so strides still fit."""
    joints = np.asarray(joints, dtype=np.float64)
    target = np.asarray(target_lengths, dtype=np.float64)
    legs = _leg_bones(skeleton)
    source = skeleton.bone_lengths(joints[:1])[0]                            # (J-1,)
    scale = target[legs].sum() / max(source[legs].sum(), 1e-9)
    out = np.empty_like(joints)
    root = skeleton.parents.index(-1)
    out[:, root] = joints[:, root] * scale
    for k, (parent, child) in enumerate(skeleton.bones()):  # a parent is placed before its child
        bone = joints[:, child] - joints[:, parent]                          # (T, 3)
        length = np.linalg.norm(bone, axis=-1, keepdims=True)
        # a zero-length bone has no direction; fall back to its rest direction
        direction = np.where(length > 1e-9, bone / np.maximum(length, 1e-9),
                             skeleton.raw_offsets[child])
        out[:, child] = out[:, parent] + direction * target[k]
    return out.astype(np.float32)


def reference_bone_lengths(path: Path | str = REFERENCE_SAMPLE) -> np.ndarray:
    """(21,) SMPL22 bone lengths (skeleton.bones() order) of HumanML3D's common body, measured on
    the bundled sample clip (HumanML3D already gave every clip that body)."""
    joints = np.load(path).astype(np.float64)
    return np.median(SMPL22.bone_lengths(joints), axis=0)
