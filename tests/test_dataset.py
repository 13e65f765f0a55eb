"""The dataset build on small inputs: DeepMimic clips and a HumanML3D-layout stand-in made from
the vendored sample (the Bandai archives are not needed here)."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.errors import MotionFormatError
from como_core.features import features_to_joints, joints_to_features
from como_core.mirroring import mirror_features, mirror_text
from como_core.skeleton import BODY_PARTS, KIT21, SMPL22, mirror_joints
from como_core.training.dataset import BuildInputs, build_dataset, describe, load_split, load_stats, split_of_take
from como_core.training.sources import KIT_TO_SMPL
from como_core.training.texts import CONTENT_PHRASES, STYLE_PHRASES, TEST_TEMPLATES, TRAIN_TEMPLATES, clip_texts

FIXTURE = Path(__file__).parent / "fixtures" / "humanml3d"
SPLITS = ("train", "val", "test")


def make_humanml3d_standin(root: Path) -> Path:
    """Six clips cut from the sample (170 frames), some with mirrored 'M' copies (joints only,
    so the build computes their features), captions (one with a time span), split lists that
    put M000006 in train while 000006 is in test."""
    joints = np.load(FIXTURE / "new_joints" / "012314.npy")
    vecs = np.load(FIXTURE / "new_joint_vecs" / "012314.npy")
    for sub in ("new_joints", "new_joint_vecs", "texts"):
        (root / sub).mkdir(parents=True)
    for k in range(1, 7):
        a, b = 5 * k, 5 * k + 100 + 5 * k
        cid = f"{k:06d}"
        np.save(root / "new_joints" / f"{cid}.npy", joints[a:b])
        np.save(root / "new_joint_vecs" / f"{cid}.npy", vecs[a:b])
        np.save(root / "new_joints" / f"M{cid}.npy", mirror_joints(joints[a:b]))
        lines = [f"a person walks and turns {k}.#a/DET person/NOUN#0.0#0.0",
                 "someone moves the left arm.#x#nan#nan"]
        if k == 2:
            lines.append("they pause#x#1.0#3.0")
        (root / "texts" / f"{cid}.txt").write_text("\n".join(lines) + "\n")
    (root / "train.txt").write_text("000001\nM000001\n000002\nM000002\n000003\nM000003\nM000006\n")
    (root / "val.txt").write_text("000004\nM000004\n")
    (root / "test.txt").write_text("000005\nM000005\n000006\n")
    return root


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, deepmimic_clips):
    root = tmp_path_factory.mktemp("inputs")
    dm = root / "deepmimic"
    dm.mkdir()
    for f in deepmimic_clips:
        shutil.copy(f, dm / f.name)
    return BuildInputs(deepmimic=dm, humanml3d=[make_humanml3d_standin(root / "hml")])


@pytest.fixture(scope="module")
def built(tmp_path_factory, inputs):
    out = tmp_path_factory.mktemp("dataset")
    manifest = build_dataset(out, inputs, progress=False)
    return out, manifest, {s: load_split(out, s) for s in SPLITS}


def test_build_counts_every_clip_once(built):
    out, manifest, splits = built
    assert manifest["reused"] is False
    names = [c["name"] for s in splits.values() for c in s.clips]
    assert len(names) == len(set(names))
    # 15 DeepMimic + 6 clips + 6 mirrors + 1 segment sub-clip, none left out
    assert len(names) == 15 + 6 + 6 + 1 and manifest["skipped"] == []
    for split, s in splits.items():
        assert manifest["splits"][split]["clips"] == len(s)
        assert manifest["splits"][split]["frames"] == len(s.features) == len(s.joints)
        assert (s.steps * 4 == np.diff(np.append(s.frame_start, len(s.features)))).all()
        assert s.levels.dtype == np.int8 and len(s.levels) == s.steps.sum()
    assert "humanml3d:hml/000002#1-3" in names
    assert "\n".join(describe(manifest)).count("clips") >= 3


def test_arrays_agree_with_each_other(built):
    _, _, splits = built
    s = splits["train"]
    for i in range(len(s)):
        levels, feats, joints = s.clip(i)
        assert levels.shape == (len(feats) // 4, 70) and joints.shape == (len(feats), 22, 3)
        CB.validate_levels(levels)
        # the stored joints are what the stored features decode to
        assert np.abs(features_to_joints(feats) - joints).max() < 1e-6, s.clips[i]["name"]
    mean, std = load_stats(built[0])
    assert mean.shape == std.shape == (263,) and (std > 0).all()
    # computed over the training features and their mirror images: mirror-symmetric
    assert np.allclose(mirror_features(mean), mean, atol=1e-5)


def test_records_have_texts_and_keywords(built):
    _, _, splits = built
    for split, s in splits.items():
        for c in s.clips:
            assert c["split"] == split
            assert set(c["keywords"]) == set(BODY_PARTS) | {"mood"}
            assert c["texts"] and all(isinstance(t, str) and t for t in c["texts"])
            if c["source"] == "deepmimic":
                assert len(set(c["texts"])) >= 4 and c["content"] and c["keywords"]["mood"] == ""
    hml = {c["name"]: c for s in splits.values() for c in s.clips}
    assert hml["humanml3d:hml/000002#1-3"]["texts"] == ["they pause"]
    assert hml["humanml3d:hml/000002#1-3"]["frames"] == 40            # 1.0-3.0 s at 20 fps
    assert "a person walks and turns 3." in hml["humanml3d:hml/000003"]["texts"]


def test_splits_never_mix_takes(built):
    _, _, splits = built
    where: dict[str, set] = {}
    for split, s in splits.items():
        for c in s.clips:
            where.setdefault(c["take"], set()).add(split)
    assert all(len(v) == 1 for v in where.values()), where
    by_name = {c["name"]: split for split, s in splits.items() for c in s.clips}
    # the list names M000006 in train, but its take 000006 is a test take
    assert by_name["humanml3d:hml/M000006"] == by_name["humanml3d:hml/000006"] == "test"
    assert by_name["humanml3d:hml/000004"] == "val" and by_name["humanml3d:hml/000001"] == "train"
    assert by_name["humanml3d:hml/000002#1-3"] == by_name["humanml3d:hml/000002"]
    for name, split in by_name.items():
        if name.startswith("deepmimic/"):
            assert split == split_of_take(name)


def test_split_rule_is_deterministic_and_about_80_5_15():
    takes = [f"bandai-2/dataset-2_walk_normal_{k:04d}" for k in range(20000)]
    got = [split_of_take(t) for t in takes]
    assert got == [split_of_take(t) for t in takes]
    share = {s: got.count(s) / len(got) for s in SPLITS}
    assert abs(share["train"] - 0.80) < 0.015 and abs(share["val"] - 0.05) < 0.01
    assert abs(share["test"] - 0.15) < 0.015


def test_test_templates_are_never_used_for_training():
    assert not set(TRAIN_TEMPLATES) & set(TEST_TEMPLATES)
    for content in ("wave-left-hand", "walk", "backflip"):
        for style in ("exhausted", "normal", None):
            train = {t for k in range(30) for t in clip_texts(content, style, f"c{k}", test=False)}
            test = {t for k in range(30) for t in clip_texts(content, style, f"c{k}", test=True)}
            assert train and test and not train & test
    texts = clip_texts("dataset-2_wave-left-hand", "dataset-2_exhausted", "a clip", test=False)
    assert len(set(texts)) == 5 and all("left hand" in t for t in texts)
    assert clip_texts("walk", "happy", "k", False) == clip_texts("walk", "happy", "k", False)
    assert "foo bar" in clip_texts("foo-bar", None, "k", False)[0]   # unknown labels still speak
    assert all(CONTENT_PHRASES[c] for c in CONTENT_PHRASES) and "exhausted" in STYLE_PHRASES


def test_rerun_reuses_cache_until_an_input_changes(tmp_path, deepmimic_clips):
    dm = tmp_path / "dm"
    dm.mkdir()
    for f in deepmimic_clips[:3]:
        shutil.copy(f, dm / f.name)
    inputs = BuildInputs(deepmimic=dm)
    out = tmp_path / "ds"
    first = build_dataset(out, inputs, progress=False)
    assert first["reused"] is False
    stamp = (out / "train.safetensors").stat().st_mtime_ns
    again = build_dataset(out, inputs, progress=False)
    assert again["reused"] is True               # nothing re-imported (its time: bench_failures.py)
    assert (out / "train.safetensors").stat().st_mtime_ns == stamp
    assert again["splits"] == first["splits"]
    f = next(dm.iterdir())
    os.utime(f, ns=(f.stat().st_atime_ns, f.stat().st_mtime_ns + 10**9))
    assert build_dataset(out, inputs, progress=False)["reused"] is False
    assert build_dataset(out, inputs, progress=False, force=True)["reused"] is False


def test_windows_are_aligned_to_code_steps(built):
    s = built[2]["train"]
    rng = np.random.default_rng(0)
    levels, feats, mask = s.sample_windows(rng, 64, 12)
    assert levels.shape == (64, 12, 70) and feats.shape == (64, 48, 263) and mask.shape == (64, 48)
    for b in range(64):
        # find the window in its clip: its first level row and feature row start the same step
        real = int(mask[b].sum())
        assert real % 4 == 0 and mask[b, :real].all()
        found = False
        for i in range(len(s)):
            cl, cf, _ = s.clip(i)
            for k in range(s.steps[i]):
                if (real == 4 * min(12, s.steps[i] - k)
                        and np.array_equal(feats[b, :real], cf[4 * k:4 * k + real])
                        and np.array_equal(levels[b, :real // 4], cl[k:k + real // 4])):
                    found = True
                    # padding repeats the clip's last step and rows
                    assert (levels[b, real // 4:] == cl[-1]).all() and (feats[b, real:] == cf[-1]).all()
        assert found, b
    assert (~mask).any()        # some DeepMimic clips are shorter than 12 steps: padded


def test_mirror_features_equals_features_of_mirrored_joints():
    joints = np.load(FIXTURE / "new_joints" / "012314.npy")
    feats = joints_to_features(joints)
    np.testing.assert_allclose(mirror_features(feats), joints_to_features(mirror_joints(joints)),
                               atol=1e-5)
    np.testing.assert_array_equal(mirror_features(mirror_features(feats)), feats)
    assert mirror_text("wave the Left hand, turn right; L-knee") == "wave the Right hand, turn left; R-knee"
    assert mirror_text("spin clockwise") == "spin counterclockwise"


def test_kit_layout_is_mapped_onto_smpl(tmp_path):
    """A KIT-ML-layout folder (21 joints, millimeters, 12.5 fps) imports onto SMPL-22 at 20 fps."""
    smpl = np.load(FIXTURE / "new_joints" / "012314.npy")[::8][:20]        # 2.5 fps → stand-in
    kit = np.zeros((len(smpl), 21, 3), np.float32)
    for canon, name in KIT_TO_SMPL.items():
        kit[:, KIT21.index(name)] = smpl[:, SMPL22.index(canon)] * 1000.0
    for side in "LR":                                                       # toe tips: unmapped
        kit[:, KIT21.index(f"{side}_foot")] = kit[:, KIT21.index(f"{side}_mtoe")] + (0, 0, 50)
    root = tmp_path / "kit"
    (root / "new_joints").mkdir(parents=True)
    np.save(root / "new_joints" / "00001.npy", kit)
    manifest = build_dataset(tmp_path / "ds", BuildInputs(humanml3d=[root]), progress=False)
    (split,) = [s for s in SPLITS if manifest["splits"][s]["clips"]]
    s = load_split(tmp_path / "ds", split)
    assert s.clips[0]["source"] == "kit:kit"
    # 20 frames at 12.5 fps = 1.52 s → 31 frames at 20 fps → 7 steps of 4 frames
    assert s.steps.tolist() == [7]
    assert 1.2 < s.joints[:, 15, 1].max() < 2.2                          # head height in meters


def test_bad_humanml3d_folder_is_a_clear_error(tmp_path):
    (tmp_path / "x").mkdir()
    with pytest.raises(MotionFormatError, match="new_joints"):
        build_dataset(tmp_path / "ds", BuildInputs(humanml3d=[tmp_path / "x"]), progress=False)


def test_cli_data_build(tmp_path, inputs, capsys):
    out = tmp_path / "ds"
    args = ["data", "build", "--out", str(out), "--no-bandai", "--deepmimic",
            str(inputs.deepmimic), "--humanml3d", str(inputs.humanml3d[0])]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "train" in text and "frames" in text and "built in" in text
    assert json.loads((out / "manifest.json").read_text())["splits"]["train"]["clips"] > 0
    assert main(args) == 0 and "reused" in capsys.readouterr().out
    assert main(["data", "build", "--out", str(out), "--no-bandai", "--no-deepmimic"]) == 2
