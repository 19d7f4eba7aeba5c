"""OpenGL plumbing shared by the renderer and the editor: shader loading, contexts."""
