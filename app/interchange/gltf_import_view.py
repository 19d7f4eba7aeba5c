"""What a document holds beside its objects, read back from glTF: timing, camera, background.

Inbetween's exporter records them in ``scenes[0].extras.inbetween`` (``camera``
``{"center", "height"}``, ``background``, ``fps``, ``frame_start``, ``frame_end``)
and the timing also in ``asset.extras.inbetween``; anything unusable there is
ignored, never an error (extras are free-form). A file from another tool has no
such record: its first orthographic camera looking down −z gives the view
(``center`` = the node's world x, y; ``height`` = 2 · ``ymag``); a perspective
camera, or one turned in the picture plane, is a loss.
"""

from __future__ import annotations

import numpy as np

from app.interchange.gltf_import_rig import is_planar, rotation_part
from app.interchange.gltf_io import entity, is_finite_number, shown
from app.limits import MAX_MAGNITUDE


def _extras(holder) -> dict:
    extras = holder.get("extras") if isinstance(holder, dict) else None
    record = extras.get("inbetween") if isinstance(extras, dict) else None
    return record if isinstance(record, dict) else {}


def _number(value, ok=lambda v: True) -> float | None:
    usable = is_finite_number(value) and abs(value) <= MAX_MAGNITUDE and ok(value)
    return float(value) if usable else None


def recorded_settings(gltf: dict, scene: dict | None) -> dict:
    """The usable parts of the exporter's records: fps, frame_start, frame_end, camera,
    background (each key present only when usable); the scene's record wins."""
    out: dict = {}
    for record in (_extras(gltf.get("asset")), _extras(scene)):
        fps = _number(record.get("fps"), lambda v: v > 0)
        start = _number(record.get("frame_start"))
        end = _number(record.get("frame_end"))
        for key, value in (("fps", fps), ("frame_start", start), ("frame_end", end)):
            if value is not None:
                out[key] = value
        camera = record.get("camera")
        if isinstance(camera, dict):
            center = camera.get("center")
            height = _number(camera.get("height"), lambda v: v > 0)
            if (isinstance(center, list) and len(center) == 2
                    and all(_number(c) is not None for c in center) and height is not None):
                out["camera"] = {"center": [float(c) for c in center], "height": height}
        background = record.get("background")
        if (isinstance(background, list) and len(background) == 3
                and all(_number(c, lambda v: 0 <= v <= 1) is not None for c in background)):
            out["background"] = [float(c) for c in background]
    if "frame_end" in out and out["frame_end"] < out.get("frame_start", out["frame_end"]):
        del out["frame_end"]
    return out


def camera_from_nodes(asset, tree, lose) -> dict | None:
    """The document camera from the scene's first usable glTF camera (see the module)."""
    found = None
    for n in tree.order:
        node = tree.nodes[n]
        if "camera" not in node:
            continue
        path = f"nodes[{n}].camera"
        camera = entity(asset, "cameras", node["camera"], path)
        cpath = f"cameras[{node['camera']}]"
        if found is not None:
            lose(path, "a second camera: the document has one view (the first camera's)")
            continue
        kind = camera.get("type")
        if kind != "orthographic":
            lose(cpath, f"a {shown(kind)} camera: the document's view is orthographic, so it "
                 "keeps its default camera" if kind == "perspective" else
                 f"camera type {shown(kind)} is not a view the document can hold")
            continue
        ortho = camera.get("orthographic")
        ymag = ortho.get("ymag") if isinstance(ortho, dict) else None
        if _number(ymag, lambda v: v != 0) is None:
            raise asset.error(cpath + ".orthographic.ymag", "must be a non-zero number")
        world = tree.world[n]
        rotation = rotation_part(world)
        if not is_planar(rotation):
            lose(path, "the camera does not look down −z (the picture plane's normal): "
                 "the document keeps its default camera")
            continue
        turn = float(np.degrees(np.arctan2(rotation[1, 0], rotation[0, 0])))
        if abs(turn) > 1e-3:
            lose(path, f"the camera is turned by {turn:.3g}° in the picture plane: the "
                 "document's view is upright")
        found = {"center": [float(world[0, 3]), float(world[1, 3])],
                 "height": float(abs(2.0 * ymag * np.linalg.norm(world[:3, 1])))}
    return found
