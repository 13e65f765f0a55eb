"""Decoders on bodies that are not the training body: reconstruction fidelity, pose and heading.

    .venv/bin/python benchmarks/bench_rigs.py [--decoder DIR/STEM ...] [--json OUT] [--typical]
                                              [--import-check]

For every clip of each set: grid = encode(clip), motion = decode(grid), and

- fidelity: the share of grid cells that re-parsing the decoded motion gives back (all the
  decoder's categories, the paper's 70 body categories alone, and the 4 trajectory ones);
- pose error: mean joint error in mm with each frame's pelvis on the source's and both bodies
  turned to face +Z (the pose alone, whatever the path and heading);
- heading error: mean over frames of the angle between the facing directions (degrees, 0-180;
  both motions start facing +Z), and the net-turn error at the clip's end (unwrapped: a spin
  decoded as standing still counts 360).
- heading ceiling: the heading error of a decoder that turned every step at its turn level's
  typical rate (codebook.TRAJECTORY_TYPES) and otherwise matched the source: what the turn code
  alone lets any decoder reach. ``--typical`` measures those rates on the training split.

``--by-type``: each set's fidelity per threshold type (angle, distance, ...) as well.

``--import-check``: 30 Bandai test clips written as BVH files of three rigs made by tests/rigs.py
(the issue's Mixamo-like rig at 120 fps in inches, a 3ds Max Biped at 30 fps, a Character
Creator rig at 60 fps) and imported back with no joint map: the codes the import keeps and the
facing it keeps, against the clips themselves; those clips and their imports are then scored as
more sets ("test-30", "test-30 via issue_rig", ...).

Each decoder is scored three times: the network alone (``raw``), with its turning held to the
turn codes (``turns``, turning.py), and with its limbs held to the pose codes as well
(``conform``, what decode_levels returns; pose_conform.py). ``skate`` is the decoded feet's
mean horizontal speed near the floor over the source's (editing.motion.physics.skate, the
source's floor); ``cpu`` the CPU milliseconds of the conformance passes per 10 s of motion.

Sets (fixed before any tuning; the scaled bodies use their own seed and ranges, not training's):

- deepmimic: the 15 DeepMimic clips on the DeepMimic humanoid's own proportions (13 of them are
  training clips, there on HumanML3D's body: this set measures the rig, not new content);
- humanml3d: the HumanML3D sample clip (HumanML3D's body, not a training clip);
- bandai-test: the Bandai test split as the dataset stores it (the training body);
- bandai-test-scaled: the same clips moved onto a random body each (segments ±12 %, statures
  1.45-1.95 m, seed 2026).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.common import shared_data  # noqa: E402
from como_core.canonical import canonicalize, heading_angles  # noqa: E402
from como_core.codebook import TRAJECTORY_CODEBOOK  # noqa: E402
from como_core.editing.motion import physics  # noqa: E402
from como_core.features import reference_bone_lengths, uniform_skeleton  # noqa: E402
from como_core.formats import load_motion  # noqa: E402
from como_core.formats.bvh import load_bvh  # noqa: E402
from como_core.models.decoder import conform_passes, load_decoder  # noqa: E402
from como_core.paths import MODELS  # noqa: E402
from como_core.posecodes import STEP, encode, measure  # noqa: E402
from como_core.training.body_augment import BodyAugment, random_bone_lengths  # noqa: E402
from como_core.training.dataset import default_data_dir, load_split  # noqa: E402

PAPER = 70
SCALED = BodyAugment(jitter=0.12, stature=(1.45, 1.95), turn_prob=0.0)
SCALED_SEED = 2026


def foreign_sets(data_dir: Path) -> dict[str, list[np.ndarray]]:
    """Set name -> clips (T, 22, 3), canonical placement, 20 fps."""
    shared = shared_data()
    sets = {"deepmimic": [load_motion(p).joints for p in sorted((shared / "deepmimic").glob("humanoid3d_*.txt"))],
            "humanml3d": [load_motion(p).joints
                          for p in sorted((shared / "humanml3d-sample" / "new_joints").glob("*.npy"))]}
    test = load_split(data_dir, "test")
    stored = [test.clip_joints(i) for i in range(len(test))]
    sets["bandai-test"] = stored
    rng = np.random.default_rng(SCALED_SEED)
    ref = reference_bone_lengths()
    sets["bandai-test-scaled"] = [canonicalize(uniform_skeleton(j, random_bone_lengths(rng, ref, SCALED)))
                                  for j in stored]
    return sets


def _facing_frame(joints: np.ndarray) -> np.ndarray:
    """Each frame with its pelvis at the origin, turned to face +Z."""
    yaw = heading_angles(joints)
    c, s = np.cos(-yaw)[:, None], np.sin(-yaw)[:, None]
    rel = joints - joints[:, :1]
    return np.stack([c * rel[..., 0] + s * rel[..., 2], rel[..., 1], -s * rel[..., 0] + c * rel[..., 2]], -1)


def _turn_error(src: np.ndarray, out_heading: np.ndarray) -> tuple[np.ndarray, float]:
    """(T,) degrees between the facing turns since frame 0 (wrapped), and the net-turn error."""
    h_src = np.unwrap(heading_angles(src))
    turn = (out_heading - out_heading[0]) - (h_src - h_src[0])           # (T,) radians
    return np.degrees(np.abs((turn + np.pi) % (2 * np.pi) - np.pi)), float(np.degrees(abs(turn[-1])))


def turn_category(codebook):
    return next(c for c in codebook.categories if c.type.measure == "yaw_rate")


def typical_rates(data_dir: Path) -> dict[int, float]:
    """Turn level -> mean yaw rate (degrees/s) over the training split's steps."""
    cat = turn_category(TRAJECTORY_CODEBOOK)
    train = load_split(data_dir, "train")
    rates = np.concatenate([measure(train.clip_joints(i), TRAJECTORY_CODEBOOK)[:, cat.id]
                            for i in range(len(train))])
    levels = cat.type.quantize(rates)
    return {k: float(rates[levels == k].mean()) for k in range(cat.type.num_levels) if (levels == k).any()}


def heading_ceiling(clips: list[np.ndarray]) -> float:
    """Mean heading error (degrees) of turning every step at its level's typical rate."""
    cat = turn_category(TRAJECTORY_CODEBOOK)
    err, frames = 0.0, 0
    for joints in clips:
        levels = encode(joints, TRAJECTORY_CODEBOOK)[:, cat.id]
        src = joints[:STEP * len(levels)]
        per_frame = np.radians(np.repeat(np.asarray(cat.type.typical)[levels], STEP)) / 20.0
        heading = np.concatenate([[0.0], np.cumsum(per_frame[:len(src) - 1])])
        err += float(_turn_error(src, heading)[0].sum())
        frames += len(src)
    return err / frames


def import_check(data_dir: Path, clips: int = 30, seed: int = 0) -> tuple[dict[str, dict], dict[str, list]]:
    """Rig name -> codes kept (share of cells), mean joint and facing difference after a BVH
    round trip through that rig (module doc); and the sets to score: the clips and each rig's
    imports."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from rigs import biped_rig, cc_rig, issue_rig, write_rig

    test = load_split(data_dir, "test")
    pick = np.random.default_rng(seed).choice(len(test), min(clips, len(test)), replace=False)
    out, sets = {}, {f"test-{len(pick)}": [test.clip_joints(int(i)) for i in pick]}
    for rig, fps, order, units in ((issue_rig, 120, "XYZ", 1 / 0.0254), (biped_rig, 30, "ZYX", 100.0),
                                   (cc_rig, 60, "YXZ", 100.0)):
        kept, joint_m, facing, imported = [], [], [], []
        with tempfile.TemporaryDirectory() as tmp:
            for i in pick:
                src = test.clip_joints(int(i))
                back = load_bvh(write_rig(Path(tmp) / "clip.bvh", src, rig(), fps=fps, order=order,
                                          units=units)).joints
                n = min(len(src), len(back))
                imported.append(back)
                kept.append((encode(src[:n], TRAJECTORY_CODEBOOK) == encode(back[:n], TRAJECTORY_CODEBOOK)).mean())
                joint_m.append(np.linalg.norm(src[:n] - back[:n], axis=-1).mean())
                turn = heading_angles(src[:n]) - heading_angles(back[:n])
                facing.append(np.degrees(np.abs((turn + np.pi) % (2 * np.pi) - np.pi)).mean())
        out[rig.__name__] = {"codes_kept": float(np.mean(kept)), "joint_mm": 1000 * float(np.mean(joint_m)),
                             "facing_deg": float(np.mean(facing))}
        sets[f"test-{len(pick)} via {rig.__name__}"] = imported
    return out, sets


MODES = {"raw": False, "turns": ("turns",), "conform": True}   # decode_levels' conform argument


@torch.inference_mode()
def score(decoder, clips: list[np.ndarray], conform=True) -> dict:
    cells = agree = agree_paper = frames = 0
    pose_m = heading_deg = cpu = 0.0
    by_type: dict[str, list[int]] = {}
    net, skate, skate_src = [], 0.0, 0.0
    codebook = decoder.codebook
    for joints in clips:
        levels = encode(joints, codebook)
        n = STEP * len(levels)
        src = joints[:n]
        raw = decoder.decode_levels(levels, conform=False)
        start = time.process_time()
        out = raw
        for conform_pass in conform_passes(conform):
            out = conform_pass(out, levels, codebook)
        cpu += time.process_time() - start
        out = out[:len(src)]
        src = src[:len(out)]
        floor = physics.floor_heights(src)
        skate += physics.skate(out, floor) * len(src)
        skate_src += physics.skate(src, floor) * len(src)
        same = encode(out, codebook)[:len(levels)] == levels[:len(out) // STEP]
        cells += same.size
        agree += int(same.sum())
        agree_paper += int(same[:, :PAPER].sum())
        for c in codebook.categories[:PAPER]:
            tally = by_type.setdefault(c.type.name, [0, 0])
            tally[0] += int(same[:, c.id].sum())
            tally[1] += len(same)
        pose_m += float(np.linalg.norm(_facing_frame(out) - _facing_frame(src), axis=-1).mean(-1).sum())
        wrapped, net_turn = _turn_error(src, np.unwrap(heading_angles(out)))
        heading_deg += float(wrapped.sum())
        net.append(net_turn)
        frames += len(src)
    k = codebook.num_categories
    return {"clips": len(clips), "frames": frames, "fidelity": agree / cells,
            "fidelity_paper": agree_paper / (cells / k * PAPER),
            "fidelity_trajectory": (agree - agree_paper) / max(cells / k * (k - PAPER), 1),
            "pose_mm": 1000 * pose_m / frames,
            "heading_deg": heading_deg / frames, "net_turn_deg": float(np.mean(net)),
            "skate": skate / max(skate_src, 1e-9), "cpu_ms_per_10s": 1000 * cpu / (frames / 200),
            "by_type": {t: a / n for t, (a, n) in by_type.items()}}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--decoder", action="append", help="checkpoint (default: the embedded default)")
    p.add_argument("--data", help="dataset cache (default ~/.cache/como/dataset)")
    p.add_argument("--json", help="write the results here")
    p.add_argument("--import-check", action="store_true",
                   help="also round-trip test clips through three foreign BVH rigs")
    p.add_argument("--by-type", action="store_true",
                   help="also print each set's fidelity per threshold type (the paper's categories)")
    p.add_argument("--typical", action="store_true",
                   help="also measure each turn level's mean rate on the training split")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    data_dir = Path(args.data) if args.data else default_data_dir()
    sets = foreign_sets(data_dir)
    results: dict = {"ceiling": {name: heading_ceiling(clips) for name, clips in sets.items()}}
    if args.import_check:
        results["import"], more = import_check(data_dir)
        sets.update(more)
        for rig, m in results["import"].items():
            print(f"import through {rig}: codes kept {100 * m['codes_kept']:.1f} %, joints "
                  f"{m['joint_mm']:.1f} mm, facing {m['facing_deg']:.2f} deg from the clip")
    if args.typical:
        results["typical"] = typical_rates(data_dir)
        print("turn level -> mean training rate, degrees/s:",
              {k: round(v, 1) for k, v in results["typical"].items()})
    print("heading ceiling (each step at its level's typical rate), degrees:",
          {k: round(v, 1) for k, v in results["ceiling"].items()})
    print(f"{'decoder':<36} {'mode':<7} {'set':<24} {'clips':>5} {'fidelity':>8} {'body':>6} {'traj':>6} "
          f"{'pose':>6} {'heading':>7} {'net turn':>8} {'skate':>6} {'cpu':>6}")
    print(f"{'':<36} {'':<7} {'':<24} {'':>5} {'%':>8} {'%':>6} {'%':>6} {'mm':>6} {'deg':>7} {'deg':>8} "
          f"{'x':>6} {'ms/10s':>6}")
    for path in args.decoder or [str(MODELS / "decoder")]:
        decoder = load_decoder(path)
        for mode, conform in MODES.items():
            results.setdefault(path, {})[mode] = {}
            for name, clips in sets.items():
                m = score(decoder, clips, conform=conform)
                results[path][mode][name] = m
                print(f"{path[-36:]:<36} {mode:<7} {name:<24} {m['clips']:>5} {100 * m['fidelity']:8.1f} "
                      f"{100 * m['fidelity_paper']:6.1f} {100 * m['fidelity_trajectory']:6.1f} "
                      f"{m['pose_mm']:6.1f} {m['heading_deg']:7.1f} {m['net_turn_deg']:8.1f} {m['skate']:6.2f} "
                      f"{m['cpu_ms_per_10s']:6.1f}", flush=True)
                if args.by_type:
                    print("    by type, %: " + ", ".join(f"{t} {100 * v:.1f}" for t, v in m["by_type"].items()))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
