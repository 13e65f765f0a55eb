"""BVH export: round trips through our parser and through Blender's bundled importer.

Every clip at hand (the four Bandai samples, the DeepMimic clips, the HumanML3D sample) is exported
and read back twice: raw forward kinematics of the file (``bvh_positions``, no retargeting) and the
full importer (``load_bvh``, names mapped back through the ``smpl`` scheme, units guessed). The
target is DESIGN §7's ≤ 1 cm mean joint error; the bounds below sit a little above what is measured
(about 0.002 mm mean, 0.03 mm max: the clips are rigid, so only number formatting is lost).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from como_core.formats import load_motion, save_motion
from como_core.formats.bvh import bvh_positions, load_bvh, local_transforms, parse_bvh, read_bvh
from como_core.formats.bvh_writer import ROTATION_ORDERS, bvh_text, save_bvh
from como_core.motion import Motion
from como_core.skeleton import SMPL22

from support import WAIT_S

ROOT = Path(__file__).resolve().parents[1]
TARGET_MEAN_M = 0.01          # DESIGN §7 / the issue: ≤ 1 cm mean joint error
MEASURED_MEAN_M = 3e-6        # measured 0.5-2.3 µm per clip: %.6g formatting is all that is lost
MEASURED_MAX_M = 4e-5         # worst joint of any frame of any clip: 27 µm (the Bandai kick)
BLENDER_MEAN_M = 3e-6         # Blender computes in float32: measured 2.3 / 2.2 µm mean
BLENDER_MAX_M = 2e-5          # measured 5.8 / 10.4 µm max
LEAVES = ("head", "L_wrist", "R_wrist", "L_foot", "R_foot")


def clip_paths(shared_data: Path) -> list[Path]:
    bandai = sorted((shared_data / "samples").glob("*.bvh"))
    deepmimic = sorted((shared_data / "deepmimic").glob("*.txt"))
    assert len(bandai) == 4 and len(deepmimic) >= 15, (bandai, deepmimic)
    return bandai + deepmimic + [humanml3d_sample(shared_data)]


def humanml3d_sample(shared_data: Path) -> Path:
    """The vendored HumanML3D clip where there is one, else the shared sample."""
    vendored = ROOT / "tests" / "fixtures" / "humanml3d" / "new_joints" / "012314.npy"
    path = vendored if vendored.is_file() else shared_data / "humanml3d-sample" / "new_joints" / "012314.npy"
    assert path.is_file(), path
    return path


def in_smpl_order(bvh, positions: np.ndarray) -> np.ndarray:
    """Reorder (T, J, 3) joints from the file's depth-first order to SMPL-22 order, by name."""
    return positions[:, [bvh.names.index(name) for name in SMPL22.joints]]


def joint_errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    assert a.shape == b.shape, (a.shape, b.shape)
    return np.linalg.norm(np.asarray(a, np.float64) - np.asarray(b, np.float64), axis=-1)


@pytest.fixture(scope="module")
def round_trips(shared_data, tmp_path_factory) -> list[dict]:
    """Export every clip, read it back both ways; per clip the errors in meters."""
    out = tmp_path_factory.mktemp("bvh_export")
    rows = []
    for path in clip_paths(shared_data):
        motion = load_motion(path)
        target = out / f"{path.stem}.bvh"
        save_bvh(motion, target, rig="smpl")
        bvh = read_bvh(target)
        fk = joint_errors(in_smpl_order(bvh, bvh_positions(bvh)), motion.joints)
        back = load_bvh(target, canonical=False, fps=motion.fps)
        imported = joint_errors(back.joints, motion.joints)
        rows.append(dict(name=path.name, path=target, frames=motion.num_frames, fk=fk, imported=imported,
                         provenance=back.provenance))
    print("\nBVH export round trip (mean / max joint error, mm):")
    for r in rows:
        print(f"  {r['name']:45s} {r['frames']:4d} frames  FK {r['fk'].mean() * 1e3:.5f} / "
              f"{r['fk'].max() * 1e3:.4f}   load_bvh {r['imported'].mean() * 1e3:.5f} / "
              f"{r['imported'].max() * 1e3:.4f}")
    return rows


def test_round_trip_reproduces_the_joints(round_trips):
    assert len(round_trips) >= 20
    for r in round_trips:
        for how in ("fk", "imported"):
            err = r[how]
            assert err.mean() <= TARGET_MEAN_M, (r["name"], how, err.mean())
            assert err.mean() <= MEASURED_MEAN_M, (r["name"], how, err.mean())
            assert err.max() <= MEASURED_MAX_M, (r["name"], how, err.max())


def test_import_reads_the_export_as_smpl_in_meters(round_trips):
    for r in round_trips:
        p = r["provenance"]
        assert p["joint_scheme"] == "smpl" and p["units"] == "m" and p["filled_joints"] == [], (r["name"], p)
        assert p["source_frames"] == r["frames"]


def test_written_file_structure(shared_data, tmp_path):
    walk = load_motion(shared_data / "samples" / "dataset-1_walk_normal_001.bvh")
    target = tmp_path / "walk.bvh"
    save_motion(walk, target, rig="smpl")          # through the WRITERS table
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.bvh"], "a temporary file was left"
    bvh = read_bvh(target)
    assert sorted(bvh.names) == sorted(SMPL22.joints) and bvh.names[0] == "pelvis"
    by_name = {j.name: j for j in bvh.joints}
    for name, parent in zip(SMPL22.joints, SMPL22.parents):
        joint = by_name[name]
        assert (bvh.names[joint.parent] if joint.parent >= 0 else None) == \
            (SMPL22.joints[parent] if parent >= 0 else None), name
        assert joint.rotation_order == ROTATION_ORDERS[name]
        assert (joint.end_site is not None) == (name in LEAVES), name
    assert by_name["pelvis"].channels[:3] == ("Xposition", "Yposition", "Zposition")
    assert len(by_name["pelvis"].channels) == 6
    assert all(len(j.channels) == 3 for j in bvh.joints[1:])
    assert len(bvh.motion) == walk.num_frames and bvh.motion.shape[1] == 6 + 3 * 21
    assert bvh.frame_time == pytest.approx(1 / walk.fps, rel=1e-9)

    # T-pose-like rest: legs down, spine up, arms out along ±X, feet forward; the bone lengths
    # are the clip's.
    off = {j.name: j.offset for j in bvh.joints}
    assert off["L_knee"][1] < 0 and off["spine2"][1] > 0 and off["head"][1] > 0
    assert off["L_elbow"][0] > 0 > off["R_elbow"][0] and off["L_foot"][2] > 0
    assert off["L_hip"][0] > 0 > off["R_hip"][0] and off["L_collar"][0] > 0 > off["R_collar"][0]
    lengths = SMPL22.bone_lengths(walk.joints.astype(np.float64)).mean(axis=0)
    for (_, child), length in zip(SMPL22.bones(), lengths):
        assert np.linalg.norm(off[SMPL22.joints[child]]) == pytest.approx(length, abs=2e-6)


def test_other_rates_single_frames_and_one_rotation_order(shared_data):
    joints = load_motion(shared_data / "deepmimic" / "humanoid3d_spinkick.txt").joints
    for fps, frames, order in ((30.0, joints, None), (12.5, joints[:1], None), (20.0, joints, "ZXY")):
        bvh = parse_bvh(bvh_text(frames, fps, order=order))
        assert len(bvh.motion) == len(frames) and bvh.fps == pytest.approx(fps, rel=1e-8)
        if order:
            assert {j.rotation_order for j in bvh.joints} == {order}
        err = joint_errors(in_smpl_order(bvh, bvh_positions(bvh)), frames)
        assert err.max() < MEASURED_MAX_M, (fps, order, err.max())


def test_noisy_joints_error_stays_at_the_noise_level(shared_data):
    """Non-rigid input (bone lengths jitter): aiming bones from where FK put the parent keeps the
    error from adding up along chains. σ = 3 mm per axis (≈ 4.8 mm per joint) gives 3.8 mm mean,
    15 mm max (aiming from the observed parent instead: about twice that)."""
    motion = load_motion(humanml3d_sample(shared_data))
    noisy = motion.joints + np.random.default_rng(0).normal(0, 0.003, motion.joints.shape)
    bvh = parse_bvh(bvh_text(noisy, motion.fps))
    err = joint_errors(in_smpl_order(bvh, bvh_positions(bvh)), noisy)
    print(f"\nnoisy joints (σ 3 mm): mean {err.mean() * 1e3:.2f} mm, max {err.max() * 1e3:.2f} mm")
    assert err.mean() < 0.0042 and err.max() < 0.017, (err.mean(), err.max())


def test_euler_curves_have_no_flips(round_trips):
    """No ±180° or gimbal flips: a channel never steps much more than the joint really turns.

    Measured with the per-joint orders: 0 flips on all clips (single orders: ZXY 123, ZYX 93,
    YZX 84), and no step more than 23° above the true turn (knees swing up to 30° a frame).
    """
    for r in round_trips:
        bvh = read_bvh(r["path"])
        quats, _ = local_transforms(bvh)                                  # (T, J, 4)
        turn = np.degrees((Rotation.from_quat(quats[1:].reshape(-1, 4)).inv()
                           * Rotation.from_quat(quats[:-1].reshape(-1, 4))).magnitude())
        turn = turn.reshape(len(quats) - 1, -1)                            # (T-1, J)
        ends = bvh.channel_starts() + [len(j.channels) for j in bvh.joints]  # rotations come last
        step = np.stack([np.abs(np.diff(bvh.motion[:, e - 3:e], axis=0)).max(-1) for e in ends],
                        axis=1)                                             # (T-1, J)
        flips = step > 2 * turn + 10.0
        assert not flips.any(), (r["name"], int(flips.sum()), float((step - turn).max()))
        assert (step - turn).max() < 30.0, (r["name"], float((step - turn).max()))


# ---------------------------------------------------------------- Blender


def blender_positions(bvh_path: Path, json_path: Path) -> dict:
    blender = shutil.which("blender")
    if blender is None:
        if os.environ.get("COMO_SKIP_BLENDER") == "1":
            pytest.skip("Blender not on PATH and COMO_SKIP_BLENDER=1")
        pytest.fail("Blender (3.4) is not on PATH: install it, or set COMO_SKIP_BLENDER=1 to skip "
                    "the Blender import check")
    cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1",
           "--python", str(ROOT / "tests" / "blender_import.py"), "--", str(bvh_path), str(json_path)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=WAIT_S)
    assert done.returncode == 0 and json_path.is_file(), \
        f"Blender failed (rc {done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return json.loads(json_path.read_text())


@pytest.mark.blender
@pytest.mark.parametrize("clip", ["samples/dataset-1_walk_normal_001.bvh",
                                  "deepmimic/humanoid3d_cartwheel.txt"])
def test_blender_imports_the_same_motion(shared_data, tmp_path, clip):
    motion = load_motion(shared_data / clip)
    save_bvh(motion, tmp_path / "clip.bvh", rig="smpl")
    out = blender_positions(tmp_path / "clip.bvh", tmp_path / "clip.json")
    assert sorted(out["bones"]) == sorted(SMPL22.joints)
    # BVH frame i is Blender frame frame_start + i; the scene's fps is left as it was (the
    # importer's defaults do not touch it), so frames are compared by number, not by time.
    blender = np.array(out["frames"])               # (T, 22, 3) Blender axes, Z up
    assert blender.shape == (motion.num_frames, 22, 3)
    # The importer's default axis_forward='-Z', axis_up='Y' maps BVH (X, Y, Z) to Blender
    # (X, -Z, Y); back: BVH = (x, z, -y).
    ours = np.stack([blender[..., 0], blender[..., 2], -blender[..., 1]], axis=-1)
    ours = ours[:, [out["bones"].index(name) for name in SMPL22.joints]]
    err = joint_errors(ours, motion.joints)
    print(f"\nBlender import of {clip}: mean {err.mean() * 1e3:.5f} mm, max {err.max() * 1e3:.4f} mm")
    assert err.mean() <= TARGET_MEAN_M
    assert err.mean() <= BLENDER_MEAN_M and err.max() <= BLENDER_MAX_M, (err.mean(), err.max())


def test_save_bvh_refuses_other_skeletons(tmp_path):
    from como_core.skeleton import KIT21

    motion = Motion(joints=np.zeros((2, 21, 3), np.float32), fps=12.5, skeleton=KIT21)
    with pytest.raises(ValueError, match="SMPL-22"):
        save_bvh(motion, tmp_path / "kit.bvh")
    assert not list(tmp_path.iterdir())
