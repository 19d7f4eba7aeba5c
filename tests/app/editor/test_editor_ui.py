"""The editor driven like a user: simulated mouse and keys on the headless UI."""

from __future__ import annotations

import numpy as np
from PIL import Image

from app.document import dumps, load


def test_headless_screenshot_shows_the_document(tmp_path, scene_file):
    """`inbetween edit --headless --screenshot` writes the whole UI; the viewport area
    shows the document's background colour (the rest is the dark theme)."""
    from app.cli import main

    out = tmp_path / "ui.png"
    assert main(["edit", str(scene_file), "--headless", "--size", "800x500",
                 "--screenshot", str(out)]) == 0
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (500, 800, 3)
    background = np.round(np.array([0.1, 0.2, 0.3]) * 255)
    matches = np.all(np.abs(img.astype(int) - background) <= 3, axis=2)
    # The viewport is large: a real share of the screen is the scene's background.
    assert matches.mean() > 0.08
    # ...and the UI around it is not: the top-left (menu bar) is the theme's colour.
    assert not matches[:20, :200].any()


def test_headless_needs_an_output(capsys):
    from app.cli import main

    assert main(["edit", "--headless"]) == 2
    assert "--screenshot" in capsys.readouterr().err


def test_bad_file_on_the_command_line_is_an_error_not_a_crash(tmp_path, capsys):
    from app.cli import main

    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "inbetween", "version": 1, "fps": -3}')
    assert main(["edit", str(bad), "--headless", "--screenshot", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "fps" in err


def test_viewport_click_selects_and_empty_click_deselects(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.click(ui.world_to_screen(ui.world_position("box")))
    assert ui.state.selection.objects == {"box"}
    # A point inside the box but off its centre (box is 2 x 1 around (2.5, 1)).
    ui.click(ui.world_to_screen((3.3, 1.3)))
    assert ui.state.selection.objects == {"box"}
    ui.click(ui.world_to_screen((-3.0, 0.5 + 0.55)), mods=("shift",))
    assert ui.state.selection.objects == {"box", "dot"}
    ui.click(ui.world_to_screen((0.0, 2.0)))      # nothing there
    assert ui.state.selection.objects == set()


def test_viewport_click_selects_a_bone(open_editor, scene_file):
    ui = open_editor(scene_file)
    # The bone runs from the armature origin (0, -3) along +x for 2 units.
    ui.click(ui.world_to_screen((1.2, -3.0)))
    assert ui.state.selection.bones == {("arm", "upper")}


def test_dragging_an_object_with_auto_key_creates_a_key(open_editor, scene_file):
    ui = open_editor(scene_file)
    original = ui.state.text()
    ui.state.set_frame(7)
    ui.click("viewport:autokey")
    assert ui.state.auto_key
    start = ui.world_to_screen(ui.world_position("box"))
    ui.drag(start, (start[0] + 60, start[1] - 30))
    ppu = ui.pixels_per_unit
    x_track = ui.state.track_index("box/location.x")
    y_track = ui.state.track_index("box/location.y")
    assert x_track is not None and y_track is not None
    (kx,) = ui.state.fcurve(x_track).keys
    (ky,) = ui.state.fcurve(y_track).keys
    assert kx.frame == 7 and ky.frame == 7
    assert abs(kx.value - (2.5 + 60 / ppu)) < 1e-6
    assert abs(ky.value - (1.0 + 30 / ppu)) < 1e-6
    # The whole drag is one undo step, and undoing it gives the document back exactly.
    assert ui.state.history.labels == ["Move box"]
    ui.key("z", mods=("ctrl",))
    assert ui.state.text() == original


def test_dragging_without_auto_key_moves_a_static_object(open_editor, scene_file):
    ui = open_editor(scene_file)
    start = ui.world_to_screen(ui.world_position("box"))
    ui.drag(start, (start[0] - 40, start[1]))
    box = ui.state.doc.object("box")
    assert abs(box.props["location.x"] - (2.5 - 40 / ui.pixels_per_unit)) < 1e-6
    assert ui.state.track_index("box/location.x") is None


def test_rotating_a_bone_by_dragging_around_its_head(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.state.auto_key = True
    head = np.array([0.0, -3.0])
    # Whole-pixel mouse positions (ImGui floors them) a quarter turn apart around the head.
    start = np.floor(ui.world_to_screen(head + [1.5, 0.0]))
    end = np.floor(ui.world_to_screen(head + [0.0, 1.5]))
    ui.drag(tuple(start), tuple(end), steps=8)
    vp = ui.app.viewport
    a, b = (vp.camera.pixel_to_world(vp.screen_to_pixel(*p)) - head for p in (start, end))
    expected = np.degrees(np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b))
    assert 89 < expected < 91
    index = ui.state.track_index("arm/upper/rotation")
    assert index is not None
    (key,) = ui.state.fcurve(index).keys
    assert abs(key.value - expected) < 1e-6
    tail = ui.state.pose.bones[("arm", "upper")].tail
    turn = np.radians(expected)
    assert np.allclose(tail, head + 2.0 * np.array([np.cos(turn), np.sin(turn)]), atol=1e-9)


def test_insert_key_from_properties(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.click("outliner:object:box")
    assert ui.state.selection.active_object == "box"
    ui.state.set_frame(5)
    ui.frames(1)
    ui.click("properties:key:box/rotation")
    index = ui.state.track_index("box/rotation")
    assert index is not None
    (key,) = ui.state.fcurve(index).keys
    assert (key.frame, key.value) == (5.0, 0.0)
    # Hovering a field and pressing I keys that property (Blender).
    ui.move_mouse(*ui.center("properties:box/scale.x"))
    ui.key("i")
    index = ui.state.track_index("box/scale.x")
    assert index is not None and ui.state.fcurve(index).keys[0].value == 1.0
    # Alt+I over it deletes that key again (and with it the one-key track).
    ui.key("i", mods=("alt",))
    assert ui.state.track_index("box/scale.x") is None


def test_editing_an_animated_property_keys_the_current_frame(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.click("outliner:object:dot")
    ui.state.set_frame(12)
    ui.frames(1)
    x0, y0, x1, y1 = ui.rect("properties:dot/location.y")
    before = ui.state.pose.values["dot/location.y"]
    ui.drag(((x0 + x1) / 2, (y0 + y1) / 2), ((x0 + x1) / 2 + 50, (y0 + y1) / 2))
    fc = ui.state.fcurve(ui.state.track_index("dot/location.y"))
    assert [k.frame for k in fc.keys] == [1.0, 12.0, 24.0]
    assert fc.keys[1].value > before
    assert len(ui.state.history.labels) == 1


def test_undo_restores_a_byte_identical_document(open_editor, scene_file):
    ui = open_editor(scene_file)
    on_disk = scene_file.read_text()
    assert ui.state.text() == on_disk
    ui.state.auto_key = True
    start = ui.world_to_screen(ui.world_position("dot"))
    ui.drag(start, (start[0] + 30, start[1] + 30))
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    ui.double_click("outliner:object:box")
    ui.type_text("crate")
    ui.key("enter")
    assert "crate" in [o.name for o in ui.state.doc.objects]
    edited = ui.state.text()
    n = len(ui.state.history.labels)
    assert n == 3
    for _ in range(n):
        ui.key("z", mods=("ctrl",))
    assert ui.state.text() == on_disk
    assert not ui.state.dirty
    for _ in range(n):
        ui.key("z", mods=("ctrl", "shift"))
    assert ui.state.text() == edited
    assert ui.state.dirty


def test_title_shows_the_dirty_marker_and_save_clears_it(open_editor, scene_file):
    ui = open_editor(scene_file)
    assert ui.state.title == "scene.json - Inbetween"
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    assert ui.state.title.startswith("*scene.json")
    ui.key("s", mods=("ctrl",))
    assert not ui.state.dirty
    assert dumps(load(scene_file)) == ui.state.text()


def test_bad_file_opened_from_the_menu_shows_the_message(open_editor, scene_file, tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"format": "inbetween", "version": 1, "objects": [{"kind": "circle"}]}')
    ui = open_editor(scene_file)
    before = ui.state.text()
    ui.menu("File", "Open...")
    ui.click("dialog:file/name")
    ui.type_text(str(bad))
    ui.key("enter")
    ui.frames(2)
    dialog = ui.app.dialogs.current
    assert dialog is not None and dialog.title == "Cannot open the document"
    assert "broken.json" in dialog.text and "objects[0]" in dialog.text
    ui.click("button:OK")
    assert ui.app.dialogs.current is None
    assert ui.state.text() == before and ui.state.path == scene_file


def test_new_with_unsaved_changes_asks_first(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    ui.key("n", mods=("ctrl",))
    assert ui.app.dialogs.current.title == "Unsaved changes"
    ui.click("button:Cancel")
    assert ui.state.path == scene_file and ui.state.dirty
    ui.key("n", mods=("ctrl",))
    ui.click("button:Don't Save")
    assert ui.state.path is None and not ui.state.dirty
    assert [o.name for o in ui.state.doc.objects] == ["ball"]


def test_outliner_rename_and_delete(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.double_click("outliner:object:dot")
    ui.type_text("pebble")
    ui.key("enter")
    names = [o.name for o in ui.state.doc.objects]
    assert "pebble" in names and "dot" not in names
    assert ui.state.doc.tracks[0].target == "pebble/location.y"
    ui.click("outliner:object:pebble")
    ui.key("delete")
    assert "pebble" not in [o.name for o in ui.state.doc.objects]
    assert ui.state.doc.tracks == []


def test_high_dpi_draws_at_framebuffer_resolution(open_editor, scene_file):
    ui = open_editor(scene_file, size=(1600, 1000), scale=2.0)
    x0, y0, x1, y1 = ui.rect("viewport:canvas")
    assert x1 <= 800 and y1 <= 500          # ImGui lays out in logical pixels...
    vp = ui.app.viewport
    assert vp.size == (int((x1 - x0) * 2), int((y1 - y0) * 2))  # ...the scene is sharp
    ui.click(ui.world_to_screen(ui.world_position("box")))
    assert ui.state.selection.objects == {"box"}


def test_idle_frames_do_no_gpu_work_in_the_viewport(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.frames(2)
    renders = ui.app.viewport.renders
    growth = ui.app.renderer.buffer_reallocations
    ui.frames(5)
    assert ui.app.viewport.renders == renders
    assert ui.app.renderer.buffer_reallocations == growth
    ui.state.set_frame(3)
    ui.frames(1)
    assert ui.app.viewport.renders == renders + 1


def test_playback_advances_with_the_frame_clock(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.state.set_frame(1)
    ui.key("space")
    assert ui.state.playing
    ui.frames(30)          # 60 Hz UI frames: half a second at 24 fps = 12 frames
    ui.key("space")
    assert not ui.state.playing
    # The two key frames themselves (1/60 s each) also counted.
    assert ui.state.frame == 1 + int(32 / 60 * 24)


def test_render_runs_in_the_background_while_the_ui_goes_on(open_editor, scene_file,
                                                            tmp_path):
    ui = open_editor(scene_file)
    ui.menu("File", "Render...")
    settings = ui.app.dialogs.render_settings
    settings.directory = str(tmp_path / "frames")
    settings.first, settings.last = 3, 5
    settings.width, settings.height = 160, 90
    ui.click("button:Render")
    job = ui.app.dialogs.render_job
    assert job is not None
    frames_while_rendering = 0
    while not job.finished:
        ui.frames(1)                  # the UI keeps drawing while the worker renders
        frames_while_rendering += 1
        assert frames_while_rendering < 2000
    assert job.error is None and not job.cancelled
    written = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert written == ["frame_0003.png", "frame_0004.png", "frame_0005.png"]
    img = np.asarray(Image.open(tmp_path / "frames" / "frame_0004.png").convert("RGB"))
    assert img.shape == (90, 160, 3)
    # The document's background colour fills most of the render.
    bg = np.round(np.array([0.1, 0.2, 0.3]) * 255)
    assert np.all(np.abs(img.astype(int) - bg) <= 3, axis=2).mean() > 0.5


def test_render_can_be_cancelled(open_editor, scene_file, tmp_path):
    ui = open_editor(scene_file)
    ui.menu("File", "Render...")
    settings = ui.app.dialogs.render_settings
    settings.directory = str(tmp_path / "frames")
    settings.first, settings.last = 1, 400
    settings.width, settings.height = 64, 64
    ui.click("button:Render")
    job = ui.app.dialogs.render_job
    ui.click("button:Cancel")
    job.join(30)
    assert job.finished and job.cancelled and job.done < 400


def test_export_keyframe_json_from_the_menu(open_editor, scene_file, tmp_path):
    import json

    from app.interchange.baked import bake_document

    ui = open_editor(scene_file)
    out = tmp_path / "baked.json"
    ui.menu("File", "Export Keyframe JSON...")
    ui.click("dialog:file/name")
    ui.key("a", mods=("ctrl",))
    ui.type_text(str(out))
    ui.key("enter")
    assert json.loads(out.read_text()) == json.loads(json.dumps(bake_document(ui.state.doc)))


def test_help_window_lists_the_shortcuts(open_editor, scene_file):
    from app.editor.shortcuts import SHORTCUTS

    ui = open_editor(scene_file, size=(1280, 2000))   # tall enough to show every row
    assert "panel:Keyboard Shortcuts" not in ui.state.ui_rects
    ui.key("f1")
    ui.frames(2)
    x0, y0, x1, y1 = ui.rect("panel:Keyboard Shortcuts")
    rows = [ui.rect(f"help:{s.action}") for s in SHORTCUTS]
    assert len({r[1] for r in rows}) == len(SHORTCUTS)      # one row each
    ui.key("f1")
    assert "panel:Keyboard Shortcuts" not in ui.state.ui_rects


def test_parenting_from_properties_keeps_the_hierarchy_valid(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.click("outliner:object:dot")
    ui.click("combo:parent")
    ui.click("combo:parent/box")
    assert ui.state.doc.object("dot").parent == "box"
    # The child now moves with its parent: world = parent world · own local.
    box = ui.state.pose.world["box"]
    local = np.array([-3.0, ui.state.pose.values["dot/location.y"], 1.0])
    assert np.allclose(ui.state.pose.world["dot"][:, 2], box @ local)
    # The box cannot become a child of its own child: it is not offered.
    ui.click("outliner:object:box")
    ui.click("combo:parent")
    assert "combo:parent/dot" not in ui.state.ui_rects
    assert "combo:parent/arm" in ui.state.ui_rects


def test_key_interpolation_from_properties(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.state.selection.keys = {(0, 0)}
    ui.frames(1)
    ui.click("combo:interp")
    ui.click("combo:interp/elastic")
    key = ui.state.fcurve(0).keys[0]
    assert key.interpolation == "elastic"
    # Elastic shows its parameters and the easing; the curve now overshoots its end value.
    assert "combo:easing" in ui.state.ui_rects
    values = ui.state.fcurve(0).evaluate(np.linspace(1, 24, 200))
    assert values.max() > 2.5 + 1e-3
    ui.key("z", mods=("ctrl",))
    assert ui.state.fcurve(0).keys[0].interpolation == "bezier"


def test_save_as_then_reopen_gives_the_same_animation(open_editor, scene_file, tmp_path):
    ui = open_editor(scene_file)
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    edited = ui.state.text()
    target = tmp_path / "copy.json"
    ui.key("s", mods=("ctrl", "shift"))
    ui.frames(2)
    ui.click("dialog:file/name")
    ui.key("a", mods=("ctrl",))
    ui.type_text(str(tmp_path / "copy"))         # ".json" is added
    ui.key("enter")
    assert ui.state.path == target and not ui.state.dirty
    assert ui.state.title == "copy.json - Inbetween"
    # Reopen from the menu: the same document, byte for byte.
    ui.menu("File", "Open...")
    ui.click("dialog:file/name")
    ui.key("a", mods=("ctrl",))
    ui.type_text(str(target))
    ui.key("enter")
    assert ui.state.text() == edited and ui.state.history.labels == []


def test_quitting_an_untitled_document_offers_to_save_it_first(open_editor, scene_doc,
                                                               tmp_path):
    ui = open_editor(scene_doc)
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    ui.key("q", mods=("ctrl",))
    assert ui.app.dialogs.current.title == "Unsaved changes" and not ui.app.quit_requested
    ui.click("button:Save")
    ui.frames(2)
    assert ui.app.dialogs.current.title == "Save Document As"
    ui.click("dialog:file/name")
    ui.key("a", mods=("ctrl",))
    ui.type_text(str(tmp_path / "kept.json"))
    ui.key("enter")
    assert ui.app.quit_requested
    assert load(tmp_path / "kept.json").track_for("box/rotation") is not None


def test_imgui_fast_paths_draw_the_same_pixels(open_editor, scene_file):
    """Solid shapes drawn without texture fetch / blending give exactly the pixels of
    the general textured, blended path."""
    from imgui_bundle import imgui

    ui = open_editor(scene_file)
    ui.click("outliner:object:box")          # a full UI: outliner, properties, curves
    renderer = ui.app.renderer
    draw_data = imgui.get_draw_data()
    renderer.render(draw_data, ui.runner.fbo, force=True, clear=(0.3, 0.1, 0.1))
    fast = ui.runner.read_rgb()
    classify = renderer._triangle_classes
    classes = []

    def general_only(*args):
        found = classify(*args)
        classes.append(found)
        return np.zeros_like(found)

    renderer._triangle_classes = general_only
    renderer.render(draw_data, ui.runner.fbo, force=True, clear=(0.3, 0.1, 0.1))
    renderer._triangle_classes = classify
    general = ui.runner.read_rgb()
    assert (classes[0] & 1).any() and (classes[0] & 2).any()   # both fast paths were used
    assert np.array_equal(fast, general)


def test_dragging_one_of_several_selected_objects_moves_them_all(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.state.auto_key = True
    ui.click(ui.world_to_screen(ui.world_position("box")))
    ui.click(ui.world_to_screen(ui.world_position("dot")), mods=("shift",))
    assert ui.state.selection.objects == {"box", "dot"}
    before = {n: ui.world_position(n) for n in ("box", "dot")}
    start = ui.world_to_screen(before["box"])
    ui.drag(start, (start[0] + 50, start[1]))
    shift = np.array([50 / ui.pixels_per_unit, 0.0])
    for name in ("box", "dot"):
        assert np.allclose(ui.world_position(name), before[name] + shift, atol=1e-9)
    assert ui.state.history.labels == ["Move box"]


def test_outliner_drag_and_drop_parents(open_editor, scene_file):
    ui = open_editor(scene_file)
    ui.drag("outliner:object:dot", "outliner:object:box", steps=8)
    assert ui.state.doc.object("dot").parent == "box"
    assert ui.state.history.labels == ["Parent dot to box"]
    # Dropped on the "Scene" row it goes back to the top level.
    ui.drag("outliner:object:dot", "outliner:scene", steps=8)
    assert ui.state.doc.object("dot").parent is None


def test_a_failing_panel_costs_a_frame_not_the_session(open_editor, scene_file, monkeypatch,
                                                       capsys):
    from imgui_bundle import imgui

    from app.editor import properties

    ui = open_editor(scene_file)
    ui.app.raise_errors = False
    real = properties.draw

    def broken(state):
        imgui.begin_child("##half_drawn")        # left open: the stack must be repaired
        raise RuntimeError("panel bug")

    monkeypatch.setattr(properties, "draw", broken)
    ui.frames(2)
    assert "Properties: internal error (RuntimeError: panel bug)" in ui.state.messages[-1]
    assert "panel bug" in capsys.readouterr().err
    assert ui.app.dialogs.current.title == "Internal error"    # reported once, in a modal
    monkeypatch.setattr(properties, "draw", real)
    ui.click("button:OK")
    assert not ui.app.dialogs.modal_open
    ui.click("outliner:object:box")
    assert "properties:key:box/rotation" in ui.state.ui_rects


def test_clicking_a_shape_on_an_animated_rig_selects_the_rig(open_editor, tmp_path, scene_data):
    from app.document import Document, save

    data = scene_data
    data["objects"].append({"name": "rig", "kind": "empty", "location.x": 0.0,
                            "location.y": 2.0})
    data["objects"][0]["parent"] = "rig"          # the box rides on the rig...
    data["objects"][0]["location.y"] = -1.0
    data["tracks"].append({"target": "rig/location.x",   # ...which carries the animation
                           "keys": [{"frame": 1, "value": 0.0}, {"frame": 24, "value": 1.0}]})
    path = tmp_path / "rigged.json"
    save(Document.from_dict(data), path)
    ui = open_editor(path)
    box = ui.world_to_screen(ui.world_position("box"))
    ui.click(box)
    assert ui.state.selection.objects == {"rig"}
    ui.click(box, mods=("ctrl",))
    assert ui.state.selection.objects == {"box"}
