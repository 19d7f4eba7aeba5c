// Textured 2-D mesh. UV (0, 0) is the bottom-left of the image (the image is uploaded
// bottom row first), so a UV equal to the normalized vertex position shows it upright.
// The texture, stored premultiplied (clean filtered edges), is multiplied by the
// object's colour (u_color.rgb); u_color.a carries the opacity. The outline is anti-aliased analytically (see _edge_aa.glsl).
// The onion-skin tint is a mode: u_tint.a > 0 mixes towards u_tint.rgb. Output is
// premultiplied alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;
uniform mat3 u_model;

in vec2 in_pos;
in vec2 in_uv;
in float in_edges;

out vec2 vs_uv;
out float vs_edges;

void main() {
    vec3 world = u_model * vec3(in_pos, 1.0);
    gl_Position = vec4((u_view * world).xy, 0.0, 1.0);
    vs_uv = in_uv;
    vs_edges = in_edges;
}

#elif defined(GEOMETRY_SHADER)

in vec2 vs_uv[];
in float vs_edges[];

out vec2 v_uv;

// Fringe corners extrapolate the texture coordinates, so the image is not skewed.
#define EDGE_AA_VARYINGS(b) v_uv = b.x * vs_uv[0] + b.y * vs_uv[1] + b.z * vs_uv[2]
#include "_edge_aa.glsl"

void main() {
    edge_aa_main(vs_edges[0]);
}

#elif defined(FRAGMENT_SHADER)

uniform sampler2D u_texture;    // premultiplied RGBA
uniform vec4 u_color;
uniform vec4 u_tint;

in vec2 v_uv;

out vec4 frag_color;

#include "_edge_aa.glsl"

void main() {
    vec4 texel = texture(u_texture, v_uv) * vec4(u_color.rgb, 1.0);
    vec3 rgb = mix(texel.rgb, u_tint.rgb * texel.a, u_tint.a);
    frag_color = vec4(rgb, texel.a) * (u_color.a * edge_aa_coverage());
}

#endif
