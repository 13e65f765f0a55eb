"""The edit pipeline after the plan: splicing an edited grid into motion, and `como edit`."""

from __future__ import annotations

import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from como_core.codebook import PAPER_CODEBOOK as CB
from como_core.editing.grid import ops
from como_core.editing.interpret.interpreter import interpret
from como_core.editing.motion import splice
from como_core.formats import load_motion
from como_core.paths import SAMPLES
from como_core.posecodes import encode

from support import WAIT_S

ROOT = Path(__file__).resolve().parents[1]
WALK = SAMPLES / "deepmimic_walk.txt"
L_WRIST = CB.skeleton.index("L_wrist")


@pytest.fixture(scope="module")
def walk_clip(deepmimic_clips) -> Path:
    return next(p for p in deepmimic_clips if p.name == "humanoid3d_walk.txt")


# -- splicing, with a decoder whose output we know -----------------------------------------------

def _turned(joints, yaw, shift):
    c, s = np.cos(yaw), np.sin(yaw)
    x, y, z = joints[..., 0], joints[..., 1], joints[..., 2]
    return np.stack([c * x + s * z + shift[0], y, -s * x + c * z + shift[2]], axis=-1)


class KnownDecoder:
    """A perfect decoder for one source: a step the source has decodes to the source's frames of
    that step (found by lining the grids up as splice.changed_steps does, stretched steps by
    nearest step), a changed step to the same frames with the left wrist 0.5 m higher; all of it
    turned and moved elsewhere on the floor, as a real decoder's own placement would be."""

    def __init__(self, joints, grid):
        self.joints, self.grid = np.asarray(joints, dtype=np.float64), np.asarray(grid)

    def source_step(self, i, p, q, Le):
        Ls = len(self.grid)
        if i < p:
            return i
        if i >= Le - q:
            return i - (Le - Ls)
        n, m = Ls - p - q, Le - p - q
        return p + min(n - 1, int((i - p + 0.5) * n / m)) if n > 0 else min(p, Ls - 1)

    def decode_levels(self, levels, conform=True):
        levels = np.asarray(levels)
        p, q = splice.changed_steps(self.grid, levels)
        frames = []
        for i, row in enumerate(levels):
            k = self.source_step(i, p, q, len(levels))
            block = self.joints[4 * k:4 * k + 4].copy()
            if not np.array_equal(row, self.grid[k]):
                block[:, L_WRIST, 1] += 0.5
            frames.append(block)
        return _turned(np.concatenate(frames), 0.7, (3.0, 0.0, -2.0)).astype(np.float32)


@pytest.fixture(scope="module")
def long_walk():
    """The vendored HumanML3D clip (170 frames, 42 steps) and its grid, cut to 40 steps."""
    joints = np.load(ROOT / "tests" / "fixtures" / "humanml3d" / "new_joints" / "012314.npy")
    joints = joints[:160].astype(np.float64)
    return joints, encode(joints)


def test_crossfade_of_an_unchanged_grid_is_the_source(long_walk):
    joints, grid = long_walk
    out = splice.crossfade(KnownDecoder(joints, grid), joints, grid, grid)
    assert np.allclose(out, joints[:4 * len(grid)], atol=1e-6)


def test_crossfade_keeps_the_source_outside_and_the_edit_inside(long_walk):
    joints, grid = long_walk
    plan = interpret("raise the left hand from 3 to 5 seconds", grid)
    edited = ops.apply_plan(grid, plan)
    p, q = splice.changed_steps(grid, edited)
    assert (p, len(grid) - q) == (15, 25)
    out = splice.crossfade(KnownDecoder(joints, grid), joints, grid, edited, margin=6)
    assert out.shape == (160, 22, 3)
    assert np.allclose(out[:57], joints[:57], atol=1e-5)            # before the seam's blend
    assert np.allclose(out[103:], joints[103:160], atol=1e-4)       # after it
    inside = out[63:97] - joints[63:97]                             # the decoded edit, in place
    # (at the source's bone lengths: this decoder's raise stretches the forearm, so the wrist
    # comes back along it to a third of a metre or so)
    assert (inside[:, L_WRIST, 1] > 0.3).all() and (inside[:, L_WRIST, 1] <= 0.5 + 1e-4).all()
    assert np.abs(np.delete(inside, L_WRIST, axis=1)).max() < 2e-3
    jumps = np.linalg.norm(np.diff(out, axis=0), axis=-1).max()
    assert jumps < np.linalg.norm(np.diff(joints, axis=0), axis=-1).max() + 0.5 / 6 * 2


def test_crossfade_after_a_time_stretch_shifts_the_rest(long_walk):
    joints, grid = long_walk
    edited = ops.time_stretch(grid, 10, 20, 1.5)
    out = splice.crossfade(KnownDecoder(joints, grid), joints, grid, edited)
    assert out.shape == (4 * len(edited), 22, 3) == (180, 22, 3)
    assert np.allclose(out[:30], joints[:30], atol=1e-5)
    # after the stretched window the source continues, 20 frames later, moved to fit the seam
    after, source = out[4 * 25 + 6:], joints[4 * 20 + 6:]
    def rel(j):
        return j - j[:, :1] * [1, 0, 1]

    assert np.allclose(rel(after)[:, :, 1], rel(source)[:, :, 1], atol=1e-4)
    assert np.allclose(np.linalg.norm(rel(after), axis=-1), np.linalg.norm(rel(source), axis=-1),
                       atol=1e-4)


def test_both_splices_share_a_signature(long_walk):
    joints, grid = long_walk
    edited = ops.shift_levels(grid, [0], 5, 9, -3)
    dec = KnownDecoder(joints, grid)
    for method in splice.SPLICES:
        out = splice.splice(method, dec, joints, grid, edited, margin=4)
        assert out.shape == (4 * len(edited), 22, 3) and np.isfinite(out).all()
    assert np.allclose(splice.decode_whole(dec, joints, grid, edited), dec.decode_levels(edited))
    with pytest.raises(ValueError, match="unknown splice"):
        splice.splice("glue", dec, joints, grid, edited)


# -- `como edit` ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_decoder(tmp_path_factory) -> Path:
    """A small untrained decoder checkpoint: the CLI's mechanics do not need a good one."""
    import torch

    from como_core.models.checkpoint import save_checkpoint
    from como_core.models.decoder import Decoder, DecoderConfig

    torch.manual_seed(0)
    model = Decoder(DecoderConfig(width=32, code_dim=32, depth=1))
    return save_checkpoint(tmp_path_factory.mktemp("dec") / "tiny", model,
                           {"kind": "decoder", "config": model.config_dict()})


def edit(*args):
    return main(["edit", *map(str, args)])


def test_edit_end_to_end_writes_the_edited_levels(walk_clip, tiny_decoder, tmp_path, capsys):
    out = tmp_path / "raised.npz"
    assert edit(walk_clip, "raise the left hand at the end", "-o", out, "--decoder", tiny_decoder) == 0
    printed = capsys.readouterr().out
    assert "steps 4-6" in printed and "L-wrist vs neck up/down position" in printed
    assert "below → above" in printed and f"wrote {out}" in printed
    grid = encode(load_motion(walk_clip).joints)
    expected = ops.apply_plan(grid, interpret("raise the left hand at the end", grid))
    result = load_motion(out)
    assert np.array_equal(result.levels, expected)
    assert result.joints.shape == (4 * len(grid), 22, 3) and result.fps == 20
    assert result.provenance["edits"] == ["raise the left hand at the end"]


def test_dry_run_prints_the_plan_and_writes_nothing(walk_clip, tmp_path, capsys):
    out = tmp_path / "never.npz"
    assert edit(walk_clip, "bend the left elbow more", "-o", out, "--dry-run") == 0
    printed = capsys.readouterr().out
    assert "L-elbow bend angle" in printed and "dry run: nothing written" in printed
    assert not out.exists() and not list(tmp_path.iterdir())


def test_edits_stack_through_the_npz(walk_clip, tiny_decoder, tmp_path, capsys):
    first, second = tmp_path / "one.npz", tmp_path / "two.npz"
    assert edit(walk_clip, "raise the left hand at the end", "-o", first, "--decoder", tiny_decoder) == 0
    assert edit(first, "keep both knees deeply bent", "-o", second, "--decoder", tiny_decoder,
                "--splice", "crossfade") == 0
    one, two = load_motion(first), load_motion(second)
    # the second edit starts from the first one's grid, not from a parse of its (decoded) joints
    plan = interpret("keep both knees deeply bent", one.levels)
    assert np.array_equal(two.levels, ops.apply_plan(one.levels, plan))
    above = CB.types["relpos_y"].words.index("above")
    wrist = next(c.id for c in CB.categories if c.name == "L-wrist vs neck")
    assert (two.levels[4:, wrist] == above).all()               # still raised from the first edit
    assert two.provenance["edits"] == ["raise the left hand at the end", "keep both knees deeply bent"]


def test_bvh_output_and_frames_selection(walk_clip, tiny_decoder, tmp_path, capsys):
    out = tmp_path / "sel.bvh"
    assert edit(walk_clip, "raise the left hand", "--frames", "8:16", "-o", out,
                "--decoder", tiny_decoder, "--splice", "crossfade") == 0
    assert "steps 2-4" in capsys.readouterr().out
    assert load_motion(out).num_frames == 26            # the source's 26 frames, its last 2 kept


def test_an_edit_that_leaves_the_end_keeps_the_frames_past_the_last_whole_step(walk_clip, tiny_decoder,
                                                                             tmp_path, capsys):
    """The walk has 26 frames, 6 whole code steps (24 frames): frames 24-25 are no step's, and an
    edit that does not touch the end keeps them, the source's pose continuing from the edit."""
    source = load_motion(walk_clip).joints
    kept, cut = tmp_path / "start.npz", tmp_path / "end.npz"
    assert edit(walk_clip, "raise the left hand at the start", "-o", kept, "--decoder", tiny_decoder) == 0
    assert edit(walk_clip, "raise the left hand at the end", "-o", cut, "--decoder", tiny_decoder) == 0
    edited = load_motion(kept).joints
    assert len(edited) == len(source) == 26 and load_motion(cut).num_frames == 24

    def shape(j):                       # pairwise joint distances: the pose, wherever it stands
        return np.linalg.norm(j[:, :, None] - j[:, None], axis=-1)
    assert np.allclose(shape(edited[24:]), shape(source[24:]), atol=1e-4)
    step = np.linalg.norm(edited[24, 0] - edited[23, 0])      # continues from the edit's last frame
    assert step == pytest.approx(np.linalg.norm(source[24, 0] - source[23, 0]), abs=0.02)


def test_speed_edits_change_the_length(walk_clip, tiny_decoder, tmp_path, capsys):
    out = tmp_path / "slow.npz"
    assert edit(walk_clip, "walk twice as slow", "-o", out, "--decoder", tiny_decoder) == 0
    assert "6 → 12 steps" in capsys.readouterr().out
    assert load_motion(out).joints.shape[0] == 48


@pytest.mark.parametrize("args, says", [
    (["do a backflip"], "could not understand the instruction"),
    (["raise the left hand", "--frames", "9:3"], "--frames"),
    (["raise the left hand", "--frames", "200:300"], "past the clip"),
    (["raise the left hand", "--llm", "http://127.0.0.1:9"], "no model"),
])
def test_errors_are_one_line_and_leave_no_file(walk_clip, tiny_decoder, tmp_path, capsys, monkeypatch,
                                               args, says):
    for name in ("COMO_LLM_MODEL", "COMO_LLM_CONFIG"):          # no model configured elsewhere
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "no-config"))
    out = tmp_path / "out.npz"
    assert edit(walk_clip, *args, "-o", out, "--decoder", tiny_decoder) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1 and err.startswith("como: error:")
    assert not out.exists()


def test_a_word_it_cannot_use_is_refused_with_what_it_understood(walk_clip, tiny_decoder, tmp_path,
                                                                  capsys):
    before = Path(walk_clip).read_bytes()
    out = tmp_path / "out.bvh"
    assert edit(walk_clip, "wave the left hand like a windmill", "-o", out, "--decoder", tiny_decoder) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "understood" in err and "'wave' (action: wave)" in err
    assert "not understood: 'windmill'" in err
    assert not out.exists() and Path(walk_clip).read_bytes() == before


def test_bad_output_name(walk_clip, tmp_path, capsys):
    assert edit(walk_clip, "raise the left hand", "-o", tmp_path / "x.txt") == 2
    assert "write .bvh or .npz" in capsys.readouterr().err


def test_llm_hook_says_when_the_protocol_is_missing(walk_clip, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "como_core.editing.llm.protocol", None)   # import fails
    assert edit(walk_clip, "raise the left hand", "--dry-run", "--llm", "http://127.0.0.1:9",
                "--model", "m") == 2
    assert "LLM protocol" in capsys.readouterr().err


def test_llm_edit_through_a_loopback_endpoint(walk_clip, tiny_decoder, tmp_path, capsys,
                                              monkeypatch):
    """`--llm URL --model M` runs the three-step protocol: the user's --frames skip step 1, then
    one question for the categories and one per category for its codes."""
    import json

    from llm_server import ScriptedLLM

    for name in ("COMO_LLM_API_KEY", "OPENAI_API_KEY", "COMO_LLM_CONFIG"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "no-config"))
    hand = next(c for c in CB.categories if c.meaning == "L-hand vs L-shoulder up/down position")
    answers = [json.dumps({"categories": [hand.id]}),
               json.dumps({"codes": [CB.code_id(hand.id, 2)] * 2})]
    out = tmp_path / "llm.npz"
    with ScriptedLLM(answers) as llm:
        assert edit(walk_clip, "lift the left hand", "--frames", "16:24", "-o", out,
                    "--decoder", tiny_decoder, "--llm", llm.base_url, "--model", "test-model") == 0
    assert len(llm.requests) == 2
    printed = capsys.readouterr().out
    assert "steps 4-6" in printed and "(test-model)" in printed
    levels = load_motion(out).levels
    assert (levels[4:6, hand.id] == 2).all()


def test_llm_unreachable_is_one_line(walk_clip, tmp_path, capsys, monkeypatch):
    import socket

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "no-config"))
    monkeypatch.delenv("COMO_LLM_CONFIG", raising=False)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert edit(walk_clip, "raise the left hand", "--dry-run", "--frames", "0:8",
                "--llm", f"http://127.0.0.1:{port}", "--model", "m") == 2
    err = capsys.readouterr().err
    assert "cannot reach the LLM" in err and err.count("\n") == 1


def test_the_command_line_process(tmp_path):
    """A real process: the plan on stdout, a one-line error and exit status 2 on stderr."""
    def run(*a):
        return subprocess.run([sys.executable, "-m", "app.cli", "edit", str(WALK), *a],
                              capture_output=True, text=True, timeout=WAIT_S, cwd=ROOT)

    ok = run("stop waving halfway", "--dry-run")
    assert ok.returncode == 0 and "stop wave" in ok.stdout
    bad = run("juggle three balls", "-o", str(tmp_path / "x.npz"))
    assert bad.returncode == 2 and bad.stderr.startswith("como: error: could not understand")
    assert not (tmp_path / "x.npz").exists()


def test_the_default_decoder_when_there_is_one(walk_clip, tmp_path, capsys):
    from app.commands.editing import decoder_path

    if decoder_path(types.SimpleNamespace(decoder=None), required=False) is None:
        pytest.skip("no trained decoder in como_core/assets/models or artifacts/decoder")
    out = tmp_path / "default.npz"
    assert edit(walk_clip, "keep both knees deeply bent", "-o", out) == 0
    assert np.isfinite(load_motion(out).joints).all()
