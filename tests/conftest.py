"""Shared fixtures: a headless EGL context for every test that draws."""

import moderngl
import pytest


@pytest.fixture(scope="session")
def gl_ctx():
    """One standalone EGL context (Mesa llvmpipe in CI) shared by the session's GL tests."""
    ctx = moderngl.create_standalone_context(backend="egl")
    yield ctx
    ctx.release()


@pytest.fixture(autouse=True)
def _gl_ctx_current(request):
    """moderngl sends calls to the current context: tests that create or release another
    context (in-process renders, the headless editor) leave that one current (EGL keeps a
    context released while current until another is made current), so re-make it."""
    if "gl_ctx" in request.fixturenames:
        request.getfixturevalue("gl_ctx").__enter__()
