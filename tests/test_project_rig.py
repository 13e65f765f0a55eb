""".como projects keep the source rig of a BVH document: a reopened project exports onto it;
a damaged rig field is refused naming it; projects without one (other sources, older versions)
open as before. Rigs made here (tests/rigs.py)."""

import io
import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from como_core.errors import MotionFormatError
from como_core.formats.bvh import load_bvh, read_bvh
from engine import Session
from engine.commands import Paint
from engine.project import read_project, save_project

sys.path.insert(0, str(Path(__file__).parent))
from rigs import issue_rig, write_rig  # noqa: E402


@pytest.fixture(scope="module")
def lab_bvh(shared_data, tmp_path_factory):
    walk = load_bvh(shared_data / "samples" / "dataset-1_walk_normal_001.bvh")
    return write_rig(tmp_path_factory.mktemp("rig") / "lab.bvh", walk.joints[:120], issue_rig(),
                     fps=60, order="XYZ")


def test_a_reopened_project_exports_onto_the_source_rig(tmp_path, lab_bvh):
    s = Session(threads=1, refine_edits=False)
    try:
        s.open(lab_bvh)
        s.run(Paint(category=8, start=20, end=29, level=2))          # the last 2 s: the left hand
        s.wait()
        s.export(tmp_path / "before.bvh")
        project = s.save(tmp_path / "take.como")
        s.open(project)
        s.wait()
        assert s.state.rig is not None
        s.export(tmp_path / "after.bvh")                       # the default: the source rig
    finally:
        s.close()
    src, before, after = read_bvh(lab_bvh), read_bvh(tmp_path / "before.bvh"), read_bvh(tmp_path / "after.bvh")
    assert after.names == src.names and after.frame_time == pytest.approx(src.frame_time)
    assert [j.channels for j in after.joints] == [j.channels for j in src.joints]
    np.testing.assert_allclose(after.motion, before.motion, atol=1e-3)
    untouched = np.flatnonzero((before.motion == src.motion).all(axis=1))   # rows copied
    assert len(untouched) > len(src.motion) // 3                # the clip's start: the source's rows
    np.testing.assert_array_equal(after.motion[untouched], src.motion[untouched])


def _project_with_rig(tmp_path, lab_bvh) -> tuple[Path, dict]:
    s = Session(start_models=False)
    try:
        state = s.read(lab_bvh).state
    finally:
        s.close()
    path = tmp_path / "rig.como"
    save_project(path, state)
    return path, json.loads(zipfile.ZipFile(path).read("project.json"))


def _rewritten(path: Path, out: Path, meta: dict | None = None, members: dict | None = None,
               drop: str = "") -> Path:
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(out, "w") as o:
        for name in z.namelist():
            if name == drop:
                continue
            data = json.dumps(meta).encode() if meta is not None and name == "project.json" else z.read(name)
            o.writestr(name, (members or {}).get(name, data))
    return out


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def test_the_rig_is_checked_on_read(tmp_path, lab_bvh):
    path, meta = _project_with_rig(tmp_path, lab_bvh)
    state, _ = read_project(path)
    rig = state.rig
    assert rig.bvh.names == read_bvh(lab_bvh).names and rig.mapping.joints["L_hip"] == rig.bvh.names.index("LeftUpLeg")
    np.testing.assert_array_equal(rig.bvh.motion, read_bvh(lab_bvh).motion)

    def refused(match, **change):
        with pytest.raises(MotionFormatError, match=match):
            read_project(_rewritten(path, tmp_path / "bad.como", **change))

    r = meta["rig"]
    refused(r"rig\.joints\.L_hip", meta={**meta, "rig": {**r, "joints": {**r["joints"], "L_hip": 999}}})
    refused(r"rig\.joints.*'elbow'", meta={**meta, "rig": {**r, "joints": {**r["joints"], "elbow": 1}}})
    refused(r"rig\.scale", meta={**meta, "rig": {**r, "scale": -1.0}})
    refused(r"rig\.offset", meta={**meta, "rig": {**r, "offset": [0, "x", 0]}})
    refused(r"rig\.hierarchy.*line", meta={**meta, "rig": {**r, "hierarchy": "HIERARCHY\nROOT Hips\n{"}})
    refused(r"rig\.frame_time", meta={**meta, "rig": {**r, "frame_time": 0}})
    refused("must be an object", meta={**meta, "rig": [1, 2]})
    channels = read_bvh(lab_bvh).motion
    refused(r"\[rig_motion\].*channel values", members={"rig_motion.npy": _npy(channels[:, :-1])})
    refused(r"\[rig_motion\].*20 fps", members={"rig_motion.npy": _npy(channels[:30])})
    refused("no rig_motion.npy", drop="rig_motion.npy")


def test_projects_without_a_rig_still_open(tmp_path, lab_bvh):
    path, meta = _project_with_rig(tmp_path, lab_bvh)
    old = {k: v for k, v in meta.items() if k not in ("rig", "goals", "parts")}
    old_path = _rewritten(path, tmp_path / "v1.como", meta={**old, "version": 1}, drop="rig_motion.npy")
    state, _ = read_project(old_path)
    assert state.rig is None and len(state.source) == len(read_project(path)[0].source)

