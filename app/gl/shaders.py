"""Load the GLSL programs of ``shaders/`` by name.

Each ``shaders/NAME.glsl`` holds every stage of one program, selected by
``#if defined(VERTEX_SHADER) ... #elif defined(GEOMETRY_SHADER) ... #elif
defined(FRAGMENT_SHADER) ... #endif``. A stage is compiled from::

    #version 330
    #define VERTEX_SHADER          (or GEOMETRY_SHADER / FRAGMENT_SHADER)
    #define NAME VALUE             (caller's defines)
    #line 1
    <the file>

so the driver's line numbers are the file's. A line ``#include "_NAME.glsl"`` pastes
a shared fragment of GLSL (files starting with ``_`` are fragments, not programs)
between ``#line 1 K`` and ``#line N 0`` directives, so errors inside it are reported
against the fragment's own file and line. Compile and link errors are raised as
:class:`ShaderError` with ``shaders/NAME.glsl:LINE: message`` lines.

Usage::

    prog = load_program(ctx, "lines")
    skin = load_program(ctx, "mesh_skinned", defines={"TEXTURED": 1})
    capture = load_program(ctx, "mesh_skinned", varyings=("v_world",))  # vertex stage only

Programs are cached per context (the same object is returned for the same name,
defines and varyings), file text once per process. ``ctx`` must be the current
context when a program is first loaded (see :func:`app.gl.context.make_current`):
moderngl compiles in whichever context is current, and a program made in another
one would stay cached for ``ctx`` and draw nothing there.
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

# Driver messages (source string, line): Mesa "0:42(7): error: ...",
# NVIDIA "0(42) : error ...", AMD/Intel "ERROR: 0:42: ...".
_LOCATION = re.compile(
    r"^(?:ERROR:\s*|WARNING:\s*)?(\d+)(?::(\d+)(?:\(\d+\))?|\((\d+)\))\s*:?\s*(.*)$"
)
_INCLUDE = re.compile(r'^\s*#include\s+"(_\w+)\.glsl"\s*$')

_programs: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class ShaderError(RuntimeError):
    """A GLSL program failed to compile or link; the message names file and line."""


def program_names() -> list[str]:
    """Names of every program shipped in ``shaders/`` (file stems, sorted)."""
    root = importlib.resources.files("shaders")
    return sorted(
        p.name[: -len(".glsl")]
        for p in root.iterdir()
        if p.name.endswith(".glsl") and not p.name.startswith("_")
    )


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
    """Compile a program from one multi-stage source; errors are reported against ``path``.

    ``#include "_NAME.glsl"`` lines are resolved from ``shaders/``.
    """
    varyings = tuple(varyings)
    # Stages are those the program's own file has (fragments serve several stages).
    present = [(k, m) for k, m in _STAGES if f"defined({m})" in source]
    source, files = _expand_includes(source, path)
    header_defines = "".join(f"#define {k} {v}\n" for k, v in (defines or {}).items())
    stages = {}
    for keyword, macro in present:
        if varyings and keyword != "vertex_shader":
            continue
        stages[keyword] = f"{GLSL_VERSION}\n#define {macro}\n{header_defines}#line 1\n{source}"
    if "vertex_shader" not in stages:
        raise ShaderError(f"{path}: no VERTEX_SHADER section")
    try:
        return ctx.program(**stages, varyings=varyings) if varyings else ctx.program(**stages)
    except Exception as exc:  # moderngl.Error: compile and link failures
        raise ShaderError(_map_error(str(exc), files)) from None


def _expand_includes(source: str, path: str) -> tuple[str, list[str]]:
    """Paste included fragments; returns the text and the file of each GLSL source number."""
    files = [path]
    out = []
    for number, line in enumerate(source.splitlines(), start=1):
        match = _INCLUDE.match(line)
        if not match:
            out.append(line)
            continue
        name = match.group(1)
        text = read_source(name)
        if any(_INCLUDE.match(inner) for inner in text.splitlines()):
            raise ShaderError(f"shaders/{name}.glsl: nested #include is not supported")
        files.append(f"shaders/{name}.glsl")
        out.append(f"#line 1 {len(files) - 1}")
        out.append(text.rstrip("\n"))
        out.append(f"#line {number + 1} 0")
    return "\n".join(out) + "\n", files


def _map_error(message: str, files: list[str]) -> str:
    """Rewrite a driver log into ``file:LINE: [stage] message`` lines."""
    path = files[0]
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
            source = int(match.group(1))
            where = files[source] if source < len(files) else path
            line = match.group(2) or match.group(3)
            lines.append(f"{where}:{line}: [{stage}] {match.group(4)}")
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
