"""Any rig in, the same rig out: rigs made here (tests/rigs.py) with other names, topologies,
rotation orders and frame rates; mapping by topology; same-rig export; `como decode`."""

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from como_core.codebook import TRAJECTORY_CODEBOOK
from como_core.errors import MotionFormatError
from como_core.formats import load_motion, save_motion
from como_core.formats.bvh import bvh_positions, load_bvh, read_bvh
from como_core.posecodes import encode
from como_core.skeleton import SMPL22

sys.path.insert(0, str(Path(__file__).parent))
from rigs import biped_rig, cc_rig, issue_rig, write_rig  # noqa: E402

WALK = "dataset-1_walk_normal_001.bvh"


@pytest.fixture
def como(capsys):
    """The `como` command line, in-process: (returncode, stdout, stderr)."""
    from app.cli import main

    def run(*args):
        capsys.readouterr()
        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return SimpleNamespace(returncode=code, stdout=out.out, stderr=out.err)
    return run


@pytest.fixture(scope="module")
def shared_samples(shared_data):
    return shared_data / "samples"


@pytest.fixture(scope="module")
def walk(shared_samples):
    return load_bvh(shared_samples / WALK)


def _mapped_error(motion, reference, mapping) -> float:
    """Max distance (m) of the joints the file has (not synthesized) from the reference's."""
    have = [SMPL22.index(c) for c in mapping.joints] + [SMPL22.index(c) for c in mapping.end_sites]
    return float(np.abs(motion.joints[:, have] - reference[:len(motion.joints), have]).max())


@pytest.mark.parametrize("rig, fps, order, scheme", [
    (issue_rig, 120, "XYZ", "names+topology"),
    (biped_rig, 30, "ZYX", "names+topology"),
    (cc_rig, 60, "YXZ", "names+topology"),
])
def test_foreign_rigs_import_with_no_map(tmp_path, walk, rig, fps, order, scheme):
    path = write_rig(tmp_path / "rig.bvh", walk.joints, rig(), fps=fps, order=order)
    motion = load_bvh(path)
    mapping = motion.rig.mapping
    assert motion.provenance["joint_scheme"] == scheme and motion.provenance["units"] == "cm"
    assert motion.provenance["source_fps"] == pytest.approx(fps, rel=1e-4)
    n = motion.num_frames                   # 30 fps cannot end on the last 20 fps frame
    assert n in (walk.num_frames, walk.num_frames - 1)
    # every file joint made from canonical joint c is the one mapped to c
    made_from = {pt: name for name, _, pt in rig() if isinstance(pt, str)}
    names = read_bvh(path).names
    assert {c: names[j] for c, j in mapping.joints.items()} == {c: made_from[c] for c in mapping.joints}
    assert set(mapping.joints) | set(mapping.synthesized) == set(SMPL22.joints)
    # the rig is rigid, the walk's synthesized spine2 is not: centimetres, not millimetres
    assert _mapped_error(motion, walk.joints[:n], mapping) < 0.03
    # what is synthesized lands near the real joint (interpolated along the chain)
    assert np.linalg.norm(motion.joints - walk.joints[:n], axis=-1).mean() < 0.02
    ignored = {names[j] for j in range(len(names))} - {names[j] for j in mapping.joints.values()}
    assert not any(w in n for n in mapping.joints for w in ("Index", "Thumb", "Finger", "Twist", "Prop"))
    assert any("Index" in n or "Finger" in n or "Twist" in n for n in ignored)


def test_the_issue_rig_synthesizes_spine_and_neck_and_info_prints_the_map(tmp_path, walk, como):
    path = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig(), fps=120, order="XYZ")
    mapping = load_bvh(path).rig.mapping
    assert set(mapping.synthesized) == {"spine1", "spine2", "neck"}
    assert mapping.joints["spine3"] == read_bvh(path).names.index("Spine")
    r = como("info", path)
    assert r.returncode == 0, r.stderr
    assert "LeftForeArm → L_elbow" in r.stdout and "Spine → spine3" in r.stdout
    assert "synthesized: spine1, spine2, neck" in r.stdout


def test_prefixes_and_separators(tmp_path, walk):
    rig = [(("mixamorig:" + n), ("mixamorig:" + p) if p else None, pt) for n, p, pt in issue_rig()]
    motion = load_bvh(write_rig(tmp_path / "mixamo.bvh", walk.joints, rig))
    assert _mapped_error(motion, walk.joints, motion.rig.mapping) < 2e-3
    dotted = [(n.replace("Left", "").replace("Right", "") + (".L" if "Left" in n else ".R" if "Right" in n else ""),
               (p.replace("Left", "").replace("Right", "") + (".L" if "Left" in p else ".R" if "Right" in p else ""))
               if p else None, pt) for n, p, pt in issue_rig()]
    motion = load_bvh(write_rig(tmp_path / "dotted.bvh", walk.joints, dotted))
    assert motion.rig.mapping.joints["L_wrist"] == read_bvh(tmp_path / "dotted.bvh").names.index("Hand.L")
    assert _mapped_error(motion, walk.joints, motion.rig.mapping) < 2e-3


def test_sides_from_geometry_when_names_have_none(tmp_path, walk):
    swap = {"Left": "A", "Right": "B"}          # A is the body's left, names do not say so
    rig = [(n.replace("Left", swap["Left"]).replace("Right", swap["Right"]),
            p.replace("Left", swap["Left"]).replace("Right", swap["Right"]) if p else None, pt)
           for n, p, pt in issue_rig()]
    motion = load_bvh(write_rig(tmp_path / "unsided.bvh", walk.joints, rig))
    names = read_bvh(tmp_path / "unsided.bvh").names
    assert names[motion.rig.mapping.joints["L_wrist"]] == "AHand"
    assert _mapped_error(motion, walk.joints, motion.rig.mapping) < 2e-3


def test_rigs_without_legs_or_with_a_wrong_map_fail_clearly(tmp_path, walk, como):
    armless = [r for r in issue_rig() if "Left" not in r[0] or "Leg" in r[0] or "Foot" in r[0] or "Toe" in r[0]]
    path = write_rig(tmp_path / "armless.bvh", walk.joints, armless)
    r = como("info", path)
    assert r.returncode == 2
    assert "L_wrist not found" in r.stderr and "Joints in the file: Hips, Spine" in r.stderr
    assert "--joint-map" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    # an inline map that names the missing hand fixes it... when the file has one
    r = como("info", path, "--joint-map", '{"L_wrist": "LeftPalm"}')
    assert r.returncode == 2 and "LeftPalm" in r.stderr and "not in the file" in r.stderr
    good = write_rig(tmp_path / "good.bvh", walk.joints, issue_rig())
    inline = como("info", good, "--joint-map", '{"L_wrist": "LeftHandIndex1"}')
    assert inline.returncode == 0, inline.stderr
    assert "LeftHandIndex1 → L_wrist" in inline.stdout and "user+names+topology" in inline.stdout
    (tmp_path / "map.json").write_text(json.dumps({"L_wrist": "LeftHand"}))
    assert como("info", good, "--joint-map", tmp_path / "map.json").returncode == 0
    r = como("info", good, "--joint-map", '{"L_wrist": ')
    assert r.returncode == 2 and "--joint-map: cannot read the joint map" in r.stderr


def _rotate_left_arm(joints: np.ndarray, frames: slice, degrees: float) -> np.ndarray:
    out = joints.astype(np.float64).copy()
    sh = SMPL22.index("L_shoulder")
    turn = Rotation.from_rotvec([-np.radians(degrees), 0, 0])
    for k in (SMPL22.index("L_elbow"), SMPL22.index("L_wrist")):
        out[frames, k] = out[frames, sh] + turn.apply(out[frames, k] - out[frames, sh])
    return out.astype(np.float32)


def test_same_rig_export_keeps_the_hierarchy_and_the_untouched_frames(tmp_path, walk):
    src = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig(), fps=120, order="XYZ")
    motion = load_bvh(src)
    edited = motion.with_(joints=_rotate_left_arm(motion.joints, slice(40, 80), 45.0))
    save_motion(edited, tmp_path / "out.bvh")                     # source rig: the default
    a, b = read_bvh(src), read_bvh(tmp_path / "out.bvh")
    assert b.names == a.names and b.frame_time == pytest.approx(a.frame_time)
    assert [j.channels for j in b.joints] == [j.channels for j in a.joints]
    assert all(np.allclose(x.offset, y.offset, atol=1e-4) for x, y in zip(a.joints, b.joints))
    assert len(b.motion) == len(a.motion)
    pa, pb = bvh_positions(a), bvh_positions(b)                   # file units: cm
    moved = np.flatnonzero(np.abs(pb - pa).max(axis=(1, 2)) > 0.1)
    assert moved.min() >= 39 * 6 and moved.max() <= 80 * 6        # 120 fps frames of 20 fps 40..79
    outside = np.setdiff1d(np.arange(len(pa)), np.arange(39 * 6, 80 * 6 + 1))
    assert np.abs(pb[outside] - pa[outside]).max() < 0.1          # 1 mm
    back = load_bvh(tmp_path / "out.bvh")
    err = np.linalg.norm(back.joints - edited.joints, axis=-1)[42:78]   # inside the edit
    assert err.mean() < 0.005 and err.max() < 0.02
    # fingers and the prop keep their local channels: they ride along with the hand
    starts = a.channel_starts()
    for name in ("LeftHandIndex1", "Prop_Sword"):
        j = a.names.index(name)
        cols = slice(starts[j], starts[j] + len(a.joints[j].channels))
        np.testing.assert_allclose(b.motion[:, cols], a.motion[:, cols], atol=1e-3)


def test_rig_option_and_a_length_change(tmp_path, walk, como):
    src = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig(), fps=60, order="ZXY")
    r = como("convert", src, tmp_path / "smpl.bvh", "--rig", "smpl")
    assert r.returncode == 0, r.stderr
    assert read_bvh(tmp_path / "smpl.bvh").names[0] == "pelvis"
    r = como("convert", src, tmp_path / "same.bvh")
    assert r.returncode == 0 and read_bvh(tmp_path / "same.bvh").names == read_bvh(src).names
    np.testing.assert_allclose(read_bvh(tmp_path / "same.bvh").motion, read_bvh(src).motion, atol=1e-3)
    r = como("convert", tmp_path / "smpl.bvh", tmp_path / "x.npz")
    assert r.returncode == 0
    r = como("convert", tmp_path / "x.npz", tmp_path / "y.bvh", "--rig", "source")
    assert r.returncode == 2 and "no source rig" in r.stderr
    motion = load_bvh(src)
    slow = motion.with_(joints=np.repeat(motion.joints, 2, axis=0)[:-1])   # twice as long
    save_motion(slow, tmp_path / "slow.bvh", rig="source")
    out = read_bvh(tmp_path / "slow.bvh")
    assert out.names == read_bvh(src).names and out.fps == pytest.approx(60, rel=1e-4)
    assert len(out.motion) == pytest.approx(2 * len(read_bvh(src).motion), abs=4)


def test_como_decode_writes_motion_and_refuses_bad_grids(tmp_path, shared_samples, como):
    r = como("encode", shared_samples / WALK, "--codebook", "trajectory", "-o", tmp_path / "grid.npz")
    assert r.returncode == 0, r.stderr
    for out in ("m.bvh", "m.npz"):
        r = como("decode", tmp_path / "grid.npz", "-o", tmp_path / out)
        assert r.returncode == 0, r.stderr
    levels = np.load(tmp_path / "grid.npz")["levels"]
    decoded = load_motion(tmp_path / "m.npz")
    assert decoded.num_frames == 4 * len(levels) and (decoded.levels == levels).all()
    assert read_bvh(tmp_path / "m.bvh").names[0] == "pelvis"
    r = como("decode", tmp_path / "grid.npz", "-o", tmp_path / "raw.npz", "--conform", "none")
    assert r.returncode == 0, r.stderr
    kept = {name: (encode(load_motion(tmp_path / name).joints, TRAJECTORY_CODEBOOK) == levels).mean()
            for name in ("m.npz", "raw.npz")}
    assert kept["m.npz"] > kept["raw.npz"], kept            # the pose and turn passes hold more codes
    np.savez(tmp_path / "paper.npz", levels=levels[:, :70])
    np.savez(tmp_path / "high.npz", levels=np.where(np.arange(74) == 3, 99, levels))
    np.savez(tmp_path / "none.npz", joints=np.zeros((4, 22, 3)))
    for grid, says in (("paper.npz", "70 categories per step; the decoder reads 74"),
                       ("high.npz", "levels"), ("none.npz", "field 'levels' is missing")):
        r = como("decode", tmp_path / grid, "-o", tmp_path / "bad.bvh")
        assert r.returncode == 2 and says in r.stderr and r.stderr.startswith("como: error:"), r.stderr
    assert not (tmp_path / "bad.bvh").exists()


def test_user_map_naming_a_joint_the_file_lacks(walk, tmp_path):
    path = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig())
    with pytest.raises(MotionFormatError, match="joint map names joints not in the file: neck: 'Neck'"):
        load_bvh(path, joint_map={"neck": "Neck"})


@pytest.mark.blender
def test_blender_imports_a_same_rig_export(tmp_path, walk):
    from test_bvh_export import blender_positions

    src = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig(), fps=60, order="XYZ")
    motion = load_bvh(src)
    save_motion(motion.with_(joints=_rotate_left_arm(motion.joints, slice(40, 80), 45.0)),
                tmp_path / "out.bvh")
    out = blender_positions(tmp_path / "out.bvh", tmp_path / "out.json")
    bvh = read_bvh(tmp_path / "out.bvh")
    assert sorted(out["bones"]) == sorted(bvh.names)
    blender = np.array(out["frames"])                    # (T, J, 3), Blender axes, file units
    ours_axes = np.stack([blender[..., 0], blender[..., 2], -blender[..., 1]], axis=-1)
    ours_axes = ours_axes[:, [out["bones"].index(n) for n in bvh.names]]
    err = np.linalg.norm(ours_axes - bvh_positions(bvh), axis=-1) / 100.0   # cm → m
    print(f"\nBlender import of a same-rig export: mean {err.mean() * 1e3:.4f} mm, max {err.max() * 1e3:.4f} mm")
    assert err.max() < 0.01


def test_the_studio_exports_onto_the_source_rig(tmp_path, walk):
    from engine import Session

    src = write_rig(tmp_path / "lab.bvh", walk.joints, issue_rig(), fps=60, order="XYZ")
    s = Session(threads=1, refine_edits=False)
    try:
        s.open(src)
        s.wait()
        s.export(tmp_path / "same.bvh")                       # the default: the source rig
        s.export(tmp_path / "smpl.bvh", rig="smpl")
        s.instruct("raise the left hand at the end")
        s.wait()
        s.export(tmp_path / "edited.bvh")
    finally:
        s.close()
    a = read_bvh(src)
    same, edited = read_bvh(tmp_path / "same.bvh"), read_bvh(tmp_path / "edited.bvh")
    assert same.names == edited.names == a.names and read_bvh(tmp_path / "smpl.bvh").names[0] == "pelvis"
    np.testing.assert_allclose(same.motion, a.motion, atol=1e-3)
    changed = np.flatnonzero(np.abs(edited.motion - a.motion).max(axis=1) > 1e-3)
    assert len(changed) and changed.min() > len(a.motion) // 2      # "at the end": the start is the source's
