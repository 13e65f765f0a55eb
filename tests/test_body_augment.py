"""Decoder training on other bodies: random bone lengths, extra turning, features recomputed."""

import numpy as np
import pytest
import torch

from como_core.canonical import heading_angles
from como_core.codebook import TRAJECTORY_CODEBOOK
from como_core.features import REFERENCE_SAMPLE, features_to_joints, joints_to_features, reference_bone_lengths
from como_core.posecodes import encode
from como_core.skeleton import SMPL22
from como_core.training.body_augment import (
    BodyAugment,
    add_turning,
    augmented_window,
    random_bone_lengths,
    rest_stature,
)


@pytest.fixture(scope="module")
def clip():
    """The bundled HumanML3D clip as the dataset stores a clip: the joints its features decode to."""
    joints = np.load(REFERENCE_SAMPLE).astype(np.float64)
    feats = joints_to_features(joints)
    n = (len(feats) // 4) * 4
    return features_to_joints(feats[:n]), feats[:n]


def test_random_bodies_span_the_statures_and_keep_left_and_right_alike():
    ref = reference_bone_lengths()
    rng = np.random.default_rng(1)
    aug = BodyAugment()
    statures, ratios = [], []
    for _ in range(200):
        lengths = random_bone_lengths(rng, ref, aug)
        statures.append(rest_stature(lengths))
        ratios.append(lengths / ref)
        for k, (_, child) in enumerate(SMPL22.bones()):
            m = [c for _, c in SMPL22.bones()].index(SMPL22.mirror[child])
            assert lengths[k] == pytest.approx(lengths[m] * ref[k] / ref[m])
    assert 1.4 - 1e-9 <= min(statures) < 1.45 and 1.95 < max(statures) <= 2.0 + 1e-9
    # per segment, relative to the body's overall scale, within the jitter
    rel = np.array(ratios) / np.median(np.array(ratios), axis=1, keepdims=True)
    assert rel.min() > (1 - 0.15) / (1 + 0.15) - 1e-9 and rel.max() < (1 + 0.15) / (1 - 0.15)
    assert rel.std() > 0.05


def test_the_reference_body_without_turning_gives_back_the_stored_window(clip):
    joints, feats = clip
    ref = reference_bone_lengths()
    same = BodyAugment(jitter=0.0, stature=(rest_stature(ref),) * 2, turn_prob=0.0)
    stored = encode(joints, TRAJECTORY_CODEBOOK)
    levels, f, mask = augmented_window(joints, 5, 16, np.random.default_rng(0), same,
                                       TRAJECTORY_CODEBOOK, ref)
    assert mask.all() and f.shape == (64, 263) and levels.shape == (16, 74)
    assert (levels == stored[5:21]).mean() > 0.99
    np.testing.assert_allclose(f[:, :4], feats[20:84, :4], atol=2e-3)


def test_a_new_body_decodes_to_its_bone_lengths_on_the_clip_floor(clip):
    joints, _ = clip
    ref = reference_bone_lengths()
    aug = BodyAugment(stature=(1.9, 1.9), turn_prob=0.0)
    rng = np.random.default_rng(3)
    lengths = random_bone_lengths(np.random.default_rng(3), ref, aug)
    levels, f, mask = augmented_window(joints, 0, 16, rng, aug, TRAJECTORY_CODEBOOK, ref)
    decoded = features_to_joints(f)
    np.testing.assert_allclose(np.median(SMPL22.bone_lengths(decoded), axis=0), lengths, rtol=0.02)
    assert abs(decoded[..., 1].min()) < 0.05          # the clip's floor, not lifted or sunk
    assert (levels == encode(decoded, TRAJECTORY_CODEBOOK)[:16]).mean() > 0.9


def test_turning_adds_the_asked_yaw_rate_and_keeps_the_path_length(clip):
    joints, _ = clip
    turned = add_turning(joints, 60.0)
    seconds = (len(joints) - 1) / 20.0
    extra = np.unwrap(heading_angles(turned) - heading_angles(joints))
    assert np.degrees(extra[-1] - extra[0]) == pytest.approx(60.0 * seconds, abs=0.5)
    step = lambda j: np.linalg.norm(np.diff(j[:, 0], axis=0), axis=-1)   # noqa: E731
    np.testing.assert_allclose(step(turned), step(joints), atol=1e-6)
    np.testing.assert_allclose(SMPL22.bone_lengths(turned), SMPL22.bone_lengths(joints), atol=1e-5)
    # the turn codes see it: a still-standing clip reads "turns left" throughout
    turn = TRAJECTORY_CODEBOOK.num_categories - 2
    levels = encode(add_turning(np.repeat(joints[:1], 80, axis=0), 90.0), TRAJECTORY_CODEBOOK)
    assert (levels[:, turn] == 3).all()


def test_training_batches_move_windows_onto_other_bodies_and_fine_tune_from_weights(tiny_dataset,
                                                                                    tmp_path):
    from como_core.models.checkpoint import save_checkpoint
    from como_core.models.decoder import Decoder, DecoderConfig, load_decoder
    from como_core.training.dataset import load_split
    from como_core.training.train_decoder import TrainConfig, make_batch, train_decoder

    train = load_split(tiny_dataset, "train", TRAJECTORY_CODEBOOK)
    mean, std = np.load(tiny_dataset / "Mean.npy"), np.load(tiny_dataset / "Std.npy")
    plain, moved = (make_batch(train, np.random.default_rng(4),
                               TrainConfig(batch_size=6, window_steps=8, mirror_prob=0.0,
                                           body_prob=p, stature_min=1.9, stature_max=2.0), mean, std)
                    for p in (0.0, 1.0))
    # the same windows, on a taller body: the decoded joints are farther from the pelvis
    reach = lambda f: np.abs(features_to_joints(f * std + mean)[:, 1:, 1]).mean()  # noqa: E731
    for b in range(6):
        if plain[2][b].all():
            assert reach(moved[1][b].numpy()) > 1.1 * reach(plain[1][b].numpy())

    cfg = DecoderConfig.for_codebook("trajectory", code_dim=24, width=24, depth=1)
    torch.manual_seed(123)             # not the run's own seed-0 initialization
    start = Decoder(cfg)
    start.set_normalization(mean, std)
    save_checkpoint(tmp_path / "start", start, {"config": start.config_dict()})
    train_decoder(tiny_dataset, tmp_path / "run", TrainConfig(steps=1, batch_size=4, val_every=1, lr=0.0,
                                                              warmup_steps=0, min_lr_ratio=1.0,
                                                              body_prob=1.0, init=str(tmp_path / "start")),
                  cfg, progress=False, echo=lambda s: None)
    tuned = load_decoder(tmp_path / "run" / "last")
    for a, b in zip(start.state_dict().values(), tuned.state_dict().values()):
        assert torch.equal(a, b)       # learning rate 0: the run kept the weights it started from
    # the decoder alone can be packaged (the generator's files are someone else's to write)
    from como_core.training.package import package_default

    report = package_default(tmp_path / "run" / "last", None, tmp_path / "pkg",
                             np.zeros((3, 74), np.int64))
    assert sorted(p.name for p in (tmp_path / "pkg").iterdir()) == ["decoder.json", "decoder.safetensors"]
    assert report["half_precision_error_mm"] < 1.0
