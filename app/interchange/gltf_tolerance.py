"""One world distance → the tolerance of every resampled glTF channel.

The export promises that no drawn point (a mesh vertex, a skinned vertex, a
bone's tail, a child's origin) is more than ``world`` scene units from where
the document puts it, at any sub-frame. A channel's own error moves the points
of its node's subtree:

* translation by δ (largest component): at most ``σ · √2 · δ``;
* rotation by δ radians: at most ``σ · δ · |S p|``;
* scale by δ (largest component): at most ``σ · δ · |p|``;

where ``σ`` is the largest singular value of the parent's world matrix, ``p``
a subtree point in the node's own coordinates (before its scale ``S``). The
errors of the channels above a point add up, so each channel gets ``world``
divided by the most resampled channels on any path through its node. Points
are a node's vertices, or the corners of their bounding box when there are
many (a distance to a convex set is largest at a corner, also after an affine
map), skinned vertices those in each joint's rest space (a blend of joint matrices
moves a vertex by at most the most any of its joints moves it).
"""

from __future__ import annotations

import numpy as np

from app.interchange.gltf_channels import Channel

#: Default world tolerance of a glTF export, as a share of the camera's height.
WORLD_TOLERANCE_SHARE = 1e-5
#: The same for LINEAR-only exports: linear keys close in on a curve like the
#: square of their spacing (cubic ones like the 4th power), so 1e-5 would take
#: tens of keys a frame; 1e-4 of the view is still 0.1 pixel at 1080 lines.
LINEAR_TOLERANCE_SHARE = 1e-4
# Nodes without points of their own (an empty, a bone with nothing skinned to
# it) still count as this large (a share of the camera height): an importer
# may hang things on them.
MIN_LEVER_SHARE = 1e-2
# A node keeps up to this many of its points as they are (else their box's corners).
MAX_OWN_POINTS = 256
# Lever arms are measured this many times a frame (they change slowly; the
# fit's own checks are 32 a frame) and widened by this margin for between.
LEVER_SAMPLES_PER_FRAME = 2
LEVER_MARGIN = 1.1
# A mirrored rotation pair is held at most this many times looser than each of
# its channels would be on its own.
MAX_PAIR_GAIN = 10.0
# At most this many node-frames of matrices at once (long or large documents
# are measured on fewer frames).
MAX_NODE_FRAMES = 1 << 21


def default_world_tolerance(doc, interpolation: str = "auto") -> float:
    """The default distance an export may be off: 1e-5 of the camera height
    (1e-4 for LINEAR-only exports)."""
    share = LINEAR_TOLERANCE_SHARE if interpolation == "linear" else WORLD_TOLERANCE_SHARE
    return share * float(doc.camera.height)


def box_corners(points: np.ndarray) -> np.ndarray:
    """``points`` (n, 2) themselves when there are few (a circle's polygon), else the
    four corners of their bounding box."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(points) <= MAX_OWN_POINTS:
        return points
    lo, hi = points.min(axis=0), points.max(axis=0)
    return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def lever_frames(start: float, end: float, n_nodes: int) -> np.ndarray:
    n = int(np.ceil((end - start) * LEVER_SAMPLES_PER_FRAME)) + 1
    n = max(2, min(n, MAX_NODE_FRAMES // max(n_nodes, 1)))
    return np.linspace(start, end, n)


def _static_trs(node: dict, n: int):
    t = np.tile(np.asarray(node.get("translation", [0.0, 0.0, 0.0]), dtype=np.float64), (n, 1))
    q = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    angle = np.full(n, np.degrees(2.0 * np.arctan2(q[2], q[3])))
    s = np.tile(np.asarray(node.get("scale", [1.0, 1.0, 1.0]), dtype=np.float64), (n, 1))
    return t, angle, s


def _matrices(t: np.ndarray, angle: np.ndarray, s: np.ndarray) -> np.ndarray:
    r = np.radians(angle)
    c, si = np.cos(r), np.sin(r)
    m = np.zeros((len(angle), 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = c * s[:, 0], -si * s[:, 1], t[:, 0]
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = si * s[:, 0], c * s[:, 1], t[:, 1]
    m[:, 2, 2] = 1.0
    return m


def channel_tolerances(nodes: list[dict], roots: list[int], channels: list[Channel],
                       resampled: list[int], points: dict[int, np.ndarray],
                       frames: np.ndarray, world: float, camera_height: float) -> dict[int, float]:
    """Absolute tolerance (channel units; degrees for rotations) of each channel in
    ``resampled`` (indices into ``channels``) so that no point moves more than
    ``world``. ``nodes`` are the glTF nodes (static TRS, children), ``points``
    each node's points in its own coordinates."""
    n = len(frames)
    parent: dict[int, int | None] = {r: None for r in roots}
    order: list[int] = []
    stack = list(roots)
    while stack:  # parents before children
        node = stack.pop()
        order.append(node)
        for child in nodes[node].get("children", []):
            parent[child] = node
            stack.append(child)
    trs = {}
    by_node: dict[int, list[int]] = {}
    for k in resampled:
        by_node.setdefault(channels[k].node, []).append(k)
    # Mirrored rotation pairs (see Channel.mirrors) count once on a path.
    index = {id(ch): k for k, ch in enumerate(channels)}
    pairs = {k: index[id(channels[k].mirrors)] for k in resampled
             if channels[k].mirrors is not None and index.get(id(channels[k].mirrors)) in
             set(resampled)}
    wanted = set(by_node)  # nodes whose channels need a tolerance ...
    for node in list(wanted):
        p = parent.get(node)
        while p is not None:  # ... their ancestors (for σ) ...
            wanted.add(p)
            p = parent[p]
    for node in order:  # ... and their subtrees (for the points)
        if parent.get(node) in wanted and node not in wanted:
            wanted.add(node)
    for node in order:
        if node in wanted:
            trs[node] = list(_static_trs(nodes[node], n))
    slot = {"translation": 0, "rotation": 1, "scale": 2}
    for ch in channels:
        if ch.node in trs:
            value = np.asarray(ch.sample(frames), dtype=np.float64)
            trs[ch.node][slot[ch.path]] = value.reshape(n) if ch.path == "rotation" else value
    local = {node: _matrices(*trs[node]) for node in trs}
    world_m: dict[int, np.ndarray] = {}
    for node in order:
        if node in local:
            p = parent[node]
            world_m[node] = local[node] if p is None else world_m[p] @ local[node]
    count = {}  # resampled channels from the root down to each node
    for node in order:
        if node in local:
            p = parent[node]
            count[node] = (0 if p is None else count[p]) + len(
                [k for k in by_node.get(node, ()) if k not in pairs])
    floor = MIN_LEVER_SHARE * camera_height
    out: dict[int, float] = {}
    for node, ks in by_node.items():
        rel, most = _subtree_points(node, nodes, local, points, count, n)
        p = parent[node]
        sigma = np.ones(n) if p is None else largest_singular_value(world_m[p][:, :2, :2])
        share = world / max(most, 1)
        scale = trs[node][2][:, :2]
        own = np.linalg.norm(rel, axis=2)  # (n, k): |p|
        turned = np.linalg.norm(rel * scale[:, None, :], axis=2)  # |S p|
        lever_s = max(float(np.max(sigma[:, None] * own, initial=0.0)) * LEVER_MARGIN,
                      floor * float(sigma.max()))
        lever_r = max(float(np.max(sigma[:, None] * turned, initial=0.0)) * LEVER_MARGIN,
                      floor * float(sigma.max()))
        for k in ks:
            path = channels[k].path
            if k in pairs:
                # R(ψ+e)·D·R(−ψ−e) − R(ψ)·D·R(−ψ) has norm |a − 1/a|·|sin e|: the pair
                # moves a point by at most σ_outer's parent · |a − 1/a| · e · |S p|.
                outer = channels[pairs[k]].node
                outer_scale = trs[outer][2][:, :2]
                spread = float(np.max(np.abs(outer_scale[:, 0] - outer_scale[:, 1])))
                q = parent[outer]
                sigma_q = (np.ones(n) if q is None
                           else largest_singular_value(world_m[q][:, :2, :2]))
                lever = max(float(np.max(sigma_q[:, None] * turned, initial=0.0))
                            * spread * LEVER_MARGIN, 1e-300)
                separate = float(np.degrees(share / max(lever_r, 1e-300)))
                # (never looser than this many times the channels on their own)
                pair = min(float(np.degrees(share / lever)), MAX_PAIR_GAIN * separate)
                out[k] = out[pairs[k]] = pair
                continue
            if k in out:
                continue  # the outer half of a pair, set with its inner half
            if path == "translation":
                out[k] = share / (np.sqrt(2.0) * max(float(sigma.max()), 1e-300))
            elif path == "rotation":
                out[k] = float(np.degrees(share / max(lever_r, 1e-300)))
            else:
                out[k] = share / max(lever_s, 1e-300)
    return out


def largest_singular_value(m: np.ndarray) -> np.ndarray:
    """σ_max of (n, 2, 2) matrices, in closed form (numpy's norm(ord=2) runs an SVD)."""
    a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
    total = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return np.sqrt(0.5 * (total + np.sqrt(np.maximum(total * total - 4 * det * det, 0.0))))


def _subtree_points(node: int, nodes: list[dict], local: dict, points: dict, count: dict,
                    n: int) -> tuple[np.ndarray, int]:
    """Every point of ``node``'s subtree in its own coordinates (n frames, k, 2), and
    the most resampled channels on a path from the root into the subtree."""
    gathered = []
    most = count[node]
    stack = [(node, None)]
    while stack:
        current, to_node = stack.pop()  # to_node: current's coordinates → node's
        most = max(most, count[current])
        own = points.get(current)
        if own is not None and len(own):
            homog = np.column_stack([own, np.ones(len(own))])
            if to_node is None:
                gathered.append(np.broadcast_to(own, (n, *own.shape)))
            else:
                gathered.append(np.einsum("fij,kj->fki", to_node, homog)[:, :, :2])
        if to_node is not None:  # a descendant's origin is a point too
            gathered.append(to_node[:, None, :2, 2])
        for child in nodes[current].get("children", []):
            child_m = local[child]
            stack.append((child, child_m if to_node is None else to_node @ child_m))
    if not gathered:
        return np.zeros((n, 1, 2)), most
    return np.concatenate(gathered, axis=1), most
