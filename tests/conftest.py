"""Shared fixtures: a headless EGL context for every test that draws."""

import moderngl
import pytest


@pytest.fixture(scope="session")
def gl_ctx():
    """One standalone EGL context (Mesa llvmpipe in CI) shared by the session's GL tests."""
    ctx = moderngl.create_standalone_context(backend="egl")
    yield ctx
    ctx.release()
