"""Importers on real files: Bandai BVH, DeepMimic, HumanML3D .npy, NPZ; retargeting and units."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from como_core.canonical import heading_angles
from como_core.formats import load_motion, save_motion
from como_core.formats.bvh import BvhFile, BvhJoint, bvh_positions, dump_bvh, load_bvh, parse_bvh, read_bvh
from como_core.skeleton import SMPL22

J = SMPL22.index
FEET = [J("L_ankle"), J("R_ankle"), J("L_foot"), J("R_foot")]
# Clips whose actor spends a good part upside down or lying: judged on their last frame only.
ACROBATIC = {"backflip", "cartwheel", "roll", "getup_facedown", "getup_faceup", "crawl"}


def assert_looks_like_a_person(joints: np.ndarray, upright: bool = True) -> None:
    bones = SMPL22.bone_lengths(joints)
    assert bones.min() > 0.02, "a bone collapsed"
    assert (bones.std(axis=0) < 1e-4).all(), f"bone lengths change over time: {bones.std(axis=0).max()}"
    lowest_foot = joints[:, FEET, 1].min(axis=1)
    assert abs(lowest_foot.min()) < 1e-5, "floor is not at the lowest foot point"
    assert (lowest_foot < 0.1).mean() > 0.5, "feet are off the floor most of the time"
    head_up = joints[:, J("head"), 1] - joints[:, J("pelvis"), 1]
    assert head_up[-1] > 0.1
    if upright:
        assert (head_up > 0).mean() > 0.95, "head is not above the pelvis"
    # canonical placement: root at the origin, facing +Z, the left hip on +X
    assert np.allclose(joints[0, 0, [0, 2]], 0, atol=1e-5)
    assert abs(heading_angles(joints[:1])[0]) < 1e-4
    assert joints[0, J("L_hip"), 0] > joints[0, J("R_hip"), 0]


def test_bandai_samples_import_as_people(bandai_samples):
    for path in bandai_samples:
        motion = load_motion(path)
        assert motion.fps == 20 and motion.skeleton is SMPL22
        assert motion.provenance["joint_scheme"] == "bandai" and motion.provenance["units"] == "cm"
        src = motion.provenance["source_frames"]
        assert motion.num_frames == (src - 1) * 2 // 3 + 1
        assert_looks_like_a_person(motion.joints)
        height = motion.joints[0, J("head"), 1]
        assert 1.2 < height < 1.9, f"{path.name}: head at {height:.2f} m"


def test_walk_moves_forward(bandai_samples):
    walk = load_motion(next(p for p in bandai_samples if "walk" in p.name))
    travel = walk.joints[-1, 0] - walk.joints[0, 0]
    assert travel[2] > 4.0 and abs(travel[0]) < 1.5, travel


@pytest.mark.parametrize("index", range(15))
def test_deepmimic_clips_import_as_people(deepmimic_clips, index):
    path = deepmimic_clips[index]
    name = path.stem.removeprefix("humanoid3d_")
    motion = load_motion(path)
    assert motion.fps == 20 and motion.source_format == "deepmimic"
    assert_looks_like_a_person(motion.joints, upright=name not in ACROBATIC)


def test_resampling_keeps_source_rate_when_asked(bandai_samples):
    bvh = read_bvh(bandai_samples[0])
    native = load_bvh(bandai_samples[0], fps=30, canonical=False)
    assert native.num_frames == len(bvh.motion)
    resampled = load_bvh(bandai_samples[0], canonical=False)
    # frame k at 20 fps is frame 1.5 k at 30 fps: even frames coincide exactly
    assert np.allclose(resampled.joints[::2], native.joints[::3][: len(resampled.joints[::2])], atol=1e-5)


def write(folder, text, name):
    (folder / name).write_text(text)
    return folder / name


def _rewrite(bvh: BvhFile, **changes) -> BvhFile:
    return BvhFile(**{**bvh.__dict__, **changes})


def test_bvh_variants_give_the_same_joints(bandai_samples, tmp_path):
    path = next(p for p in bandai_samples if "kick" in p.name)
    text = path.read_text()
    reference = load_bvh(path).joints

    crlf = write(tmp_path, text.replace("\n", "\r\n"), "crlf.bvh")
    assert np.allclose(load_bvh(crlf).joints, reference, atol=1e-6)
    old_mac = write(tmp_path, text.replace("\n", "\r"), "cr.bvh")
    assert np.allclose(load_bvh(old_mac).joints, reference, atol=1e-6)

    # meters instead of centimeters: the unit guess must notice
    bvh = read_bvh(path)
    starts = bvh.channel_starts()
    motion = bvh.motion.copy()
    joints = []
    for joint, start in zip(bvh.joints, starts):
        for k, ch in enumerate(joint.channels):
            if ch.endswith("position"):
                motion[:, start + k] *= 0.01
        joints.append(BvhJoint(joint.name, joint.parent, joint.offset * 0.01, joint.channels,
                               joint.end_site, joint.line))
    meters = write(tmp_path, dump_bvh(_rewrite(bvh, joints=tuple(joints), motion=motion)), "m.bvh")
    in_meters = load_bvh(meters)
    assert in_meters.provenance["units"] == "m"
    assert np.allclose(in_meters.joints, reference, atol=1e-5)


def test_three_channel_joints_and_other_rotation_orders(bandai_samples):
    """Rewrite every joint but the root as 3 rotation channels in XYZ order: same motion."""
    path = bandai_samples[0]
    bvh = read_bvh(path)
    reference = bvh_positions(bvh)
    joints, columns = [], []
    for i, (joint, start) in enumerate(zip(bvh.joints, bvh.channel_starts())):
        rot_cols = [start + k for k, c in enumerate(joint.channels) if c.endswith("rotation")]
        rot = Rotation.from_euler(joint.rotation_order, bvh.motion[:, rot_cols], degrees=True)
        if i <= 1:  # joint_Root and Hips keep positions (Hips carries the translation)
            pos_cols = [start + k for k, c in enumerate(joint.channels) if c.endswith("position")]
            columns += [bvh.motion[:, pos_cols], rot.as_euler("YXZ", degrees=True)]
            channels = ("Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation")
        else:
            columns.append(rot.as_euler("XYZ", degrees=True))
            channels = ("Xrotation", "Yrotation", "Zrotation")
        joints.append(BvhJoint(joint.name, joint.parent, joint.offset, channels, joint.end_site, joint.line))
    rewritten = parse_bvh(dump_bvh(_rewrite(bvh, joints=tuple(joints), motion=np.hstack(columns))))
    assert [len(j.channels) for j in rewritten.joints][2:] == [3] * (len(joints) - 2)
    assert np.abs(bvh_positions(rewritten) - reference).max() < 1e-3  # file units (cm)


def test_cmu_and_mixamo_names_and_user_maps(bandai_samples, tmp_path):
    path = bandai_samples[1]
    text = path.read_text()
    reference = load_bvh(path).joints
    cmu_names = {"Spine": "Spine", "Chest": "Spine1", "UpperLeg_L": "LeftUpLeg", "LowerLeg_L": "LeftLeg",
                 "Foot_L": "LeftFoot", "Toes_L": "LeftToeBase", "Shoulder_L": "LeftShoulder",
                 "UpperArm_L": "LeftArm", "LowerArm_L": "LeftForeArm", "Hand_L": "LeftHand"}
    cmu_names |= {k.replace("_L", "_R"): v.replace("Left", "Right") for k, v in cmu_names.items()}
    renamed = text
    for old, new in sorted(cmu_names.items(), key=lambda kv: -len(kv[0])):
        renamed = renamed.replace(f"JOINT {old}\n", f"JOINT {new}\n")
    cmu = load_bvh(write(tmp_path, renamed, "cmu.bvh"))
    assert cmu.provenance["joint_scheme"] == "cmu"
    assert np.allclose(cmu.joints, reference, atol=1e-6)

    mixamo = load_bvh(write(tmp_path, renamed.replace("JOINT Left", "JOINT mixamorig:Left")
                                .replace("JOINT Right", "JOINT mixamorig:Right"), "mixamo.bvh"))
    assert np.allclose(mixamo.joints, reference, atol=1e-6)

    odd = text.replace("JOINT LowerLeg_L\n", "JOINT knee of the left leg\n")
    by_topology = load_bvh(write(tmp_path, odd, "odd.bvh"))     # no scheme fits; the tree does
    assert by_topology.provenance["joint_scheme"] == "names+topology"
    assert np.allclose(by_topology.joints, reference, atol=1e-6)
    handless = text.replace("JOINT Hand_L\n", "JOINT thing\n")
    with pytest.raises(Exception, match="L_wrist not found.*Joints in the file: joint_Root, Hips.*--joint-map"):
        load_bvh(write(tmp_path, handless, "handless.bvh"))
    bandai_map = {"pelvis": "Hips", "spine1": "Spine", "spine3": "Chest", "neck": "Neck", "head": "Head"}
    for side in "LR":
        bandai_map |= {f"{side}_hip": f"UpperLeg_{side}", f"{side}_knee": f"LowerLeg_{side}",
                       f"{side}_ankle": f"Foot_{side}", f"{side}_foot": f"Toes_{side}",
                       f"{side}_collar": f"Shoulder_{side}", f"{side}_shoulder": f"UpperArm_{side}",
                       f"{side}_elbow": f"LowerArm_{side}", f"{side}_wrist": f"Hand_{side}"}
    bandai_map["L_knee"] = "knee of the left leg"
    mapped = load_bvh(write(tmp_path, odd, "odd.bvh"), joint_map=bandai_map)
    assert mapped.provenance["joint_scheme"] == "user"
    assert np.allclose(mapped.joints, reference, atol=1e-6)


def test_humanml3d_npy_joints_and_features(humanml3d_dir):
    joints = load_motion(humanml3d_dir / "new_joints" / "012314.npy")
    feats = load_motion(humanml3d_dir / "new_joint_vecs" / "012314.npy")
    assert joints.joints.shape == (170, 22, 3) and joints.fps == 20
    assert feats.features.shape == (170, 263)
    assert np.abs(feats.joints - joints.joints).max() < 1e-4


def test_npz_round_trip(tmp_path, humanml3d_dir):
    motion = load_motion(humanml3d_dir / "new_joints" / "012314.npy").with_(
        text="a person walks", levels=np.zeros((42, 70), dtype=np.int64))
    save_motion(motion, tmp_path / "clip.npz")
    back = load_motion(tmp_path / "clip.npz")
    assert np.array_equal(back.joints, motion.joints)
    assert back.text == "a person walks" and back.fps == 20
    assert np.array_equal(back.levels, motion.levels)
    with np.load(tmp_path / "clip.npz", allow_pickle=False) as data:
        assert data["joints"].dtype == np.float32
        assert json.loads(str(data["provenance"]))["array"] == "joints"


def test_npy_output_writes_joints_or_features(tmp_path, bandai_samples):
    motion = load_motion(bandai_samples[0])
    save_motion(motion, tmp_path / "j.npy")
    save_motion(motion, tmp_path / "f.npy", features=True)
    assert np.load(tmp_path / "j.npy").shape == motion.joints.shape
    assert np.load(tmp_path / "f.npy").shape == (motion.num_frames - 1, 263)
    back = load_motion(tmp_path / "f.npy")
    assert np.abs(back.joints - motion.joints[:-1]).max() < 1e-3


def test_forward_kinematics_agrees_with_bvhio(bandai_samples):
    """bvhio (PyPI) is an independent BVH implementation: our world positions must match it."""
    import bvhio
    path = bandai_samples[3]
    root = bvhio.readAsHierarchy(str(path))
    layout = root.layout()
    names = [joint.Name for joint, _, _ in layout]
    ours = bvh_positions(read_bvh(path))
    order = [read_bvh(path).names.index(n) for n in names]
    for frame in (0, len(ours) // 2, len(ours) - 1):
        root.loadPose(frame)
        theirs = np.array([[j.PositionWorld.x, j.PositionWorld.y, j.PositionWorld.z] for j, _, _ in layout])
        assert np.abs(ours[frame, order] - theirs).max() < 1e-3  # centimeters


def test_saved_files_get_the_usual_permissions(tmp_path, humanml3d_dir):
    import os
    import stat

    motion = load_motion(humanml3d_dir / "new_joints" / "012314.npy")
    save_motion(motion, tmp_path / "clip.bvh")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(tmp_path / "clip.bvh").st_mode) == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["clip.bvh"]  # no temporary file left behind
