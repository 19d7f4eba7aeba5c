"""Adding objects and paths to the document: the edits behind the Add menu and its tools.

Every function here is one undoable edit (``state.edit``) that leaves the new
thing selected, or raises :class:`~app.editor.edits.EditRefused` with the one
line the status bar shows, having changed nothing. New things get unique names
(``circle``, ``circle.001``... as Blender names copies) and sizes that suit the
document camera, and are placed at a world point (the 2-D cursor or the view
centre, chosen by the caller). Positions arrive in world coordinates; a new
object has no parent, so its location is that point.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from app.editor.edits import EditRefused
from app.editor.state import EditorState

#: Size of a new shape as a fraction of the document camera's height: a new circle's
#: diameter is a tenth of the frame, big enough to grab, small enough to place.
SHAPE_FRACTION = 0.1
#: Alpha (0..255) above which an image pixel counts as part of the shape.
ALPHA_THRESHOLD = 8
#: Cells along the long side of a mesh that follows an image's alpha (finer: the
#: outline is made of cell edges) and of one that shows the whole image.
OUTLINE_CELLS = 16
GRID_CELLS = 6
#: Colours given to new shapes in turn (after the shape count), so neighbours differ.
PALETTE = ((0.95, 0.55, 0.2), (0.3, 0.7, 0.95), (0.55, 0.85, 0.35), (0.9, 0.4, 0.6),
           (0.95, 0.85, 0.3), (0.65, 0.5, 0.95))


# ---------------------------------------------------------------------------
# Names and sizes
# ---------------------------------------------------------------------------

def unique_name(taken, base: str) -> str:
    """``base``, or ``base.001``, ``base.002``... the first not in ``taken``."""
    taken = set(taken)
    stem = base
    if len(base) > 4 and base[-4] == "." and base[-3:].isdigit():
        stem = base[:-4]  # a copy of "ball.001" is "ball.002", not "ball.001.001"
    if base not in taken:
        return base
    n = 1
    while f"{stem}.{n:03d}" in taken:
        n += 1
    return f"{stem}.{n:03d}"


def object_name(state: EditorState, base: str) -> str:
    return unique_name((o.name for o in state.doc.objects), base)


def path_name(state: EditorState, base: str) -> str:
    return unique_name((p.name for p in state.doc.paths), base)


def shape_size(state: EditorState) -> float:
    """The size (a circle's diameter, a rectangle's height) of a new shape."""
    return float(state.doc.camera.height) * SHAPE_FRACTION


def _next_color(state: EditorState) -> tuple[float, float, float]:
    shapes = sum(1 for o in state.doc.objects if o.kind not in ("empty", "armature"))
    return PALETTE[shapes % len(PALETTE)]


def _top_z(state: EditorState) -> float:
    """A z that draws the new object on top (list order breaks ties, and it is last)."""
    return max((float(o.z) for o in state.doc.objects), default=0.0)


# ---------------------------------------------------------------------------
# Objects
# ---------------------------------------------------------------------------

def _place(state: EditorState, obj, at) -> str:
    """Append ``obj`` at world point ``at``, select it; one undo step."""
    obj.props["location.x"], obj.props["location.y"] = float(at[0]), float(at[1])
    with state.edit(f"Add {obj.name}"):
        state.doc.objects.append(obj)
        state.touch([], geometry=True)
    state.selection.select_object(obj.name)
    return obj.name


def add_empty(state: EditorState, at) -> str:
    from app.document import SceneObject

    return _place(state, SceneObject(name=object_name(state, "empty"), kind="empty",
                                     z=_top_z(state)), at)


def add_circle(state: EditorState, at) -> str:
    from app.document import SceneObject

    obj = SceneObject(name=object_name(state, "circle"), kind="circle",
                      color=_next_color(state), z=_top_z(state),
                      radius=shape_size(state) / 2)
    return _place(state, obj, at)


def add_rectangle(state: EditorState, at) -> str:
    from app.document import SceneObject

    size = shape_size(state)
    obj = SceneObject(name=object_name(state, "rectangle"), kind="rectangle",
                      color=_next_color(state), z=_top_z(state), width=2 * size, height=size)
    return _place(state, obj, at)


def polygon_problem(points) -> str | None:
    """Why ``points`` cannot make a polygon (the loader's own rule), or None."""
    from app.validation import _polygon_problem

    if len(points) < 3:
        return "a polygon needs at least 3 points"
    return _polygon_problem([list(map(float, p)) for p in points])


def add_polygon(state: EditorState, world_points) -> str:
    """A polygon through ``world_points`` (clicked in order), located at their centroid."""
    from app.document import SceneObject

    pts = np.asarray(world_points, float).reshape(-1, 2)
    problem = polygon_problem(pts)
    if problem is not None:
        raise EditRefused(f"Cannot add the polygon: {problem}")
    center = pts.mean(axis=0)
    local = [(float(x), float(y)) for x, y in pts - center]
    obj = SceneObject(name=object_name(state, "polygon"), kind="polygon",
                      color=_next_color(state), z=_top_z(state), points=local)
    return _place(state, obj, center)


def add_armature(state: EditorState, at) -> str:
    """An armature with one bone pointing up, as long as a shape is tall."""
    from app.document import Bone, SceneObject

    obj = SceneObject(name=object_name(state, "armature"), kind="armature", z=_top_z(state),
                      bones=[Bone(name="bone", head=(0.0, 0.0),
                                  length=shape_size(state) * 2, rest_rotation=90.0)])
    return _place(state, obj, at)


# ---------------------------------------------------------------------------
# Mesh from an image
# ---------------------------------------------------------------------------

def texture_name(state: EditorState, image: Path) -> str:
    """How the document names ``image``: its path relative to the document's folder."""
    if state.path is None:
        raise EditRefused("Save the document first: an image is named relative to it")
    base = state.path.resolve().parent
    try:
        relative = Path(os.path.relpath(Path(image).resolve(), base))
    except ValueError:  # another drive (Windows)
        relative = Path("..")
    if relative.parts and relative.parts[0] == "..":
        raise EditRefused(f"{image}: the image must be in the document's folder ({base}) "
                          "or below it, so that the document can name it")
    return relative.as_posix()


def cell_mesh(rgba: np.ndarray, rows: int, cols: int,
              outline: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A grid mesh over an image: ``rows`` x ``cols`` cells, two triangles each; with
    ``outline``, only the cells holding an opaque pixel (so the mesh's outline follows
    the alpha, concave parts and holes included, at the cell size, and never cuts into
    the picture). Returns uv vertices (0..1, v up; only those used) and
    counter-clockwise triangles. Raises :class:`EditRefused` for an image with no
    opaque pixel.

    Inner vertices let the mesh bend smoothly where bones meet and give weight
    painting something to paint (Spine's mesh from image traces the outline; a grid
    of the opaque cells is the same idea with the inside filled).
    """
    h, w = rgba.shape[:2]
    occupied = np.ones((rows, cols), bool)
    if outline:
        opaque = rgba[..., 3] > ALPHA_THRESHOLD
        r_edges = np.linspace(0, h, rows + 1)
        c_edges = np.linspace(0, w, cols + 1)
        for r in range(rows):
            r0, r1 = math.floor(r_edges[r]), math.ceil(r_edges[r + 1])
            for c in range(cols):
                c0, c1 = math.floor(c_edges[c]), math.ceil(c_edges[c + 1])
                occupied[r, c] = opaque[r0:r1, c0:c1].any()
        if not occupied.any():
            raise EditRefused("Cannot use the image: it has no opaque pixel")
    # vertex (r, c) for r = 0..rows from the top row of the image, c = 0..cols
    vid = np.arange((rows + 1) * (cols + 1)).reshape(rows + 1, cols + 1)
    r, c = np.nonzero(occupied)
    tl, tr, bl, br = vid[r, c], vid[r, c + 1], vid[r + 1, c], vid[r + 1, c + 1]
    triangles = np.concatenate([np.stack([bl, br, tr], 1), np.stack([bl, tr, tl], 1)])
    vr, vc = np.divmod(np.arange(vid.size), cols + 1)
    uv = np.stack([vc / cols, 1.0 - vr / rows], axis=1)
    used = np.unique(triangles)
    renumber = np.full(vid.size, -1)
    renumber[used] = np.arange(len(used))
    return uv[used], renumber[triangles]


def grid_size(aspect: float, cells: int) -> tuple[int, int]:
    """(rows, cols) of square-ish cells, ``cells`` along the long side of the image."""
    if aspect >= 1.0:  # wide
        return max(1, round(cells / aspect)), cells
    return cells, max(1, round(cells * aspect))


def add_mesh_from_image(state: EditorState, image, at, outline: bool = True) -> str:
    """A textured mesh showing ``image`` (:func:`cell_mesh`: its opaque part, or with
    ``outline`` False the whole image), of the image's aspect, a shape's size tall,
    centred at ``at``."""
    from app.document import SceneObject
    from app.images import TextureError, texture_path
    from app.images import decode_image as decode

    image = Path(image)
    name = object_name(state, Path(image).stem.replace("/", "_") or "image")
    texture = texture_name(state, image)
    base = state.path.resolve().parent
    try:
        found = texture_path(texture, base, name)
        rgba = decode(found, f"{image}")
    except TextureError as exc:
        raise EditRefused(f"Cannot use the image: {exc}") from None
    h_px, w_px = rgba.shape[:2]
    height = shape_size(state) * 2
    width = height * w_px / h_px
    cells = OUTLINE_CELLS if outline else GRID_CELLS
    uv, triangles = cell_mesh(rgba, *grid_size(w_px / h_px, cells), outline=outline)
    vertices = (uv - 0.5) * [width, height]
    obj = SceneObject(name=name, kind="mesh", z=_top_z(state), color=(1.0, 1.0, 1.0),
                      vertices=[(float(x), float(y)) for x, y in vertices],
                      triangles=[tuple(int(i) for i in t) for t in np.asarray(triangles)],
                      uvs=[(float(u), float(v)) for u, v in uv], texture=texture)
    return _place(state, obj, at)


# ---------------------------------------------------------------------------
# Motion paths
# ---------------------------------------------------------------------------

def add_path(state: EditorState, points, joints) -> str:
    """A bezier motion path from its 3n+1 control points (world) and n-1 joint types."""
    from app.document import MotionPath

    pts = [(float(x), float(y)) for x, y in np.asarray(points, float).reshape(-1, 2)]
    if len(pts) < 4 or (len(pts) - 1) % 3:
        raise EditRefused("A motion path needs at least two points: click twice or more")
    knots = np.asarray(pts[::3])
    if np.all(np.hypot(*(knots[1:] - knots[:-1]).T) < 1e-9):
        raise EditRefused("A motion path needs two different points")
    path = MotionPath(name=path_name(state, "path"), kind="bezier", points=pts,
                      joints=list(joints), closed=False)
    with state.edit(f"Add path {path.name}"):
        state.doc.paths.append(path)
        state.touch([], geometry=True)
    return path.name


def follow(state: EditorState, names, path: str, orient: bool = True) -> None:
    """Make the objects ``names`` ride ``path`` (where ``path_offset`` says: 0 is its start).
    The path is in world space for an object without a parent, in its parent's else
    (the format's rule)."""
    from app.document import FollowPath

    names = list(names)
    if not names:
        raise EditRefused("Select the objects that should follow the path")
    state.doc.path(path)  # KeyError for a path that is not there
    with state.edit(f"Follow {path}"):
        for name in names:
            state.doc.object(name).follow_path = FollowPath(path=path, orient=orient)
        state.touch([], geometry=True)


def unfollow(state: EditorState, names) -> None:
    with state.edit("Clear follow path"):
        for name in names:
            state.doc.object(name).follow_path = None
        state.touch([], geometry=True)
