"""Load the GLSL programs of ``shaders/`` by name.

Each ``shaders/NAME.glsl`` holds every stage of one program, selected by
``#if defined(VERTEX_SHADER) ... #elif defined(GEOMETRY_SHADER) ... #elif
defined(FRAGMENT_SHADER) ... #endif``. A stage is compiled from::

    #version 330
    #define VERTEX_SHADER          (or GEOMETRY_SHADER / FRAGMENT_SHADER)
    #define NAME VALUE             (caller's defines)
    #line 1
    <the file>

so the driver's line numbers are the file's. Compile and link errors are raised as
:class:`ShaderError` with ``shaders/NAME.glsl:LINE: message`` lines.

Usage::

    prog = load_program(ctx, "lines")
    skin = load_program(ctx, "mesh_skinned", defines={"TEXTURED": 1})
    capture = load_program(ctx, "mesh_skinned", varyings=("v_world",))  # vertex stage only

Programs are cached per context (the same object is returned for the same name,
defines and varyings), file text once per process.
"""

from __future__ import annotations

import functools
import importlib.resources
import re
import weakref
from collections.abc import Iterable, Mapping

GLSL_VERSION = "#version 330"

_STAGES = (
    ("vertex_shader", "VERTEX_SHADER"),
    ("geometry_shader", "GEOMETRY_SHADER"),
    ("fragment_shader", "FRAGMENT_SHADER"),
)

# Driver messages: Mesa "0:42(7): error: ...", NVIDIA "0(42) : error ...",
# AMD/Intel "ERROR: 0:42: ...".
_LOCATION = re.compile(r"^(?:ERROR:\s*|WARNING:\s*)?\d+[:(](\d+)\)?(?:\(\d+\))?\s*:?\s*(.*)$")

_programs: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class ShaderError(RuntimeError):
    """A GLSL program failed to compile or link; the message names file and line."""


def program_names() -> list[str]:
    """Names of every program shipped in ``shaders/`` (file stems, sorted)."""
    root = importlib.resources.files("shaders")
    return sorted(p.name[: -len(".glsl")] for p in root.iterdir() if p.name.endswith(".glsl"))


@functools.cache
def read_source(name: str) -> str:
    """Text of ``shaders/NAME.glsl`` (cached for the process)."""
    resource = importlib.resources.files("shaders").joinpath(f"{name}.glsl")
    if not resource.is_file():
        raise ShaderError(f"shaders/{name}.glsl: no such shader program")
    return resource.read_text(encoding="utf-8")


def load_program(
    ctx,
    name: str,
    defines: Mapping[str, object] | None = None,
    varyings: Iterable[str] = (),
):
    """Compile (or fetch from this context's cache) the program ``shaders/NAME.glsl``.

    Parameters
    ----------
    ctx : moderngl.Context
    name : str
        File stem in ``shaders/``.
    defines : mapping, optional
        Extra ``#define NAME VALUE`` lines for every stage.
    varyings : iterable of str, optional
        Capture these vertex outputs by transform feedback; only the vertex stage is
        compiled then.

    Returns
    -------
    moderngl.Program

    Raises
    ------
    ShaderError
        On a missing file or a compile/link error, with ``shaders/NAME.glsl:LINE:``.
    """
    key = (name, tuple(sorted((str(k), str(v)) for k, v in (defines or {}).items())),
           tuple(varyings))
    per_context = _programs.setdefault(ctx, {})
    program = per_context.get(key)
    if program is None:
        program = program_from_source(
            ctx, read_source(name), f"shaders/{name}.glsl", dict(key[1]), key[2]
        )
        per_context[key] = program
    return program


def program_from_source(
    ctx,
    source: str,
    path: str,
    defines: Mapping[str, object] | None = None,
    varyings: Iterable[str] = (),
):
    """Compile a program from one multi-stage source; errors are reported against ``path``."""
    varyings = tuple(varyings)
    header_defines = "".join(f"#define {k} {v}\n" for k, v in (defines or {}).items())
    stages = {}
    for keyword, macro in _STAGES:
        if f"defined({macro})" not in source:
            continue
        if varyings and keyword != "vertex_shader":
            continue
        stages[keyword] = f"{GLSL_VERSION}\n#define {macro}\n{header_defines}#line 1\n{source}"
    if "vertex_shader" not in stages:
        raise ShaderError(f"{path}: no VERTEX_SHADER section")
    try:
        return ctx.program(**stages, varyings=varyings) if varyings else ctx.program(**stages)
    except Exception as exc:  # moderngl.Error: compile and link failures
        raise ShaderError(_map_error(str(exc), path)) from None


def _map_error(message: str, path: str) -> str:
    """Rewrite a driver log into ``path:LINE: [stage] message`` lines."""
    stage = ""
    lines = []
    for raw in message.splitlines():
        text = raw.strip()
        if not text or set(text) == {"="}:
            continue
        if text == "Program":  # heading of a link log
            continue
        if text in {"vertex_shader", "geometry_shader", "fragment_shader"}:
            stage = text.replace("_shader", "")
            continue
        if text.startswith("GLSL Compiler failed") or text.startswith("GLSL Linker failed"):
            continue
        match = _LOCATION.match(text)
        if match:
            lines.append(f"{path}:{match.group(1)}: [{stage}] {match.group(2)}")
        else:
            lines.append(f"{path}: [{stage or 'link'}] {text}")
    return "\n".join(lines) if lines else f"{path}: {message.strip()}"


def set_uniforms(program, **values) -> None:
    """Set uniforms that exist in ``program`` (the linker drops unused ones)."""
    for name, value in values.items():
        member = program.get(name, None)
        if member is None:
            continue
        if isinstance(value, bytes):
            member.write(value)
        else:
            member.value = value
