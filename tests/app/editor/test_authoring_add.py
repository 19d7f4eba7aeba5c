"""The Add menu and the tools that draw new things, driven by simulated input."""

from __future__ import annotations

import numpy as np
import pytest
from authoring_helpers import add, check_undo_redo, click_world, drag_world, keys, world_of
from PIL import Image

from app.document import Document, load, save
from app.editor.add_objects import unique_name
from app.editor.edits import EditRefused


def _empty_doc() -> Document:
    return Document.from_dict({"format": "inbetween", "version": 1, "objects": [],
                               "camera": {"center": [0, 0], "height": 10}})


@pytest.fixture
def blank(tmp_path) -> tuple:
    path = tmp_path / "shot.json"
    save(_empty_doc(), path)
    return path


def test_unique_names_follow_blender():
    assert unique_name([], "circle") == "circle"
    assert unique_name(["circle"], "circle") == "circle.001"
    assert unique_name(["circle", "circle.001"], "circle") == "circle.002"
    assert unique_name(["ball", "ball.001"], "ball.001") == "ball.002"


def test_shift_a_adds_each_kind_at_the_cursor_with_unique_names(open_editor, blank):
    ui = open_editor(blank)
    where = tuple(np.floor(ui.center("viewport:canvas")) + (40, -30))
    cursor = world_of(ui, where)
    ui.click(where, button=1, mods=("shift",))   # the 2-D cursor
    assert np.allclose(ui.state.cursor, cursor)
    for label in ("Circle", "Circle", "Rectangle", "Empty", "Armature"):
        before = ui.state.text()
        add(ui, label)
        assert ui.state.selection.objects == {ui.state.doc.objects[-1].name}  # the new one
        check_undo_redo(ui, before)
    doc = ui.state.doc
    assert [o.name for o in doc.objects] == ["circle", "circle.001", "rectangle", "empty",
                                             "armature"]
    for obj in doc.objects:
        assert np.allclose([obj.props["location.x"], obj.props["location.y"]], cursor)
    # sizes follow the document camera (10 units tall): a tenth of it for a circle
    assert doc.object("circle").radius == pytest.approx(0.5)
    assert (doc.object("rectangle").width, doc.object("rectangle").height) == \
        pytest.approx((2.0, 1.0))
    assert len(doc.object("armature").bones) == 1


def test_the_main_menu_has_the_same_add_items(open_editor, blank):
    ui = open_editor(blank)
    ui.menu("Add", "Circle")
    assert [o.kind for o in ui.state.doc.objects] == ["circle"]


def test_polygon_from_clicks_backspace_and_enter(open_editor, blank):
    ui = open_editor(blank)
    add(ui, "Polygon")
    clicked = [click_world(ui, p) for p in ((-2, -1), (2, -1), (-3, 1.5), (2, 2), (-2, 2))]
    before = ui.state.text()
    keys(ui, "enter")       # the third point makes the outline cross itself
    assert ui.state.text() == before and ui.state.tool is not None
    assert "crosses itself" in ui.state.messages[-1]
    # Backspace removes the last points; clicking again mends the outline
    keys(ui, "backspace backspace backspace")
    clicked = clicked[:2] + [click_world(ui, p) for p in ((2, 2), (-2, 2))]
    keys(ui, "enter")
    assert ui.state.tool is None
    poly = ui.state.doc.object("polygon")
    centre = np.mean(clicked, axis=0)
    assert np.allclose([poly.props["location.x"], poly.props["location.y"]], centre)
    assert np.allclose(np.asarray(poly.points) + centre, clicked)
    check_undo_redo(ui, before)
    # the outline is where the clicks were, as drawn
    world = ui.state.pose.world["polygon"]
    assert np.allclose(np.asarray(poly.points) @ world[:2, :2].T + world[:2, 2], clicked)


def test_escape_cancels_a_polygon(open_editor, blank):
    ui = open_editor(blank)
    before = ui.state.text()
    add(ui, "Polygon")
    for p in ((0, 0), (1, 0), (0, 1)):
        click_world(ui, p)
    keys(ui, "escape")
    assert ui.state.tool is None and ui.state.text() == before


def test_pen_path_click_and_drag_then_follow(open_editor, blank):
    ui = open_editor(blank)
    add(ui, "Circle")                              # selected: it will ride the path
    add(ui, "Motion Path")
    a = click_world(ui, (-3, 0))
    b0, b1 = drag_world(ui, (0, 1), (1, 1))        # drag: symmetric handles
    c0, c1 = drag_world(ui, (3, 0), (3, -1), mods=("alt",))   # Alt: a corner
    d = click_world(ui, (4, 2))
    keys(ui, "enter")
    doc = ui.state.doc
    path = doc.path("path")
    pts = np.asarray(path.points)
    assert np.allclose(pts[[0, 3, 6, 9]], [a, b0, c0, d])
    assert np.allclose(pts[4] - b0, b1 - b0)       # the dragged handle
    assert np.allclose(pts[2] - b0, -(b1 - b0))    # and its mirror
    assert np.allclose(pts[1], a + (b0 - a) / 3)   # a clicked point: straight side
    assert np.allclose(pts[7] - c0, c1 - c0)       # Alt: only the outgoing handle...
    assert np.allclose(pts[5], c0 + (b0 - c0) / 3)  # ...the incoming side stays straight
    assert path.joints == ["smooth", "corner"]
    assert doc.object("circle").follow_path.path == "path"
    # The circle rides it: at path_offset 0 it sits on the first point.
    assert np.allclose(ui.state.pose.world["circle"][:2, 2], a, atol=1e-9)


def _png(path, w, h, alpha=None):
    rgba = np.zeros((h, w, 4), np.uint8)
    rgba[..., :3] = 200
    rgba[..., 3] = 255 if alpha is None else alpha
    Image.fromarray(rgba).save(path)


def test_mesh_from_image_is_a_quad_of_its_aspect_named_relative(open_editor, blank):
    (blank.parent / "art").mkdir()
    _png(blank.parent / "art" / "card.png", 40, 20)
    ui = open_editor(blank)
    before = ui.state.text()
    add(ui, "Mesh from Image...")
    ui.click("add:image:outline")                  # the plain quad
    ui.click("add:image:path")
    ui.type_text("art/card.png")
    ui.click("add:image:ok")
    mesh = ui.state.doc.object("card")
    assert mesh.texture == "art/card.png"
    v = np.asarray(mesh.vertices)
    span = v.max(axis=0) - v.min(axis=0)
    assert span[0] / span[1] == pytest.approx(2.0)        # the image's aspect
    assert np.allclose(np.asarray(mesh.uvs), (v - v.min(axis=0)) / span)
    check_undo_redo(ui, before)
    ui.key("s", mods=("ctrl",))
    assert load(blank).object("card").texture == "art/card.png"


def test_unreadable_image_is_refused_with_a_message(open_editor, blank):
    (blank.parent / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    ui = open_editor(blank)
    before = ui.state.text()
    add(ui, "Mesh from Image...")
    ui.click("add:image:path")
    ui.type_text("broken.png")
    ui.click("add:image:ok")
    assert ui.state.text() == before
    assert "broken.png" in ui.state.messages[-1]
    ui.click("add:image:cancel")
    assert ui.state.tool is None


def test_cell_mesh_follows_the_alpha_concave_parts_included():
    from app.editor.add_objects import cell_mesh

    rgba = np.zeros((40, 40, 4), np.uint8)
    rgba[0:40, 0:10, 3] = 255                      # an L: a bar down the left...
    rgba[30:40, 0:40, 3] = 255                     # ...and one along the bottom
    uv, tris = cell_mesh(rgba, 4, 4)
    a, b, c = uv[tris[:, 0]], uv[tris[:, 1]], uv[tris[:, 2]]
    area = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(area > 0)                                       # counter-clockwise
    assert area.sum() == pytest.approx(7 / 16)                    # the 7 opaque cells
    centroids = (a + b + c) / 3
    assert not np.any((centroids[:, 0] > 0.25) & (centroids[:, 1] > 0.25))   # the notch
    full, full_tris = cell_mesh(rgba, 2, 3, outline=False)
    assert len(full) == 12 and len(full_tris) == 12               # the plain 3 x 2 grid
    with pytest.raises(EditRefused):
        cell_mesh(np.zeros((4, 4, 4), np.uint8), 2, 2)


def test_drawing_changes_nothing_until_it_finishes(open_editor, blank):
    """Mouse moves while drawing a polygon or a path touch neither the document nor the
    scene evaluator: the picture of the tool is drawn over the scene image."""
    ui = open_editor(blank)
    for label in ("Polygon", "Motion Path"):
        add(ui, label)
        revision, renders = ui.state.revision, ui.app.viewport.renders
        click_world(ui, (-1, -1))
        for x in np.linspace(-1, 2, 12):
            ui.move_mouse(*ui.world_to_screen((x, 0.5 * x)))
        click_world(ui, (2, 1))
        assert ui.state.revision == revision
        assert ui.app.viewport.renders == renders      # no scene render per mouse move
        keys(ui, "escape")


def test_right_click_menu_adds_too(open_editor, blank):
    ui = open_editor(blank)
    ui.click(ui.center("viewport:canvas"), button=1)
    ui.frames(1)
    ui.move_mouse(*ui.center("context:Add"))
    ui.frames(2)
    ui.click("context:Add/Empty")
    assert [o.kind for o in ui.state.doc.objects] == ["empty"]


def test_outliner_scene_menu_adds(open_editor, blank):
    ui = open_editor(blank)
    ui.click("outliner:scene", button=1)
    ui.frames(2)
    ui.click("outliner:add:Rectangle")
    assert [o.kind for o in ui.state.doc.objects] == ["rectangle"]


def test_an_image_outside_the_documents_folder_is_refused(open_editor, blank, tmp_path_factory):
    elsewhere = tmp_path_factory.mktemp("elsewhere") / "far.png"
    _png(elsewhere, 8, 8)
    ui = open_editor(blank)
    before = ui.state.text()
    add(ui, "Mesh from Image...")
    ui.click("add:image:path")
    ui.type_text(str(elsewhere))
    ui.click("add:image:ok")
    assert ui.state.text() == before
    assert "document's folder" in ui.state.messages[-1]


def test_an_unsaved_document_cannot_name_an_image(open_editor):
    ui = open_editor(_empty_doc())
    add(ui, "Mesh from Image...")
    assert ui.state.tool is None and "Save the document first" in ui.state.messages[-1]


def test_a_second_click_on_the_same_spot_adds_no_point(open_editor, blank):
    ui = open_editor(blank)
    add(ui, "Polygon")
    clicked = [click_world(ui, p) for p in ((0, 0), (0, 0), (1, 0), (0, 1))]
    keys(ui, "enter")
    poly = ui.state.doc.object("polygon")
    assert len(poly.points) == 3
    assert np.allclose(np.asarray(poly.points) + [poly.props["location.x"],
                                                  poly.props["location.y"]], clicked[1:])


def test_ctrl_click_puts_polygon_points_on_the_grid(open_editor, blank):
    from app.editor.viewport_tools import grid_step

    ui = open_editor(blank)
    add(ui, "Polygon")
    step = grid_step(ui.app.viewport.height)
    for p in ((0.13, 0.08), (2.04, -0.11), (0.92, 1.96)):
        click_world(ui, p, mods=("ctrl",))
    keys(ui, "enter")
    poly = ui.state.doc.object("polygon")
    world = np.asarray(poly.points) + [poly.props["location.x"], poly.props["location.y"]]
    assert np.allclose(world, [[0, 0], [2, 0], [1, 2]]) and step == 1.0


def test_mesh_from_image_follows_its_alpha_by_default(open_editor, blank):
    alpha = np.zeros((32, 64), np.uint8)
    alpha[:, :32] = 255                            # only the left half is opaque
    _png(blank.parent / "half.png", 64, 32, alpha)
    ui = open_editor(blank)
    add(ui, "Mesh from Image...")
    ui.click("add:image:path")
    ui.type_text("half.png")
    ui.click("add:image:ok")
    mesh = ui.state.doc.object("half")
    uv = np.asarray(mesh.uvs)
    assert uv[:, 0].max() == pytest.approx(0.5) and uv[:, 0].min() == 0.0
    # vertices and uvs agree: the mesh shows the image's own aspect (2:1)
    v = np.asarray(mesh.vertices)
    assert np.allclose((v - v.min(axis=0)) / (v.max(axis=0) - v.min(axis=0)) * [0.5, 1], uv)
