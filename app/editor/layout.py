"""The dock space: which panels there are and their default arrangement."""

from __future__ import annotations

from imgui_bundle import imgui

DOCKSPACE_NAME = "InbetweenDockSpace"
# Bumped when the default arrangement changes, so an old remembered layout is replaced.
LAYOUT_VERSION = 1
PANELS = ("Viewport", "Graph Editor", "Timeline", "Properties", "Outliner", "History")


def build_default_layout(dock_id: int) -> None:
    """The default arrangement: outliner left, properties right, viewport over
    the graph editor over the timeline in the middle."""
    internal = imgui.internal
    vp = imgui.get_main_viewport()
    internal.dock_builder_remove_node(dock_id)
    internal.dock_builder_add_node(
        dock_id, int(internal.DockNodeFlagsPrivate_.dock_space.value))
    internal.dock_builder_set_node_pos(dock_id, vp.work_pos)
    internal.dock_builder_set_node_size(dock_id, vp.work_size)
    left, rest = internal.dock_builder_split_node_py(dock_id, imgui.Dir.left, 0.16)[1:]
    right, center = internal.dock_builder_split_node_py(rest, imgui.Dir.right, 0.23)[1:]
    bottom, top = internal.dock_builder_split_node_py(center, imgui.Dir.down, 0.46)[1:]
    timeline, graph = internal.dock_builder_split_node_py(bottom, imgui.Dir.down, 0.36)[1:]
    history, outline = internal.dock_builder_split_node_py(left, imgui.Dir.down, 0.32)[1:]
    internal.dock_builder_dock_window("Viewport", top)
    internal.dock_builder_dock_window("Graph Editor", graph)
    internal.dock_builder_dock_window("Timeline", timeline)
    internal.dock_builder_dock_window("Properties", right)
    internal.dock_builder_dock_window("Outliner", outline)
    internal.dock_builder_dock_window("History", history)
    internal.dock_builder_finish(dock_id)
