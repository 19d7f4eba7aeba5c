"""Binding meshes to armatures in the editor: automatic or rigid weights, re-bind, unbind.

A skinned mesh's vertices are in its armature's space at rest (the format's
rule), so binding converts them from the mesh's own space through the world as
it is at the current frame (mesh world, then the armature's inverse): the mesh
stays where it is on screen when the armature is at rest. Unbinding does the
reverse with the mesh's own (unchanged, while skinned unused) transform, so
bind then unbind gives the vertices back.
"""

from __future__ import annotations

import numpy as np

from app.editor.edits import EditRefused
from app.editor.state import EditorState
from app.skinning import auto_weights, point_segment_distances, rigid_weights

METHODS = ("auto", "rigid")


def _apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ m[:2, :2].T + m[:2, 2]


def _rest_world(state: EditorState, armature: str) -> np.ndarray:
    return state.pose.world[armature]


def bind_pair(state: EditorState) -> tuple[str, str]:
    """The (mesh, armature) of the selection: one mesh and one armature selected."""
    doc = state.doc
    chosen = [doc.object(n) for n in sorted(state.selection.objects)]
    meshes = [o.name for o in chosen if o.kind == "mesh"]
    arms = [o.name for o in chosen if o.kind == "armature"]
    if len(meshes) != 1 or len(arms) != 1:
        raise EditRefused("Bind: select one mesh and one armature (Shift+click)")
    return meshes[0], arms[0]


def bind(state: EditorState, mesh: str, armature: str, method: str = "auto") -> None:
    """Bind (or re-bind) ``mesh`` to ``armature``; refused when no vertex is within the
    armature's reach (its total bone length from a bone)."""
    from app.document import Skin

    if method not in METHODS:
        raise EditRefused(f"unknown binding {method!r}")
    doc = state.doc
    obj, arm = doc.object(mesh), doc.object(armature)
    if obj.kind != "mesh" or arm.kind != "armature":
        raise EditRefused("Bind: a mesh binds to an armature")
    if not arm.bones:
        raise EditRefused(f"{armature} has no bones to bind to")
    if not obj.vertices:
        raise EditRefused(f"{mesh} has no vertices")
    verts = _world_vertices(state, obj)
    local = _apply(np.linalg.inv(_rest_world(state, armature)), verts)
    segments = state.scene.rest_segments(armature)
    reach = float(sum(b.length for b in arm.bones))
    nearest = float(point_segment_distances(local, segments).min())
    if nearest > reach:
        raise EditRefused(f"Cannot bind {mesh} to {armature}: the mesh is out of its reach "
                          f"({nearest:.3g} units from the nearest bone; the bones are "
                          f"{reach:.3g} long in all)")
    make = rigid_weights if method == "rigid" else auto_weights
    joints, weights = make(local, segments)
    with state.edit(f"Bind {mesh} to {armature} ({method})"):
        obj.vertices = [(float(x), float(y)) for x, y in local]
        obj.skin = Skin(armature=armature,
                        joints=[tuple(int(j) for j in row) for row in joints],
                        weights=[tuple(float(w) for w in row) for row in weights])
        state.touch(None, geometry=True)


def _world_vertices(state: EditorState, obj) -> np.ndarray:
    """The mesh's vertices in world space as the user sees them now (at rest, for a
    skinned mesh: the armature's world with rest bones)."""
    verts = np.asarray(obj.vertices, float)
    if obj.skin is not None:
        return _apply(_rest_world(state, obj.skin.armature), verts)
    return _apply(state.pose.world[obj.name], verts)


def unbind(state: EditorState, mesh: str) -> None:
    obj = state.doc.object(mesh)
    if obj.skin is None:
        raise EditRefused(f"{mesh} is not bound to an armature")
    world = _world_vertices(state, obj)
    local = _apply(np.linalg.inv(state.pose.world[mesh]), world)
    with state.edit(f"Unbind {mesh}"):
        obj.vertices = [(float(x), float(y)) for x, y in local]
        obj.skin = None
        state.touch(None, geometry=True)


def bind_selected(state: EditorState, method: str) -> str:
    mesh, armature = bind_pair(state)
    bind(state, mesh, armature, method)
    return f"Bound {mesh} to {armature} ({method} weights)"


def unbind_selected(state: EditorState) -> str:
    meshes = [n for n in sorted(state.selection.objects)
              if state.doc.object(n).kind == "mesh" and state.doc.object(n).skin is not None]
    if not meshes:
        raise EditRefused("Unbind: select a bound mesh")
    with state.edit("Unbind"):
        for mesh in meshes:
            unbind(state, mesh)
    return f"Unbound {', '.join(meshes)}"
