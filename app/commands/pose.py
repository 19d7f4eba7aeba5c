"""``inbetween pose FILE --frame F [--vertices]``: the evaluated scene as JSON.

Prints every object's world transform (the 3×3 row-major matrix and its
location / rotation / scale), every bone's head and tail, and with
``--vertices`` every mesh's vertices in world space (skinned meshes deformed
by the numpy linear-blend-skinning reference). Nothing here touches GL.

The output is strict JSON: a frame or a document whose values make the pose
overflow (a location of 1e308 scaled by 10) is refused with the object and
the frame named, never printed as ``NaN`` or ``Infinity``.
"""

from __future__ import annotations

import json
import math
import sys

from app.commands.arguments import frame_number


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "pose",
        help="print world transforms and bone positions at a frame, as JSON",
        description="Evaluate FILE at a frame and print, as JSON, every object's world "
        "transform and every bone's head and tail (world coordinates).",
    )
    parser.add_argument("file", help="an Inbetween document (.json)")
    parser.add_argument(
        "--frame", type=frame_number, required=True, metavar="F",
        help="frame number (may be fractional, within ±1e9)",
    )
    parser.add_argument(
        "--vertices",
        action="store_true",
        help="also print every mesh's world-space vertices (skinned meshes deformed)",
    )
    parser.set_defaults(func=run)


def run(args) -> int:
    from app.cli import error
    from app.document import DocumentError, load
    from app.scene import SceneEvaluator

    try:
        doc = load(args.file)
    except DocumentError as err:
        return error(str(err))
    try:
        evaluator = SceneEvaluator(doc)
        report = pose_report(evaluator, args.frame, vertices=args.vertices)
    except ValueError as err:
        return error(f"{args.file}: {err}")
    where = non_finite_path(report)
    if where is not None:
        return error(f"{args.file}: frame {args.frame!r}: {where}: evaluates to a non-finite "
                     f"number (values too large for the pose to be computed)")
    sys.stdout.write(format_json(report) + "\n")
    return 0


def non_finite_path(value, path: str = "") -> str | None:
    """The JSON path of the first NaN or infinity in ``value`` (e.g.
    ``objects.ball.matrix[0][2]``), or None when every number is finite."""
    if isinstance(value, float):
        return None if math.isfinite(value) else path
    if isinstance(value, dict):
        items = ((f"{path}.{k}" if path else str(k), v) for k, v in value.items())
    elif isinstance(value, (list, tuple)):
        items = ((f"{path}[{i}]", v) for i, v in enumerate(value))
    else:
        return None
    for where, item in items:
        found = non_finite_path(item, where)
        if found is not None:
            return found
    return None


def format_json(value, indent: int = 0) -> str:
    """JSON with objects spread over lines and arrays of numbers kept on one line.

    A 3×3 matrix then reads as three rows and a vertex list as one pair per
    line, which is what a person grepping the output wants.
    """
    pad = " " * (indent + 2)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = (f"{pad}{json.dumps(k)}: {format_json(v, indent + 2)}" for k, v in value.items())
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    if isinstance(value, list) and any(isinstance(v, (list, dict)) for v in value):
        items = (pad + format_json(v, indent + 2) for v in value)
        return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
    if isinstance(value, float):
        # + 0.0 turns -0.0 into 0.0; allow_nan=False: never print invalid JSON
        return json.dumps(value + 0.0, allow_nan=False)
    if isinstance(value, list):
        return "[" + ", ".join(format_json(v) for v in value) + "]"
    return json.dumps(value, allow_nan=False)


def pose_report(evaluator, frame: float, vertices: bool = False) -> dict:
    """The JSON-ready description of ``evaluator``'s document at ``frame``.

    ``{"frame", "objects": {name: {"kind", "matrix", "location", "rotation", "scale",
    "opacity"}}, "bones": {armature: {bone: {"head", "tail"}}}, "vertices": {mesh:
    [[x, y], ...]}}`` (``vertices`` only when asked). ``location`` is the world
    position of the object's pivot (its anchor).
    """
    import numpy as np

    from app.scene import decompose
    from app.skinning import skin_vertices

    pose = evaluator.evaluate(frame)
    objects = {}
    meshes = {}
    for obj in evaluator.doc.objects:
        matrix = pose.world[obj.name]
        _, rotation, scale = decompose(matrix)
        # Where the object's pivot is in the world: its anchor point, which is what
        # ``location`` places (the matrix's own translation is where (0, 0) of the
        # shape went, the same point only while the anchor is (0, 0)).
        pivot = matrix @ np.array([obj.anchor[0], obj.anchor[1], 1.0])
        objects[obj.name] = {
            "kind": obj.kind,
            "matrix": matrix.tolist(),
            "location": [float(pivot[0]), float(pivot[1])],
            "rotation": rotation,
            "scale": list(scale),
            "opacity": pose.opacity[obj.name],
        }
        if obj.kind == "mesh":
            meshes[obj.name] = obj
    bones: dict[str, dict] = {}
    for (armature, bone), bone_pose in pose.bones.items():
        bones.setdefault(armature, {})[bone] = {
            "head": bone_pose.head.tolist(),
            "tail": bone_pose.tail.tolist(),
        }
    report = {"frame": pose.frame, "objects": objects, "bones": bones}
    if vertices:
        out = {}
        for name, mesh in meshes.items():
            rest = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 2)
            if name in pose.skin_matrices:
                deformed = skin_vertices(
                    rest, mesh.skin.joints, mesh.skin.weights, pose.skin_matrices[name]
                )
            else:
                m = pose.world[name]
                deformed = rest @ m[:2, :2].T + m[:2, 2]
            out[name] = deformed.tolist()
        report["vertices"] = out
    return report
