"""The renderer on Mesa's software rasterizer: positions, areas, skinning, lines, looks."""

import math

import moderngl
import numpy as np
import pytest
from image_compare import assert_matches_reference, read_rgb
from PIL import Image

from app.document import Document
from app.gl.context import make_current
from app.gl.shaders import load_program
from app.render import Camera, Renderer, RenderError
from app.render.geometry import ear_clip, signed_area
from app.render.lines import LineDrawer
from app.render.markers import MarkerDrawer
from app.render.scene_layer import bone_rows
from app.scene import SceneEvaluator
from app.skinning import skin_vertices
from app.vocabulary import VERSION


@pytest.fixture(autouse=True)
def _gl_current(gl_ctx):
    """Other tests create and release contexts; draw and read on the shared one."""
    make_current(gl_ctx)


BLACK = [0.0, 0.0, 0.0]
WHITE = [1.0, 1.0, 1.0]


def document(objects, **fields) -> Document:
    # The current version: some tests pass objects from Document.to_dict(), which writes
    # every field of the current format (a version-1 file may not have them).
    data = {"format": "inbetween", "version": VERSION, "background": BLACK,
            "camera": {"center": [0, 0], "height": 10}, "objects": objects}
    data.update(fields)
    return Document.from_dict(data)


def render(ctx, doc, frame=1, size=(320, 180), overlays=(), base_dir=None, samples=4):
    framebuffer = ctx.simple_framebuffer(size)
    renderer = Renderer(ctx, doc, base_dir=base_dir, samples=samples)
    try:
        renderer.render(frame, framebuffer, size, overlays)
        return read_rgb(framebuffer, size)
    finally:
        renderer.release()
        framebuffer.release()


def coverage(image: np.ndarray, channel: int = 0) -> np.ndarray:
    return image[..., channel].astype(np.float64) / 255.0


def centroid(weights: np.ndarray) -> np.ndarray:
    """Coverage-weighted centre in pixel coordinates (top-left origin, pixel centres at +0.5)."""
    rows, cols = np.indices(weights.shape)
    total = weights.sum()
    x = ((cols + 0.5) * weights).sum() / total
    y = ((rows + 0.5) * weights).sum() / total
    return np.array([x, y])


def key(frame, value, interpolation="linear"):
    return {"frame": frame, "value": value, "interpolation": interpolation}


# -- camera -------------------------------------------------------------------------


def test_camera_maps_the_document_rectangle_onto_the_framebuffer():
    camera = Camera((2.0, -1.0), 10.0, (640, 360))
    assert camera.width == pytest.approx(10.0 * 640 / 360)
    np.testing.assert_allclose(camera.world_to_pixel([2.0, -1.0]), [320, 180])
    # Top-left pixel corner is the world's (left, top).
    left, top = 2.0 - camera.width / 2, -1.0 + 5.0
    np.testing.assert_allclose(camera.world_to_pixel([left, top]), [0, 0], atol=1e-9)
    np.testing.assert_allclose(camera.world_to_pixel([left, -6.0]), [0, 360], atol=1e-9)
    points = np.random.default_rng(1).normal(size=(20, 2)) * 7
    np.testing.assert_allclose(camera.pixel_to_world(camera.world_to_pixel(points)), points)
    # The GL matrix agrees with the pixel mapping: NDC (-1, 1) is pixel (0, 0).
    ndc = (camera.view_matrix() @ np.array([left, top, 1.0]))[:2]
    np.testing.assert_allclose(ndc, [-1.0, 1.0], atol=1e-12)


# -- positions and areas ----------------------------------------------------------


def test_object_at_known_keys_lands_on_the_computed_pixel(gl_ctx):
    size = (320, 180)
    doc = document(
        [{"name": "dot", "kind": "circle", "radius": 0.3, "color": WHITE}],
        tracks=[
            {"target": "dot/location.x", "keys": [key(1, -4.0), key(11, 5.0)]},
            {"target": "dot/location.y", "keys": [key(1, 3.0), key(11, -2.5)]},
        ],
        camera={"center": [0.5, 0.25], "height": 9},
    )
    camera = Camera((0.5, 0.25), 9.0, size)
    # At keys the value is the key; linear interpolation halfway is the average.
    for frame, world in [(1, (-4.0, 3.0)), (11, (5.0, -2.5)), (6, (0.5, 0.25)),
                         (3.5, (-4.0 + 9.0 / 4, 3.0 - 5.5 / 4))]:
        image = render(gl_ctx, doc, frame, size)
        found = centroid(coverage(image))
        np.testing.assert_allclose(found, camera.world_to_pixel(world), atol=1.0)


def test_parented_object_lands_where_the_matrices_say(gl_ctx):
    size = (200, 200)
    doc = document(
        [
            {"name": "arm", "kind": "empty", "location.x": 1.0, "location.y": -1.0,
             "rotation": 90.0, "scale.x": 2.0, "scale.y": 2.0},
            {"name": "hand", "kind": "circle", "radius": 0.25, "parent": "arm",
             "location.x": 1.5, "color": WHITE},
        ],
    )
    # arm · (1.5, 0): rotate 90° → (0, 1.5), scale 2 → (0, 3), move → (1, 2).
    found = centroid(coverage(render(gl_ctx, doc, 1, size)))
    np.testing.assert_allclose(found, Camera((0, 0), 10.0, size).world_to_pixel((1.0, 2.0)),
                               atol=1.0)


@pytest.mark.parametrize("squash", [0.5, 0.8, 1.6, 2.5])
def test_squash_keeps_the_drawn_area(gl_ctx, squash):
    size = (400, 400)
    pixels_per_unit = 400 / 10
    rest = document([{"name": "ball", "kind": "circle", "radius": 1.5, "color": WHITE}])
    squashed = document([{"name": "ball", "kind": "circle", "radius": 1.5, "color": WHITE,
                          "squash": squash, "rotation": 30.0}])
    expected = math.pi * (1.5 * pixels_per_unit) ** 2
    rest_area = coverage(render(gl_ctx, rest, 1, size)).sum()
    area = coverage(render(gl_ctx, squashed, 1, size)).sum()
    assert rest_area == pytest.approx(expected, rel=0.005)
    assert area == pytest.approx(rest_area, rel=0.02)
    # And it really is squashed: the bounding box changed.
    mask = coverage(render(gl_ctx, squashed, 1, size)) > 0.5
    rows = np.flatnonzero(mask.any(axis=1))
    assert np.ptp(rows) + 1 != pytest.approx(2 * 1.5 * pixels_per_unit, abs=4)


def test_draw_order_follows_z_then_list_order(gl_ctx):
    red = {"name": "red", "kind": "rectangle", "width": 4, "height": 4, "color": [1, 0, 0]}
    green = {"name": "green", "kind": "rectangle", "width": 4, "height": 4, "color": [0, 1, 0]}
    centre = (90, 160)  # (row, column) of the world origin at 320x180
    assert tuple(render(gl_ctx, document([red, green]))[centre]) == (0, 255, 0)
    assert tuple(render(gl_ctx, document([{**red, "z": 1}, green]))[centre]) == (255, 0, 0)


def test_opacity_blends_over_what_is_below(gl_ctx):
    doc = document(
        [
            {"name": "blue", "kind": "rectangle", "width": 6, "height": 6, "color": [0, 0, 1]},
            {"name": "red", "kind": "rectangle", "width": 3, "height": 3, "color": [1, 0, 0],
             "opacity": 0.25},
        ],
        background=[0, 1, 0],
    )
    image = render(gl_ctx, doc)
    np.testing.assert_allclose(image[90, 160], [0.25 * 255, 0, 0.75 * 255], atol=1.5)
    np.testing.assert_allclose(image[5, 5], [0, 255, 0], atol=0.5)  # the background colour


def test_edges_are_antialiased(gl_ctx):
    doc = document([{"name": "ball", "kind": "circle", "radius": 3.0, "color": WHITE}])
    values = np.unique(render(gl_ctx, doc)[..., 0])
    assert len(values) > 30  # edge pixels take many levels between black and white


def test_edge_coverage_is_the_covered_fraction_of_the_pixel(gl_ctx):
    # One world unit per pixel; the rectangle spans x in [39.7, 60.3] px, y in [30.25, 69.75].
    doc = document([{"name": "bar", "kind": "rectangle", "width": 20.6, "height": 39.5,
                     "color": WHITE}], camera={"center": [0, 0], "height": 100})
    image = coverage(render(gl_ctx, doc, 1, (100, 100)))
    row = image[50]
    assert row[39] == pytest.approx(0.3, abs=1.5 / 255)
    assert row[60] == pytest.approx(0.3, abs=1.5 / 255)
    assert np.all(row[40:60] == 1.0) and row[38] == 0.0 and row[61] == 0.0
    column = image[:, 50]
    assert column[30] == pytest.approx(0.75, abs=1.5 / 255)
    assert column[69] == pytest.approx(0.75, abs=1.5 / 255)
    # A corner pixel is covered by the product of both fractions.
    assert image[30, 39] == pytest.approx(0.3 * 0.75, abs=1.5 / 255)


@pytest.mark.parametrize("opacity", [1.0, 0.5])
def test_concave_corners_stay_solid_and_blend_once(gl_ctx, opacity):
    # An L whose inner (reflex) corner sits mid-pixel; 20 px per world unit.
    size = (120, 120)
    points = [[-2, -2], [2, -2], [2, -0.49], [-0.51, -0.49], [-0.51, 2], [-2, 2]]
    doc = document([{"name": "ell", "kind": "polygon", "points": points, "color": WHITE,
                     "opacity": opacity, "rotation": 0.0}],
                   camera={"center": [0, 0], "height": 6})
    image = coverage(render(gl_ctx, doc, 1, size))
    camera = Camera((0.0, 0.0), 6.0, size)
    corner = camera.world_to_pixel((-0.51, -0.49))
    # Pixels inside the L within 3 px of its inner corner are fully covered...
    rows, cols = np.indices(image.shape)
    world = camera.pixel_to_world(np.stack([cols + 0.5, rows + 0.5], axis=-1))
    inside = (world[..., 0] < -0.51 - 0.05) | (world[..., 1] < -0.49 - 0.05)
    near = np.hypot(cols + 0.5 - corner[0], rows + 0.5 - corner[1]) < 3
    np.testing.assert_allclose(image[inside & near], opacity, atol=1 / 255)
    # ...nothing is blended twice, and the area is the polygon's.
    assert image.max() <= opacity + 1.5 / 255
    area = image.sum() / opacity / camera.pixels_per_unit**2
    assert area == pytest.approx(signed_area(np.array(points)), rel=0.005)


def test_outline_edges_and_reflex_corners():
    from app.render.geometry import outline_edges

    ell = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    triangles = np.array([[0, 1, 2], [0, 2, 3], [5, 0, 3], [3, 4, 5]])
    masks = outline_edges(ell, triangles)
    # Outline edges by hand: 0-1, 1-2, 2-3, 3-4, 4-5, 5-0; vertex 3 (1, 1) is reflex.
    assert masks.tolist() == [0b011, 0b010 | 1 << (6 + 1), 0b001, 0b011 | 1 << 3]
    # Clockwise triangles give the same outline and the same reflex corner.
    flipped = outline_edges(ell, triangles[:, ::-1])
    # [5, 4, 3]: edges 5-4 and 4-3 on the outline, the second ends at the reflex vertex.
    assert flipped[3] == 0b011 | 1 << (6 + 1)
    # A quad split along its diagonal, with its vertices duplicated (a UV seam): the
    # diagonal is still shared.
    quad = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0], [1, 1]], float)
    assert outline_edges(quad, [[0, 1, 2], [4, 5, 3]]).tolist() == [0b011, 0b110]


def test_polygon_is_filled_by_ear_clipping(gl_ctx):
    size = (400, 400)
    arrow = [[-3, -1], [1, -1], [1, -2.5], [3.5, 0], [1, 2.5], [1, 1], [-3, 1]]
    doc = document([{"name": "arrow", "kind": "polygon", "points": arrow, "color": WHITE}])
    area = coverage(render(gl_ctx, doc, 1, size)).sum()
    assert area == pytest.approx(signed_area(np.array(arrow)) * 40.0**2, rel=0.01)


# -- triangulation ------------------------------------------------------------------


@pytest.mark.parametrize(
    "points",
    [
        [[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]],  # L shape
        [[math.cos(a) * (1 if i % 2 == 0 else 0.4), math.sin(a) * (1 if i % 2 == 0 else 0.4)]
         for i, a in enumerate(np.linspace(0, 2 * math.pi, 10, endpoint=False))],  # star
        [[0, 0], [0, 2], [1, 1.5], [2, 2], [2, 0], [1, 0.2]][::-1],  # clockwise, two notches
        [[0, 0], [1, 0], [2, 0], [2, 2], [0, 2]],  # a collinear vertex
    ],
)
def test_ear_clipping_covers_the_polygon_exactly(points):
    pts = np.array(points, dtype=float)
    triangles = ear_clip(pts)
    areas = [signed_area(pts[t]) for t in triangles]
    assert min(areas) > 0  # all counter-clockwise, none degenerate
    assert sum(areas) == pytest.approx(abs(signed_area(pts)))
    assert len(triangles) <= len(pts) - 2


# -- skinning -------------------------------------------------------------------------


def test_gpu_skinning_equals_the_numpy_reference(gl_ctx):
    rng = np.random.default_rng(7)
    n_vertices, n_bones = 500, 12
    vertices = rng.uniform(-3, 3, size=(n_vertices, 2))
    joints = rng.integers(0, n_bones, size=(n_vertices, 4))
    weights = rng.uniform(0, 1, size=(n_vertices, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, n_bones)
    matrices = np.zeros((n_bones, 3, 3))
    matrices[:, 0, 0] = matrices[:, 1, 1] = np.cos(angles) * rng.uniform(0.5, 2, n_bones)
    matrices[:, 0, 1] = -np.sin(angles)
    matrices[:, 1, 0] = np.sin(angles)
    matrices[:, :2, 2] = rng.uniform(-5, 5, size=(n_bones, 2))
    matrices[:, 2, 2] = 1.0

    program = load_program(gl_ctx, "mesh_skinned", varyings=("v_world",))
    data = np.hstack([vertices, joints, weights]).astype(np.float32)
    vbo = gl_ctx.buffer(data.tobytes())
    bones = gl_ctx.buffer(reserve=32 * 256)
    bones.write(bone_rows(matrices))
    program["Bones"].binding = 3
    bones.bind_to_uniform_block(3)
    out = gl_ctx.buffer(reserve=n_vertices * 8)
    vao = gl_ctx.vertex_array(program, [(vbo, "2f 4f 4f", "in_pos", "in_joints", "in_weights")])
    # A surfaceless EGL context has no default framebuffer: bind one or draws fail.
    framebuffer = gl_ctx.simple_framebuffer((1, 1))
    framebuffer.use()
    vao.transform(out, moderngl.POINTS)
    gpu = np.frombuffer(out.read(), np.float32).reshape(-1, 2)
    for obj in (vao, vbo, bones, out, framebuffer):
        obj.release()
    np.testing.assert_allclose(gpu, skin_vertices(vertices, joints, weights, matrices),
                               atol=2e-5 * 10)


def _rig_document(bend: float, vertices=None, skinned=True) -> Document:
    """A two-bone arm with a skinned strip along it, elbow bent by ``bend`` degrees."""
    xs = np.linspace(0.0, 4.0, 17)
    strip = [[x, y] for x in xs for y in (-0.4, 0.4)]
    triangles = [[2 * i, 2 * i + 2, 2 * i + 1] for i in range(16)]
    triangles += [[2 * i + 1, 2 * i + 2, 2 * i + 3] for i in range(16)]
    joints = [[0, 1, 0, 0] for _ in strip]
    weights = []
    for x, _ in strip:
        t = float(np.clip((x - 1.5) / 1.0, 0.0, 1.0))  # blend across the elbow at x = 2
        weights.append([1.0 - t, t, 0.0, 0.0])
    mesh = {"name": "skin", "kind": "mesh", "color": WHITE,
            "vertices": vertices if vertices is not None else strip, "triangles": triangles}
    if skinned:
        mesh["skin"] = {"armature": "rig", "joints": joints, "weights": weights}
    rig = {"name": "rig", "kind": "armature", "location.x": -2.0, "location.y": -1.0,
           "rotation": 10.0,
           "bones": [{"name": "upper", "head": [0, 0], "length": 2.0},
                     {"name": "lower", "parent": "upper", "head": [2.0, 0], "length": 2.0,
                      "rotation": bend}]}
    return document([rig, mesh])


def test_skinned_mesh_pixels_match_the_numpy_deformed_mesh(gl_ctx):
    size = (320, 240)
    doc = _rig_document(bend=55.0)
    pose = SceneEvaluator(doc).evaluate(1)
    mesh = doc.object("skin")
    deformed = skin_vertices(np.array(mesh.vertices), np.array(mesh.skin.joints),
                             np.array(mesh.skin.weights), pose.skin_matrices["skin"])
    reference = _rig_document(bend=55.0, vertices=deformed.tolist(), skinned=False)
    gpu = coverage(render(gl_ctx, doc, 1, size))
    cpu = coverage(render(gl_ctx, reference, 1, size))
    assert gpu.sum() > 1000  # the strip is on screen
    # float32 on the GPU vs float64 here: at most one of the 4 MSAA samples of an edge
    # pixel may flip, and only on a few pixels.
    difference = np.abs(gpu - cpu)
    assert difference.max() <= 0.26
    assert difference.sum() < 0.002 * gpu.sum()
    # The bend moved the far end: the rest pose covers other pixels.
    rest = coverage(render(gl_ctx, _rig_document(bend=0.0), 1, size))
    assert np.abs(gpu - rest).sum() > 500


# -- lines and markers ------------------------------------------------------------------


@pytest.mark.parametrize("width", [1.0, 3.0, 6.5, 12.0])
@pytest.mark.parametrize("angle", [0.0, 90.0, 37.0])
def test_thick_lines_have_the_requested_width(gl_ctx, width, angle):
    size = (256, 256)
    camera = Camera((0.0, 0.0), 256.0, size)  # one world unit per pixel
    framebuffer = gl_ctx.simple_framebuffer(size)
    framebuffer.use()
    framebuffer.clear(0, 0, 0, 1)
    lines = LineDrawer(gl_ctx)
    direction = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    length = 150.0
    start = np.array([0.3, -0.2]) - direction * length / 2
    # Three collinear points: the middle join must not add or lose coverage.
    lines.draw([[start, start + direction * length / 2, start + direction * length]],
               color=(1, 1, 1, 1), width=width, camera=camera)
    area = coverage(read_rgb(framebuffer, size)).sum()
    lines.release()
    framebuffer.release()
    # A capsule: the rectangle plus two half-disc round caps.
    expected = width * length + math.pi * width**2 / 4
    assert area == pytest.approx(expected, rel=0.03)


def test_line_profile_is_as_wide_as_asked(gl_ctx):
    size = (64, 64)
    camera = Camera((0.0, 0.0), 64.0, size)
    framebuffer = gl_ctx.simple_framebuffer(size)
    framebuffer.use()
    framebuffer.clear(0, 0, 0, 1)
    lines = LineDrawer(gl_ctx)
    lines.draw([[(-30, 0.25), (30, 0.25)]], color=(1, 1, 1, 1), width=5.0, camera=camera)
    column = coverage(read_rgb(framebuffer, size))[:, 32]
    lines.release()
    framebuffer.release()
    assert column.sum() == pytest.approx(5.0, abs=0.05)
    assert (column > 0.99).sum() == 4  # fully covered core, 1 px smooth edge beyond it


@pytest.mark.parametrize("closed", [False, True])
def test_translucent_polylines_blend_each_pixel_once(gl_ctx, closed):
    size = (200, 200)
    camera = Camera((0.0, 0.0), 200.0, size)
    framebuffer = gl_ctx.simple_framebuffer(size)
    framebuffer.use()
    framebuffer.clear(0, 0, 0, 1)
    lines = LineDrawer(gl_ctx)
    angles = np.linspace(0.0, 2 * math.pi if closed else 1.5 * math.pi, 120)
    ring = 70.0 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    if closed:
        ring[-1] = ring[0]
    lines.draw([ring], color=(1, 1, 1, 0.5), width=6.0, camera=camera)
    image = coverage(read_rgb(framebuffer, size))
    lines.release()
    framebuffer.release()
    # Overlapping joins would blend twice: 0.5 + 0.5 * 0.5 = 0.75.
    assert image.max() <= 0.5 + 1.5 / 255
    arc = 70.0 * (angles[-1] - angles[0])
    caps = 0.0 if closed else math.pi * 3.0**2
    assert image.sum() / 0.5 == pytest.approx(6.0 * arc + caps, rel=0.02)


def test_many_strips_in_one_batch_stay_separate(gl_ctx):
    size = (100, 100)
    camera = Camera((0.0, 0.0), 100.0, size)
    framebuffer = gl_ctx.simple_framebuffer(size)
    framebuffer.use()
    framebuffer.clear(0, 0, 0, 1)
    lines = LineDrawer(gl_ctx)
    lines.draw([[(-40, 30), (-10, 30)], [(10, -30), (40, -30)]], (1, 1, 1, 1), 3.0,
               camera=camera)
    image = coverage(read_rgb(framebuffer, size))
    lines.release()
    framebuffer.release()
    assert image[50, 50] == 0.0  # nothing joins the end of one strip to the next one
    assert image[20, 25] > 0.9 and image[80, 75] > 0.9


def test_markers_shapes_sizes_and_selection(gl_ctx):
    size = (200, 100)
    camera = Camera((0.0, 0.0), 100.0, size)
    framebuffer = gl_ctx.simple_framebuffer(size)
    framebuffer.use()
    framebuffer.clear(0, 0, 0, 1)
    markers = MarkerDrawer(gl_ctx)
    markers.draw([(-60, 0)], "circle", 30.0, (1, 1, 1, 1), camera=camera)
    markers.draw([(0, 0)], "square", 30.0, (1, 1, 1, 1), selected=True, camera=camera)
    markers.draw([(60, 0)], "diamond", 30.0, (1, 1, 1, 0), camera=camera)
    image = read_rgb(framebuffer, size)
    markers.release()
    framebuffer.release()
    from app.render.markers import OUTLINE_COLOR, SELECTED_COLOR

    alpha = OUTLINE_COLOR[3]
    outline_value = OUTLINE_COLOR[0] * alpha * 255  # premultiplied over black
    # Circle: filled white inside its outline band, as large as asked.
    assert tuple(image[50, 40]) == (255, 255, 255)
    lit = image[:, :70, 0] > 128
    inner = 15.0 - 1.5  # radius minus the outline band
    assert lit.sum() == pytest.approx(math.pi * inner**2, rel=0.05)
    # Selected square is filled with the selection colour.
    np.testing.assert_allclose(image[50, 100], np.array(SELECTED_COLOR[:3]) * 255, atol=1.0)
    # A hollow diamond keeps only its outline: the centre stays background.
    assert tuple(image[50, 160]) == (0, 0, 0)
    assert image[50, 142, 0] == pytest.approx(outline_value, abs=2)


# -- textures ------------------------------------------------------------------------------


def _quad_mesh(texture):
    return {"name": "card", "kind": "mesh", "color": WHITE,
            "vertices": [[-4, -4], [4, -4], [4, 4], [-4, 4]],
            "triangles": [[0, 1, 2], [0, 2, 3]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]],
            "texture": texture}


def test_textured_mesh_shows_the_image_upright(gl_ctx, tmp_path):
    image = np.zeros((64, 64, 4), np.uint8)
    image[:32] = [255, 0, 0, 255]  # top half red
    image[32:] = [0, 0, 255, 255]  # bottom half blue
    image[:32, 32:] = [0, 255, 0, 255]  # top right quarter green
    Image.fromarray(image, "RGBA").save(tmp_path / "card.png")
    doc = document([_quad_mesh("card.png")])
    out = render(gl_ctx, doc, 1, (180, 180), base_dir=tmp_path)
    assert tuple(out[50, 40]) == (255, 0, 0)
    assert tuple(out[50, 140]) == (0, 255, 0)
    assert tuple(out[130, 60]) == (0, 0, 255)


def test_textured_mesh_is_tinted_by_its_colour_and_opacity(gl_ctx, tmp_path):
    Image.new("RGBA", (16, 16), (200, 100, 50, 255)).save(tmp_path / "flat.png")
    mesh = {**_quad_mesh("flat.png"), "color": [0.5, 1.0, 0.2], "opacity": 0.5}
    out = render(gl_ctx, document([mesh], background=[0, 0, 1]), 1, (180, 180),
                 base_dir=tmp_path)
    expected = np.array([200 * 0.5, 100 * 1.0, 50 * 0.2]) * 0.5 + np.array([0, 0, 255]) * 0.5
    np.testing.assert_allclose(out[90, 90], expected, atol=1.5)


def test_missing_texture_is_a_clear_error(gl_ctx, tmp_path):
    doc = document([_quad_mesh("nowhere.png")])
    with pytest.raises(RenderError, match=r"'card'.*'nowhere\.png' not found"):
        render(gl_ctx, doc, base_dir=tmp_path)


def test_rebuilding_the_scene_after_an_edit_reuses_decoded_textures(gl_ctx, tmp_path,
                                                                    monkeypatch):
    Image.new("RGBA", (16, 16), (200, 100, 50, 255)).save(tmp_path / "flat.png")
    doc = document([{**_quad_mesh("flat.png"), "color": [1.0, 1.0, 1.0]}],
                   background=[0, 0, 1])
    uploads = []
    real = gl_ctx.texture
    monkeypatch.setattr(gl_ctx, "texture", lambda *a, **k: uploads.append(a) or real(*a, **k))
    framebuffer = gl_ctx.simple_framebuffer((180, 180))
    renderer = Renderer(gl_ctx, doc, base_dir=tmp_path, samples=1)
    try:
        renderer.render(1, framebuffer, (180, 180))
        doc.objects[0].color = (0.5, 1.0, 1.0)   # an edit that rebuilds the shapes
        renderer.invalidate()
        renderer.render(1, framebuffer, (180, 180))
        texture_uploads = [a for a in uploads if a and a[0] == (16, 16)]
        assert len(texture_uploads) == 1
        pixel = read_rgb(framebuffer, (180, 180))[90, 90]
        np.testing.assert_allclose(pixel, [100, 100, 50], atol=1.5)  # the new tint shows
    finally:
        renderer.release()
        framebuffer.release()


def test_a_failed_scene_build_releases_what_it_had_made(gl_ctx, tmp_path, monkeypatch):
    from app.render.scene_layer import SceneLayer

    made = []
    for factory in ("buffer", "vertex_array", "texture"):
        real = getattr(gl_ctx, factory)

        def recording(*args, _real=real, **kwargs):
            made.append(_real(*args, **kwargs))
            return made[-1]

        monkeypatch.setattr(gl_ctx, factory, recording)
    circle = {"name": "dot", "kind": "circle", "radius": 1.0}
    doc = document([circle, _quad_mesh("nowhere.png")])   # the circle builds, the mesh fails
    with pytest.raises(RenderError):
        SceneLayer(gl_ctx, doc, base_dir=tmp_path)
    assert made  # the circle's buffers were made before the failure...
    assert all(isinstance(obj.mglo, moderngl.InvalidObject) for obj in made)  # ...and released


# -- per-frame work -------------------------------------------------------------------------


def test_frames_after_the_first_create_no_buffers(gl_ctx, monkeypatch):
    doc = _rig_document(bend=30.0)
    size = (160, 90)
    framebuffer = gl_ctx.simple_framebuffer(size)
    renderer = Renderer(gl_ctx, doc)
    overlays = {"bones", "grid", "onion"}
    renderer.render(1, framebuffer, size, overlays)
    created = []
    original = gl_ctx.buffer
    monkeypatch.setattr(gl_ctx, "buffer", lambda *a, **k: created.append(a) or original(*a, **k))
    renderer.render(2, framebuffer, size, overlays)
    renderer.render(3, framebuffer, size, overlays)
    assert created == []
    monkeypatch.undo()
    renderer.invalidate()  # the document changed: geometry is rebuilt on the next frame
    created.clear()
    monkeypatch.setattr(gl_ctx, "buffer", lambda *a, **k: created.append(a) or original(*a, **k))
    renderer.render(3, framebuffer, size, overlays)
    assert created
    monkeypatch.undo()
    renderer.release()
    framebuffer.release()


def test_edits_show_after_invalidation(gl_ctx):
    size = (180, 180)
    doc = document([{"name": "ball", "kind": "circle", "radius": 1.0, "color": WHITE}],
                   tracks=[{"target": "ball/location.x", "keys": [key(1, 0.0)]}])
    framebuffer = gl_ctx.simple_framebuffer(size)
    renderer = Renderer(gl_ctx, doc)
    pixels_per_unit = 18.0

    def area_and_centre():
        renderer.render(1, framebuffer, size)
        weights = coverage(read_rgb(framebuffer, size))
        return weights.sum() / pixels_per_unit**2, centroid(weights)

    area, centre = area_and_centre()
    assert area == pytest.approx(math.pi, rel=0.01)
    doc.object("ball").radius = 2.0
    assert area_and_centre()[0] == pytest.approx(area)  # geometry is cached until told
    renderer.invalidate()
    assert area_and_centre()[0] == pytest.approx(4 * math.pi, rel=0.01)
    # A key edit only needs the animation re-read.
    track = doc.track_for("ball/location.x")
    track.fcurve.keys[0].value = 3.0
    track.fcurve.update()
    renderer.invalidate_animation()
    np.testing.assert_allclose(area_and_centre()[1], centre + [3.0 * pixels_per_unit, 0],
                               atol=1.0)
    # A document carrying a revision counter is watched.
    doc.object("ball").radius = 0.5
    doc.revision = 1
    assert area_and_centre()[0] == pytest.approx(math.pi / 4, rel=0.02)
    renderer.release()
    framebuffer.release()


def test_unknown_overlay_is_refused(gl_ctx):
    framebuffer = gl_ctx.simple_framebuffer((8, 8))
    renderer = Renderer(gl_ctx, document([]))
    with pytest.raises(ValueError, match="unknown overlay"):
        renderer.render(1, framebuffer, (8, 8), {"sparkles"})
    renderer.release()


def test_renders_into_a_multisampled_target_too(gl_ctx):
    doc = document([{"name": "ball", "kind": "circle", "radius": 2.0, "color": WHITE}])
    size = (160, 90)
    msaa = gl_ctx.framebuffer(color_attachments=[gl_ctx.renderbuffer(size, 4, samples=4)])
    plain = gl_ctx.simple_framebuffer(size)
    renderer = Renderer(gl_ctx, doc)
    renderer.render(1, msaa, size)
    gl_ctx.copy_framebuffer(plain, msaa)
    area = coverage(read_rgb(plain, size)).sum()
    renderer.release()
    assert area == pytest.approx(math.pi * (2.0 * 9.0) ** 2, rel=0.01)


# -- reference images ------------------------------------------------------------------------


def _shapes_document() -> Document:
    star = [[math.cos(math.pi / 2 + i * math.pi / 5) * (1 if i % 2 == 0 else 0.45),
             math.sin(math.pi / 2 + i * math.pi / 5) * (1 if i % 2 == 0 else 0.45)]
            for i in range(10)]
    return document(
        [
            {"name": "floor", "kind": "rectangle", "width": 16, "height": 0.4,
             "location.y": -3.2, "color": [0.35, 0.3, 0.42]},
            {"name": "ball", "kind": "circle", "radius": 1.0, "location.x": -4,
             "location.y": -2, "squash": 0.8, "color": [0.95, 0.45, 0.3]},
            {"name": "star", "kind": "polygon", "points": star, "location.x": 2,
             "location.y": 1, "rotation": 15, "scale.x": 2, "scale.y": 2,
             "color": [1, 0.85, 0.3], "opacity": 0.8},
            {"name": "box", "kind": "rectangle", "width": 2, "height": 1.2, "location.x": -1,
             "location.y": 1.5, "rotation": 30, "color": [0.3, 0.7, 0.9], "z": 1,
             "opacity": 0.7},
        ],
        background=[0.12, 0.12, 0.14],
    )


def test_reference_image_shapes(gl_ctx):
    assert_matches_reference(render(gl_ctx, _shapes_document(), 1, (320, 180), {"grid"}),
                             "shapes")


@pytest.mark.parametrize(
    "path",
    [
        {"kind": "bezier", "points": [[-6, -2], [-4, 3], [-1, 3], [0, 0], [1, -3], [4, -3],
                                      [6, 2]]},
        {"kind": "hermite", "points": [[-6, -2], [0, 0], [6, 2]],
         "tangents": [[6, 9], [3, 0], [6, 9]]},
        {"kind": "catmull_rom", "points": [[-6, -2], [-3, 2], [0, 0], [3, -2], [6, 2]]},
    ],
    ids=lambda p: p["kind"],
)
def test_handles_overlay_marks_knots_and_handles(gl_ctx, path):
    from app.render.overlays import HANDLE_COLOR, KNOT_COLOR

    size = (320, 180)
    doc = document([], paths=[{"name": "arc", **path}])
    image = render(gl_ctx, doc, 1, size, ("paths", "handles"))
    camera = Camera((0.0, 0.0), 10.0, size)
    segments = np.asarray(doc.paths[0].to_path2d().segments)
    knots = np.vstack([segments[:, 0], segments[-1:, 3]])
    handles = segments[:, 1:3].reshape(-1, 2)
    for points, color in ((handles, HANDLE_COLOR), (knots, KNOT_COLOR)):
        for x, y in camera.world_to_pixel(points):
            if 0 <= x < size[0] and 0 <= y < size[1]:
                np.testing.assert_allclose(image[int(y), int(x)], np.array(color[:3]) * 255,
                                           atol=2.0)
    # The flattened curve is drawn between the knots: its middle is lit.
    middle = camera.world_to_pixel(doc.paths[0].to_path2d().point_at_fraction(0.25))
    assert image[int(middle[1]), int(middle[0])].max() > 100


def _animated_document() -> Document:
    """A little of everything: a path ride, keyed motion, a posed rig with a skin, a texture."""
    rig = _rig_document(bend=0.0)
    rig_objects = [o.to_dict() for o in rig.objects]
    rig_objects[0].update({"location.x": -6.0, "location.y": -3.5, "rotation": 0.0,
                           "scale.x": 0.6, "scale.y": 0.6})
    rig_objects[1]["color"] = [0.55, 0.8, 0.5]
    objects = rig_objects + [
        {"name": "ball", "kind": "circle", "radius": 0.6, "color": [0.95, 0.45, 0.3]},
        {"name": "plane", "kind": "polygon", "points": [[0.5, 0], [-0.4, 0.3], [-0.2, 0],
                                                        [-0.4, -0.3]],
         "color": [0.95, 0.92, 0.8], "follow_path": {"path": "swoop", "orient": True}},
        {"name": "card", "kind": "mesh", "vertices": [[4, -4], [7, -4], [7, -1], [4, -1]],
         "triangles": [[0, 1, 2], [0, 2, 3]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]],
         "texture": "checker.png", "rotation": 10.0},
    ]
    tracks = [
        {"target": "ball/location.x", "keys": [key(1, -6.0, "bezier"), key(20, 2.0, "bezier")]},
        {"target": "ball/location.y", "keys": [key(1, 3.0, "bezier"), key(10, -1.0, "bezier"),
                                               key(20, 2.5, "bezier")]},
        {"target": "ball/squash", "keys": [key(1, 1.0, "bezier"), key(10, 0.7, "bezier"),
                                           key(20, 1.0, "bezier")]},
        {"target": "plane/path_offset", "keys": [key(1, 0.0, "bezier"), key(20, 1.0, "bezier")]},
        {"target": "rig/lower/rotation", "keys": [key(1, 0.0, "bezier"), key(20, 80.0, "bezier")]},
    ]
    paths = [{"name": "swoop", "kind": "bezier",
              "points": [[-7, 4], [-4, 5], [-2, 1], [1, 2.5], [3, 3.5], [5, 4.5], [7, 2]]}]
    return document(objects, tracks=tracks, paths=paths, frame_start=1, frame_end=20,
                    background=[0.12, 0.12, 0.14])


def _checker(path) -> None:
    cells = (np.indices((8, 8)).sum(axis=0) % 2).astype(bool)
    image = np.where(cells[..., None], [240, 200, 90, 255], [60, 70, 120, 255]).astype(np.uint8)
    Image.fromarray(np.kron(image, np.ones((8, 8, 1), np.uint8)), "RGBA").save(path)


def test_reference_image_overlays(gl_ctx, tmp_path):
    _checker(tmp_path / "checker.png")
    image = render(gl_ctx, _animated_document(), 10, (480, 270),
                   ("grid", "onion", "paths", "handles", "ticks", "bones"), base_dir=tmp_path)
    assert_matches_reference(image, "overlays")


def test_spacing_ticks_cross_the_motion_at_every_frame():
    from app.render.overlays import tick_marks

    # Moving along +x, holding still for three frames, then moving along +y.
    positions = np.array([[0, 0], [1, 0], [3, 0], [3, 0], [3, 0], [3, 0], [3, 2], [3, 5]],
                         dtype=float)
    marks = tick_marks(positions, 0.5)
    assert marks.shape == (8, 2, 2)
    np.testing.assert_allclose(marks.mean(axis=1), positions)  # centred on the positions
    directions = marks[:, 1] - marks[:, 0]
    np.testing.assert_allclose(np.hypot(*directions.T), 1.0)
    velocity = np.gradient(positions, axis=0)
    moving = np.hypot(*velocity.T) > 0
    # Perpendicular to the motion where it moves...
    np.testing.assert_allclose((directions * velocity).sum(axis=1)[moving], 0.0, atol=1e-12)
    # ...and a held frame borrows the direction of its nearest moving frame.
    assert np.flatnonzero(~moving).tolist() == [3, 4]
    np.testing.assert_allclose(directions[3], directions[2])  # 1 frame back vs 2 ahead
    np.testing.assert_allclose(directions[4], directions[5])  # 2 frames back vs 1 ahead
    assert tick_marks(np.zeros((5, 2)), 0.5).shape == (0, 2, 2)  # never moves: no chart
