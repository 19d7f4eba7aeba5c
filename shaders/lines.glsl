// Thick anti-aliased polylines with round joins and caps.
//
// Input is GL_LINE_STRIP (many strips in one draw, separated by primitive restart).
// The geometry shader turns every segment into a screen-space quad padded by half the
// width plus one pixel; the fragment shader measures the distance to the segment, so
// the ends of consecutive segments overlap as discs: round joins and round caps for free.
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

layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

uniform vec2 u_viewport;    // framebuffer size in pixels
uniform float u_width;      // line width in pixels

in vec4 vs_color[];

out vec2 gs_px;             // this fragment's position in pixels
flat out vec2 gs_a;         // segment ends in pixels
flat out vec2 gs_b;
flat out vec4 gs_color_a;
flat out vec4 gs_color_b;

vec2 to_pixels(vec4 clip) {
    return (clip.xy * 0.5 + 0.5) * u_viewport;
}

void emit(vec2 px) {
    gs_px = px;
    gs_a = to_pixels(gl_in[0].gl_Position);
    gs_b = to_pixels(gl_in[1].gl_Position);
    gs_color_a = vs_color[0];
    gs_color_b = vs_color[1];
    gl_Position = vec4(px / u_viewport * 2.0 - 1.0, 0.0, 1.0);
    EmitVertex();
}

void main() {
    vec2 a = to_pixels(gl_in[0].gl_Position);
    vec2 b = to_pixels(gl_in[1].gl_Position);
    vec2 d = b - a;
    float len = length(d);
    // A zero-length segment still draws a dot (a round cap), oriented arbitrarily.
    vec2 t = len > 1e-4 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-t.y, t.x);
    float r = 0.5 * u_width + 1.0;   // half width plus the smooth edge
    emit(a - t * r - n * r);
    emit(a - t * r + n * r);
    emit(b + t * r - n * r);
    emit(b + t * r + n * r);
    EndPrimitive();
}

#elif defined(FRAGMENT_SHADER)

uniform float u_width;

in vec2 gs_px;
flat in vec2 gs_a;
flat in vec2 gs_b;
flat in vec4 gs_color_a;
flat in vec4 gs_color_b;

out vec4 frag_color;

void main() {
    vec2 pa = gs_px - gs_a;
    vec2 ba = gs_b - gs_a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-8), 0.0, 1.0);
    float dist = length(pa - ba * h);
    // One pixel wide smooth edge centred on the nominal border.
    float coverage = clamp(0.5 * u_width + 0.5 - dist, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    vec4 color = mix(gs_color_a, gs_color_b, h);
    float alpha = color.a * coverage;
    frag_color = vec4(color.rgb * alpha, alpha);
}

#endif
