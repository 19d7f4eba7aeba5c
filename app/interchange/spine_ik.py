"""IK constraints of a Spine export: the document's bone ``ik`` as Spine ``ik`` entries.

Spine's IK (``IkConstraint``, 4.2) and the scene's (:mod:`app.rig.constraints`)
are the same solver for what Spine holds: one bone aims at the target, two
bones reach it with the end bone's tail by the law of cosines, ``bendPositive``
is the document's ``bend = +1`` (counter-clockwise elbow), the rotation changes
are mixed by ``mix`` (the end bone's ``ik_mix``), and ``stretch`` scales the
chain's root along its length when the target is out of reach.

The target is a Spine bone either way: an object's bone stands on its anchor
(the point the scene aims at), an armature bone's on its head.

Not held, each named in a warning: chains of more than two bones (Spine's IK
has one or two; the bones are written without the constraint, so the runtime
shows their FK pose), and pole targets (Spine has none: the bend side the pole
gives at the first frame is written as ``bendPositive``).
"""

from __future__ import annotations

import numpy as np


def constraint_name(arm: str, bone: str) -> str:
    return f"{arm}/{bone}"


def chain_bones(arm, bone) -> list[str]:
    """The chain's bones, root first (the document keeps chains within the ancestry)."""
    names, current = [], bone
    for _ in range(bone.ik.chain):
        names.append(current.name)
        current = arm.bone(current.parent) if current.parent is not None else None
    return names[::-1]


def target_bone(arm, ref) -> str:
    """The Spine bone at an IK target: the object's (on its anchor) or ``ARM/BONE``."""
    return ref.name if ref.kind == "object" else f"{arm.name}/{ref.name}"


def pole_bend(exporter, arm, chain: list[str], ik) -> int:
    """The bend sign a pole gives at the first frame (the elbow on the pole's side)."""
    from app.rig.ik import bend_from_pole

    pose = exporter.evaluator.evaluate(exporter.start)

    def point(ref):
        if ref.kind == "bone":
            return pose.bones[(arm.name, ref.name)].head
        o = exporter.objects[ref.name]
        return (pose.world[o.name] @ [*o.anchor, 1.0])[:2]

    root = pose.bones[(arm.name, chain[0])].head
    return int(bend_from_pole(root, point(ik.target), point(ik.pole)))


def build_constraints(exporter) -> list[dict]:
    """Spine ``ik`` entries of every armature bone with ``ik`` (warning on what is lost);
    an animated ``ik_mix`` is keyed into ``exporter.ik_mix`` for :func:`ik_timelines`."""
    constraints = []
    for arm in exporter.doc.objects:
        if arm.kind != "armature":
            continue
        for bone in arm.bones:
            ik = bone.ik
            if ik is None:
                continue
            name = constraint_name(arm.name, bone.name)
            if ik.chain > 2:
                exporter.warn(f"armature {arm.name!r}: bone {bone.name!r}: an IK chain of "
                              f"{ik.chain} bones is not representable in Spine (its IK holds "
                              "one or two); written without the constraint (the FK pose)")
                continue
            chain = chain_bones(arm, bone)
            bend = ik.bend
            if ik.pole is not None:
                bend = pole_bend(exporter, arm, chain, ik)
                exporter.warn(f"armature {arm.name!r}: bone {bone.name!r}: Spine has no IK "
                              f"pole; written as the bend it gives at frame "
                              f"{exporter.start:g} ({'+' if bend > 0 else '-'}1)")
            target = f"{arm.name}/{bone.name}/ik_mix"
            mix0 = float(np.clip(exporter.value(target), 0.0, 1.0))
            constraints.append({
                "name": name, "order": len(constraints),
                "bones": [f"{arm.name}/{b}" for b in chain],
                "target": target_bone(arm, ik.target), "mix": mix0, "softness": 0.0,
                "bendPositive": bend > 0, "compress": False, "stretch": bool(ik.stretch),
                "uniform": False,
            })
            exporter.mix_channel(name, target)
    return constraints


def ik_timelines(exporter, constraints: list[dict]) -> dict:
    """Spine's ``ik`` timelines from the fitted ``mix`` keys: each key carries the
    constraint's bend and stretch (Spine's reader defaults them, not the setup), and
    a curve for mix and a flat one for softness (two channels: 8 numbers)."""
    setup = {c["name"]: c for c in constraints}
    out = {}
    for name, kinds in exporter.ik_mix.items():
        c = setup[name]
        keys = []
        for key in kinds["mix"]:
            k = {"time": key["time"], "mix": key["value"], "softness": 0.0,
                 "bendPositive": c["bendPositive"], "compress": False,
                 "stretch": c["stretch"]}
            curve = key.get("curve")
            if isinstance(curve, list):
                k["curve"] = [*curve, curve[0], 0.0, curve[2], 0.0]
            elif curve is not None:
                k["curve"] = curve
            keys.append(k)
        out[name] = keys
    return out
