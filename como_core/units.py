"""Time units, defined once: every motion inside CoMo runs at ``CANONICAL_FPS``, and the pose-code
grid has one step per ``STEP`` frames (l in the paper), so ``STEPS_PER_SECOND`` steps a second.

A leaf module (no imports), so light modules and the GUI can use the units without loading the
parser or torch.
"""

CANONICAL_FPS = 20.0                       # frames per second of every canonical motion
STEP = 4                                   # frames per code step
STEPS_PER_SECOND = CANONICAL_FPS / STEP    # 5.0 code steps per second
