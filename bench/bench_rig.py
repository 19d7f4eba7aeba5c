"""IK and physics cost per frame: a 100-bone rig, played, then scrubbed at random.

The rig: one armature of 100 bones, half of them in IK chains (ten two-bone
arms solved exactly and ten three-bone legs solved by FABRIK, each reaching
for an animated empty), half in ten five-bone physics tails (springs on every
bone) hanging off an animated body. Three figures:

* ``play``: :meth:`SceneEvaluator.evaluate` on every frame in order, as
  playback does; physics extends its cache by the substeps of one frame.
* ``scrub``: the same frames in a random order once the cache holds them,
  as dragging the time cursor does (goal: <= 16.7 ms a frame, one 60 Hz
  refresh).
* ``ik_only`` / ``physics_only``: the bone pass alone for each half (goal for
  IK + physics together: <= 1 ms a frame for 100 bones).

Times are this process's CPU time (steadier than wall time on a shared machine).

Run: ``.venv/bin/python bench/bench_rig.py [--frames 240] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

PHYSICS = {"inertia": 0.5, "strength": 100.0, "damping": 0.85, "mass": 1.0, "gravity": 2.0,
           "wind": 0.0, "step": 60.0}


def rig_document(frames: int, with_ik: bool = True, with_physics: bool = True):
    from app.document import Document

    bones, objects, tracks = [], [], []

    def key_track(target, *fv):
        return {"target": target, "keys": [{"frame": f, "value": v} for f, v in fv]}

    for limb in range(20):
        n = 2 if limb < 10 else 3
        names = [f"limb{limb}_{i}" for i in range(n)]
        for i, name in enumerate(names):
            bones.append({"name": name, "parent": names[i - 1] if i else None,
                          "head": [0.8 if i else limb * 0.3, 0.0], "length": 0.8,
                          "rest_rotation": 30.0 if i == 0 else -20.0})
        # the targets exist (and move) in every variant, so that the figures differ by
        # the bone work alone
        goal = f"goal{limb}"
        if with_ik:
            bones[-1]["ik"] = {"target": {"object": goal}, "chain": n}
        objects.append({"name": goal, "kind": "empty", "location.x": limb * 0.3 + 1.0,
                        "location.y": 1.0})
        tracks.append(key_track(f"{goal}/location.y", (1, 0.5), (frames / 2, 1.6),
                                (frames, 0.5)))
    for tail in range(10):
        names = [f"tail{tail}_{i}" for i in range(5)]
        for i, name in enumerate(names):
            bones.append({"name": name, "parent": names[i - 1] if i else None,
                          "head": [0.4 if i else -tail * 0.2, 0.0], "length": 0.4,
                          "rest_rotation": 200.0 if i == 0 else -8.0,
                          "physics": dict(PHYSICS) if with_physics else None})
    assert len(bones) == 100
    objects.insert(0, {"name": "body", "kind": "armature", "bones": bones})
    tracks.append(key_track("body/location.x", (1, -3.0), (frames / 3, 2.0), (frames, -1.0)))
    tracks.append(key_track("body/location.y", (1, 0.0), (frames / 4, 1.5), (frames / 2, 0.0)))
    return Document.from_dict({"format": "inbetween", "version": 2, "fps": 24,
                               "frame_start": 1, "frame_end": frames, "objects": objects,
                               "tracks": tracks})


def per_frame(evaluator, frames) -> float:
    start = time.process_time()
    for f in frames:
        evaluator.evaluate(float(f))
    return (time.process_time() - start) / len(frames)


def main() -> None:
    from app.scene import SceneEvaluator

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=240)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    frames = np.arange(1, args.frames + 1, dtype=np.float64)
    shuffled = np.random.default_rng(0).permutation(frames)

    rows = []
    for label, ik, physics in (("fk only", False, False), ("ik only", True, False),
                               ("physics only", False, True), ("ik + physics", True, True)):
        best_play = best_scrub = first_far = float("inf")
        for _ in range(args.repeat):
            evaluator = SceneEvaluator(rig_document(args.frames, ik, physics))
            start = time.process_time()
            evaluator.evaluate(float(frames[-1]))  # cold: a far frame fills the cache
            first_far = min(first_far, time.process_time() - start)
            evaluator = SceneEvaluator(rig_document(args.frames, ik, physics))
            best_play = min(best_play, per_frame(evaluator, frames))
            best_scrub = min(best_scrub, per_frame(evaluator, shuffled))
        rows.append((label, best_play, best_scrub, first_far))

    print(f"100 bones (20 IK chains: 10 two-bone, 10 three-bone FABRIK; 10 five-bone physics "
          f"tails at 60 substeps/s), {args.frames} frames at 24 fps")
    print(f"{'rig':>14} {'play ms/frame':>14} {'scrub ms/frame':>15} {'cold far frame ms':>18}")
    for label, play, scrub, far in rows:
        print(f"{label:>14} {play * 1e3:14.3f} {scrub * 1e3:15.3f} {far * 1e3:18.1f}")
    fk = rows[0]
    both = rows[-1]
    print(f"IK + physics over FK: {(both[2] - fk[2]) * 1e3:.3f} ms a frame scrubbing "
          f"(goal <= 1 ms for the bone work); scrub {both[2] * 1e3:.3f} ms "
          f"(goal <= 16.7 ms)")


if __name__ == "__main__":
    main()
