"""The GLSL programs compile, and errors name the right file and line."""

import moderngl
import pytest

from app.gl import shaders
from app.gl.context import make_current
from app.gl.shaders import ShaderError, load_program, program_from_source, program_names


@pytest.fixture(autouse=True)
def _gl_current(gl_ctx):
    """Other tests create and release contexts; compile on the shared one."""
    make_current(gl_ctx)


EXPECTED_PROGRAMS = {"lines", "markers", "grid", "mesh_flat", "mesh_textured", "mesh_skinned",
                     "layer_composite"}
#: Full-screen passes and the uniform each one must expose.
FULL_SCREEN_UNIFORMS = {"grid": "u_ndc_to_world", "layer_composite": "u_layer"}


def test_every_program_is_shipped():
    assert EXPECTED_PROGRAMS <= set(program_names())


@pytest.mark.parametrize("name", program_names())
def test_program_compiles_and_links(gl_ctx, name):
    program = load_program(gl_ctx, name)
    assert isinstance(program, moderngl.Program)
    # World-space programs take the view matrix; the full-screen passes take what they
    # draw from instead (the grid its camera, the layer compositor its texture).
    expected = FULL_SCREEN_UNIFORMS.get(name, "u_view")
    assert expected in program


def test_variants_compile(gl_ctx):
    textured = load_program(gl_ctx, "mesh_skinned", defines={"TEXTURED": 1})
    assert "in_uv" in textured and "u_texture" in textured
    capture = load_program(gl_ctx, "mesh_skinned", varyings=("v_world",))
    assert "Bones" in capture


def test_lines_program_has_a_geometry_stage(gl_ctx):
    # The thick-line quads come from the geometry shader: its uniforms must be live.
    program = load_program(gl_ctx, "lines")
    assert "u_viewport" in program and "u_width" in program


def test_programs_are_cached_per_context(gl_ctx):
    assert load_program(gl_ctx, "lines") is load_program(gl_ctx, "lines")
    assert load_program(gl_ctx, "mesh_skinned") is not load_program(
        gl_ctx, "mesh_skinned", defines={"TEXTURED": 1}
    )
    other = moderngl.create_standalone_context(backend="egl")
    try:
        assert load_program(other, "lines") is not load_program(gl_ctx, "lines")
        assert load_program(other, "lines").ctx is other
    finally:
        other.release()
        make_current(gl_ctx)


def _with_error_at(source: str, marker: str, bad: str) -> tuple[str, int]:
    """Insert ``bad`` right after the line containing ``marker``; return the new line number."""
    lines = source.splitlines()
    index = next(i for i, line in enumerate(lines) if marker in line)
    lines.insert(index + 1, bad)
    return "\n".join(lines) + "\n", index + 2


@pytest.mark.parametrize(
    "marker, stage",
    [
        ("gl_Position = vec4((u_view * vec3(in_pos, 1.0)).xy, 0.0, 1.0);", "vertex"),
        ("vec2 n = vec2(-t.y, t.x);", "geometry"),
        ("vec4 color = mix(gs_color_a, gs_color_b, here.y);", "fragment"),
    ],
)
def test_compile_error_names_file_and_line(gl_ctx, monkeypatch, marker, stage):
    real = shaders.read_source("lines")
    broken, line = _with_error_at(real, marker, "    float oops = undefined_name;")
    monkeypatch.setattr(shaders, "read_source", lambda name: broken)
    with pytest.raises(ShaderError) as info:
        load_program(gl_ctx, "lines_broken_" + stage)
    message = str(info.value)
    assert f"shaders/lines_broken_{stage}.glsl:{line}:" in message
    assert f"[{stage}]" in message
    assert "undefined_name" in message


def test_error_line_is_right_with_defines(gl_ctx):
    source = "#if defined(VERTEX_SHADER)\nvoid main() {\n    gl_Position = vec4(X);\n}\n#endif\n"
    bad = source.replace("vec4(X)", "vec4(X) +")
    with pytest.raises(ShaderError, match=r"shaders/t\.glsl:3:"):
        program_from_source(gl_ctx, bad, "shaders/t.glsl", defines={"X": 1.0, "Y": 2})
    program_from_source(gl_ctx, source, "shaders/t.glsl", defines={"X": 1.0})


def test_missing_program_and_missing_vertex_stage(gl_ctx):
    with pytest.raises(ShaderError, match="no such shader program"):
        load_program(gl_ctx, "does_not_exist")
    with pytest.raises(ShaderError, match="no VERTEX_SHADER"):
        program_from_source(gl_ctx, "void main() {}", "shaders/empty.glsl")


def test_link_error_is_reported_against_the_file(gl_ctx):
    # Each stage compiles, but they disagree on the type of v_value: a link error.
    source = (
        "#if defined(VERTEX_SHADER)\nout vec2 v_value;\n"
        "void main() { v_value = vec2(1.0); gl_Position = vec4(0.0); }\n"
        "#elif defined(FRAGMENT_SHADER)\nin vec3 v_value;\nout vec4 c;\n"
        "void main() { c = vec4(v_value, 1.0); }\n#endif\n"
    )
    with pytest.raises(ShaderError, match=r"shaders/link\.glsl"):
        program_from_source(gl_ctx, source, "shaders/link.glsl")
