"""GLSL programs, one file per program, loaded by name (see app/gl/shaders.py)."""
