"""Headless OpenGL contexts (EGL: no window, no X server)."""

from __future__ import annotations


class GLUnavailable(RuntimeError):
    """No OpenGL 3.3 context could be created; the message says why and what to install."""


def create_headless_context(require: int = 330):
    """Create a standalone OpenGL context on EGL (Mesa's llvmpipe works without a GPU).

    Parameters
    ----------
    require : int
        Minimum OpenGL version code (330 = 3.3 core, what every shader here needs).

    Returns
    -------
    moderngl.Context

    Raises
    ------
    GLUnavailable
        When moderngl or EGL is missing or no context of that version can be made.
    """
    try:
        import moderngl
    except ImportError as exc:
        raise GLUnavailable(f"moderngl is not installed ({exc})") from None
    try:
        return moderngl.create_standalone_context(require=require, backend="egl")
    except Exception as exc:
        raise GLUnavailable(
            "cannot create a headless OpenGL 3.3 context on EGL "
            f"({str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__}); "
            "install Mesa's EGL and GL drivers (e.g. libegl1 libgl1-mesa-dri) or run on a "
            "machine with a GPU driver"
        ) from None



def make_current(ctx) -> None:
    """Make ``ctx`` the current GL context of this thread.

    moderngl sends every call (object creation included) to whichever context is
    current, and creating or releasing another context (a headless export, a test)
    changes that: whoever owns several contexts calls this before using one.

    Releasing a context does not make it stop being current: EGL only marks a current
    context for deletion and keeps it current until another is made current. Until
    then, calls meant for any other context go to the dead one, silently: its objects
    there (and programs that :func:`app.gl.shaders.load_program` caches for the other
    context) are names in the wrong context, which draw nothing once that context is
    current again. Hence :func:`app.render.frames.render_frames` calls this first.

    (moderngl's ``with ctx:`` does not reliably restore the previous EGL context on
    exit, so the context simply stays current.)
    """
    ctx.__enter__()
