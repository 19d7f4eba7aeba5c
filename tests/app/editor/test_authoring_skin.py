"""Binding meshes (automatic, rigid), unbinding, and the weight-paint brush."""

from __future__ import annotations

import numpy as np
from authoring_helpers import check_undo_redo, drag_world, hover_world, keys

from app.document import Document
from app.skinning import (
    dense_weights,
    pack_weights,
    paint_weights,
    rigid_weights,
    vertex_neighbours,
)


def test_rigid_weights_pick_the_nearest_bone_only():
    rng = np.random.default_rng(3)
    segs = np.array([[[0, 0], [2, 0]], [[2, 0], [2, 3]], [[-1, 1], [-1, 1]]], float)
    pts = rng.uniform(-3, 4, (200, 2))
    joints, weights = rigid_weights(pts, segs)
    # independent: distance to each segment by dense sampling along it
    t = np.linspace(0, 1, 2001)
    samples = segs[:, None, 0] + t[None, :, None] * (segs[:, None, 1] - segs[:, None, 0])
    d = np.linalg.norm(pts[:, None, None] - samples[None], axis=-1).min(axis=2)
    clear = np.sort(d, axis=1)[:, 1] - np.sort(d, axis=1)[:, 0] > 1e-2
    assert np.array_equal(joints[clear, 0], np.argmin(d, axis=1)[clear])
    assert np.all(weights[:, 0] == 1) and np.all(weights[:, 1:] == 0)


def test_paint_keeps_rows_normalised_and_moves_the_right_way():
    rng = np.random.default_rng(1)
    dense = rng.uniform(0, 1, (30, 3))
    dense /= dense.sum(axis=1, keepdims=True)
    s = rng.uniform(0, 1, 30)
    added = paint_weights(dense, 1, s, "add")
    taken = paint_weights(dense, 1, s, "subtract")
    assert np.allclose(added.sum(axis=1), 1) and np.allclose(taken.sum(axis=1), 1)
    assert np.allclose(added[:, 1], dense[:, 1] + (1 - dense[:, 1]) * s)
    assert np.allclose(taken[:, 1], dense[:, 1] * (1 - s))
    # the other bones keep their proportions
    ratio = dense[:, 0] / dense[:, 2]
    assert np.allclose(added[:, 0] / added[:, 2], ratio)
    # smooth: full strength gives the neighbours' mean
    tris = [[0, 1, 2]]
    small = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    smooth = paint_weights(small, 0, np.array([1.0, 0, 0]), "smooth",
                           vertex_neighbours(3, tris))
    assert np.allclose(smooth[0], [0, 0.5, 0.5]) and np.allclose(smooth[1:], small[1:])


def test_pack_and_dense_round_trip():
    joints = np.array([[2, 0, 0, 0], [1, 3, 0, 0]])
    weights = np.array([[1.0, 0, 0, 0], [0.25, 0.75, 0, 0]])
    dense = dense_weights(joints, weights, 4)
    assert np.allclose(dense, [[0, 0, 1, 0], [0, 0.25, 0, 0.75]])
    j, w = pack_weights(dense)
    assert np.allclose(dense_weights(j, w, 4), dense)


def _doc(far: bool = False) -> Document:
    dx = 40.0 if far else 0.0
    return Document.from_dict({
        "format": "inbetween", "version": 2, "camera": {"center": [0, 0], "height": 10},
        "objects": [
            {"name": "arm", "kind": "armature", "location.x": -2.0, "location.y": -1.0,
             "bones": [{"name": "upper", "head": [0, 0], "length": 2.0},
                       {"name": "lower", "parent": "upper", "head": [2, 0], "length": 2.0}]},
            {"name": "sleeve", "kind": "mesh", "location.x": dx, "location.y": -1.0,
             "vertices": [[-2, -0.3], [-0.5, -0.3], [0.5, -0.3], [2, -0.3],
                          [2, 0.3], [0.5, 0.3], [-0.5, 0.3], [-2, 0.3]],
             "triangles": [[0, 1, 6], [0, 6, 7], [1, 2, 5], [1, 5, 6], [2, 3, 4], [2, 4, 5]]},
        ]})


def _select_pair(ui):
    ui.state.selection.select_object("sleeve")
    ui.state.selection.select_object("arm", extend=True)   # the armature active
    hover_world(ui, (0, 4))


def _world_vertices(ui, name):
    from app.editor.viewport import _mesh_world_vertices

    return _mesh_world_vertices(ui.state.doc.object(name), ui.state.pose)


def test_ctrl_p_binds_with_rigid_weights_and_alt_p_unbinds(open_editor):
    ui = open_editor(_doc())
    world = _world_vertices(ui, "sleeve").copy()
    _select_pair(ui)
    before = ui.state.text()
    keys(ui, "ctrl+p")
    ui.frames(1)
    ui.click("parent:Bind with Rigid Weights")
    skin = ui.state.doc.object("sleeve").skin
    assert skin is not None and skin.armature == "arm"
    assert [row[0] for row in skin.joints] == [0, 0, 1, 1, 1, 1, 0, 0]
    assert all(row == (1.0, 0.0, 0.0, 0.0) for row in skin.weights)
    assert np.allclose(_world_vertices(ui, "sleeve"), world)     # at rest, nothing moved
    check_undo_redo(ui, before)
    # posed: the lower part turns rigidly with its bone about the elbow at (0, -1)
    from app.editor import edits

    edits.set_value(ui.state, "arm/lower/rotation", 90.0)
    posed = _world_vertices(ui, "sleeve")
    elbow = np.array([0.0, -1.0])
    rot = np.array([[0, -1], [1, 0]])
    lower = [2, 3, 4, 5]
    assert np.allclose(posed[lower], (world[lower] - elbow) @ rot.T + elbow)
    assert np.allclose(posed[[0, 1, 6, 7]], world[[0, 1, 6, 7]])
    edits.set_value(ui.state, "arm/lower/rotation", 0.0)
    _select_pair(ui)
    keys(ui, "alt+p")
    assert ui.state.doc.object("sleeve").skin is None
    assert np.allclose(_world_vertices(ui, "sleeve"), world)
    assert np.allclose(ui.state.doc.object("sleeve").vertices, _doc().object("sleeve").vertices)


def test_automatic_bind_from_the_object_menu(open_editor):
    ui = open_editor(_doc())
    _select_pair(ui)
    ui.menu("Object", "Bind with Automatic Weights")
    skin = ui.state.doc.object("sleeve").skin
    w = np.asarray(skin.weights)
    assert np.allclose(w.sum(axis=1), 1) and np.any((w[:, 0] > 0) & (w[:, 0] < 1))


def test_binding_out_of_reach_is_refused(open_editor):
    ui = open_editor(_doc(far=True))
    _select_pair(ui)
    before = ui.state.text()
    ui.menu("Object", "Bind with Rigid Weights")
    assert ui.state.text() == before
    assert "out of its reach" in ui.state.messages[-1]


def test_weight_paint_brush(open_editor):
    ui = open_editor(_doc())
    _select_pair(ui)
    ui.menu("Object", "Bind with Rigid Weights")
    ui.state.selection.select_object("sleeve")
    hover_world(ui, (0, 4))
    keys(ui, "ctrl+tab")
    tool = ui.state.tool
    assert tool is not None and tool.name == "Weight Paint"
    keys(ui, "b")                                   # bone 1: lower
    assert tool.bone_name(ui.state) == "lower"
    before = ui.state.text()
    skin0 = dense_weights(ui.state.doc.object("sleeve").skin.joints,
                          ui.state.doc.object("sleeve").skin.weights, 2)
    target = _world_vertices(ui, "sleeve")[1]        # a vertex of the upper bone
    drag_world(ui, target + (0.01, 0), target + (0.02, 0), steps=4)
    skin = ui.state.doc.object("sleeve").skin
    dense = dense_weights(skin.joints, skin.weights, 2)
    assert dense[1, 1] > skin0[1, 1] and np.allclose(dense.sum(axis=1), 1)
    far = [0, 3, 4, 7]                                # outside the 40 px brush
    assert np.allclose(dense[far], skin0[far])
    assert ui.state.history.labels[-1] == "Paint weights of sleeve"
    check_undo_redo(ui, before)
    keys(ui, "tab")
    assert ui.state.tool is None


def test_properties_rebind_and_unbind(open_editor):
    from app.editor import skin_ops

    ui = open_editor(_doc())
    world = _world_vertices(ui, "sleeve").copy()
    skin_ops.bind(ui.state, "sleeve", "arm", "auto")
    ui.state.selection.select_object("sleeve")
    ui.click("properties:rebind:rigid")
    w = np.asarray(ui.state.doc.object("sleeve").skin.weights)
    assert np.all(w[:, 0] == 1.0)
    assert ui.state.history.labels[-1] == "Bind sleeve to arm (rigid)"
    ui.click("properties:unbind")
    assert ui.state.doc.object("sleeve").skin is None
    assert np.allclose(_world_vertices(ui, "sleeve"), world)


def test_rigid_skin_of_a_document_mesh():
    from app.skinning import rigid_skin

    doc = _doc()
    doc.object("sleeve").vertices = [(0.5, 0.1), (3.5, 0.2), (1.9, -0.1)]   # armature space
    doc.object("sleeve").triangles = [(0, 1, 2)]
    skin = rigid_skin(doc, "sleeve", "arm")
    assert [row[0] for row in skin.joints] == [0, 1, 0]
    assert all(row == (1.0, 0.0, 0.0, 0.0) for row in skin.weights)
