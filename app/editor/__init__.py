"""The interactive editor: Dear ImGui panels over an :class:`EditorState`.

Importing this package imports nothing heavy; ``app.editor.app`` pulls in
imgui-bundle and moderngl.
"""
