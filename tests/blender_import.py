"""Blender side of the export test: import a BVH with Blender's own importer, dump joint positions.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender_import.py -- IN.bvh OUT.json

Imports with ``bpy.ops.import_anim.bvh`` at its defaults (axis_forward='-Z', axis_up='Y',
frame_start=1, rotate_mode='NATIVE', global_scale=1, no fps scaling), then for every BVH frame i
(Blender frame 1 + i) writes each pose bone's head in world space. Output JSON:
{"bones": [names], "frame_start": 1, "scene_fps": float, "frames": [[[x, y, z], ...], ...]}
in Blender's axes (Z up). Runs under Blender's Python only (bpy).
"""

import builtins
import json
import sys

import bpy

FRAME_START = 1


def _without_universal_newlines(open_):
    """The importer opens files with mode 'rU', which Python 3.11 rejects; 'r' means the same."""
    def wrapped(file, mode="r", *args, **kwargs):
        if isinstance(mode, str) and "U" in mode:
            mode = mode.replace("U", "") or "r"
        return open_(file, mode, *args, **kwargs)
    return wrapped


def frame_count(path):
    with open(path) as fh:
        for line in fh:
            if line.strip().lower().startswith("frames:"):
                return int(line.split(":", 1)[1])
    raise SystemExit(f"{path}: no 'Frames:' line")


def main(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    if len(args) != 2:
        raise SystemExit("usage: blender -b --python blender_import.py -- IN.bvh OUT.json")
    src, dst = args
    original = builtins.open
    builtins.open = _without_universal_newlines(original)
    try:
        result = bpy.ops.import_anim.bvh(filepath=src, frame_start=FRAME_START)
    finally:
        builtins.open = original
    if result != {"FINISHED"}:
        raise SystemExit(f"the BVH importer returned {result}")
    armature = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    scene = bpy.context.scene
    bones = list(armature.pose.bones)
    frames = []
    for i in range(frame_count(src)):
        scene.frame_set(FRAME_START + i)
        world = armature.matrix_world
        frames.append([list(world @ bone.head) for bone in bones])
    out = {"bones": [b.name for b in bones], "frame_start": FRAME_START,
           "scene_fps": scene.render.fps / scene.render.fps_base, "frames": frames}
    with open(dst, "w") as fh:
        json.dump(out, fh)


main(sys.argv)
