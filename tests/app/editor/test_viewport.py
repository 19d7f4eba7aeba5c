"""Viewport navigation, picking geometry and path editing."""

from __future__ import annotations

import numpy as np

from app.editor.viewport import _boundary_loop, _point_in_polygon, _segment_distance


def test_point_in_polygon_even_odd():
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]], float)
    assert _point_in_polygon(np.array([1.0, 1.0]), square)
    assert not _point_in_polygon(np.array([3.0, 1.0]), square)
    # A concave "U": the notch is outside.
    u = np.array([[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3], [0, 0]],
                 float)
    assert not _point_in_polygon(np.array([1.5, 2.0]), u)
    assert _point_in_polygon(np.array([0.5, 2.0]), u)


def test_boundary_loop_of_two_triangles_is_the_square():
    verts = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    loop = _boundary_loop(verts, [[0, 1, 2], [0, 2, 3]])
    assert len(loop) == 5 and np.array_equal(loop[0], loop[-1])
    assert {tuple(p) for p in loop} == {tuple(p) for p in verts}   # the diagonal is inside


def test_segment_distance():
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert _segment_distance(np.array([2.0, 3.0]), a, b) == 3.0
    assert _segment_distance(np.array([7.0, 4.0]), a, b) == 5.0


def test_wheel_zooms_around_the_cursor(open_editor, scene_file):
    ui = open_editor(scene_file)
    vp = ui.app.viewport
    # ImGui floors mouse positions: use a whole-pixel cursor position.
    where = tuple(np.floor(ui.world_to_screen((2.5, 1.0))))
    anchor = vp.camera.pixel_to_world(vp.screen_to_pixel(*where))
    height = vp.height
    ui.scroll(2.0, where)
    assert abs(vp.height - height / 1.15 ** 2) < 1e-9
    # The world point under the cursor did not move on screen.
    assert np.allclose(ui.world_to_screen(anchor), where, atol=1e-6)


def test_middle_drag_pans(open_editor, scene_file):
    ui = open_editor(scene_file)
    vp = ui.app.viewport
    x0, y0, x1, y1 = ui.rect("viewport:canvas")
    start = (float(np.floor((x0 + x1) / 2)), float(np.floor((y0 + y1) / 2)))
    grabbed = vp.camera.pixel_to_world(vp.screen_to_pixel(*start))
    ui.drag(start, (start[0] + 80, start[1] + 20), button=2)
    # The grabbed world point followed the mouse.
    assert np.allclose(ui.world_to_screen(grabbed), (start[0] + 80, start[1] + 20), atol=1e-6)
    assert ui.state.history.labels == []         # navigation is not an edit


def test_home_frames_everything(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.scroll(-12.0, "viewport:canvas")          # zoom far out
    ui.key("home")
    x0, y0, x1, y1 = ui.rect("viewport:canvas")
    # Everything there is: the path's ends, the dot's whole trajectory, box and bone ends.
    content = np.array([[-4, 3], [4, 3], [-3.6, 0.5], [-3.6, 2.5], [3.5, 1.5], [2, -3]])
    screen = np.array([ui.world_to_screen(p) for p in content])
    assert np.all((screen[:, 0] > x0) & (screen[:, 0] < x1))
    assert np.all((screen[:, 1] > y0) & (screen[:, 1] < y1))
    # ...and a close fit, not the far-out view: the content fills one of the directions.
    span = screen.max(axis=0) - screen.min(axis=0)
    assert span[0] > 0.7 * (x1 - x0) or span[1] > 0.7 * (y1 - y0)


def test_dragging_a_bezier_anchor_carries_its_handles(open_editor, scene_file):
    ui = open_editor(scene_file)
    before = np.array(ui.state.doc.path("arc").points)
    anchor = before[3]                            # the interior knot (0, 3)
    start = ui.world_to_screen(anchor)
    ui.drag(start, (start[0], start[1] + 40))
    after = np.array(ui.state.doc.path("arc").points)
    dy = -40 / ui.pixels_per_unit
    moved = after - before
    assert np.allclose(moved[[2, 3, 4]], [[0, dy]] * 3, atol=1e-6)   # knot and both handles
    assert np.allclose(moved[[0, 1, 5, 6]], 0.0)
    assert ui.state.history.labels == ["Move point of arc"]


def test_dragging_a_smooth_handle_mirrors_the_other(open_editor, scene_file):
    ui = open_editor(scene_file)
    pts = np.array(ui.state.doc.path("arc").points)
    start = ui.world_to_screen(pts[4])            # right handle of the smooth knot
    ui.drag(start, (start[0] + 30, start[1] - 30))
    after = np.array(ui.state.doc.path("arc").points)
    knot = after[3]
    assert np.allclose(after[2] - knot, -(after[4] - knot), atol=1e-9)   # C1: mirrored
    assert not np.allclose(after[4], pts[4])


def test_escape_cancels_a_drag(open_editor, scene_file):
    ui = open_editor(scene_file)
    original = ui.state.text()
    start = ui.world_to_screen(ui.world_position("box"))
    ui.move_mouse(*start)
    ui.mouse_down()
    ui.move_mouse(start[0] + 50, start[1])
    ui.move_mouse(start[0] + 60, start[1])
    assert ui.state.text() != original
    ui.key("escape")
    ui.mouse_up()
    assert ui.state.text() == original and ui.state.history.labels == []


def test_overlay_toggle_buttons(open_editor, scene_file):
    ui = open_editor(scene_file)
    assert ui.state.overlays["ticks"]
    ui.click("viewport:overlay:ticks")
    assert not ui.state.overlays["ticks"]
    # With handles hidden, path points are not picked: the click goes to what is below.
    ui.click("viewport:overlay:handles")
    pts = np.array(ui.state.doc.path("arc").points)
    ui.click(ui.world_to_screen(pts[3]))
    assert ui.state.selection.paths == set()


def test_joint_type_from_properties_makes_a_corner(open_editor, scene_file):
    ui = open_editor(scene_file)
    pts = np.array(ui.state.doc.path("arc").points)
    ui.click(ui.world_to_screen(pts[3]))          # select the interior knot
    assert ui.state.selection.paths == {("arc", 3)}
    ui.click("combo:joint")
    ui.click("combo:joint/corner")
    assert ui.state.doc.path("arc").joints == ["corner"]
    # A corner lets one handle move alone.
    start = ui.world_to_screen(pts[4])
    ui.drag(start, (start[0] + 25, start[1] + 25))
    after = np.array(ui.state.doc.path("arc").points)
    assert np.allclose(after[2], pts[2]) and not np.allclose(after[4], pts[4])


def test_dragging_a_path_rider_slides_it_along_its_path(open_editor, tmp_path, scene_data):
    from app.document import Document, save

    data = scene_data
    data["objects"].append({"name": "rider", "kind": "circle", "radius": 0.3,
                            "path_offset": 0.2, "follow_path": {"path": "arc"}})
    path_file = tmp_path / "rider.json"
    save(Document.from_dict(data), path_file)
    ui = open_editor(path_file)
    start = ui.world_to_screen(ui.world_position("rider"))
    end = (float(np.floor(start[0] + 120)), float(np.floor(start[1] + 35)))
    ui.drag(start, end)
    vp = ui.app.viewport
    mouse = vp.camera.pixel_to_world(vp.screen_to_pixel(*end))
    rider = ui.world_position("rider")
    # The rider sits at the point of its path nearest to the mouse.
    curve = ui.state.doc.path("arc").to_path2d()
    samples = curve.point_at_fraction(np.linspace(0, 1, 4001))
    nearest = np.hypot(*(samples - mouse).T).min()
    assert abs(np.hypot(*(rider - mouse)) - nearest) < 1e-3
    assert ui.state.doc.object("rider").props["path_offset"] > 0.2


def test_a_missing_texture_is_reported_once_not_as_a_crash(open_editor, tmp_path, scene_data):
    from app.document import Document, save

    scene_data["objects"].append(
        {"name": "card", "kind": "mesh", "vertices": [[0, 0], [1, 0], [1, 1]],
         "triangles": [[0, 1, 2]], "uvs": [[0, 0], [1, 0], [1, 1]], "texture": "gone.png"})
    path = tmp_path / "textured.json"
    save(Document.from_dict(scene_data, str(path)), path)
    ui = open_editor(path)
    ui.app.raise_errors = False
    ui.frames(2)
    problems = [m for m in ui.state.messages if "Cannot draw the scene" in m]
    assert len(problems) == 1 and "gone.png" in problems[0]
    assert not any("internal error" in m for m in ui.state.messages)
    for frame in (3, 4, 5):        # every new frame tries again; the message is not repeated
        ui.state.set_frame(frame)
        ui.frames(1)
    assert len([m for m in ui.state.messages if "Cannot draw the scene" in m]) == 1
