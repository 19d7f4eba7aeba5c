"""Linear blend skinning (numpy reference) and automatic skin weights.

The GPU skins meshes in its vertex shader; this module is the reference it is
tested against, and what ``inbetween pose --vertices`` prints. Skin matrices
come from :class:`app.scene.SceneEvaluator` (bone world · inverse rest), so a
rest-pose vertex in the armature's local space maps straight to world space.
"""

from __future__ import annotations

import numpy as np

MAX_INFLUENCES = 4  # the document stores exactly four (joint, weight) pairs per vertex


def skin_vertices(
    vertices: np.ndarray, joints: np.ndarray, weights: np.ndarray, matrices: np.ndarray
) -> np.ndarray:
    """Deform rest-pose vertices by linear blend skinning.

    Parameters
    ----------
    vertices : (n_vert, 2) array
        Rest-pose positions in the armature's local space.
    joints : (n_vert, k) int array
        Bone indices of each vertex's influences (k is 4 in documents).
    weights : (n_vert, k) array
        Influence weights, one row per vertex (expected to sum to 1).
    matrices : (n_bones, 3, 3) array
        Homogeneous skin matrices, bone world · inverse rest.

    Returns
    -------
    (n_vert, 2) array
        ``sum_i w_i · M[j_i] · [x, y, 1]``, dropping the homogeneous 1.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    joints = np.asarray(joints, dtype=np.intp)
    weights = np.asarray(weights, dtype=np.float64)
    matrices = np.asarray(matrices, dtype=np.float64)
    # Blend the 2x3 affine parts first (n_vert small matrices), then apply once:
    # cheaper than transforming every vertex by every influence.
    blended = np.einsum("nk,nkij->nij", weights, matrices[joints][..., :2, :])
    return np.einsum("nij,nj->ni", blended[..., :2], vertices) + blended[..., 2]


def point_segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from every point to every segment.

    Parameters
    ----------
    points : (n, 2) array
    segments : (m, 2, 2) array
        ``segments[j] = [[head_x, head_y], [tail_x, tail_y]]``.

    Returns
    -------
    (n, m) array of Euclidean distances.
    """
    points = np.asarray(points, dtype=np.float64)
    segments = np.asarray(segments, dtype=np.float64)
    head = segments[:, 0]  # (m, 2)
    axis = segments[:, 1] - head  # (m, 2)
    length2 = np.einsum("mi,mi->m", axis, axis)
    rel = points[:, None, :] - head[None, :, :]  # (n, m, 2)
    # Zero-length bones degenerate to their head point.
    safe = np.where(length2 > 0.0, length2, 1.0)
    t = np.clip(np.einsum("nmi,mi->nm", rel, axis) / safe, 0.0, 1.0)
    t = np.where(length2 > 0.0, t, 0.0)
    closest = head[None] + t[..., None] * axis[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=-1)


def auto_weights(
    vertices: np.ndarray,
    bones_world_segments: np.ndarray,
    max_influences: int = MAX_INFLUENCES,
    falloff: float = 4.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Skin weights from the distance of each vertex to each bone.

    Each bone's raw weight is ``1 / (d + eps) ** falloff`` where ``d`` is the
    distance from the vertex to the bone's segment; the ``max_influences``
    largest are kept and normalised to sum to 1. A larger ``falloff`` gives
    crisper joints (4 bends like a soft elbow; 1-2 smear the whole mesh).

    Parameters
    ----------
    vertices : (n_vert, 2) array
        Rest-pose vertices, in the same space as the segments (the
        armature's local space for a document skin).
    bones_world_segments : (n_bones, 2, 2) array
        Rest head and tail of each bone (see ``SceneEvaluator.rest_segments``).
    max_influences : int
        Influences kept per vertex, 1..4.
    falloff : float
        Exponent of the inverse-distance falloff, > 0.

    Returns
    -------
    joints : (n_vert, 4) int array
        Bone indices, strongest first; unused slots hold 0 with weight 0.
    weights : (n_vert, 4) float array
        Non-negative, each row sums to 1.
    """
    segments = np.asarray(bones_world_segments, dtype=np.float64)
    if segments.ndim != 3 or segments.shape[1:] != (2, 2) or len(segments) == 0:
        raise ValueError("bones_world_segments must have shape (n_bones, 2, 2), n_bones >= 1")
    if not 1 <= max_influences <= MAX_INFLUENCES:
        raise ValueError(f"max_influences must be between 1 and {MAX_INFLUENCES}")
    if not falloff > 0:
        raise ValueError("falloff must be > 0")
    distances = point_segment_distances(vertices, segments)
    # eps relative to the rig's size, so a vertex lying on a bone gets (almost)
    # all of it without a division by zero, whatever the document units.
    extent = float(np.ptp(segments.reshape(-1, 2), axis=0).max()) or 1.0
    raw = 1.0 / (distances + 1e-6 * extent) ** falloff
    k = min(max_influences, segments.shape[0])
    # Stable sort on -raw: ties (a vertex equidistant to two bones) keep bone order.
    order = np.argsort(-raw, axis=1, kind="stable")[:, :k]
    kept = np.take_along_axis(raw, order, axis=1)
    kept /= kept.sum(axis=1, keepdims=True)
    n = distances.shape[0]
    joints = np.zeros((n, MAX_INFLUENCES), dtype=np.int64)
    weights = np.zeros((n, MAX_INFLUENCES), dtype=np.float64)
    joints[:, :k] = order
    weights[:, :k] = kept
    return joints, weights


def auto_skin(doc, mesh: str, armature: str, falloff: float = 4.0):
    """Bind document mesh ``mesh`` to ``armature`` with automatic weights.

    The mesh's vertices are taken as they are, in the armature's local space
    at rest pose (the document's convention for skinned meshes), and weighted
    against the bones' rest segments. Returns a new :class:`app.document.Skin`;
    assign it to ``doc.object(mesh).skin`` (through an undoable command in the
    editor) and rebuild the scene evaluator.
    """
    return _skin(doc, mesh, armature, lambda v, s: auto_weights(v, s, falloff=falloff))


def rigid_skin(doc, mesh: str, armature: str):
    """As :func:`auto_skin`, with :func:`rigid_weights`: each vertex follows its nearest
    bone only (rods, shells, anything that must not bend)."""
    return _skin(doc, mesh, armature, rigid_weights)


def _skin(doc, mesh: str, armature: str, weigh):
    from app.document import Skin
    from app.scene import SceneEvaluator

    target = doc.object(mesh)
    if target.kind != "mesh":
        raise ValueError(f"{mesh!r} is a {target.kind}, not a mesh")
    if doc.object(armature).kind != "armature":
        raise ValueError(f"{armature!r} is not an armature")
    if not doc.object(armature).bones:
        raise ValueError(f"armature {armature!r} has no bones")
    segments = SceneEvaluator(doc).rest_segments(armature)
    joints, weights = weigh(np.asarray(target.vertices), segments)
    return Skin(
        armature=armature,
        joints=[tuple(int(j) for j in row) for row in joints],
        weights=[tuple(float(w) for w in row) for row in weights],
    )


# ---------------------------------------------------------------------------
# Rigid weights and weight painting
# ---------------------------------------------------------------------------


def rigid_weights(
    vertices: np.ndarray, bones_world_segments: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every vertex bound to its nearest bone only (weight 1), as rigid parts need.

    Same inputs and outputs as :func:`auto_weights`; a vertex equally near two
    bones takes the first of them (bone order), so the result never depends on
    floating-point noise in the order of the segments.
    """
    segments = np.asarray(bones_world_segments, dtype=np.float64)
    if segments.ndim != 3 or segments.shape[1:] != (2, 2) or len(segments) == 0:
        raise ValueError("bones_world_segments must have shape (n_bones, 2, 2), n_bones >= 1")
    distances = point_segment_distances(vertices, segments)
    nearest = np.argmin(distances, axis=1)  # argmin takes the first of equal minima
    n = distances.shape[0]
    joints = np.zeros((n, MAX_INFLUENCES), dtype=np.int64)
    weights = np.zeros((n, MAX_INFLUENCES), dtype=np.float64)
    joints[:, 0] = nearest
    weights[:, 0] = 1.0
    return joints, weights


def dense_weights(joints, weights, n_bones: int) -> np.ndarray:
    """(n_vert, 4) joint / weight rows as one (n_vert, n_bones) weight per bone."""
    joints = np.asarray(joints, dtype=np.intp).reshape(-1, MAX_INFLUENCES)
    weights = np.asarray(weights, dtype=np.float64).reshape(-1, MAX_INFLUENCES)
    dense = np.zeros((len(joints), n_bones))
    rows = np.repeat(np.arange(len(joints)), MAX_INFLUENCES)
    np.add.at(dense, (rows, np.clip(joints.ravel(), 0, n_bones - 1)), weights.ravel())
    return dense


def pack_weights(dense: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four strongest bones of each row, normalised to sum 1 (as the format stores
    them); a row with no weight at all goes wholly to bone 0."""
    dense = np.asarray(dense, dtype=np.float64)
    n, n_bones = dense.shape
    k = min(MAX_INFLUENCES, n_bones)
    order = np.argsort(-dense, axis=1, kind="stable")[:, :k]
    kept = np.take_along_axis(dense, order, axis=1)
    total = kept.sum(axis=1, keepdims=True)
    empty = total[:, 0] <= 0
    kept[empty] = 0.0
    kept[empty, 0] = 1.0
    order[empty, 0] = 0
    total[empty] = 1.0
    joints = np.zeros((n, MAX_INFLUENCES), dtype=np.int64)
    weights = np.zeros((n, MAX_INFLUENCES), dtype=np.float64)
    joints[:, :k] = order
    weights[:, :k] = kept / total
    return joints, weights


def vertex_neighbours(n_vertices: int, triangles) -> list[np.ndarray]:
    """For each vertex, the vertices it shares a triangle edge with."""
    tris = np.asarray(triangles, dtype=np.intp).reshape(-1, 3)
    links: list[set[int]] = [set() for _ in range(n_vertices)]
    for a, b, c in tris:
        links[a].update((b, c))
        links[b].update((a, c))
        links[c].update((a, b))
    return [np.fromiter(sorted(s), dtype=np.intp) for s in links]


def paint_weights(dense: np.ndarray, bone: int, strength: np.ndarray, mode: str,
                  neighbours: list[np.ndarray] | None = None) -> np.ndarray:
    """One brush dab on per-bone weights; rows stay normalised.

    ``strength`` (n_vert,) in 0..1 is the brush at each vertex (0 outside it).
    ``add`` moves the bone's weight towards 1 by that fraction, ``subtract``
    towards 0; the other bones share the rest in their old proportions (a
    vertex with no other bone keeps its weight: there is no one to give it to).
    ``smooth`` blends each touched row towards the mean of its neighbours' rows.
    """
    dense = np.array(dense, dtype=np.float64)
    s = np.clip(np.asarray(strength, dtype=np.float64), 0.0, 1.0)
    if mode == "smooth":
        if neighbours is None:
            raise ValueError("smooth needs the vertex neighbours")
        means = np.array([dense[nb].mean(axis=0) if len(nb) else dense[i]
                          for i, nb in enumerate(neighbours)])
        out = (1 - s[:, None]) * dense + s[:, None] * means
    elif mode in ("add", "subtract"):
        old = dense[:, bone]
        goal = 1.0 if mode == "add" else 0.0
        new = old + (goal - old) * s
        others = dense.sum(axis=1) - old
        out = dense.copy()
        has_others = others > 1e-12
        scale = np.where(has_others, (1.0 - new) / np.where(has_others, others, 1.0), 0.0)
        out *= scale[:, None]
        out[:, bone] = np.where(has_others | (mode == "add"), new, old)
        out[~has_others & (mode == "add"), bone] = 1.0
    else:
        raise ValueError(f"unknown paint mode {mode!r}")
    total = out.sum(axis=1, keepdims=True)
    return np.where(total > 0, out / np.where(total > 0, total, 1.0), out)
