"""An independent numpy player of glTF animation and skinning, for the import tests.

It follows the glTF 2.0 specification directly (Appendix C interpolation, node
TRS chains, ``Σ w · G_j · IBM_j · v`` skinning) and shares no code with the
importer beyond reading accessors' bytes (:mod:`app.interchange.gltf_io`): what the
importer turns into a document is checked against what a glTF runtime plays. All
animations of the file play together on one timeline (as the importer merges them).
"""

from __future__ import annotations

import numpy as np

from app.interchange.gltf_io import read_accessor, read_gltf


def rotation_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def slerp(a, b, s) -> np.ndarray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = float(np.dot(a, b))
    if d < 0:
        b, d = -b, -d
    if d > 1 - 1e-12:
        out = a + s * (b - a)
    else:
        theta = np.arccos(d)
        out = (np.sin((1 - s) * theta) * a + np.sin(s * theta) * b) / np.sin(theta)
    return out / np.linalg.norm(out)


class Player:
    def __init__(self, path):
        self.asset = read_gltf(path)
        self.gltf = self.asset.gltf
        self.nodes = self.gltf.get("nodes", [])
        self.parent = {c: i for i, n in enumerate(self.nodes) for c in n.get("children", [])}
        self.channels: dict[tuple[int, str], tuple] = {}
        self.kinds: list[str] = []
        for anim in self.gltf.get("animations", []):
            for ch in anim["channels"]:
                s = anim["samplers"][ch["sampler"]]
                key = (ch["target"]["node"], ch["target"]["path"])
                if key in self.channels or key[1] not in ("translation", "rotation", "scale"):
                    continue
                t = read_accessor(self.asset, s["input"], "x")[:, 0]
                v = read_accessor(self.asset, s["output"], "x")
                kind = s.get("interpolation", "LINEAR")
                self.kinds.append(kind)
                self.channels[key] = (kind, t, v)

    def accessor(self, index: int) -> np.ndarray:
        """An accessor's values, read once (a file's reads are budgeted by its size)."""
        cache = self.__dict__.setdefault("_accessors", {})
        if index not in cache:
            cache[index] = read_accessor(self.asset, index, "x")
        return cache[index]

    def index(self, name: str) -> int:
        return next(i for i, n in enumerate(self.nodes) if n.get("name") == name)

    def value(self, node: int, path: str, t: float) -> np.ndarray:
        n = self.nodes[node]
        default = {"translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]}[path]
        if (node, path) not in self.channels:
            if "matrix" in n:
                raise NotImplementedError("matrix nodes")
            return np.asarray(n.get(path, default), dtype=np.float64)
        kind, times, values = self.channels[(node, path)]
        width = values.shape[1]
        if kind == "CUBICSPLINE":
            tri = values.reshape(len(times), 3, width)
            a_tan, v, b_tan = tri[:, 0], tri[:, 1], tri[:, 2]
        else:
            v = values
        if t <= times[0]:
            return v[0] / (np.linalg.norm(v[0]) if path == "rotation" else 1.0)
        if t >= times[-1]:
            return v[-1] / (np.linalg.norm(v[-1]) if path == "rotation" else 1.0)
        k = int(np.searchsorted(times, t, side="right")) - 1
        td = times[k + 1] - times[k]
        s = (t - times[k]) / td
        if kind == "STEP":
            out = v[k]
        elif kind == "LINEAR":
            out = slerp(v[k], v[k + 1], s) if path == "rotation" else v[k] + s * (v[k + 1] - v[k])
        else:
            s2, s3 = s * s, s * s * s
            out = ((2 * s3 - 3 * s2 + 1) * v[k] + td * (s3 - 2 * s2 + s) * b_tan[k]
                   + (-2 * s3 + 3 * s2) * v[k + 1] + td * (s3 - s2) * a_tan[k + 1])
        return out / np.linalg.norm(out) if path == "rotation" else out

    def local(self, node: int, t: float) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = rotation_matrix(self.value(node, "rotation", t)) * self.value(node, "scale",
                                                                                   t)
        m[:3, 3] = self.value(node, "translation", t)
        return m

    def world(self, node: int, t: float) -> np.ndarray:
        m = self.local(node, t)
        while node in self.parent:
            node = self.parent[node]
            m = self.local(node, t) @ m
        return m

    def positions(self, node: int) -> tuple[np.ndarray, dict]:
        prim = self.gltf["meshes"][self.nodes[node]["mesh"]]["primitives"][0]
        return self.accessor(prim["attributes"]["POSITION"]), prim

    def vertices(self, node: int, t: float) -> np.ndarray:
        """World positions of a node's first primitive, skinned if the node has a skin."""
        pos, prim = self.positions(node)
        points = np.column_stack([pos, np.ones(len(pos))])
        if "skin" not in self.nodes[node]:
            return (points @ self.world(node, t).T)[:, :3]
        skin = self.gltf["skins"][self.nodes[node]["skin"]]
        ibm = self.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4)
        ibm = ibm.transpose(0, 2, 1)
        joints = self.accessor(prim["attributes"]["JOINTS_0"]).astype(int)
        weights = self.accessor(prim["attributes"]["WEIGHTS_0"])
        mats = np.array([self.world(j, t) @ ibm[k] for k, j in enumerate(skin["joints"])])
        blended = np.einsum("nk,nkij->nij", weights, mats[joints])
        return np.einsum("nij,nj->ni", blended, points)[:, :3]
