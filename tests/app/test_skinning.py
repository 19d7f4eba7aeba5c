"""Linear blend skinning reference and automatic weights."""

import numpy as np
import pytest

from app.scene import trs_matrices
from app.skinning import auto_weights, point_segment_distances, skin_vertices

RNG = np.random.default_rng(7)


def _random_affines(n):
    return trs_matrices(
        RNG.uniform(-3, 3, n),
        RNG.uniform(-3, 3, n),
        RNG.uniform(-180, 180, n),
        RNG.uniform(0.5, 2, n),
        RNG.uniform(0.5, 2, n),
    )


def test_rigid_single_bone_equals_the_bone_transform_exactly():
    vertices = RNG.uniform(-2, 2, (50, 2))
    matrices = _random_affines(3)
    joints = np.zeros((50, 4), dtype=int)
    joints[:, 0] = 2
    joints[:, 1:] = RNG.integers(0, 3, (50, 3))  # ignored: zero weight
    weights = np.zeros((50, 4))
    weights[:, 0] = 1.0
    got = skin_vertices(vertices, joints, weights, matrices)
    m = matrices[2]
    expected = np.array([(m @ [x, y, 1.0])[:2] for x, y in vertices])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_blend_matches_per_vertex_sum():
    n, n_bones = 40, 5
    vertices = RNG.uniform(-2, 2, (n, 2))
    matrices = _random_affines(n_bones)
    joints = RNG.integers(0, n_bones, (n, 4))
    weights = RNG.uniform(0, 1, (n, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    got = skin_vertices(vertices, joints, weights, matrices)
    for v in range(n):
        p = np.array([*vertices[v], 1.0])
        expected = sum(weights[v, k] * (matrices[joints[v, k]] @ p) for k in range(4))
        np.testing.assert_allclose(got[v], expected[:2], atol=1e-12)


def test_identity_matrices_leave_vertices_in_place():
    vertices = RNG.uniform(-2, 2, (10, 2))
    joints = RNG.integers(0, 3, (10, 4))
    weights = np.full((10, 4), 0.25)
    got = skin_vertices(vertices, joints, weights, np.repeat(np.eye(3)[None], 3, axis=0))
    np.testing.assert_allclose(got, vertices, atol=1e-14)


def test_point_segment_distance_cases():
    segments = np.array([[[0.0, 0.0], [2.0, 0.0]], [[5.0, 5.0], [5.0, 5.0]]])
    points = np.array([[1.0, 3.0], [-3.0, 4.0], [2.0, 0.0], [5.0, 8.0]])
    d = point_segment_distances(points, segments)
    # beside the middle, beyond the head (3-4-5), on the tail, and to a degenerate bone
    np.testing.assert_allclose(d[:, 0], [3.0, 5.0, 0.0, np.hypot(3.0, 8.0)])
    np.testing.assert_allclose(d[:, 1], np.hypot(points[:, 0] - 5, points[:, 1] - 5))


def test_auto_weights_sum_to_one_and_prefer_the_nearest_bone():
    # Three bones along a bent chain, points scattered around it.
    segments = np.array(
        [[[0.0, 0.0], [2.0, 0.0]], [[2.0, 0.0], [2.0, 2.0]], [[2.0, 2.0], [0.0, 3.0]]]
    )
    points = RNG.uniform(-1, 4, (200, 2))
    joints, weights = auto_weights(points, segments)
    assert joints.shape == weights.shape == (200, 4)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-12)
    assert (weights >= 0).all()
    nearest = point_segment_distances(points, segments).argmin(axis=1)
    np.testing.assert_array_equal(joints[:, 0], nearest)
    # weights come sorted, strongest first
    assert (np.diff(weights, axis=1) <= 1e-15).all()
    # only three bones exist: the fourth slot is empty
    np.testing.assert_array_equal(weights[:, 3], 0.0)


def test_auto_weights_follow_the_inverse_distance_law():
    segments = np.array([[[0.0, -1.0], [0.0, 1.0]], [[3.0, -1.0], [3.0, 1.0]]])
    point = np.array([[1.0, 0.0]])  # distances 1 and 2
    joints, weights = auto_weights(point, segments, falloff=2.0)
    assert joints[0, 0] == 0
    # raw weights 1 and 1/4 → normalised 0.8, 0.2
    np.testing.assert_allclose(weights[0, :2], [0.8, 0.2], atol=1e-5)


def test_auto_weights_vertex_on_a_bone_is_rigid():
    segments = np.array([[[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [2.0, 0.0]]])
    joints, weights = auto_weights(np.array([[0.25, 0.0]]), segments)
    assert joints[0, 0] == 0 and weights[0, 0] > 0.999999


def test_auto_weights_max_influences():
    segments = np.array([[[float(i), 0.0], [float(i), 1.0]] for i in range(6)])
    joints, weights = auto_weights(RNG.uniform(0, 5, (30, 2)), segments, max_influences=2)
    assert (weights[:, 2:] == 0).all()
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)


@pytest.mark.parametrize(
    "kwargs", [{"max_influences": 0}, {"max_influences": 5}, {"falloff": 0.0}]
)
def test_auto_weights_rejects_bad_parameters(kwargs):
    with pytest.raises(ValueError):
        auto_weights(np.zeros((1, 2)), np.array([[[0.0, 0.0], [1.0, 0.0]]]), **kwargs)


def test_auto_skin_binds_a_document_mesh():
    from app.document import Document
    from app.scene import SceneEvaluator
    from app.skinning import auto_skin

    # a strip along two bones: the first along +x, the second turned up at x = 2
    xs = np.linspace(0, 2, 5)
    strip = [[x, y] for x in xs for y in (-0.1, 0.1)] + [[2.0, 1.0], [2.1, 2.0]]
    doc = Document.from_dict({
        "format": "inbetween", "version": 1,
        "objects": [
            {"name": "rig", "kind": "armature", "bones": [
                {"name": "a", "head": [0, 0], "length": 2},
                {"name": "b", "parent": "a", "head": [2, 0], "length": 2, "rest_rotation": 90},
            ]},
            {"name": "m", "kind": "mesh", "vertices": strip,
             "triangles": [[0, 1, 2], [1, 2, 3]]},
        ],
    })
    skin = auto_skin(doc, "m", "rig")
    assert skin.armature == "rig" and len(skin.joints) == len(strip)
    assert skin.joints[0][0] == 0 and skin.joints[-1][0] == 1  # nearest bones first
    np.testing.assert_allclose(np.sum(skin.weights, axis=1), 1.0)
    # the bound document evaluates: at rest every vertex stays where it is
    doc.object("m").skin = skin
    pose = SceneEvaluator(doc).evaluate(1)
    rest = skin_vertices(strip, skin.joints, skin.weights, pose.skin_matrices["m"])
    np.testing.assert_allclose(rest, strip, atol=1e-12)
    with pytest.raises(ValueError):
        auto_skin(doc, "rig", "rig")
