// Flat-coloured 2-D geometry (circles, rectangles, polygons, untextured meshes).
//
// Vertices are in the object's local space; u_model is its 3x3 world matrix, so a frame
// only changes uniforms. The outline is anti-aliased analytically (see _edge_aa.glsl).
// The onion-skin tint is a mode of this program: u_tint.a > 0 mixes the colour towards
// u_tint.rgb. Output is premultiplied alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;        // world -> normalized device coordinates
uniform mat3 u_model;       // local -> world

in vec2 in_pos;
in float in_edges;          // outline mask of this vertex's triangle

out float vs_edges;

void main() {
    vec3 world = u_model * vec3(in_pos, 1.0);
    gl_Position = vec4((u_view * world).xy, 0.0, 1.0);
    vs_edges = in_edges;
}

#elif defined(GEOMETRY_SHADER)

in float vs_edges[];

#include "_edge_aa.glsl"

void main() {
    edge_aa_main(vs_edges[0]);
}

#elif defined(FRAGMENT_SHADER)

uniform vec4 u_color;       // straight RGB, alpha = opacity
uniform vec4 u_tint;        // onion skin: RGB tint, alpha = amount (0 = none)

out vec4 frag_color;

#include "_edge_aa.glsl"

void main() {
    float alpha = u_color.a * edge_aa_coverage();
    vec3 rgb = mix(u_color.rgb, u_tint.rgb, u_tint.a);
    frag_color = vec4(rgb * alpha, alpha);
}

#endif
