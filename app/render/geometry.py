"""Triangle geometry of the shape kinds, in object-local coordinates (numpy, built once)."""

from __future__ import annotations

import numpy as np

CIRCLE_SEGMENTS = 128  # chord error 0.03 % of the radius: under 0.1 px for a 300 px circle


def circle(radius: float, segments: int = CIRCLE_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """A triangle fan around the origin.

    Returns
    -------
    vertices : (segments + 1, 2) float array, the centre first
    triangles : (segments, 3) int array, counter-clockwise
    """
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    vertices = np.vstack([[0.0, 0.0], ring])
    k = np.arange(segments)
    triangles = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], axis=1)
    return vertices, triangles


def rectangle(width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Two triangles of a ``width`` × ``height`` rectangle centred on the origin."""
    w, h = 0.5 * width, 0.5 * height
    vertices = np.array([[-w, -h], [w, -h], [w, h], [-w, h]], dtype=np.float64)
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])


def shape_geometry(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
    """The one switch over shape kinds: (vertices (n, 2), triangles (m, 3), uvs (n, 2)
    or None) of a document object in its own coordinates, None for kinds that fill
    nothing (empty, armature).

    The renderer, the viewport and every exporter tessellate through here, so a
    circle has the same 128 segments and a polygon the same ear clipping everywhere.
    """
    kind = obj.kind
    if kind == "circle":
        v, t = circle(float(obj.radius))
    elif kind == "rectangle":
        v, t = rectangle(float(obj.width), float(obj.height))
    elif kind == "polygon":
        v = np.asarray(obj.points, dtype=np.float64).reshape(-1, 2)
        t = ear_clip(v)
    elif kind == "mesh":
        v = np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 2)
        t = np.asarray(obj.triangles, dtype=np.int64).reshape(-1, 3)
        uvs = None if obj.uvs is None else np.asarray(obj.uvs, dtype=np.float64).reshape(-1, 2)
        return v, t, uvs
    else:
        return None
    return v, np.asarray(t, dtype=np.int64).reshape(-1, 3), None


def signed_area(points: np.ndarray) -> float:
    """Shoelace area of a closed polygon (positive when counter-clockwise)."""
    p = np.asarray(points, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    return 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))


def ear_clip(points) -> np.ndarray:
    """Triangulate a simple polygon by ear clipping.

    Parameters
    ----------
    points : (n, 2) array-like, n >= 3, either winding

    Returns
    -------
    (n - 2, 3) int array of indices into ``points``, every triangle counter-clockwise
    (fewer rows when collinear vertices are dropped).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 3:
        raise ValueError("a polygon needs at least 3 points")
    ring = list(range(len(pts)))
    if signed_area(pts) < 0:
        ring.reverse()
    scale = float(np.ptp(pts, axis=0).max()) or 1.0
    eps = 1e-12 * scale * scale
    triangles: list[tuple[int, int, int]] = []
    while len(ring) > 3:
        m = len(ring)
        clipped = False
        for k in range(m):
            i0, i1, i2 = ring[k - 1], ring[k], ring[(k + 1) % m]
            if _cross(pts[i0], pts[i1], pts[i2]) <= eps:
                continue  # reflex or flat corner: not an ear
            others = [j for j in ring if j not in (i0, i1, i2)]
            if others and _any_inside(pts[others], pts[i0], pts[i1], pts[i2]):
                continue
            triangles.append((i0, i1, i2))
            del ring[k]
            clipped = True
            break
        if not clipped:
            # Only flat corners left (or a self-touching outline): drop the flattest
            # corner, which adds no area, so the loop always terminates.
            flatness = [abs(_cross(pts[ring[k - 1]], pts[ring[k]], pts[ring[(k + 1) % m]]))
                        for k in range(m)]
            del ring[int(np.argmin(flatness))]
    if abs(_cross(pts[ring[0]], pts[ring[1]], pts[ring[2]])) > eps:
        triangles.append((ring[0], ring[1], ring[2]))
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def _cross(a, b, c) -> float:
    return float((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]))


def _any_inside(points: np.ndarray, a, b, c) -> bool:
    """Whether any of ``points`` (m, 2) lies in the closed triangle abc (CCW)."""
    def side(p, q):
        return (q[0] - p[0]) * (points[:, 1] - p[1]) - (q[1] - p[1]) * (points[:, 0] - p[0])

    inside = (side(a, b) >= 0) & (side(b, c) >= 0) & (side(c, a) >= 0)
    return bool(inside.any())


def position_ids(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distinct positions, id of each point's position): points closer than 1e-9 in
    each coordinate are one, so a mesh split at a texture seam has one outline."""
    unique_points, ids = np.unique(np.round(points, 9), axis=0, return_inverse=True)
    return unique_points, ids.reshape(-1)


def outline_edges(vertices, triangles) -> np.ndarray:
    """Which edges of each triangle lie on the outline of the mesh, and its reflex corners.

    An edge is on the outline when no other triangle shares it. Vertices at the same
    position count as one (meshes split at texture seams stay seamless). An outline
    vertex is reflex when the outline turns away from the inside there (the inner
    corner of an L): the anti-aliasing must not fade the edges that meet at it beyond
    their ends, where the shape goes on.

    Parameters
    ----------
    vertices : (n, 2) array
    triangles : (m, 3) int array, either winding

    Returns
    -------
    (m,) uint16 array of bit masks, for edge i from corner i to corner (i + 1) % 3:
    bit i: edge i is on the outline; bit 3 + i: its start corner is a reflex outline
    vertex; bit 6 + i: its end corner is.
    """
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(tris) == 0:
        return np.zeros(0, np.uint16)
    pts = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    unique_points, canonical = position_ids(pts)
    ids = canonical[tris]  # (m, 3)
    start, end = ids, np.roll(ids, -1, axis=1)  # edge i: corner i -> corner i + 1
    n_ids = int(ids.max()) + 1
    keys = (np.minimum(start, end) * n_ids + np.maximum(start, end)).reshape(-1)
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    outline = (counts[inverse] == 1).reshape(-1, 3)
    mask = (outline * np.array([1, 2, 4])).sum(axis=1)

    # Outline edges directed with the inside on their left (counter-clockwise triangles
    # keep their order), then each vertex's incoming and outgoing outline edge.
    corners = unique_points[ids]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    ccw = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) >= 0
    tri_index, edge_index = np.nonzero(outline)
    a, b = start[tri_index, edge_index], end[tri_index, edge_index]
    flip = ~ccw[tri_index]
    tail, head = np.where(flip, b, a), np.where(flip, a, b)
    outgoing = np.full(n_ids, -1)
    incoming = np.full(n_ids, -1)
    # A vertex where the outline touches itself (more than one way out) stays convex.
    single_out = np.bincount(tail, minlength=n_ids) == 1
    single_in = np.bincount(head, minlength=n_ids) == 1
    outgoing[tail] = head
    incoming[head] = tail
    reflex = np.zeros(n_ids, bool)
    ok = single_out & single_in & (outgoing >= 0) & (incoming >= 0)
    v = np.flatnonzero(ok)
    if len(v):
        before = unique_points[v] - unique_points[incoming[v]]
        after = unique_points[outgoing[v]] - unique_points[v]
        turn = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
        scale = np.hypot(*before.T) * np.hypot(*after.T)
        reflex[v] = turn < -1e-9 * scale
    start_reflex = reflex[start] & outline
    end_reflex = reflex[end] & outline
    mask = mask + (start_reflex * np.array([8, 16, 32])).sum(axis=1)
    mask = mask + (end_reflex * np.array([64, 128, 256])).sum(axis=1)
    return mask.astype(np.uint16)


def outline_loops(vertices, triangles) -> list[np.ndarray]:
    """The outline of a triangle mesh as closed loops of vertex indices.

    The edges are those :func:`outline_edges` puts on the
    outline (the edges the renderer anti-aliases), chained head to tail: one loop
    per island and per hole, so every outline edge is in exactly one loop.

    Parameters
    ----------
    vertices : (n, 2) array
    triangles : (m, 3) int array, either winding

    Returns
    -------
    list of int arrays, each ending with its first index (closed).
    """
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    pts = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    if len(tris) == 0:
        return []
    mask = outline_edges(pts, tris).astype(np.int64)
    tri_index, edge_index = np.nonzero((mask[:, None] >> np.arange(3)) & 1)
    a = tris[tri_index, edge_index]
    b = tris[tri_index, (edge_index + 1) % 3]
    # Direct every edge with the inside on its left, so that a walk from edge to
    # edge goes round the outline rather than back along it.
    corners = pts[tris[tri_index]]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    clockwise = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    tail, head = np.where(clockwise, b, a), np.where(clockwise, a, b)
    # Vertices at the same position are one (a mesh split at a texture seam has one outline)
    _, ids = position_ids(pts)
    outgoing: dict[int, list[int]] = {}
    for edge, vertex in enumerate(ids[tail].tolist()):
        outgoing.setdefault(vertex, []).append(edge)
    head_ids = ids[head].tolist()
    used = [False] * len(tail)
    loops = []
    for first in range(len(tail)):
        if used[first]:
            continue
        loop = [int(tail[first])]
        edge: int | None = first
        while edge is not None:
            used[edge] = True
            loop.append(int(head[edge]))
            # Where the outline touches itself a vertex has two ways on: take either
            # unused one, the other is walked later.
            edge = next((e for e in outgoing.get(head_ids[edge], ()) if not used[e]), None)
        if ids[loop[-1]] == ids[loop[0]]:
            loop[-1] = loop[0]  # closed on the very same point: drawn with a join
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops
