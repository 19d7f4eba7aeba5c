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
    joints, weights = auto_weights(np.asarray(target.vertices), segments, falloff=falloff)
    return Skin(
        armature=armature,
        joints=[tuple(int(j) for j in row) for row in joints],
        weights=[tuple(float(w) for w in row) for row in weights],
    )
