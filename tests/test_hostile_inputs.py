"""Hostile files, one test per class of attack (issue 13): each is generated here, read in a
subprocess whose address space is capped (``RLIMIT_AS``), and must give the project's own error
naming the file and the field, without using more memory than the cap allows. Where a document
is open, it must be unchanged afterwards.

Bombs are honest: a member's stated size is what it really inflates to, so only a reader that
checks sizes before reading passes under the cap.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from app.cli import main as como
from benchmarks.hostile_files import (  # noqa: F401
    ROOT,
    SAMPLE,
    attack,
    bomb_archive,
    deflated_zeros,
    npy_header,
    patch_member,
    project_with,
    real_project,
    rewrite_project,
)
from como_core.errors import MotionFormatError
from como_core.limits import MAX_ARCHIVE_BYTES, MAX_BVH_BYTES, MAX_JSON_BYTES, MAX_MEMBER_BYTES, MiB


def refused_all(*cases: tuple) -> list[dict]:
    """Each (path, field, problem[, reader]) gives MotionFormatError naming the file, the field
    (in its source) and the problem, on one line; all read in one capped process."""
    outs = attack(*(f"{case[3] if len(case) > 3 else 'load_motion'}({str(case[0])!r})" for case in cases))
    for (path, field, problem, *_), out in zip(cases, outs, strict=True):
        assert "error" in out, f"{path} accepted: {out}"
        assert out["error"].startswith(str(path)), out["error"]
        assert field in out["source"], out
        assert problem in out["error"], out["error"]
        assert "\n" not in out["error"]
    return outs


def refused(path: Path, field: str, problem: str, reader: str = "load_motion") -> dict:
    return refused_all((path, field, problem, reader))[0]


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    return real_project(tmp_path_factory.mktemp("project") / "walk.como")


# ---------------------------------------------------------------- 1. decompression bombs


def test_npz_member_bomb_is_refused_before_inflating(tmp_path):
    path = bomb_archive(tmp_path / "bomb.npz", {"joints.npy": MAX_MEMBER_BYTES + 64 * MiB})
    assert path.stat().st_size < 5 * MiB
    out = refused(path, "[joints.npy]", f"at most {MAX_MEMBER_BYTES // MiB} MiB per member")
    assert out["peak_mib"] < 200


def test_npz_members_together_over_the_total_cap(tmp_path):
    n = MAX_ARCHIVE_BYTES // (MAX_MEMBER_BYTES - MiB) + 1
    path = bomb_archive(tmp_path / "bombs.npz", {f"m{k}.npy": MAX_MEMBER_BYTES - MiB for k in range(n)})
    refused(path, "bombs.npz", f"at most {MAX_ARCHIVE_BYTES // MiB} MiB are read")


def test_npz_member_that_inflates_past_its_stated_size(tmp_path):
    """The stated size is the bound: a lying header gets its own size's worth, then the check."""
    path = patch_member(bomb_archive(tmp_path / "liar.npz", {"joints.npy": 200 * MiB}), "joints.npy",
                        stated_size=4096)
    out = refused(path, "[joints]", "cannot read the member (Bad CRC-32")
    assert out["peak_mib"] < 200


def test_project_member_bombs(tmp_path, project):
    frames = (MAX_MEMBER_BYTES + 64 * MiB) // 264
    source = project_with(project, tmp_path / "source.como", "source.npy", npy_header((frames, 22, 3)),
                           len(npy_header((frames, 22, 3))) + frames * 264)
    meta = project_with(project, tmp_path / "json.como", "project.json",
                         b'{"format": "como-project", "pad": "', MAX_JSON_BYTES + MiB)
    outs = refused_all((source, "[source.npy]", "per member", "read_project"),
                       (meta, "[project.json]", f"larger than {MAX_JSON_BYTES // MiB} MiB", "read_project"))
    assert outs[-1]["peak_mib"] < 200


# ---------------------------------------------------------------- 3. rates, durations, lengths


def test_npz_fps_outside_the_range(tmp_path):
    cases = []
    for k, fps in enumerate([0.001, 1e-300, 0.0, -20.0, 1e6, float("nan")]):
        np.savez(tmp_path / f"fps{k}.npz", joints=np.load(SAMPLE), fps=np.float64(fps))
        cases.append((tmp_path / f"fps{k}.npz", "[fps]", "fps must be in [0.1, 1000]"))
    refused_all(*cases)


def test_npz_clip_longer_than_4_hours(tmp_path):
    path = tmp_path / "long.npz"
    np.savez(path, joints=np.zeros((1500, 22, 3), np.float32), fps=np.float32(0.1))   # 4.2 h
    refused(path, "[fps]", "at most 4 h")


def test_deepmimic_clip_longer_than_4_hours(tmp_path, deepmimic_clips):
    data = json.loads(deepmimic_clips[0].read_text())
    frames = (data["Frames"] * (1500 // len(data["Frames"]) + 1))[:1500]
    data["Frames"] = [[10.0] + f[1:] for f in frames]       # 1500 frames of 10 s: 4.2 h
    path = tmp_path / "long.txt"
    path.write_text(json.dumps(data))
    refused(path, "long.txt", "at most 4 h")


def test_project_grid_longer_than_its_clip_allows(tmp_path, project):
    with zipfile.ZipFile(project) as z:
        grid = np.load(io.BytesIO(z.read("grid.npy")))
    huge = rewrite_project(project, tmp_path / "huge.como",
                           arrays={"grid": np.zeros((100_000, grid.shape[1]), np.int16)})
    base = rewrite_project(project, tmp_path / "base.como",
                           arrays={"base_grid": np.zeros((500, grid.shape[1]), np.int16)})
    refused_all((huge, "[grid]", "100000 steps; a clip of 42 steps is edited to at most 468", "read_project"),
                (base, "[base_grid]", "170 frames give 42", "read_project"))


def test_an_edit_cannot_grow_the_clip_past_what_a_project_may_hold(tmp_path):
    from engine import Session
    from engine.commands import TimeStretch

    s = Session(start_models=False, refine_edits=False)
    s.open(SAMPLE)                                   # 42 steps: edited to at most 468
    s.run(TimeStretch(start=0, end=42, factor=10.0))
    before = s.state
    with pytest.raises(ValueError, match="would make the clip 840 steps long; .* at most 468"):
        s.run(TimeStretch(start=0, end=420, factor=2.0))
    assert s.state is before
    s.save(tmp_path / "long.como")
    s.close()
    from engine.project import read_project

    assert len(read_project(tmp_path / "long.como")[0].grid) == 420     # what it saved opens again


def test_npz_levels_must_fit_the_frames(tmp_path):
    from engine import Session

    path = tmp_path / "levels.npz"
    np.savez(path, joints=np.load(SAMPLE), fps=np.float32(20), levels=np.zeros((1000, 74), np.int16))
    s = Session(start_models=False, refine_edits=False)
    before = s.state
    with pytest.raises(MotionFormatError, match=r"\[levels\]: 1000 steps, but the motion's 170 frames"):
        s.open(path)
    assert s.state is before
    s.close()


# ---------------------------------------------------------------- 4. BVH memory


def test_bvh_over_the_size_cap_is_refused_unread(tmp_path):
    path = tmp_path / "huge.bvh"
    with open(path, "wb") as fh:              # sparse: the size is real, the disk blocks are not
        fh.write(b"HIERARCHY\n")
        fh.truncate(MAX_BVH_BYTES + MiB)
    out = refused(path, "huge.bvh", f"BVH files up to {MAX_BVH_BYTES // MiB} MiB are read")
    assert out["peak_mib"] < 150


def test_bvh_frames_are_read_in_blocks(tmp_path, bandai_samples):
    """A 16 MB BVH is read in a small multiple of its size (a whole-file word list cost ~13x)."""
    walk = next(p for p in bandai_samples if "walk" in p.name)
    lines = walk.read_text().split("\n")
    motion = lines.index("MOTION")
    frames = [line for line in lines[motion + 3:] if line.strip()]
    body = frames * (16 * MiB // sum(len(f) + 1 for f in frames) + 1)
    path = tmp_path / "long.bvh"
    path.write_text("\n".join(lines[:motion + 1] + [f"Frames: {len(body)}", lines[motion + 2]] + body) + "\n")
    (out,) = attack(f"__import__('como_core.formats.bvh').formats.bvh.read_bvh({str(path)!r})")
    assert out.get("accepted"), out
    assert out["peak_mib"] < 70 + 4 * path.stat().st_size / MiB, out


# ---------------------------------------------------------------- 6 and 7. projects: own errors, nothing changed


@pytest.mark.parametrize("change, field, problem", [
    (lambda m: m.update(chat=5), "project.json", "field 'chat' must be a list"),
    (lambda m: m.update(chat=[{"instruction": 3}]), "chat[0]", "field 'instruction' must be a string"),
    (lambda m: m.update(chat=["x"]), "project.json", "'chat[0]' must be an object"),
    (lambda m: m.update(edits=[1, 2]), "project.json", "'edits' must be a list of strings"),
    (lambda m: m.update(origin=["a"]), "project.json", "'origin' must be a string"),
    (lambda m: m.update(version=True), "project.json", "'version' must be a positive integer"),
    (lambda m: m.update(autosave_pid="12"), "project.json", "'autosave_pid' must be an integer"),
])
def test_bad_project_fields_leave_the_document_unchanged(tmp_path, project, change, field, problem):
    from engine import Session

    bad = rewrite_project(project, tmp_path / "bad.como", meta=change)
    s = Session(start_models=False, refine_edits=False)
    s.open(project)
    before, version, chat = s.state, s.version, list(s.chat)
    with pytest.raises(MotionFormatError) as info:
        s.open(bad)
    assert field in info.value.source and problem in str(info.value), str(info.value)
    assert s.state is before and s.version == version and s.chat == chat
    with pytest.raises(MotionFormatError):
        s.recover(bad)
    assert s.state is before
    s.close()


def test_raw_exceptions_become_the_projects_own_error(tmp_path, project):
    encrypted = patch_member(rewrite_project(project, tmp_path / "enc.como"), "grid.npy", flag_bits=1)
    method = patch_member(rewrite_project(project, tmp_path / "method.como"), "source.npy", method=99)
    nested = rewrite_project(project, tmp_path / "nested.como", raw={"project.json": b"[" * 100_000})
    digits = rewrite_project(project, tmp_path / "digits.como",
                             raw={"project.json": b'{"format": "como-project", "version": ' + b"9" * 5000 + b"}"})
    header = bytearray(npy_header((10,), version=(2, 0)))
    header[8:12] = (2**32 - 1).to_bytes(4, "little")          # a 4 GB header
    huge = rewrite_project(project, tmp_path / "header.como", raw={"base_grid.npy": bytes(header) + b" " * 1000})
    npy = tmp_path / "header.npy"
    npy.write_bytes(bytes(header) + b" " * 1000)
    refused_all((encrypted, "[grid.npy]", "encrypted", "read_project"),
                (method, "[source.npy]", "unknown compression method 99", "read_project"),
                (nested, "[project.json]", "not valid JSON", "read_project"),
                (digits, "[project.json]", "not valid JSON", "read_project"),
                (huge, "[base_grid]", "the .npy header declares 4294967295 bytes", "read_project"),
                (npy, "header.npy", "the .npy header declares"))


# ---------------------------------------------------------------- 8. the CLI


def _kit_npy(folder: Path) -> Path:
    path = folder / "kit.npy"
    np.save(path, np.zeros((50, 21, 3), np.float32) + np.linspace(0, 1.7, 21)[None, :, None])
    return path


def _npz(folder: Path, name: str, **arrays) -> Path:
    arrays.setdefault("joints", np.load(SAMPLE))
    np.savez(folder / name, **arrays)
    return folder / name


CLI_CASES = {
    "kit-convert-bvh": lambda d: ["convert", str(_kit_npy(d)), str(d / "out.bvh")],
    "kit-encode": lambda d: ["encode", str(_kit_npy(d))],
    "encrypted-npz": lambda d: ["info", str(patch_member(_npz(d, "enc.npz"), "joints.npy", flag_bits=1))],
    "bad-provenance": lambda d: ["info", str(_npz(d, "prov.npz", provenance=np.str_("[1, 2")))],
    "provenance-array": lambda d: ["info", str(_npz(d, "prov2.npz", provenance=np.zeros(3)))],
    "empty-levels": lambda d: ["info", str(_npz(d, "lev.npz", levels=np.zeros((0, 70), np.int16)))],
    "missing-folder": lambda d: ["convert", str(SAMPLE), str(d / "nowhere" / "out.npz")],
    "onto-a-folder": lambda d: ["convert", str(SAMPLE), str((d / "dir.npz").mkdir() or d / "dir.npz")],
    "binary-joint-map": lambda d: ["info", str(SAMPLE), "--joint-map",
                                   str((d / "map.json").write_bytes(bytes(range(256))) and d / "map.json")],
}


@pytest.mark.parametrize("case", CLI_CASES)
def test_cli_expected_failures_are_one_line_exit_2(tmp_path, capsys, case):
    argv = CLI_CASES[case](tmp_path)
    assert como(argv) == 2
    captured = capsys.readouterr()
    (line,) = captured.err.splitlines()
    assert line.startswith("como: error: ") and str(tmp_path) in line, line
    assert "Traceback" not in captured.err


def test_cli_unexpected_failure_says_it_is_a_bug(tmp_path, capsys, monkeypatch):
    """A command that fails in a way no input explains (a stand-in for a real bug)."""
    from app.commands import motion_files

    def broken(args):
        return [][1]

    monkeypatch.setattr(motion_files, "cmd_info", broken)
    assert como(["info", str(SAMPLE)]) == 70
    err = capsys.readouterr().err
    assert err.startswith("como: internal error: IndexError: list index out of range\n")
    assert "this is a bug in CoMo Studio" in err and "Reporting a bug" in err and "Traceback" in err


# ---------------------------------------------------------------- 9. the refinement worker


def test_dead_refinement_worker_is_restarted_and_the_job_retried(tmp_path):
    import signal

    from engine import Session
    from engine.commands import Paint

    s = Session(threads=1)
    try:
        s.open(SAMPLE)
        s.run(Paint(category=18, start=3, end=9, level=4))
        s.wait(300)
        pid = s.refine_pool.pid()
        assert pid is not None and s.display_final
        os.kill(pid, signal.SIGKILL)
        s.run(Paint(category=18, start=3, end=9, level=2))
        s.wait(300)
        assert s.refine_pool.restarts == 1
        assert s.display_final and not [n for n in s.notices if n.level == "error"], s.notices
        assert s.refine_pool.pid() not in (None, pid)
        out = s.export(tmp_path / "after.npz")
        assert out.is_file()
    finally:
        s.close()


# ---------------------------------------------------------------- 10. job queues and quitting


QUIT = """
import sys, time
sys.path.insert(0, {root!r})
from engine import Session
from como_core.editing.llm.client import LLMConfig
s = Session(start_models=False, refine_edits=False)
s.llm = LLMConfig({url!r}, "stalled-model", timeout=600, total_timeout=600, max_retries=0)
entry = s.instruct("raise the left hand")
sys.stdin.readline()                 # the test says when the server holds the request
s.open_async({sample!r})
while not s.state.origin:            # the file opens while the LLM request hangs
    s.poll()
    time.sleep(0.01)
print("opened", entry.status, flush=True)
s.close()
print("closed", flush=True)
"""


def test_a_stalled_llm_call_blocks_neither_opening_nor_quitting():
    from tests.llm_server import ScriptedLLM

    seen, release = threading.Event(), threading.Event()

    def stall(body):
        seen.set()
        release.wait(120)
        return '{"start": 0, "end": 5}'

    with ScriptedLLM([stall]) as llm:
        code = QUIT.format(root=str(ROOT), url=llm.base_url, sample=str(SAMPLE))
        proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        try:
            assert seen.wait(120), "the LLM request never came"
            out, err = proc.communicate("go\n", timeout=120)   # it must end while the request still hangs
        finally:
            stalled = not release.is_set()
            release.set()
        assert seen.is_set() and stalled
        assert proc.returncode == 0, err[-2000:]
        assert out.splitlines() == ["opened pending", "closed"], out


def test_closing_a_queue_cancels_what_waits_and_stops_the_llm_protocol():
    from como_core.editing.llm.client import ChatClient, LLMConfig
    from engine.jobs import CancellableChat, Cancelled, JobQueue
    from tests.llm_server import ScriptedLLM

    q = JobQueue("test")
    started, release, ran = threading.Event(), threading.Event(), []
    q.submit(lambda: (started.set(), release.wait(60)))
    waiting = q.submit_future(lambda: ran.append("ran"))
    assert started.wait(60)
    q.close()
    release.set()
    assert q.join(60) and waiting.cancelled() and ran == []
    with pytest.raises(Cancelled):
        q.submit(lambda: None)
    with ScriptedLLM(['{"start": 0, "end": 5}']) as llm:
        client = CancellableChat(ChatClient(LLMConfig(llm.base_url, "m")), q.cancelled)
        with pytest.raises(Cancelled):
            client.complete([{"role": "user", "content": "which frames?"}])
        assert llm.requests == []                 # the cancelled protocol asked nothing more


QUIT_WHILE_LOADING = """
import atexit, sys, time
sys.path.insert(0, {root!r})
from engine import Session
s = Session(refine_edits=False)      # starts loading the models in the background
s.hub.decoder()
loading = s.hub.generation_future()  # the generator and text encoder: seconds more
while not (loading.running() or loading.done()):
    time.sleep(0.01)
s.close()
# atexit runs after the interpreter has joined every non-daemon thread: a load still running
# here is one that quitting did not wait for.
atexit.register(lambda: print("at exit:", s.hub.status()["decoder"], s.hub.status()["generator"], flush=True))
"""


def test_quitting_does_not_wait_for_the_models_to_load():
    code = QUIT_WHILE_LOADING.format(root=str(ROOT))
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.splitlines() == ["at exit: ready loading"], result.stdout


# ---------------------------------------------------------------- 11. atomic saves


def _umask_now() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("Umask:"):
            return int(line.split()[1], 8)
    pytest.skip("/proc/self/status has no Umask line")


def test_atomic_saves_keep_the_mode_and_never_touch_the_umask(tmp_path):
    from como_core.atomic import write_text_atomic

    mask = _umask_now()
    seen, stop = set(), threading.Event()

    def watch():
        while not stop.is_set():
            seen.add(_umask_now())

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        for k in range(200):
            write_text_atomic(tmp_path / f"new{k}.txt", "x")
    finally:
        stop.set()
        watcher.join()
    assert seen == {mask}
    assert (tmp_path / "new0.txt").stat().st_mode & 0o777 == 0o666 & ~mask
    kept = tmp_path / "kept.txt"
    kept.write_text("old")
    kept.chmod(0o640)
    write_text_atomic(kept, "new")
    assert kept.read_text() == "new" and kept.stat().st_mode & 0o777 == 0o640


def test_leftovers_of_killed_saves_are_cleaned_at_the_next_save(tmp_path):
    from como_core.atomic import write_text_atomic

    target = tmp_path / "clip.como"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    dead_tmp = tmp_path / f".clip.como.{dead}-0badc0de.tmp"
    live_tmp = tmp_path / f".clip.como.{os.getppid()}-0badc0de.tmp"      # a save still running elsewhere
    other = tmp_path / f".other.como.{dead}-0badc0de.tmp"
    for p in (dead_tmp, live_tmp, other):
        p.write_text("half")
    write_text_atomic(target, "saved")
    assert target.read_text() == "saved"
    assert not dead_tmp.exists() and live_tmp.exists() and other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, live_tmp.name, other.name])


# ---------------------------------------------------------------- 12. exports, autosave owners


@pytest.mark.parametrize("suffix", [".bvh", ".npz", ".npy"])
def test_exports_refuse_what_the_readers_reject(tmp_path, suffix):
    from como_core.formats import load_motion, save_motion

    motion = load_motion(SAMPLE)
    big = np.array(motion.joints)
    big[5, 3] = 1e30
    with pytest.raises(MotionFormatError, match="not exported: the joints hold"):
        save_motion(motion.with_(joints=big), tmp_path / f"big{suffix}")
    with pytest.raises(MotionFormatError, match=r"not exported: fps must be in \[0.1, 1000\]"):
        save_motion(motion.with_(fps=1e-300), tmp_path / f"slow{suffix}")
    assert list(tmp_path.iterdir()) == []
    save_motion(motion, tmp_path / f"fine{suffix}")
    assert load_motion(tmp_path / f"fine{suffix}").num_frames > 0


@pytest.mark.parametrize("owner", ["minus-one", "zero", "reused", "garbage-start"])
def test_autosaves_with_impossible_or_reused_owners_are_offered(tmp_path, project, owner):
    from engine.autosave import process_start, recoverable

    folder = tmp_path / "autosave"
    folder.mkdir()
    parent = os.getppid()                     # alive, and not the process that wrote the autosave
    started = process_start(parent)
    if owner == "reused" and started is None:
        pytest.skip("/proc cannot tell when a process started")
    fields = {"minus-one": {"autosave_pid": -1}, "zero": {"autosave_pid": 0},
              "reused": {"autosave_pid": parent, "autosave_started": started + 1},
              "garbage-start": {"autosave_pid": parent, "autosave_started": (started or 0) + 12345}}[owner]
    rewrite_project(project, folder / "left.como", meta=lambda m: m.update(fields))
    assert [r.path.name for r in recoverable(folder)] == ["left.como"]
    # the same file written by a studio that still runs is not offered
    rewrite_project(project, folder / "left.como",
                    meta=lambda m: m.update(autosave_pid=parent,
                                            **({"autosave_started": started} if started else {})))
    assert recoverable(folder) == []


def test_a_malformed_autosave_is_skipped_and_reported(tmp_path, project):
    from engine.autosave import scan

    folder = tmp_path / "autosave"
    folder.mkdir()
    rewrite_project(project, folder / "good.como")
    rewrite_project(project, folder / "bad.como", meta=lambda m: m.update(chat=5))
    (folder / "junk.como").write_bytes(b"PK\x03\x04 not a zip")
    found, problems = scan(folder)
    assert [r.path.name for r in found] == ["good.como"]
    assert len(problems) == 2 and all("could not be read and was skipped" in p for p in problems)
    assert any("field 'chat' must be a list" in p for p in problems)
    assert sorted(p.name for p in folder.iterdir()) == ["bad.como.unreadable", "good.como", "junk.como.unreadable"]
    assert scan(folder) == (found, [])     # reported once
