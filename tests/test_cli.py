"""The `como` command line, run as a user runs it: a real process, real files."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from como_core.codebook import NUM_CATEGORIES, NUM_CODES
from como_core.formats import load_motion

from support import WAIT_S


def como(*args, check=True):
    result = subprocess.run([sys.executable, "-m", "app.cli", *map(str, args)],
                            capture_output=True, text=True, timeout=WAIT_S)
    if check and result.returncode != 0:
        raise AssertionError(f"como {' '.join(map(str, args))} failed:\n{result.stderr}")
    return result


@pytest.mark.parametrize("command", ["info", "convert", "encode", "codebook"])
def test_every_command_has_help(command):
    out = como(command, "--help").stdout
    assert out.startswith("usage: como " + command)


def test_info_reports_skeleton_frames_fps_and_format(bandai_samples):
    walk = next(p for p in bandai_samples if "walk" in p.name)
    out = como("info", walk).stdout
    assert "BVH" in out and "bandai" in out and "cm" in out
    assert "smpl22 (22 joints)" in out
    assert "130 at 20 fps (source: 195 frames at 30 fps)" in out
    assert "duration:  6.50 s" in out


def test_convert_between_bvh_npz_and_npy(bandai_samples, tmp_path):
    src = bandai_samples[0]
    reference = load_motion(src).joints
    como("convert", src, tmp_path / "a.npz")
    como("convert", tmp_path / "a.npz", tmp_path / "b.bvh")
    como("convert", tmp_path / "b.bvh", tmp_path / "c.npy")
    como("convert", tmp_path / "c.npy", tmp_path / "d.npy", "--features")
    assert np.abs(load_motion(tmp_path / "a.npz").joints - reference).max() < 1e-6
    assert np.abs(load_motion(tmp_path / "b.bvh").joints - reference).max() < 1e-3
    assert np.load(tmp_path / "c.npy").shape == reference.shape
    assert np.load(tmp_path / "d.npy").shape == (len(reference) - 1, 263)
    assert np.abs(load_motion(tmp_path / "d.npy").joints - reference[:-1]).max() < 2e-3


def test_encode_writes_levels_and_khot_and_prints_a_summary(bandai_samples, tmp_path):
    src = next(p for p in bandai_samples if "raise-up-both-hands" in p.name)
    out = como("encode", src, "-o", tmp_path / "codes.npz").stdout
    assert "25 frames → 6 code steps" in out
    assert "left arm:" in out and "right leg:" in out
    with np.load(tmp_path / "codes.npz", allow_pickle=False) as data:
        levels, khot = data["levels"], data["khot"]
    assert levels.shape == (6, NUM_CATEGORIES) and khot.shape == (6, NUM_CODES)
    assert (khot.sum(axis=1) == NUM_CATEGORIES).all()


def test_codebook_json_lists_categories_in_id_order():
    cats = json.loads(como("codebook", "--json").stdout)
    assert [c["id"] for c in cats] == list(range(NUM_CATEGORIES))
    assert sum(len(c["codes"]) for c in cats) == NUM_CODES
    assert set(cats[0]) == {"id", "name", "type", "body_parts", "codes"}
    assert cats[0]["codes"][8]["meaning"] == "L-knee bent to almost 90 degrees"
    ids = [code["id"] for c in cats for code in c["codes"]]
    assert ids == list(range(NUM_CODES))
    last = como("codebook").stdout.splitlines()[-3:]
    assert last[0].split()[:3] == ["69", "R-foot", "ground"]
    assert last[2].split() == ["391", "R-foot", "ground-ignored"]


def test_bad_file_gives_one_line_and_exit_code_2(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 zero\n")
    result = como("info", bad, check=False)
    assert result.returncode == 2
    assert result.stderr.strip() == f"como: error: {bad}, line 4: OFFSET Z must be a number, found 'zero'"
    assert "Traceback" not in result.stderr
