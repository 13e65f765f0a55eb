"""What the GUI, EGL and long-running tests need, said once.

A missing display or OpenGL fails the test (CI installs Xvfb and Mesa) unless the run opts out
with COMO_SKIP_GUI=1, the way COMO_SKIP_BLENDER=1 opts out of the Blender check: a silent skip
would let CI pass without ever drawing a frame.

Waits on background work are bounded by WAIT_S, sized for a busy 2-core machine: a wait ends as
soon as the work does, so the cap only decides how long a hang takes to be reported.
"""

from __future__ import annotations

import contextlib
import os
import shutil

import pytest

WAIT_S = float(os.environ.get("COMO_TEST_WAIT_S", "600"))


def need_gui(what: str) -> None:
    """Fail (or skip, with COMO_SKIP_GUI=1) a test whose display or OpenGL is missing."""
    if os.environ.get("COMO_SKIP_GUI") == "1":
        pytest.skip(f"{what} (COMO_SKIP_GUI=1)")
    pytest.fail(f"{what}: install it (apt-get install xvfb libgl1-mesa-dri libglx-mesa0 libegl1), "
                "or set COMO_SKIP_GUI=1 to skip the GUI and EGL tests", pytrace=False)


@contextlib.contextmanager
def virtual_display(size: str):
    """A private Xvfb screen of ``size`` ("WxHxD") for a module's GUI tests."""
    if shutil.which("Xvfb") is None:
        need_gui("Xvfb is not installed")
    from app.studio.automation import VirtualDisplay

    with VirtualDisplay(size) as name:
        yield name


def refined_edit(decoder, walk, instruction: str, codebook):
    """``instruction`` planned by the offline interpreter on ``walk`` (joints, grid) and spliced
    with refinement: (plan, the source cut to the edit's length, the edited joints)."""
    from como_core.editing.grid.ops import apply_plan
    from como_core.editing.interpret.interpreter import interpret
    from como_core.editing.motion.splice import splice

    joints, grid = walk
    plan = interpret(instruction, grid, codebook=codebook)
    out = splice("refine", decoder, joints, grid, apply_plan(grid, plan, codebook), plan=plan)
    return plan, joints[:len(out)], out
