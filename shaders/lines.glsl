// Thick anti-aliased polylines with round joins and caps.
//
// Input is GL_LINE_STRIP_ADJACENCY (many strips in one draw, separated by primitive
// restart; each strip's end points are repeated as their own neighbours, see
// app/render/lines.py). The geometry shader turns every segment into a screen-space
// quad padded by half the width plus one pixel; the fragment shader measures the
// distance to the segment, so segment ends are discs: round joins and round caps.
// Where two neighbouring segments overlap (around a join), a fragment is kept only
// by the segment nearest to it, so translucent lines are not blended twice there.
// `ctx.line_width > 1` is not portable (core profiles reject it), hence the quads.
// Output is premultiplied alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;        // point space (world or pixels) -> normalized device coordinates

in vec2 in_pos;
in vec4 in_color;           // straight (not premultiplied) RGBA

out vec4 vs_color;

void main() {
    gl_Position = vec4((u_view * vec3(in_pos, 1.0)).xy, 0.0, 1.0);
    vs_color = in_color;
}

#elif defined(GEOMETRY_SHADER)

layout(lines_adjacency) in;
layout(triangle_strip, max_vertices = 4) out;

uniform vec2 u_viewport;    // framebuffer size in pixels
uniform float u_width;      // line width in pixels

in vec4 vs_color[];

out vec2 gs_px;             // this fragment's position in pixels
flat out vec2 gs_prev;      // previous point, segment ends, next point, in pixels
flat out vec2 gs_a;
flat out vec2 gs_b;
flat out vec2 gs_next;
flat out vec2 gs_neighbours;  // (has previous segment, has next segment) as 0 or 1
flat out vec4 gs_color_a;
flat out vec4 gs_color_b;

vec2 to_pixels(vec4 clip) {
    return (clip.xy * 0.5 + 0.5) * u_viewport;
}

void main() {
    vec2 prev = to_pixels(gl_in[0].gl_Position);
    vec2 a = to_pixels(gl_in[1].gl_Position);
    vec2 b = to_pixels(gl_in[2].gl_Position);
    vec2 next = to_pixels(gl_in[3].gl_Position);
    vec2 d = b - a;
    float len = length(d);
    // A zero-length segment still draws a dot (a round cap), oriented arbitrarily.
    vec2 t = len > 1e-4 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-t.y, t.x);
    float r = 0.5 * u_width + 1.0;   // half width plus the smooth edge
    vec2 corners[4] = vec2[4](a - t * r - n * r, a - t * r + n * r,
                              b + t * r - n * r, b + t * r + n * r);
    // A strip's first and last points are their own neighbours: no segment there.
    vec2 neighbours = vec2(gl_in[0].gl_Position.xy != gl_in[1].gl_Position.xy ? 1.0 : 0.0,
                           gl_in[3].gl_Position.xy != gl_in[2].gl_Position.xy ? 1.0 : 0.0);
    for (int i = 0; i < 4; ++i) {
        gs_px = corners[i];
        gs_prev = prev;
        gs_a = a;
        gs_b = b;
        gs_next = next;
        gs_neighbours = neighbours;
        gs_color_a = vs_color[1];
        gs_color_b = vs_color[2];
        gl_Position = vec4(corners[i] / u_viewport * 2.0 - 1.0, 0.0, 1.0);
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined(FRAGMENT_SHADER)

uniform float u_width;

in vec2 gs_px;
flat in vec2 gs_prev;
flat in vec2 gs_a;
flat in vec2 gs_b;
flat in vec2 gs_next;
flat in vec2 gs_neighbours;
flat in vec4 gs_color_a;
flat in vec4 gs_color_b;

out vec4 frag_color;

// Distance from p to the segment ab, and the parameter of the closest point.
vec2 segment_distance(vec2 p, vec2 a, vec2 b) {
    vec2 pa = p - a;
    vec2 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-8), 0.0, 1.0);
    return vec2(length(pa - ba * h), h);
}

void main() {
    vec2 here = segment_distance(gs_px, gs_a, gs_b);
    float dist = here.x;
    // Ownership around joins: the previous segment wins ties, the next one must be
    // strictly nearer; the union of the capsules is then drawn exactly once.
    if (gs_neighbours.x > 0.5 && segment_distance(gs_px, gs_prev, gs_a).x <= dist) {
        discard;
    }
    if (gs_neighbours.y > 0.5 && segment_distance(gs_px, gs_b, gs_next).x < dist) {
        discard;
    }
    // One pixel wide smooth edge centred on the nominal border.
    float coverage = clamp(0.5 * u_width + 0.5 - dist, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    vec4 color = mix(gs_color_a, gs_color_b, here.y);
    float alpha = color.a * coverage;
    frag_color = vec4(color.rgb * alpha, alpha);
}

#endif
