"""The editing engine without a screen: commands and undo, files, background work, autosave."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from como_core.errors import MotionFormatError
from como_core.formats import load_motion
from como_core.paths import SAMPLES
from engine import Session, commands
from engine.autosave import Autosaver, recoverable
from engine.project import VERSION, read_project, save_project
from engine.resynth import synthesize

from support import WAIT_S

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = SAMPLES / "humanml3d_012314.npy"
WALK = SAMPLES / "deepmimic_walk.txt"


@pytest.fixture(scope="module")
def session():
    s = Session(threads=1)
    s.open(SAMPLE)
    yield s
    s.close()


@pytest.fixture
def fresh(tmp_path):
    s = Session(threads=1, autosave=Autosaver(tmp_path / "autosave", interval_s=0.0))
    s.open(SAMPLE)
    yield s
    s.close()


# the random generator's command names → the command types the session runs
COMMAND_TYPES = {"paint": commands.Paint, "paint_cells": commands.PaintCells, "paste": commands.Paste,
                 "mirror": commands.Mirror, "time_stretch": commands.TimeStretch, "insert": commands.Insert,
                 "delete": commands.Delete, "set_text": commands.SetText, "set_keywords": commands.SetKeywords,
                 "apply_edit": commands.ApplyEdit, "replace": commands.Replace}


def random_command(rng: np.random.Generator, s: Session) -> tuple[str, dict]:
    """One command with random arguments; some of them out of range on purpose."""
    L, cb = s.state.num_steps, s.codebook
    a = int(rng.integers(0, L))
    b = int(rng.integers(a + 1, L + 2))          # may run past the end: must be refused cleanly
    kind = rng.choice(["paint", "paint", "paint_cells", "paste", "mirror", "time_stretch", "insert",
                       "delete", "set_text", "set_keywords", "apply_edit", "replace"])
    if kind == "paint":
        c = int(rng.integers(0, cb.num_categories))
        return kind, dict(category=c, start=a, end=b, level=int(rng.integers(0, cb.sizes[c])))
    if kind == "paint_cells":
        return kind, dict(categories=rng.choice(cb.num_categories, 3).tolist(), start=a, end=b,
                          level=int(rng.integers(0, 6)))
    if kind == "paste":
        block = s.state.grid[a:min(b, L)]
        return kind, dict(start=int(rng.integers(0, L)), block=block,
                          categories=None if rng.random() < 0.5 else rng.choice(cb.num_categories, 4).tolist())
    if kind == "mirror":
        return kind, dict(start=a, end=b)
    if kind == "time_stretch":
        return kind, dict(start=a, end=min(b, L), factor=float(rng.choice([0.5, 0.75, 1.5, 2.0])))
    if kind == "insert":
        return kind, dict(start=a, steps=int(rng.integers(1, 4)) if L < 80 else 0)
    if kind == "delete":
        return kind, dict(start=a, end=min(b, a + 4))
    if kind == "set_text":
        return kind, dict(text=f"take {rng.integers(1000)}")
    if kind == "set_keywords":
        return kind, dict(keywords={"left hand": f"raised {rng.integers(9)}", "mood": ""})
    if kind == "apply_edit":
        from como_core.editing.interpret.interpreter import interpret
        what = rng.choice(["raise the left hand at the end", "bend both knees more at the start",
                           "walk slower in the middle", "mirror the motion"])
        try:
            return kind, dict(plan=interpret(str(what), s.state.grid, codebook=cb, complete=False))
        except ValueError:
            return "mirror", dict(start=0, end=L)
    other = s.read(WALK if rng.random() < 0.5 else SAMPLE).state
    return "replace", dict(new=other, what="open")


def test_thousand_random_commands_undo_and_redo_exactly(fresh):
    s, rng = fresh, np.random.default_rng(7)
    start = s.state
    applied, refused = [], 0
    while len(applied) < 1000:
        name, args = random_command(rng, s)
        before, labels = s.state, s.history.labels()
        try:
            s.run(COMMAND_TYPES[name](**args))
        except ValueError:
            refused += 1                                   # a refused command changes nothing
            assert s.state is before and s.history.labels() == labels
            continue
        assert s.state.grid.dtype == np.int16 and not s.state.grid.flags.writeable
        s.codebook.validate_levels(s.state.grid)           # only valid codes, ever
        applied.append(s.state)
    end = s.state
    assert refused > 0                                     # the generator does produce bad input
    for k in range(999, -1, -1):
        assert s.undo() is not None
        prev = applied[k - 1] if k else start
        assert s.state.same_content(prev)
    assert s.state is start and not s.dirty and s.history.labels() == ["open humanml3d_012314.npy"]
    for k in range(1000):
        s.redo()
        assert s.state.same_content(applied[k])
    assert s.redo() is None and s.state.same_content(end) and s.dirty


def test_commands_mark_what_they_changed(session):
    s = session
    n = s.state.num_steps
    s.run(commands.Paint(category=18, start=3, end=9, level=5))
    assert s.state.changed[3:9, 18].all() and s.state.changed.sum() <= 6
    s.run(commands.TimeStretch(start=0, end=10, factor=2.0))
    assert s.state.num_steps == n + 10 and s.state.changed[:20].all() and not s.state.changed[20:].any()
    s.undo(), s.undo()
    assert s.state.num_steps == n


def test_each_command_names_its_history_entry(session):
    s = session
    name = s.codebook.categories[18].name
    steps = [(commands.Paint(category=18, start=9, end=3, level=2), f"paint {name} steps 9-3"),
             (commands.PaintCells(categories=[1, 2, 2], start=0, end=4, level=1), "set 2 categories, steps 0-4"),
             (commands.Paste(start=5, block=s.state.grid[:3]), "paste at step 5"),
             (commands.Mirror(start=0, end=10), "mirror steps 0-10"),
             (commands.TimeStretch(start=0, end=10, factor=2.0), "time-stretch steps 0-10 ×2"),
             (commands.Insert(start=4, steps=2), "insert steps at 4"),
             (commands.Delete(start=0, end=2), "delete steps 0-2"),
             (commands.SetText(text="a walk"), "set the text"),
             (commands.SetKeywords(keywords={"mood": "happy"}), "set the keywords"),
             (commands.Replace(new=s.state, what="open again"), "open again")]
    for command, label in steps:
        s.run(command)
        assert s.history.labels()[-1] == label
    kept = s.history.entries[-2].state                                     # before the Replace
    assert kept.text == "a walk" and kept.keyword_dict == {"mood": "happy"}
    assert s.state is steps[-1][0].new
    for _ in steps:
        s.undo()
    with pytest.raises(TypeError):
        commands.Paint(category=18, start=0, stop=4, level=1)    # a misspelt field fails where it is made


def test_studio_and_como_edit_read_files_the_same_way(session, tmp_path, capsys):
    """open_document: an earlier edit's levels are the document's grid in both; levels for
    another codebook are parsed again, with a note; a project opens in the studio only."""
    from app.cli import main
    from engine.document import open_document

    s = session
    edited = tmp_path / "edited.npz"
    s.run(commands.Paint(category=18, start=0, end=5, level=2))
    s.export(edited)
    opened = open_document(edited, s.hub.codebook_name)
    assert np.array_equal(opened.state.grid, s.state.grid) and opened.motion is not None and not opened.notes
    assert np.array_equal(s.read(edited).state.grid, s.state.grid)
    other = "paper" if s.hub.codebook_name != "paper" else "trajectory"
    again = open_document(edited, other)
    assert again.notes and "parsed again" in again.notes[0]
    s.undo()
    with pytest.raises(MotionFormatError, match="cannot open .xyz") as studio:
        s.open(tmp_path / "clip.xyz")
    assert main(["edit", str(tmp_path / "clip.xyz"), "raise the left hand", "--dry-run"]) == 2
    assert str(studio.value) in capsys.readouterr().err                 # the same words in both


def test_como_edit_edits_a_project_as_the_studio_does(fresh, tmp_path, capsys):
    """como edit on a .como: the edit joins the project's history (earlier edits kept) and the
    motion written is the studio's for that state; --splice decode is refused for projects."""
    from app.cli import main
    from como_core.formats import load_motion
    from como_core.skeleton import SMPL22
    from engine.project import read_project

    s = fresh
    knee = next(c.id for c in s.codebook.categories if c.meaning == "R-knee bend angle")
    s.run(commands.Paint(category=knee, start=0, end=5, level=2))
    project = s.save(tmp_path / "p.como")
    assert main(["edit", str(project), "raise the left hand above the head", "-o", str(tmp_path / "q.como")]) == 0
    state, meta = read_project(tmp_path / "q.como")
    assert meta["edits"][-1] == "edit: raise the left hand above the head" and len(meta["edits"]) >= 2
    assert np.array_equal(state.grid[:5, knee], s.state.grid[:5, knee])       # the earlier edit is kept
    assert not np.array_equal(state.grid, s.state.grid)
    capsys.readouterr()
    assert main(["edit", str(project), "raise the left hand above the head", "-o", str(tmp_path / "q.npz")]) == 0
    joints = load_motion(tmp_path / "q.npz").joints
    wrist, head = SMPL22.index("L_wrist"), SMPL22.index("head")
    assert (joints[:, wrist, 1] > joints[:, head, 1]).mean() > 0.5
    assert (s.state.source[:, wrist, 1] > s.state.source[:, head, 1]).mean() < 0.5
    assert main(["edit", str(project), "raise the left hand", "-o", str(tmp_path / "q.bvh"),
                 "--splice", "decode"]) == 2
    assert "--splice decode" in capsys.readouterr().err


def test_bad_file_leaves_the_document_as_it_was(session, tmp_path):
    s = session
    before, labels = s.state, s.history.labels()
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    with pytest.raises(MotionFormatError, match=r"broken\.bvh.*line 4"):
        s.open(bad)
    with pytest.raises(MotionFormatError, match="cannot open .xyz"):
        s.open(tmp_path / "clip.xyz")
    assert s.state is before and s.history.labels() == labels
    s.open_async(bad)
    s.wait(WAIT_S)
    assert s.state is before and "broken.bvh" in s.notices[-1].text and s.notices[-1].level == "error"


def test_resynthesis_drops_stale_results_and_matches_the_splice():
    """Without refinement the motion shown is exactly the crossfade of the last grid."""
    s = Session(threads=1, refine_edits=False)
    s.open(SAMPLE)
    s.wait(WAIT_S)
    for level in range(6):                               # a burst: only the last one may land
        s.run(commands.Paint(category=18, start=10, end=20, level=level))
    s.wait(WAIT_S)
    assert s.display_version == s.version and s.display_final
    want = synthesize(s.hub.decoder(), s.state, refine_edits=False)
    np.testing.assert_allclose(s.display, want, atol=1e-5)
    # outside the edited window (and the crossfade margin) the source stays, up to its last
    # frames past the last whole code step (the sample has 170 frames, 42 steps)
    assert len(s.state.source) % 4 and len(s.display) == len(s.state.source)
    np.testing.assert_allclose(s.display[:30], s.state.source[:30], atol=1e-4)
    # the tail is the source's own last frames, carried on from where the edited path ends: same
    # heights, same steps over the floor
    tail, src = s.display[-3:], s.state.source[-3:]
    np.testing.assert_allclose(tail[1:, :, 1], src[1:, :, 1], atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm((tail[1:] - tail[0, :1])[..., [0, 2]], axis=-1),
                               np.linalg.norm((src[1:] - src[0, :1])[..., [0, 2]], axis=-1), atol=1e-5)
    for _ in range(6):
        s.undo()
    s.wait(WAIT_S)
    assert s.display is s.state.source
    s.close()


def test_refined_motion_follows_the_draft(session):
    """With refinement (the default, in its own process) the draft lands first, then a motion
    that realizes more of the painted codes; frames away from the edit stay the source's."""
    s, cb = session, session.codebook
    s.wait(WAIT_S)
    elbow = next(c.id for c in cb.categories if c.meaning == "R-elbow bend angle")
    s.run(commands.Paint(category=elbow, start=12, end=22, level=6))
    s.poll()
    s.wait(WAIT_S)
    assert s.display_final and s.display_version == s.version
    draft = synthesize(s.hub.decoder(), s.state, refine_edits=False)
    from como_core.posecodes import encode
    def hit(joints):
        return (encode(joints, codebook=cb)[12:22, elbow] == 6).mean()

    assert hit(s.display) >= hit(draft) + 0.5, (hit(draft), hit(s.display))
    np.testing.assert_allclose(s.display[:30], s.state.source[:30], atol=1e-4)
    assert len(s.display) == len(s.state.source)          # the refined motion keeps the tail too
    s.undo()
    s.wait(WAIT_S)


def test_offline_instruction_chat_undo_and_revert(session):
    s = session
    start = s.state
    e1 = s.instruct("raise the left hand at the end")
    assert e1.status == "applied" and "left hand" in e1.plan and e1.changes
    e2 = s.instruct("bend both knees more at the start")
    assert e2.status == "applied" and s.applied(e1) and s.applied(e2)
    s.undo_entry(e1)                                     # not the latest: its cells are reverted
    assert not s.history.labels()[-1].startswith("edit") and s.applied(e2)
    kept = s.state.changed
    assert kept.any() and np.array_equal(s.state.grid[kept], start.grid[kept])
    bad = s.instruct("make it more purple")
    assert bad.status == "failed" and "purple" in bad.error
    s.undo(), s.undo()                                   # the revert, then e2
    assert not s.applied(e2) and s.applied(e1)
    s.undo()
    assert not s.applied(e1) and s.state.same_content(start)


def test_llm_instruction_over_http(session):
    sys.path.insert(0, str(Path(__file__).parent))
    from como_core.editing.llm.client import LLMConfig

    from llm_server import ScriptedLLM

    s, cb = session, session.codebook
    elbow = next(c.id for c in cb.categories if c.meaning == "L-elbow bend angle")
    window = (30, 35)
    answers = [json.dumps({"categories": [elbow]}),
               json.dumps({"codes": [cb.code_id(elbow, 3)] * 5})]
    with ScriptedLLM(answers) as llm:
        s.llm = LLMConfig(llm.base_url, "scripted-model", api_key="sk-secret-never-saved", timeout=5.0)
        try:
            entry = s.instruct("bend the left elbow a lot", selection=window)
            assert entry.status == "pending"               # the answer comes on the worker thread
            s.wait(WAIT_S)
        finally:
            s.llm = None
    assert entry.status == "applied", entry.error
    assert entry.backend == "scripted-model" and len(entry.transcript) > 0
    assert (s.state.grid[30:35, elbow] == 3).all()
    s.undo()


def test_generate_lands_as_an_undoable_document(session):
    s = session
    before = s.state
    with pytest.raises(ValueError, match="type what"):
        s.generate("   ")
    with pytest.raises(ValueError, match="unknown body part 'tail'"):
        s.generate("a person walks forward", {"tail": "wagging"})
    with pytest.raises(ValueError, match="limit is 80"):
        s.generate("a person walks forward", {"torso": "bent " * 20})
    assert s.state is before
    s.generate("a person walks forward", {"left hand": "raised high"}, seconds=4.0, seed=1)
    s.wait(WAIT_S)
    assert s.history.labels()[-1] == "generate: a person walks forward"
    assert s.state.text == "a person walks forward" and s.state.keyword_dict == {"left hand": "raised high"}
    assert 15 <= s.state.num_steps <= 25 and s.display.shape[0] == 4 * s.state.num_steps
    s.undo()
    assert s.state is before
    # a state the decoder cannot produce (bent knees under a standing raise) reaches the screen
    from como_core.keyword_states import STATE_BY_KEY, step_mask
    from como_core.posecodes import encode

    s.generate("a person raises the left hand", {"left leg": "knees bent", "right leg": "knees bent"},
               seconds=4.0, seed=0)
    s.wait(WAIT_S)
    assert step_mask(encode(s.display), STATE_BY_KEY["knees-bent"]).mean() >= 0.7
    s.undo()


def test_project_round_trip_dirty_flag_and_bad_projects(fresh, tmp_path):
    s = fresh
    assert not s.dirty
    with pytest.raises(ValueError, match="no project file"):
        s.save()
    s.run(commands.Paint(category=18, start=0, end=5, level=2))
    s.instruct("raise the left hand at the end")
    assert s.dirty
    path = s.save(tmp_path / "take")
    assert path.name == "take.como" and not s.dirty and s.state.path == str(path)
    s.undo()
    assert s.dirty
    s.redo()
    assert not s.dirty                                   # back at the saved state
    other = Session(start_models=False)
    other.open(path)
    assert other.state.same_content(s.state) and not other.dirty
    assert [c.instruction for c in other.chat] == ["raise the left hand at the end"]
    meta = json.loads(zipfile.ZipFile(path).read("project.json"))
    assert meta["version"] == VERSION and meta["edits"][-1].startswith("edit: raise")
    assert "sk-" not in path.read_bytes().decode("latin-1")
    other.close()

    def broken(name, change):
        p = tmp_path / name
        with zipfile.ZipFile(path) as z, zipfile.ZipFile(p, "w") as out:
            for item in z.namelist():
                data = z.read(item)
                out.writestr(item, change(item, data))
        return p

    newer = broken("newer.como", lambda n, d: json.dumps({**meta, "version": 9}).encode() if n == "project.json" else d)
    with pytest.raises(MotionFormatError, match="newer CoMo Studio"):
        read_project(newer)
    grid = s.state.grid.copy()
    grid[3, 18] = 99
    import io
    buf = io.BytesIO()
    np.save(buf, grid)
    bad_grid = broken("badgrid.como", lambda n, d: buf.getvalue() if n == "grid.npy" else d)
    with pytest.raises(MotionFormatError, match=r"badgrid\.como \[grid\].*99"):
        read_project(bad_grid)
    truncated = tmp_path / "cut.como"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(MotionFormatError, match=r"cut\.como"):
        read_project(truncated)
    # a failed save (unwritable folder) keeps the old project file intact
    before = path.read_bytes()
    with pytest.raises(OSError):
        save_project(tmp_path / "missing" / "x.como", s.state)
    assert path.read_bytes() == before


def test_export_bvh_and_npz(fresh, tmp_path):
    s = fresh
    s.instruct("raise the left hand at the end")
    s.wait(WAIT_S)
    s.export(tmp_path / "out.bvh")
    s.export(tmp_path / "out.npz")
    from como_core.formats.bvh import load_bvh

    bvh = load_bvh(tmp_path / "out.bvh", canonical=False, fps=20)
    npz = load_motion(tmp_path / "out.npz")
    shown = s.motion().joints
    assert np.array_equal(npz.levels, s.state.grid) and np.allclose(npz.joints, shown)
    assert bvh.num_frames == len(shown)
    assert np.linalg.norm(bvh.joints - shown, axis=-1).mean() < 0.01    # metres
    with pytest.raises(MotionFormatError, match="export to"):
        s.export(tmp_path / "out.fbx")


CRASH = """
import os, sys
sys.path.insert(0, {root!r})
from engine import Session
from engine.autosave import Autosaver
from engine.commands import Paint
s = Session(start_models=False, autosave=Autosaver(__import__('pathlib').Path({folder!r}), interval_s=0))
s.open({sample!r})
s.run(Paint(category=18, start=0, end=9, level=4))
s.poll(); s.autosave.wait(600)
os._exit(0)            # a crash: no close(), the autosave stays
"""


def test_autosave_and_crash_recovery(tmp_path):
    folder = tmp_path / "autosave"
    code = CRASH.format(root=str(ROOT), folder=str(folder), sample=str(SAMPLE))
    subprocess.run([sys.executable, "-c", code], check=True, timeout=WAIT_S)
    found = recoverable(folder)
    assert len(found) == 1 and found[0].edits == 2 and "humanml3d_012314" in found[0].origin
    s = Session(start_models=False, autosave=Autosaver(folder, interval_s=0))
    assert [f.path for f in recoverable(folder)] == [found[0].path]   # not its own file
    s.recover(found[0].path)
    assert (s.state.grid[0:9, 18] == 4).all() and s.dirty
    s.poll()
    s.autosave.wait(WAIT_S)
    s.poll()
    assert not found[0].path.exists() and s.autosave.path.exists()     # its own autosave took over
    s.close()
    assert not s.autosave.path.exists() and recoverable(folder) == []  # a clean exit leaves nothing
