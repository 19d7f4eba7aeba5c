"""The layers of a Lottie export: the glTF exporter's node tree as Lottie layers.

:class:`LayerBuilder` asks :mod:`app.interchange.gltf_export` for the object
nodes (their static transforms and the channel sources of their animated
properties), then writes one layer per node under a ``camera`` null, shapes
and images for what objects draw, and a :class:`PropSpec` for every animated
property, which :mod:`app.interchange.lottie` fits and fills in. See that
module for the y-down mapping.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# Lottie layer types (LS schema/layers).
TY_IMAGE, TY_NULL, TY_SHAPE = 2, 3, 4
# The camera null's index; a glTF node n becomes layer n + 2, extra layers follow.
CAMERA_IND = 1
# A uv → xy map is affine (a textured mesh is a transformed image) within this
# share of the mesh's size; its columns orthogonal within this share too.
AFFINE_TOLERANCE = 1e-9
# A mesh covers its whole image when its uv area is 1 within this.
COVERAGE_TOLERANCE = 1e-9


@dataclass
class PropSpec:
    """An animated Lottie property: ``scale · channel(frame) + offset`` into ``slot``."""

    name: str
    slot: tuple[dict, str]
    sample: Callable[[np.ndarray], np.ndarray]
    components: list | None  # gltf_export.Component per dimension, when affine in tracks
    curves: list
    scale: object = 1.0
    offset: object = 0.0
    exact_ok: list[bool] = field(default_factory=lambda: [True])


def static_prop(value) -> dict:
    if np.ndim(value) == 0:
        return {"a": 0, "k": float(value)}
    return {"a": 0, "k": [float(v) for v in value]}


def _angle_of(quaternion) -> float:
    x, y, z, w = quaternion
    return float(np.degrees(2.0 * np.arctan2(z, w)))


class LayerBuilder:
    """Layers, assets, warnings and the animated properties of one export."""

    def __init__(self, doc, start: float, end: float, tolerance: float,
                 base_dir: Path | None, size: tuple[int, int]):
        from app.interchange.gltf_export import _Exporter
        from app.render.camera import Camera

        self.doc, self.start, self.end = doc, start, end
        self.base_dir = base_dir
        self.fps = float(doc.fps)
        self.camera = Camera.from_document(doc, size)
        # The glTF exporter's node tree and channel sources (not its glTF output).
        self.source = _Exporter(doc, start, end, tolerance, base_dir)
        self.warnings: list[str] = []
        self.assets: list[dict] = []
        self.layers: list[dict] = []
        self.animated: list[PropSpec] = []
        self.images: dict[Path, str] = {}
        self.baked_keys = 0  # keys of baked shapes (skinned meshes)
        self.spatial_keys = self.spatial_props = 0  # follow paths written exactly
        self.poses = None  # the scene at every frame, for baking

    # -- the tree ------------------------------------------------------------

    def build(self) -> None:
        src = self.source
        src.object_nodes()
        nodes = src.b.gltf["nodes"]
        parent_of = {c: n for n, node in enumerate(nodes) for c in node.get("children", [])}
        channels: dict[int, dict[str, object]] = {}
        for ch in src.channels:
            channels.setdefault(ch.node, {})[ch.path] = ch
        objects = {o.name: o for o in self.doc.objects}
        self.next_ind = len(nodes) + 2  # extra layers come after the nodes' (n + 2)
        camera = self.camera_layer()
        drawn: dict[str, list[dict]] = {}
        nulls: list[dict] = []
        # An object's pivot is a static node of its own in the glTF tree (T(−anchor)
        # under the object's node); a Lottie layer's transform ends in T(−a) itself, so
        # the pivot folds into the anchor of its parent's layer (see :meth:`anchor`).
        folded = {n: parent_of[n] for n, node in enumerate(nodes)
                  if "anchor_of" in node.get("extras", {}).get("inbetween", {})}

        def owner(n: int) -> int:
            while n in folded:
                n = folded[n]
            return n

        for n, node in enumerate(nodes):
            info = node.get("extras", {}).get("inbetween", {})
            if "bone" in info or n in folded:
                continue  # bones: Lottie has none (skinned meshes are baked per frame)
            name = info.get("object") or info.get("stretch_of")
            obj = objects[name]
            draws = owner(src.node_of[name]) == n
            layer = self.node_layer(n, node, channels.get(n, {}), self.spatial(obj, info),
                                    self.simulated_position(obj, info))
            for pivot in (m for m, up in folded.items() if up == n):
                self.anchor(nodes[pivot], layer)
            parent = parent_of.get(n)
            layer["parent"] = camera["ind"] if parent is None else owner(parent) + 2
            if draws:
                own = self.object_drawing(obj, layer)
                drawn[name] = own
                if not any(la is layer for la in own):
                    nulls.append(layer)
            else:
                nulls.append(layer)
        order = [drawn[o.name] for o in reversed(self.doc.draw_order()) if o.name in drawn]
        self.layers = [la for group in order for la in group] + nulls + [camera]
        for obj in self.doc.objects:
            if obj.kind == "armature" and obj.bones:
                self.warnings.append(
                    f"armature {obj.name!r}: its {len(obj.bones)} bones have no Lottie "
                    "layers (Lottie has no bones; only skinned meshes follow them)")

    @staticmethod
    def anchor(pivot: dict, layer: dict) -> None:
        """A pivot node (translation ``−anchor``) as the anchor ``a`` of the layer that
        holds the object's shape and children: the document's local matrix ends in
        ``T(−anchor)`` as Lottie's does, so the layer's position (the location) places
        the anchor and rotation and scale turn about it (y flipped into layer space)."""
        t = pivot.get("translation", [0.0, 0.0, 0.0])
        layer["ks"]["a"] = static_prop([-float(t[0]), float(t[1])])

    def camera_layer(self) -> dict:
        cam = self.camera
        k = cam.pixels_per_unit
        w, h = cam.size
        ks = {"a": static_prop([0.0, 0.0]),
              "p": static_prop([0.5 * w - k * cam.center[0], 0.5 * h + k * cam.center[1]]),
              "s": static_prop([100.0 * k, 100.0 * k]), "r": static_prop(0.0),
              "o": static_prop(100.0)}
        return self.layer(CAMERA_IND, TY_NULL, "camera", ks)

    def layer(self, ind: int, ty: int, name: str, ks: dict) -> dict:
        return {"ddd": 0, "ind": ind, "ty": ty, "nm": name, "sr": 1, "ks": ks, "ao": 0,
                "ip": 0, "op": 0, "st": 0, "bm": 0}

    # -- transforms ----------------------------------------------------------

    def spatial(self, obj, info: dict) -> list[dict] | None:
        """Position keys with spatial tangents for the node that carries an object's
        follow-path location (:mod:`.lottie_path`), or None (then resampled)."""
        from app.interchange.lottie_path import follow_path_keys
        from app.interchange.spine_curves import track_pieces

        if obj.follow_path is None or info.get("object") != obj.name:
            return None
        curve = self.source.curves.get(f"{obj.name}/path_offset")
        path = next((p for p in self.doc.paths if p.name == obj.follow_path.path), None)
        if curve is None or path is None or not self.end > self.start:
            return None
        pieces = track_pieces(curve, self.start, self.end)
        keys = None if pieces is None else follow_path_keys(path.to_path2d(), pieces,
                                                            self.start)
        if keys is not None:
            self.spatial_keys += len(keys)
            self.spatial_props += 1
        return keys

    def simulated_position(self, obj, info: dict):
        """For the node carrying the location of an object with physics: its location
        as the scene shows it, lag included (the anchor point in the parent's frame),
        ``frames → (n, 2)``, to be resampled; else None. The glTF node tree keys the
        location from its tracks, which the simulation moves away from."""
        if getattr(obj, "physics", None) is None or info.get("object") != obj.name:
            return None
        src = self.source
        anchor = np.array([*obj.anchor, 1.0])

        def sample(frames: np.ndarray, o=obj) -> np.ndarray:
            worlds = src.world_many(np.asarray(frames, dtype=np.float64), o.name)
            point = worlds[o.name] @ anchor  # (n, 3)
            if o.parent is not None:
                point = np.einsum("nij,nj->ni", np.linalg.inv(worlds[o.parent]), point)
            return point[:, :2]

        return sample

    def node_layer(self, n: int, node: dict, channels: dict,
                   spatial: list[dict] | None = None, simulated=None) -> dict:
        """A null layer for glTF node ``n`` with its transform (y flipped); ``spatial``:
        its position as keys with spatial tangents instead of split x / y; ``simulated``:
        its position sampled from the scene (physics) instead of the node's channel."""
        t = node.get("translation", [0.0, 0.0, 0.0])
        angle = _angle_of(node["rotation"]) if "rotation" in node else 0.0
        s = node.get("scale", [1.0, 1.0, 1.0])
        name = node["name"]
        ks: dict = {"a": static_prop([0.0, 0.0]), "o": static_prop(100.0)}
        position = {"s": True, "x": static_prop(t[0]), "y": static_prop(-t[1])}
        ks["p"] = position
        ks["r"] = static_prop(-angle)
        ks["s"] = static_prop([100.0 * s[0], 100.0 * s[1]])
        if simulated is not None:
            curves = [c.curves for c in channels.values()]
            for j, (axis, sign) in enumerate((("x", 1.0), ("y", -1.0))):
                self.animated.append(PropSpec(
                    f"{name} position {axis}", (position, axis),
                    lambda f, j=j: simulated(f)[:, j], None,
                    curves[0] if curves else [], sign, 0.0, [False]))
        elif spatial is not None and "translation" in channels:
            ks["p"] = {"a": 1, "k": spatial}
        elif "translation" in channels:
            ch = channels["translation"]
            comps = ch.components
            for j, (axis, sign) in enumerate((("x", 1.0), ("y", -1.0))):
                self.animated.append(PropSpec(
                    f"{name} position {axis}", (position, axis),
                    lambda f, ch=ch, j=j: np.asarray(ch.sample(f))[:, j],
                    None if comps is None else [comps[j]], ch.curves, sign, 0.0))
        if "rotation" in channels:
            ch = channels["rotation"]
            self.animated.append(PropSpec(
                f"{name} rotation", (ks, "r"),
                lambda f, ch=ch: np.asarray(ch.sample(f)).reshape(-1), ch.components,
                ch.curves, -1.0, 0.0))
        if "scale" in channels:
            ch = channels["scale"]
            comps = None if ch.components is None else ch.components[:2]
            self.animated.append(PropSpec(
                f"{name} scale", (ks, "s"), lambda f, ch=ch: np.asarray(ch.sample(f))[:, :2],
                comps, ch.curves, np.array([100.0, 100.0]), np.array([0.0, 0.0]),
                [True, True]))
        return self.layer(n + 2, TY_NULL, name, ks)

    def opacity(self, obj, ks: dict) -> None:
        """The effective opacity (the scene multiplies it down the hierarchy; Lottie
        players inherit only the matrix): exact when only the object's own track
        animates it and stays within 0..1 (the scene clips it), else resampled."""
        from app.interchange.gltf_channels import Component

        src = self.source
        chain, o = [], obj
        while o is not None:
            chain.append(o)
            o = src.objects[o.parent] if o.parent else None
        targets = [f"{c.name}/opacity" for c in chain]
        animated = [t for t in targets if t in src.curves]
        statics = [float(np.clip(c.props["opacity"], 0.0, 1.0)) for c in chain]
        if not animated:
            ks["o"] = static_prop(100.0 * float(np.prod(statics)))
            return

        def sample(f, chain=chain):
            values = [np.clip(src.values(f"{c.name}/opacity", c.props["opacity"], f), 0, 1)
                      for c in chain]
            return np.prod(values, axis=0)

        comps, ok = None, [False]
        if animated == [targets[0]]:
            curve = src.curves[targets[0]]
            n = max(2, int((self.end - self.start) * 8) + 1)
            probe = curve.evaluate(np.linspace(self.start, self.end, n))
            rest = float(np.prod(statics[1:]))
            comps, ok = [Component(curve, rest, 0.0)], [bool(np.all((probe >= 0) & (probe <= 1)))]
        self.animated.append(PropSpec(f"{obj.name} opacity", (ks, "o"), sample, comps,
                                      [src.curves[t] for t in animated], 100.0, 0.0, ok))

    # -- what objects draw ---------------------------------------------------

    def object_drawing(self, obj, layer: dict) -> list[dict]:
        """The layers drawing ``obj`` (front first): its own layer turned into a shape
        layer, or an image layer under it, or none (with a warning)."""
        kind = obj.kind
        color = [float(c) for c in obj.color[:3]]
        if kind in ("empty", "armature"):
            return []
        if kind == "mesh" and obj.skin is not None:
            return self.skinned_layer(obj, color)
        if kind == "mesh" and obj.texture:
            return self.image_layers(obj, layer, color)
        shape = self.shape(obj)
        if shape is None:
            return []
        layer["ty"] = TY_SHAPE
        self.opacity(obj, layer["ks"])
        fill = {"ty": "fl", "nm": "fill", "c": static_prop([*color, 1.0]),
                "o": static_prop(100.0), "r": 1}
        group = {"ty": "gr", "nm": obj.name, "it": [*shape, fill, _group_transform()]}
        layer["shapes"] = [group]
        return [layer]

    def shape(self, obj) -> list[dict] | None:
        """Shape items in layer space (y flipped), None for nothing to draw."""
        if obj.kind == "circle":
            d = 2.0 * float(obj.radius)
            return [{"ty": "el", "nm": "circle", "p": static_prop([0.0, 0.0]),
                     "s": static_prop([d, d]), "d": 1}]
        if obj.kind == "rectangle":
            return [{"ty": "rc", "nm": "rectangle", "p": static_prop([0.0, 0.0]),
                     "s": static_prop([float(obj.width), float(obj.height)]),
                     "r": static_prop(0.0), "d": 1}]
        if obj.kind == "polygon":
            points = np.asarray(obj.points, dtype=np.float64).reshape(-1, 2)
            return [_path(points, "polygon")] if len(points) >= 3 else None
        if obj.kind == "mesh":
            v = np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 2)
            tris = np.asarray(obj.triangles, dtype=np.int64).reshape(-1, 3)
            # Triangles of a mesh do not overlap: under the nonzero rule their union
            # is filled whatever their winding.
            return [_path(v[t], f"triangle {k}") for k, t in enumerate(tris)] or None
        return None

    def skinned_layer(self, obj, color: list[float]) -> list[dict]:
        """A skinned mesh baked as per-frame path shapes in world space (Lottie has no
        skinning): a shape layer under the camera, one path per outline loop (or per
        triangle where the outline is not simple loops), one key per
        frame of the range, vertices moving linearly between frames. Named in a
        warning, since between frames it is not what the scene shows."""
        from app.limits import frame_count
        from app.skinning import skin_vertices

        rest = np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 2)
        tris = np.asarray(obj.triangles, dtype=np.int64).reshape(-1, 3)
        if obj.texture or len(tris) == 0:
            self.warnings.append(
                f"object {obj.name!r}: a skinned{' textured' if obj.texture else ''} mesh is "
                "not representable in Lottie (written as an empty layer)")
            return []
        n = frame_count(self.start, self.end, 1.0, f"baking {obj.name!r} per frame")
        frames = self.start + np.arange(n, dtype=np.float64)
        joints = np.asarray(obj.skin.joints, dtype=np.intp)
        weights = np.asarray(obj.skin.weights, dtype=np.float64)
        if self.poses is None:  # one batch for every skinned mesh
            self.poses = self.source.evaluator.evaluate_poses(frames)
        poses = self.poses
        # (frames, vertices, 2) in world space, y flipped into the camera layer's
        baked = np.stack([skin_vertices(rest, joints, weights, p.skin_matrices[obj.name])
                          for p in poses]) * [1.0, -1.0]
        moving = len(frames) > 1 and bool(np.ptp(baked, axis=0).max() > 0)
        # Plain lists: thousands of small paths, built without a numpy call each.
        per_frame = baked.tolist()
        times = (frames - self.start).tolist()
        linear = {"o": {"x": [0.0], "y": [0.0]}, "i": {"x": [1.0], "y": [1.0]}}
        # The outline loops of the rest mesh (holes wound the other way: the nonzero
        # fill leaves them out), else one path per triangle: same shape, more keys.
        loops = outline_loops(rest, tris)
        outlines = ([(f"outline {k}", loop) for k, (loop, _) in enumerate(loops)]
                    if loops is not None else
                    [(f"triangle {k}", t) for k, t in enumerate(tris.tolist())])
        paths = []
        for label, loop in outlines:
            zeros = [[0.0, 0.0]] * len(loop)
            shapes = [{"c": True, "v": [v[i] for i in loop], "i": zeros, "o": zeros}
                      for v in per_frame]
            if moving:
                keys = [{"t": t, "s": [shape], **linear} for t, shape in zip(times, shapes,
                                                                              strict=True)]
                del keys[-1]["o"], keys[-1]["i"]
                ks = {"a": 1, "k": keys}
            else:
                ks = {"a": 0, "k": shapes[0]}
            paths.append({"ty": "sh", "nm": label, "d": 1, "ks": ks})
        self.warnings.append(
            f"object {obj.name!r}: a skinned mesh is baked as per-frame path shapes "
            "(Lottie has no skinning; its vertices move linearly between frames)")
        ks = {"a": static_prop([0.0, 0.0]), "p": static_prop([0.0, 0.0]),
              "s": static_prop([100.0, 100.0]), "r": static_prop(0.0), "o": static_prop(100.0)}
        self.opacity(obj, ks)
        self.next_ind += 1
        layer = self.layer(self.next_ind - 1, TY_SHAPE, f"{obj.name}.skinned", ks)
        layer["parent"] = CAMERA_IND  # the camera: the baked vertices are in world space
        fill = {"ty": "fl", "nm": "fill", "c": static_prop([*color, 1.0]),
                "o": static_prop(100.0), "r": 1}
        layer["shapes"] = [{"ty": "gr", "nm": obj.name, "it": [*paths, fill,
                                                                _group_transform()]}]
        self.baked_keys += len(paths) * (len(frames) if moving else 0)
        return [layer]

    def image_layers(self, obj, layer: dict, color: list[float]) -> list[dict]:
        """A textured mesh whose uvs map affinely onto its vertices: the image as a
        layer under the object's, its pixels tinted by the colour as the renderer
        does, masked to the mesh where it does not cover the whole image."""
        from app.images import TextureError, encode_png, load_texture
        from app.interchange.lottie import LottieError, image_data_url

        v = np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 2)
        uv = np.asarray(obj.uvs if obj.uvs is not None else [], dtype=np.float64).reshape(-1, 2)
        tris = np.asarray(obj.triangles, dtype=np.int64).reshape(-1, 3)
        if len(uv) != len(v) or len(v) < 3 or len(tris) == 0:
            self.warnings.append(f"object {obj.name!r}: a textured mesh without matching "
                                 "uvs is not representable in Lottie (written as nothing)")
            return []
        try:
            path, rgba = load_texture(obj.texture, self.base_dir, obj.name)
        except TextureError as err:
            raise LottieError(str(err)) from None
        h, w = rgba.shape[:2]
        # pixel (px, py) ↔ uv (px / w, 1 − py / h): documents put v = 0 at the bottom.
        pixels = np.column_stack([uv[:, 0] * w, (1.0 - uv[:, 1]) * h])
        design = np.column_stack([pixels, np.ones(len(v))])
        flipped = v * [1.0, -1.0]
        coef, *_ = np.linalg.lstsq(design, flipped, rcond=None)
        size = max(float(np.ptp(v, axis=0).max()), 1e-300)
        lin = coef[:2].T  # columns: images of the pixel axes
        sx, sy = float(np.hypot(*lin[:, 0])), float(np.hypot(*lin[:, 1]))
        orthogonal = abs(float(lin[:, 0] @ lin[:, 1])) <= AFFINE_TOLERANCE * max(sx * sy, 1e-300)
        if np.max(np.abs(design @ coef - flipped)) > AFFINE_TOLERANCE * size or not orthogonal:
            self.warnings.append(
                f"object {obj.name!r}: its texture is not mapped as one rotated and scaled "
                "image (uvs not affine without shear), which Lottie cannot draw "
                "(written as nothing)")
            return []
        angle = float(np.degrees(np.arctan2(lin[1, 0], lin[0, 0])))
        det = float(np.linalg.det(lin))
        if det < 0:
            sy = -sy
        key = path
        if key not in self.images:
            tinted = rgba.astype(np.float64)
            tinted[..., :3] *= np.asarray(color)
            png = encode_png(np.clip(np.round(tinted), 0, 255).astype(np.uint8))
            ident = f"image_{len(self.images)}"
            self.images[key] = ident
            self.assets.append({"id": ident, "w": int(w), "h": int(h), "u": "",
                                "p": image_data_url(png), "e": 1})
        ks = {"a": static_prop([0.0, 0.0]), "p": static_prop([float(coef[2, 0]),
                                                                float(coef[2, 1])]),
              "r": static_prop(angle), "s": static_prop([100.0 * sx, 100.0 * sy]),
              "o": static_prop(100.0)}
        self.opacity(obj, ks)  # the image layer carries it (opacity is not inherited)
        self.next_ind += 1
        image = self.layer(self.next_ind - 1, TY_IMAGE, f"{obj.name}.image", ks)
        image["refId"] = self.images[key]
        image["parent"] = layer["ind"]
        e1, e2 = uv[tris[:, 1]] - uv[tris[:, 0]], uv[tris[:, 2]] - uv[tris[:, 0]]
        uv_area = float(np.sum(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]))) / 2
        if abs(uv_area - 1.0) > COVERAGE_TOLERANCE:
            image["hasMask"] = True
            loops = outline_loops(uv, tris)
            if loops is None:  # no simple outline: one mask per triangle (seams show)
                loops = [(t, True) for t in tris]
            image["masksProperties"] = [
                {"mode": "a" if outer else "s", "inv": False, "nm": f"outline {k}",
                 "o": static_prop(100.0), "x": static_prop(0.0),
                 "pt": _path(pixels[loop], "", flip=False)["ks"]}
                for k, (loop, outer) in enumerate(loops)]
        return [image]


def outline_loops(points: np.ndarray, tris: np.ndarray) -> list[tuple[list, bool]] | None:
    """Closed outline loops of a triangle mesh as vertex index lists, each with True for
    an outer boundary (counter-clockwise in ``points``) or False for a hole; None when
    the outline is not a set of simple loops (a vertex where two outlines touch).

    One mask per loop draws the mesh without the seams that a mask per triangle
    leaves where anti-aliased edges meet.
    """
    a, b, c = points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]
    ccw = ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]) >= 0
    tris = np.where(ccw[:, None], tris, tris[:, ::-1])
    edges = {}
    for t in tris.tolist():
        for i in range(3):
            edges[(t[i], t[(i + 1) % 3])] = True
    following: dict[int, int] = {}
    for (u, v) in edges:
        if (v, u) in edges:
            continue  # shared by two triangles: inside
        if u in following:
            return None
        following[u] = v
    loops = []
    while following:
        start, loop = next(iter(following)), []
        u = start
        while True:
            loop.append(u)
            u = following.pop(u, None)
            if u is None:
                return None
            if u == start:
                break
        p = points[loop]
        area = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
        loops.append((loop, area > 0))
    return loops


def _path(points: np.ndarray, name: str, flip: bool = True) -> dict:
    """A closed straight-edged path through ``points``: document space, y flipped into
    the layer's (``flip``), or already in it."""
    flipped = points * [1.0, -1.0] if flip else points
    zeros = [[0.0, 0.0]] * len(points)
    return {"ty": "sh", "nm": name, "d": 1,
            "ks": {"a": 0, "k": {"c": True, "v": [[float(x), float(y)] for x, y in flipped],
                                 "i": zeros, "o": zeros}}}


def _group_transform() -> dict:
    return {"ty": "tr", "nm": "transform", "a": static_prop([0.0, 0.0]),
            "p": static_prop([0.0, 0.0]), "s": static_prop([100.0, 100.0]),
            "r": static_prop(0.0), "o": static_prop(100.0), "sk": static_prop(0.0),
            "sa": static_prop(0.0)}
