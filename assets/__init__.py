"""Bundled demo documents and small textures."""
