"""The Viewport's selection highlight: a thick line in the selection colour along the
outline of what is selected (the active object lighter), read back from the pixels
of the headless editor, and the outline loops it is drawn from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from app.document import Document
from app.render.geometry import outline_loops
from app.render.overlays import ACTIVE_SELECTION_COLOR, SELECTION_COLOR

ASSETS = Path(__file__).resolve().parents[3] / "assets"
TOLERANCE = 24          # per channel, 0..255: the line's core is the colour itself


def _colour_255(color) -> np.ndarray:
    return np.asarray(color[:3], float) * 255


def _pixels(ui, world_points) -> np.ndarray:
    """The editor's pixels (RGB) under world points, at the current frame."""
    ui.frames(2)
    image = ui.runner.read_rgb().astype(float)
    scale = ui.runner.scale
    screen = np.array([ui.world_to_screen(p) for p in world_points]) * scale
    ix = np.clip(np.floor(screen).astype(int), 0, [image.shape[1] - 1, image.shape[0] - 1])
    return image[ix[:, 1], ix[:, 0]]


def _share(pixels: np.ndarray, color) -> float:
    """Fraction of pixels within TOLERANCE of ``color`` on every channel."""
    close = np.abs(pixels - _colour_255(color)).max(axis=1) <= TOLERANCE
    return float(np.mean(close))


def _circle(center, radius, n=96) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center) + radius * np.stack([np.cos(t), np.sin(t)], axis=1)


def _ball_outline(ui) -> np.ndarray:
    """The ball's world outline at the current pose (squash and stretch included)."""
    m = ui.state.pose.world["ball"]
    unit = _circle((0.0, 0.0), ui.state.doc.object("ball").radius)
    return unit @ m[:2, :2].T + m[:2, 2]


def _rectangle_edges(center, width, height, n=12) -> np.ndarray:
    """Points along the four edges of a rectangle, its corners left out."""
    t = np.linspace(-0.4, 0.4, n)
    cx, cy = center
    w, h = width / 2, height / 2
    return np.concatenate([
        np.stack([cx + t * width, np.full(n, cy - h)], axis=1),
        np.stack([cx + t * width, np.full(n, cy + h)], axis=1),
        np.stack([np.full(n, cx - w), cy + t * height], axis=1),
        np.stack([np.full(n, cx + w), cy + t * height], axis=1),
    ])


def test_clicking_a_shape_highlights_its_outline_in_the_active_colour(open_editor, scene_file):
    ui = open_editor(scene_file)
    box = ui.state.doc.object("box")
    edges = _rectangle_edges(ui.world_position("box"), box.width, box.height)
    for colour in (SELECTION_COLOR, ACTIVE_SELECTION_COLOR):
        assert _share(_pixels(ui, edges), colour) == 0.0    # nothing selected yet
    ui.click(ui.world_to_screen(ui.world_position("box")))
    assert ui.state.selection.objects == {"box"}
    assert _share(_pixels(ui, edges), ACTIVE_SELECTION_COLOR) == 1.0
    # An outline, not a fill: the middle of the box keeps its own colour.
    middle = _pixels(ui, [ui.world_position("box")])
    np.testing.assert_allclose(middle[0], _colour_255(box.color), atol=3)
    # A click on nothing clears the selection, and the highlight goes with it.
    ui.click(ui.world_to_screen((0.0, 3.5)))
    assert ui.state.selection.objects == set()
    assert _share(_pixels(ui, edges), ACTIVE_SELECTION_COLOR) == 0.0


def test_the_active_object_is_lighter_than_the_other_selected(open_editor, scene_file):
    ui = open_editor(scene_file)
    dot = ui.state.doc.object("dot")
    box = ui.state.doc.object("box")
    ring = _circle(ui.world_position("dot"), dot.radius)
    edges = _rectangle_edges(ui.world_position("box"), box.width, box.height)
    ui.click(ui.world_to_screen(ui.world_position("dot")))
    ui.click(ui.world_to_screen(ui.world_position("box")), mods=("shift",))
    assert ui.state.selection.objects == {"dot", "box"}
    assert ui.state.selection.active_object == "box"
    assert _share(_pixels(ui, edges), ACTIVE_SELECTION_COLOR) == 1.0
    assert _share(_pixels(ui, ring), SELECTION_COLOR) > 0.9
    assert _share(_pixels(ui, ring), ACTIVE_SELECTION_COLOR) == 0.0
    lighter = _colour_255(ACTIVE_SELECTION_COLOR).sum() - _colour_255(SELECTION_COLOR).sum()
    assert lighter > 60


def test_clicking_the_ball_highlights_the_ball_its_rig_carries(open_editor):
    """A click on the ball selects ``ball_rig``, an empty with no shape of its own: the
    ball is what must light up (the highlight spot inside it adds no second ring)."""
    ui = open_editor(ASSETS / "ball.json")
    ui.state.set_frame(20)
    ui.frames(2)
    outline = _ball_outline(ui)
    assert _share(_pixels(ui, outline), ACTIVE_SELECTION_COLOR) < 0.05
    ui.click(ui.world_to_screen(ui.state.pose.world["ball"][:2, 2]))
    assert ui.state.selection.objects == {"ball_rig"}
    assert _share(_pixels(ui, outline), ACTIVE_SELECTION_COLOR) > 0.9
    spot = ui.state.pose.world["highlight"]
    spot_ring = _circle(spot[:2, 2], ui.state.doc.object("highlight").radius * 0.98)
    assert _share(_pixels(ui, spot_ring), ACTIVE_SELECTION_COLOR) == 0.0


def test_a_selected_empty_without_shapes_shows_as_a_cross(open_editor, scene_data):
    scene_data["objects"].append({"name": "null", "kind": "empty", "location.x": -1.0,
                                  "location.y": -1.5})
    ui = open_editor(Document.from_dict(scene_data))
    ui.click("outliner:object:null")
    assert ui.state.selection.objects == {"null"}
    origin = np.array([-1.0, -1.5])
    arm = 5.0 / ui.pixels_per_unit           # well inside the cross, clear of its centre
    ends = origin + np.array([[arm, 0.0], [-arm, 0.0], [0.0, arm], [0.0, -arm]])
    assert _share(_pixels(ui, ends), ACTIVE_SELECTION_COLOR) == 1.0
    off = origin + np.array([[arm, arm], [-arm, -arm]])    # between the arms
    assert _share(_pixels(ui, off), ACTIVE_SELECTION_COLOR) == 0.0


def _two_island_mesh() -> dict:
    """One mesh of two separate squares: one object, two outline loops."""
    return {"name": "pair", "kind": "mesh", "color": [0.3, 0.3, 0.35],
            "vertices": [[-3, -3], [-2, -3], [-2, -2], [-3, -2],
                         [2, -3], [3, -3], [3, -2], [2, -2]],
            "triangles": [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]}


def test_every_island_of_a_selected_mesh_is_outlined(open_editor, scene_data):
    scene_data["objects"].append(_two_island_mesh())
    ui = open_editor(Document.from_dict(scene_data))
    ui.click("outliner:object:pair")
    assert ui.state.selection.objects == {"pair"}
    for center in ((-2.5, -2.5), (2.5, -2.5)):
        assert _share(_pixels(ui, _rectangle_edges(center, 1.0, 1.0)),
                      ACTIVE_SELECTION_COLOR) == 1.0


# -- the outline loops --------------------------------------------------------------


def _edges_of(loops) -> set[frozenset]:
    return {frozenset((int(a), int(b))) for loop in loops
            for a, b in zip(loop[:-1], loop[1:], strict=True)}


def test_outline_loops_of_a_square_is_one_closed_loop():
    loops = outline_loops([[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1, 2], [0, 2, 3]])
    assert len(loops) == 1 and loops[0][0] == loops[0][-1]
    assert _edges_of(loops) == {frozenset(e) for e in ((0, 1), (1, 2), (2, 3), (3, 0))}


@pytest.mark.parametrize("flip", [False, True], ids=["ccw", "cw"])
def test_outline_loops_of_a_frame_are_the_outer_edge_and_the_hole(flip):
    # A 3×3 square with the middle cell missing: 8 cells, 16 triangles.
    grid = np.array([[x, y] for y in range(4) for x in range(4)], float)
    triangles = []
    for cy in range(3):
        for cx in range(3):
            if (cx, cy) == (1, 1):
                continue
            a, b, c, d = 4 * cy + cx, 4 * cy + cx + 1, 4 * cy + cx + 5, 4 * cy + cx + 4
            triangles += [[a, b, c], [a, c, d]]
    triangles = np.array(triangles)[:, ::-1] if flip else np.array(triangles)
    loops = outline_loops(grid, triangles)
    assert sorted(len(loop) - 1 for loop in loops) == [4, 12]   # the hole, the outer edge
    assert all(loop[0] == loop[-1] for loop in loops)
    # Each loop goes round its ring: consecutive points are grid neighbours.
    for loop in loops:
        steps = np.abs(np.diff(grid[loop], axis=0)).sum(axis=1)
        assert np.all(steps == 1.0)


def test_outline_loops_join_across_a_texture_seam():
    # Two quads sharing an edge, the shared vertices duplicated (a UV seam).
    vertices = [[0, 0], [1, 0], [1, 1], [0, 1], [1, 0], [2, 0], [2, 1], [1, 1]]
    loops = outline_loops(vertices, [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    assert len(loops) == 1 and len(loops[0]) - 1 == 6    # the 2×1 outline, seam inside
    corners = {tuple(np.asarray(vertices, float)[i]) for i in loops[0]}
    assert corners == {(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)}
