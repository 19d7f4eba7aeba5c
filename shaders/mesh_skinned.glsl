// Skinned 2-D mesh: linear blend skinning in the vertex shader.
//
// Rest vertices are in the armature's local space; each vertex names 4 bones and 4
// weights (summing to 1). Bone i's skin matrix (world * inverse bind, a 2-D affine map)
// is stored as two rows, u_bones[2i] = (a, b, tx, 0) and u_bones[2i+1] = (c, d, ty, 0),
// in the std140 uniform block `Bones`, rewritten once per frame. v_world is the deformed
// world position (also captured by transform feedback to check against the numpy
// reference). Define TEXTURED for a textured skin. The outline is anti-aliased
// analytically (see _edge_aa.glsl); u_tint is the onion-skin mode.

#ifndef MAX_BONES
#define MAX_BONES 256
#endif

#if defined(VERTEX_SHADER)

layout(std140) uniform Bones {
    vec4 u_bones[2 * MAX_BONES];
};

uniform mat3 u_view;

in vec2 in_pos;
in vec4 in_joints;          // bone indices (stored as floats, exact for < 2^24)
in vec4 in_weights;
in float in_edges;
#ifdef TEXTURED
in vec2 in_uv;
out vec2 vs_uv;
#endif

out vec2 v_world;
out float vs_edges;

void main() {
    vec3 rest = vec3(in_pos, 1.0);
    vec2 world = vec2(0.0);
    for (int i = 0; i < 4; ++i) {
        int bone = int(in_joints[i] + 0.5);
        vec4 row0 = u_bones[2 * bone];
        vec4 row1 = u_bones[2 * bone + 1];
        world += in_weights[i] * vec2(dot(row0.xyz, rest), dot(row1.xyz, rest));
    }
    v_world = world;
    vs_edges = in_edges;
#ifdef TEXTURED
    vs_uv = in_uv;
#endif
    gl_Position = vec4((u_view * vec3(world, 1.0)).xy, 0.0, 1.0);
}

#elif defined(GEOMETRY_SHADER)

in float vs_edges[];
#ifdef TEXTURED
in vec2 vs_uv[];
out vec2 v_uv;
#define EDGE_AA_VARYINGS(b) v_uv = b.x * vs_uv[0] + b.y * vs_uv[1] + b.z * vs_uv[2]
#endif

#include "_edge_aa.glsl"

void main() {
    edge_aa_main(vs_edges[0]);
}

#elif defined(FRAGMENT_SHADER)

uniform vec4 u_color;       // straight RGB, alpha = opacity
uniform vec4 u_tint;
#ifdef TEXTURED
uniform sampler2D u_texture;    // premultiplied RGBA, multiplied by u_color.rgb
in vec2 v_uv;
#endif

out vec4 frag_color;

#include "_edge_aa.glsl"

void main() {
    float coverage = edge_aa_coverage();
#ifdef TEXTURED
    vec4 texel = texture(u_texture, v_uv) * vec4(u_color.rgb, 1.0);
    vec3 rgb = mix(texel.rgb, u_tint.rgb * texel.a, u_tint.a);
    frag_color = vec4(rgb, texel.a) * (u_color.a * coverage);
#else
    float alpha = u_color.a * coverage;
    vec3 rgb = mix(u_color.rgb, u_tint.rgb, u_tint.a);
    frag_color = vec4(rgb * alpha, alpha);
#endif
}

#endif
