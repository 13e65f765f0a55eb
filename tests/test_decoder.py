"""The decoder network, its loss, checkpoints, and the training loop on a tiny dataset."""

import json
import shutil
from dataclasses import asdict

import numpy as np
import pytest
import torch

from app.cli import main
from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.models.checkpoint import CheckpointError, read_checkpoint, save_checkpoint
from como_core.models.decoder import Decoder, DecoderConfig, load_decoder, reconstruction_loss
from como_core.training.dataset import load_split
from como_core.training.train_decoder import TrainConfig, evaluate, make_batch, train_decoder

TINY = DecoderConfig(code_dim=24, width=24, depth=1)


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def data_dir(tiny_dataset):
    return tiny_dataset


def _random_levels(rng, shape):
    return rng.integers(0, CB.sizes, size=shape + (70,))


def test_shapes_and_khot():
    model = Decoder(DecoderConfig())
    assert 1_000_000 < model.num_parameters() < 8_000_000            # "a few million"
    rng = np.random.default_rng(0)
    levels = torch.from_numpy(_random_levels(rng, (2, 7)))
    khot = model.khot(levels)                                          # (2, 7, 392)
    assert khot.shape == (2, 7, 392) and (khot.sum(-1) == 70).all()
    np.testing.assert_array_equal(khot.numpy(), CB.levels_to_khot(levels.numpy()))
    out = model(khot)
    assert out.shape == (2, 28, 263)
    assert torch.equal(out, model.forward_levels(levels))
    joints = model.decode_levels(levels[0].numpy())
    assert joints.shape == (28, 22, 3) and joints.dtype == np.float32
    assert Decoder(DecoderConfig(upsamplings=3, **{k: v for k, v in asdict(TINY).items()
                                                  if k != "upsamplings"}))(khot).shape == (2, 56, 263)
    with pytest.raises(ValueError, match="levels must have shape"):
        model.decode_levels(np.zeros((5, 69), int))
    with pytest.raises(ValueError, match="codebook"):
        Decoder(DecoderConfig(num_codes=400))


def test_loss_ignores_padding_and_weighs_velocity():
    torch.manual_seed(0)
    pred, target = torch.randn(2, 12, 263), torch.randn(2, 12, 263)
    mask = torch.ones(2, 12, dtype=torch.bool)
    mask[1, 8:] = False
    total, parts = reconstruction_loss(pred, target, mask)
    assert parts["loss"] == pytest.approx(parts["feature"] + 0.5 * parts["velocity"], rel=1e-5)
    changed = target.clone()
    changed[1, 8:] += 100.0                                             # padding only
    assert reconstruction_loss(pred, changed, mask)[0] == pytest.approx(float(total))
    assert float(reconstruction_loss(target, target)[0]) == 0.0


def test_a_few_training_steps_reduce_the_loss(data_dir):
    train = load_split(data_dir, "train")
    mean, std = np.load(data_dir / "Mean.npy"), np.load(data_dir / "Std.npy")
    cfg = TrainConfig(batch_size=8, window_steps=8)
    torch.manual_seed(0)
    model = Decoder(TINY)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    rng = np.random.default_rng(0)
    batch = make_batch(train, rng, cfg, mean, std)
    losses = []
    for _ in range(40):
        levels, target, mask = batch
        loss, _ = reconstruction_loss(model.forward_levels(levels), target, mask)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.7 * losses[0], losses[::10]


def test_mirrored_batches_pair_mirrored_grids_with_mirrored_motion(data_dir):
    train = load_split(data_dir, "train")
    mean, std = np.load(data_dir / "Mean.npy"), np.load(data_dir / "Std.npy")
    plain = make_batch(train, np.random.default_rng(3), TrainConfig(batch_size=6, mirror_prob=0.0), mean, std)
    flipped = make_batch(train, np.random.default_rng(3), TrainConfig(batch_size=6, mirror_prob=1.0), mean, std)
    # same windows (the flip draw comes after the window draw), mirrored
    np.testing.assert_array_equal(flipped[0].numpy(), CB.mirror_levels(plain[0].numpy()))
    assert not torch.equal(flipped[1], plain[1]) and torch.equal(flipped[2], plain[2])


def test_checkpoint_round_trip_gives_identical_outputs(tmp_path):
    torch.manual_seed(1)
    model = Decoder(TINY)
    model.set_normalization(np.arange(263, dtype=np.float32), np.full(263, 2.0, np.float32))
    save_checkpoint(tmp_path / "dec", model, {"config": model.config_dict(), "step": 7})
    loaded = load_decoder(tmp_path / "dec.safetensors")
    levels = _random_levels(np.random.default_rng(2), (9,))
    np.testing.assert_array_equal(loaded.decode_levels(levels), model.eval().decode_levels(levels))
    x = model.khot(torch.from_numpy(levels)[None])
    assert torch.equal(loaded(x), model(x))
    assert read_checkpoint(tmp_path / "dec.json")[0]["step"] == 7


def test_checkpoint_errors_are_clear(tmp_path):
    model = Decoder(TINY)
    save_checkpoint(tmp_path / "a", model, {"config": model.config_dict()})
    save_checkpoint(tmp_path / "b", model, {"config": model.config_dict()})
    with pytest.raises(CheckpointError, match="missing"):
        load_decoder(tmp_path / "nothing")
    shutil.copy(tmp_path / "b.json", tmp_path / "a.json")              # a mixed pair
    with pytest.raises(CheckpointError, match="different saves"):
        load_decoder(tmp_path / "a")
    meta = json.loads((tmp_path / "b.json").read_text())
    meta["config"]["width"] = 32                                        # config ≠ weights
    (tmp_path / "b.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="do not match"):
        load_decoder(tmp_path / "b")
    (tmp_path / "b.safetensors").write_bytes(b"\x00" * 64)              # corrupt weights
    with pytest.raises(CheckpointError, match="safetensors"):
        load_decoder(tmp_path / "b")
    (tmp_path / "b.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="JSON"):
        load_decoder(tmp_path / "b")


def test_the_best_checkpoint_decodes_to_the_mpjpe_it_recorded(data_dir, tmp_path):
    """(Resume, interrupt and keeping the best: test_fit.py, for every trainer.)"""
    cfg = TrainConfig(steps=3, batch_size=4, window_steps=8, val_every=3, log_every=3, threads=1)
    first = train_decoder(data_dir, tmp_path, cfg, TINY, progress=False, echo=lambda s: None)
    assert first["step"] == 3 and first["best"]["step"] == 3
    assert 0 < first["best"]["mpjpe_local_mm"] and 0 < first["best"]["mpjpe_mm"]
    best = load_decoder(tmp_path / "best")
    recorded = read_checkpoint(tmp_path / "best")[0]["metrics"]["mpjpe_mm"]
    assert evaluate(best, load_split(data_dir, "val"))["mpjpe_mm"] == pytest.approx(recorded, rel=1e-5)


def test_cli_train_decoder(data_dir, tmp_path, capsys):
    out = tmp_path / "dec"
    args = ["train", "decoder", "--data", str(data_dir), "--out", str(out), "--steps", "2",
            "--val-every", "2", "--width", "16", "--depth", "1", "--batch-size", "2", "--threads", "1"]
    assert main(args) == 0
    assert "best val MPJPE" in capsys.readouterr().out
    assert (out / "best.safetensors").is_file() and (out / "train.log").is_file()
    assert main(["train", "decoder", "--data", str(tmp_path / "none"), "--out", str(out)]) == 2
