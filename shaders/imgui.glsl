// Dear ImGui's triangles (app/editor/imgui_renderer.py): vertex colour times the
// texture (font atlas or a user image). Define FLAT for solid shapes that lie on the
// atlas's white texel: they need no texture fetch, which on a software rasterizer is
// most of the cost of a pixel. Output is straight (not premultiplied) alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;        // ImGui display coordinates (y down) -> normalized device coordinates

in vec2 in_pos;
in vec4 in_col;
#if !defined(FLAT)
in vec2 in_uv;
out vec2 v_uv;
#endif
out vec4 v_col;

void main() {
#if !defined(FLAT)
    v_uv = in_uv;
#endif
    v_col = in_col;
    gl_Position = vec4((u_view * vec3(in_pos, 1.0)).xy, 0.0, 1.0);
}

#elif defined(FRAGMENT_SHADER)

#if !defined(FLAT)
uniform sampler2D u_texture;
in vec2 v_uv;
#endif
in vec4 v_col;
out vec4 f_color;

void main() {
#if defined(FLAT)
    f_color = v_col;
#else
    f_color = v_col * texture(u_texture, v_uv);
#endif
}

#endif
