"""HumanML3D features against the vendored HumanML3D sample (tests/fixtures/humanml3d, MIT).

The sample pair is new_joint_vecs/012314.npy (170 rows, made by HumanML3D from a 171-frame clip)
and new_joints/012314.npy (170 frames, HumanML3D's own decoding of those rows).
"""

from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from como_core.errors import MotionFormatError
from como_core.features import (
    canonical_placement,
    denormalize,
    feature_blocks,
    features_to_joints,
    features_to_joints_torch,
    joints_to_features,
    load_mean_std,
    normalize,
    reference_bone_lengths,
    uniform_skeleton,
)
from como_core.skeleton import KIT21, SMPL22, mirror_joints

FIXTURES = Path(__file__).parent / "fixtures" / "humanml3d"
BLOCK_NAMES = ("root", "positions", "rotations", "velocities", "contacts")


@pytest.fixture(scope="module")
def sample():
    joints = np.load(FIXTURES / "new_joints" / "012314.npy")       # (170, 22, 3)
    vecs = np.load(FIXTURES / "new_joint_vecs" / "012314.npy")     # (170, 263)
    return joints, vecs


def _block_errors(ours, theirs, skeleton=SMPL22):
    blocks = feature_blocks(skeleton)
    spans = {name: getattr(blocks, name) for name in BLOCK_NAMES}
    return {name: float(np.abs(ours[:, sl] - theirs[:, sl]).max()) for name, sl in spans.items()}


def _yaw(joints, angle, offset):
    """Turn a clip about the world Y axis and shift it (what canonical placement must undo)."""
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return joints @ rot.T + np.asarray(offset)


def _missing_frame(joints, vecs):
    """Frame 170 of the clip HumanML3D encoded: frame 169 plus the last velocity row, rotated back
    to the world with the heading decoded from the angular velocities."""
    blocks = feature_blocks()
    yaw = 2.0 * vecs[:-1, 0].astype(np.float64).sum()
    local = vecs[-1, blocks.velocities].reshape(-1, 3).astype(np.float64)
    return joints[-1] + _yaw(local, -yaw, 0.0)


# ---------------------------------------------------------------- layout

def test_blocks_tile_the_row():
    for skeleton, dim in ((SMPL22, 263), (KIT21, 251)):
        b = feature_blocks(skeleton)
        assert b.dim == dim == skeleton.feature_dim
        spans = [getattr(b, n) for n in BLOCK_NAMES]
        assert spans[0].start == 0 and spans[-1].stop == dim
        assert all(a.stop == c.start for a, c in zip(spans, spans[1:]))
    b = feature_blocks(SMPL22)
    assert (b.positions, b.rotations, b.velocities, b.contacts) == (
        slice(4, 67), slice(67, 193), slice(193, 259), slice(259, 263))


# ---------------------------------------------------------------- proof 1: decoding

def test_decoding_reproduces_humanml3d_joints(sample):
    joints, vecs = sample
    recovered = features_to_joints(vecs)
    err = np.abs(recovered - joints).max()
    print(f"\ndecode max abs error vs new_joints: {err:.2e} m")
    assert recovered.shape == joints.shape and recovered.dtype == np.float32
    assert err < 1e-5   # measured 2.4e-7


# ---------------------------------------------------------------- proof 2: encoding

def test_encoding_reproduces_humanml3d_features(sample):
    joints, vecs = sample
    ours = joints_to_features(joints)
    assert ours.shape == (169, 263) and ours.dtype == np.float32
    err = _block_errors(ours, vecs[:169])
    print("\nencode max abs error per block, first 169 rows:",
          {k: f"{v:.2e}" for k, v in err.items()})
    # The Gaussian-smoothed heading near the end sees frame 170, which new_joints lacks; that
    # alone moves the last rows (rows < 120 agree to 1.4e-4). Measured: root 3.0e-4,
    # positions 6.8e-3, rotations 1.3e-2, velocities 4.1e-4, contacts 0.
    limits = {"root": 5e-4, "positions": 1e-2, "rotations": 2e-2, "velocities": 6e-4, "contacts": 0}
    for name, limit in limits.items():
        assert err[name] <= limit, (name, err[name])


def test_encoding_with_the_missing_frame_is_exact(sample):
    joints, vecs = sample
    full = np.concatenate([joints, _missing_frame(joints, vecs)[None]])    # (171, 22, 3)
    err = _block_errors(joints_to_features(full), vecs)
    print("\nencode max abs error per block, all 170 rows with frame 170 rebuilt:",
          {k: f"{v:.2e}" for k, v in err.items()})
    # measured: root 1.3e-7, positions 2.1e-7, rotations 7.7e-6, velocities 3.4e-7, contacts 0
    limits = {"root": 1e-6, "positions": 1e-6, "rotations": 3e-5, "velocities": 1e-6, "contacts": 0}
    for name, limit in limits.items():
        assert err[name] <= limit, (name, err[name])


def test_contacts_are_binary_and_follow_the_threshold(sample):
    joints, _ = sample
    contacts = joints_to_features(joints)[:, feature_blocks().contacts]
    assert set(np.unique(contacts)) <= {0.0, 1.0}
    assert joints_to_features(joints, contact_threshold=0.0)[:, -4:].sum() == 0
    assert joints_to_features(joints, contact_threshold=1e9)[:, -4:].min() == 1


# ---------------------------------------------------------------- proof 3: round trips

@pytest.mark.parametrize("variant", ["mirrored", "turned", "spinning"])
def test_round_trip_returns_the_placed_clip(sample, variant):
    joints, _ = sample
    if variant == "mirrored":
        clip = _yaw(mirror_joints(joints), 0.7, (1.5, 0.3, -2.0))
    elif variant == "turned":
        clip = _yaw(joints, -2.4, (-0.4, -0.1, 3.0))
    else:  # turns 4 degrees a frame on top of its own turning: faces -Z several times
        root = joints[:, :1] * [1, 0, 1]
        clip = np.stack([_yaw(j - r, 0.07 * t, r[0]) for t, (j, r) in enumerate(zip(joints, root))])
    recovered = features_to_joints(joints_to_features(clip))
    expected = canonical_placement(clip)[:-1]
    err = np.abs(recovered - expected).max()
    print(f"\nround trip ({variant}) max abs error: {err:.2e} m")
    assert err < 1e-5   # measured 2e-7 on all three


@settings(max_examples=15, deadline=None)
@given(angle=st.floats(-np.pi, np.pi), dx=st.floats(-5, 5), dy=st.floats(-1, 1),
       dz=st.floats(-5, 5))
def test_features_ignore_where_the_clip_stands(sample, angle, dx, dy, dz):
    joints, _ = sample
    base = joints_to_features(joints[:60])
    moved = joints_to_features(_yaw(joints[:60].astype(np.float64), angle, (dx, dy, dz)))
    blocks = feature_blocks()
    continuous = np.r_[0:blocks.contacts.start]
    np.testing.assert_allclose(moved[:, continuous], base[:, continuous], atol=1e-4)


def _synthetic_clip(skeleton, frames=80, seed=0):
    """A rest pose from the skeleton's raw offsets, wobbling and walking a turning path."""
    rng = np.random.default_rng(seed)
    lengths = np.full(skeleton.num_joints, 0.15)
    r_hip, l_hip, r_sh, l_sh = skeleton.face_joints
    lengths[[r_hip, l_hip]] = 0.1
    for sh in (r_sh, l_sh):     # shoulders wider than hips, or HumanML3D's IK forward vanishes
        lengths[[sh, skeleton.parents[sh]]] = 0.25
    rest = np.zeros((skeleton.num_joints, 3))
    for parent, child in skeleton.bones():
        rest[child] = rest[parent] + skeleton.raw_offsets[child] * lengths[child]
    rest[:, 1] += 1.0
    t = np.arange(frames)[:, None, None]
    wobble = 0.03 * np.sin(0.2 * t + rng.uniform(0, 6, (1, skeleton.num_joints, 3)))
    return np.stack([_yaw(rest + w, 0.05 * k, (0.02 * k, 0.0, 0.01 * k))
                     for k, w in enumerate(wobble)])


def test_kit_skeleton_round_trip():
    clip = _synthetic_clip(KIT21)
    features = joints_to_features(clip, KIT21)
    assert features.shape == (79, 251)
    recovered = features_to_joints(features, KIT21)
    assert np.abs(recovered - canonical_placement(clip, KIT21)[:-1]).max() < 1e-5


def test_bad_shapes_are_reported():
    with pytest.raises(MotionFormatError, match="22 joints"):
        joints_to_features(np.zeros((10, 21, 3)))
    with pytest.raises(MotionFormatError, match="2 frames"):
        joints_to_features(np.zeros((1, 22, 3)))
    with pytest.raises(MotionFormatError, match="263"):
        features_to_joints(np.zeros((10, 251)))
    with pytest.raises(MotionFormatError, match="251"):
        features_to_joints_torch(torch.zeros(10, 263), KIT21)


# ---------------------------------------------------------------- proof 4: normalization

def test_normalize_round_trip(sample):
    _, vecs = sample
    mean, std = load_mean_std(FIXTURES, SMPL22)
    assert mean.shape == std.shape == (263,) and mean.dtype == np.float32
    normed = normalize(vecs, mean, std)
    assert abs(float(normed.mean())) < 1.0 and float(normed.std()) < 5.0   # roughly unit scale
    np.testing.assert_allclose(denormalize(normed, mean, std), vecs, atol=1e-5)
    t = [torch.from_numpy(a) for a in (vecs, mean, std)]
    np.testing.assert_allclose(denormalize(normalize(*t), *t[1:]).numpy(), vecs, atol=1e-5)


def test_zero_std_is_guarded():
    x = np.array([[1.0, 2.0, 3.0]], dtype=np.float32)
    mean = np.array([0.5, 2.0, 1.0], dtype=np.float32)
    std = np.array([2.0, 0.0, 1e-12], dtype=np.float32)
    normed = normalize(x, mean, std)
    assert np.isfinite(normed).all()
    np.testing.assert_allclose(normed, [[0.25, 0.0, 2.0]])
    np.testing.assert_allclose(denormalize(normed, mean, std), x)
    normed_t = normalize(torch.from_numpy(x), torch.from_numpy(mean), torch.from_numpy(std))
    np.testing.assert_allclose(normed_t.numpy(), normed)


def _stats_dir(tmp_path, mean, std):
    for name, arr in (("Mean.npy", mean), ("Std.npy", std)):
        if arr is not None:
            np.save(tmp_path / name, arr)
    return tmp_path


@pytest.mark.parametrize("mean, std, culprit, message", [
    (np.zeros(263), None, "Std.npy", "file not found"),
    (np.zeros(262), np.ones(262), "Mean.npy", r"expected \(263,\)"),
    (np.zeros(263), np.ones((1, 263)), "Std.npy", "shape"),
    (np.zeros(263), np.r_[np.ones(262), np.nan], "Std.npy", "NaN or infinite values .* 262"),
    (np.r_[np.inf, np.zeros(262)], np.ones(263), "Mean.npy", "NaN or infinite"),
    (np.zeros(263), -np.ones(263), "Std.npy", "negative"),
])
def test_load_mean_std_names_the_bad_file(tmp_path, mean, std, culprit, message):
    directory = _stats_dir(tmp_path, mean, std)
    with pytest.raises(MotionFormatError, match=message) as info:
        load_mean_std(directory, SMPL22)
    assert info.value.source.endswith(culprit)


def test_load_mean_std_rejects_garbage_and_mismatches(tmp_path):
    (tmp_path / "Mean.npy").write_bytes(b"not a numpy file")
    np.save(tmp_path / "Std.npy", np.ones(263))
    with pytest.raises(MotionFormatError, match="readable") as info:
        load_mean_std(tmp_path)
    assert info.value.source.endswith("Mean.npy")
    np.save(tmp_path / "Mean.npy", np.zeros(251))
    with pytest.raises(MotionFormatError, match=r"\(251,\)") as info:   # no skeleton: must agree
        load_mean_std(tmp_path)
    assert info.value.source.endswith("Std.npy")
    with pytest.raises(MotionFormatError, match=r"\(263,\)"):
        load_mean_std(FIXTURES, KIT21)


# ---------------------------------------------------------------- proof 5: torch

def test_torch_decoding_agrees_with_numpy(sample):
    joints, vecs = sample
    numpy_joints = features_to_joints(vecs)
    single = features_to_joints_torch(torch.from_numpy(vecs))
    assert single.shape == (170, 22, 3) and single.dtype == torch.float32
    err = np.abs(single.numpy() - numpy_joints).max()
    print(f"\ntorch vs numpy decoding (float32): {err:.2e} m")
    assert err < 1e-5   # float32 cumulative sums; measured ~1e-6
    mirrored = joints_to_features(mirror_joints(joints))                 # (169, 263)
    batch = torch.from_numpy(np.stack([vecs[:169], mirrored])).double()  # (2, 169, 263)
    out = features_to_joints_torch(batch)
    assert out.shape == (2, 169, 22, 3)
    np.testing.assert_allclose(out[0].numpy(), numpy_joints[:169], atol=1e-6)
    np.testing.assert_allclose(out[1].numpy(), features_to_joints(mirrored), atol=1e-6)


def test_torch_decoding_is_differentiable(sample):
    _, vecs = sample
    features = torch.from_numpy(vecs[:40]).double().requires_grad_(True)
    features_to_joints_torch(features).pow(2).sum().backward()
    grad, blocks = features.grad, feature_blocks()
    assert torch.isfinite(grad).all()
    assert grad[:, :4].abs().sum() > 0 and grad[:, blocks.positions].abs().sum() > 0
    assert grad[:, blocks.rotations.start:].abs().sum() == 0   # decoding reads root + positions
    small = torch.from_numpy(vecs[:6]).double().requires_grad_(True)
    assert torch.autograd.gradcheck(lambda f: features_to_joints_torch(f), (small,))


# ---------------------------------------------------------------- one body

def test_reference_bone_lengths_are_the_sample_body(sample):
    joints, _ = sample
    lengths = reference_bone_lengths()
    assert lengths.shape == (21,)
    per_frame = SMPL22.bone_lengths(joints.astype(np.float64))
    assert np.abs(per_frame - lengths).max() < 1e-5     # HumanML3D gave the clip this body
    assert 0.38 < lengths[SMPL22.bones().index((1, 4))] < 0.41       # left thigh, meters


def test_uniform_skeleton_keeps_directions_and_sets_lengths(sample):
    joints, _ = sample
    target = reference_bone_lengths()
    # already on the reference body: nothing moves
    assert np.abs(uniform_skeleton(joints, target) - joints).max() < 1e-5
    # a 30 % larger person with the same motion comes back to the reference body and path
    assert np.abs(uniform_skeleton(joints * 1.3, target) - joints).max() < 1e-5
    # a different body: lengths follow the target, bone directions stay
    target2 = target * np.linspace(0.8, 1.2, 21)
    out = uniform_skeleton(joints, target2).astype(np.float64)
    np.testing.assert_allclose(SMPL22.bone_lengths(out), np.broadcast_to(target2, (170, 21)),
                               atol=1e-5)
    par, chi = np.array(SMPL22.bones()).T

    def directions(j):
        bone = j[:, chi] - j[:, par]
        return bone / np.linalg.norm(bone, axis=-1, keepdims=True)

    np.testing.assert_allclose(directions(out), directions(joints.astype(np.float64)), atol=1e-5)
    legs = [SMPL22.bones().index(b) for b in ((1, 4), (4, 7))]
    scale = target2[legs].sum() / target[legs].sum()
    np.testing.assert_allclose(out[:, 0], joints[:, 0] * scale, atol=1e-5)
