// Analytic anti-aliasing of a mesh's outline, shared by the mesh programs
// (a fragment pasted in by the loader's include directive, not a program of its own).
//
// Every triangle carries a bit mask, as the float attribute of its vertices: bit i is
// set when edge i (corner i to corner i+1) lies on the mesh's outline, bit 3+i / 6+i
// when that edge starts / ends at a reflex outline corner (see outline_edges in
// app/render/geometry.py).
// The geometry stage emits the triangle unchanged (shared edges stay watertight) plus,
// outside each outline edge, a fringe quad one pixel wide; it gives the fragment stage
// the outline edges' line equations in pixels. A fragment's coverage is the product,
// over those edges, of clamp(0.5 - its distance outside the edge, 0, 1): a box-filtered
// edge with 256 levels and no multisampling. Beyond the end of an edge at a reflex
// corner the shape goes on, so there the edge cuts without fading (the neighbouring
// triangle covers the other side).
//
// A program sets its own interpolated outputs for a point with barycentric coordinates
// b (in its triangle) by defining EDGE_AA_VARYINGS(b) before the include, and calls
// edge_aa_main(mask) from its geometry main().

#if defined(GEOMETRY_SHADER)

layout(triangles) in;
layout(triangle_strip, max_vertices = 15) out;

uniform vec2 u_viewport;        // framebuffer size in pixels

out vec2 gs_px;                 // fragment position in pixels
flat out vec3 gs_edge0;         // (n.x, n.y, c): distance outside = dot(n, p) - c
flat out vec3 gs_edge1;
flat out vec3 gs_edge2;
flat out vec4 gs_span0;         // (a.x, a.y, ab / |ab|^2): parameter along the edge
flat out vec4 gs_span1;
flat out vec4 gs_span2;
flat out vec3 gs_reflex_start;  // per edge: 1 when it starts at a reflex corner
flat out vec3 gs_reflex_end;

#ifndef EDGE_AA_VARYINGS
#define EDGE_AA_VARYINGS(b)
#endif

const float EDGE_AA_PUSH = 1.0;     // pixels: every partly covered pixel centre is inside
const float EDGE_AA_MITER = 4.0;    // longest corner shift, for needle-thin triangles
const vec3 EDGE_AA_NONE = vec3(0.0, 0.0, 1e6);

vec3 edge_aa_line[3];
vec4 edge_aa_span[3];
vec3 edge_aa_reflex_start;
vec3 edge_aa_reflex_end;

vec2 edge_aa_pixels(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * u_viewport;
}

void edge_aa_vertex(vec4 clip, vec2 px, vec3 b) {
    // Outputs are undefined after EmitVertex: write all of them for every vertex.
    gs_px = px;
    gs_edge0 = edge_aa_line[0];
    gs_edge1 = edge_aa_line[1];
    gs_edge2 = edge_aa_line[2];
    gs_span0 = edge_aa_span[0];
    gs_span1 = edge_aa_span[1];
    gs_span2 = edge_aa_span[2];
    gs_reflex_start = edge_aa_reflex_start;
    gs_reflex_end = edge_aa_reflex_end;
    EDGE_AA_VARYINGS(b);
    gl_Position = clip;
    EmitVertex();
}

vec4 edge_aa_clip(vec2 px) {
    return vec4(px / u_viewport * 2.0 - 1.0, 0.0, 1.0);
}

void edge_aa_main(float mask) {
    vec2 p[3] = vec2[3](edge_aa_pixels(gl_in[0].gl_Position),
                        edge_aa_pixels(gl_in[1].gl_Position),
                        edge_aa_pixels(gl_in[2].gl_Position));
    vec2 e1 = p[1] - p[0];
    vec2 e2 = p[2] - p[0];
    float area = e1.x * e2.y - e2.x * e1.y;   // twice the signed area, + when CCW
    if (abs(area) < 1e-8) {
        return;
    }
    float orient = area > 0.0 ? 1.0 : -1.0;
    int bits = int(mask + 0.5);
    vec2 normal[3];
    float push[3];
    for (int i = 0; i < 3; ++i) {
        vec2 d = p[(i + 1) % 3] - p[i];
        normal[i] = orient * vec2(d.y, -d.x) / max(length(d), 1e-8);   // outward
        bool outline = ((bits >> i) & 1) != 0;
        push[i] = outline ? EDGE_AA_PUSH : 0.0;
        edge_aa_line[i] = outline ? vec3(normal[i], dot(normal[i], p[i])) : EDGE_AA_NONE;
        edge_aa_span[i] = vec4(p[i], d / max(dot(d, d), 1e-8));
        edge_aa_reflex_start[i] = float((bits >> (3 + i)) & 1);
        edge_aa_reflex_end[i] = float((bits >> (6 + i)) & 1);
    }
    const vec3 corner_bary[3] = vec3[3](vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0),
                                        vec3(0.0, 0.0, 1.0));
    // The triangle itself, from the untouched input positions: watertight with its
    // neighbours.
    for (int k = 0; k < 3; ++k) {
        edge_aa_vertex(gl_in[k].gl_Position, p[k], corner_bary[k]);
    }
    EndPrimitive();
    if ((bits & 7) == 0) {
        return;
    }
    // Each corner pushed so that both its edges move out by their push (an interior
    // edge by 0: the corner slides along it).
    vec2 pushed[3];
    vec3 pushed_bary[3];
    for (int k = 0; k < 3; ++k) {
        vec2 na = normal[(k + 2) % 3];   // the edge ending at corner k
        vec2 nb = normal[k];             // the edge starting at it
        float pa = push[(k + 2) % 3];
        float pb = push[k];
        float det = na.x * nb.y - na.y * nb.x;
        vec2 shift = abs(det) > 1e-4
            ? vec2(pa * nb.y - pb * na.y, na.x * pb - nb.x * pa) / det
            : na * pa + nb * pb;
        float len = length(shift);
        if (len > EDGE_AA_MITER) {
            shift *= EDGE_AA_MITER / len;
        }
        pushed[k] = p[k] + shift;
        vec2 q = pushed[k] - p[0];
        float b1 = (q.x * e2.y - e2.x * q.y) / area;
        float b2 = (e1.x * q.y - q.x * e1.y) / area;
        pushed_bary[k] = vec3(1.0 - b1 - b2, b1, b2);
    }
    // A fringe quad outside every outline edge.
    for (int i = 0; i < 3; ++i) {
        if (push[i] == 0.0) {
            continue;
        }
        int j = (i + 1) % 3;
        edge_aa_vertex(gl_in[i].gl_Position, p[i], corner_bary[i]);
        edge_aa_vertex(edge_aa_clip(pushed[i]), pushed[i], pushed_bary[i]);
        edge_aa_vertex(gl_in[j].gl_Position, p[j], corner_bary[j]);
        edge_aa_vertex(edge_aa_clip(pushed[j]), pushed[j], pushed_bary[j]);
        EndPrimitive();
    }
}

#elif defined(FRAGMENT_SHADER)

in vec2 gs_px;
flat in vec3 gs_edge0;
flat in vec3 gs_edge1;
flat in vec3 gs_edge2;
flat in vec4 gs_span0;
flat in vec4 gs_span1;
flat in vec4 gs_span2;
flat in vec3 gs_reflex_start;
flat in vec3 gs_reflex_end;

float edge_aa_factor(vec3 line, vec4 span, float reflex_start, float reflex_end) {
    float outside = dot(line, vec3(gs_px, -1.0));
    float t = dot(gs_px - span.xy, span.zw);
    if ((t < 0.0 && reflex_start > 0.5) || (t > 1.0 && reflex_end > 0.5)) {
        return outside > 0.0 ? 0.0 : 1.0;
    }
    return clamp(0.5 - outside, 0.0, 1.0);
}

// Fraction of this pixel inside the triangle's outline edges.
float edge_aa_coverage() {
    return edge_aa_factor(gs_edge0, gs_span0, gs_reflex_start.x, gs_reflex_end.x)
         * edge_aa_factor(gs_edge1, gs_span1, gs_reflex_start.y, gs_reflex_end.y)
         * edge_aa_factor(gs_edge2, gs_span2, gs_reflex_start.z, gs_reflex_end.z);
}

#endif
