// Instanced markers: keys, control points, tangent handles.
//
// One quad per instance, sized in pixels around a point given in world (or pixel) space.
// The fragment shader evaluates a signed distance in pixels for the shape (0 circle,
// 1 square, 2 diamond), fills it and draws an outline band inside its border, with a
// one pixel smooth edge. A fill colour with alpha 0 gives a hollow marker (ring).
// Selected instances use the selection colour. Output is premultiplied alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;
uniform vec2 u_viewport;

in vec2 in_corner;          // per vertex: quad corner in [-1, 1]^2
in vec2 in_center;          // per instance: marker position
in float in_size;           // per instance: diameter in pixels
in float in_shape;          // per instance: 0 circle, 1 square, 2 diamond
in vec4 in_color;           // per instance: straight RGBA fill
in float in_selected;       // per instance: 0 or 1

out vec2 v_offset;          // pixels from the marker centre
flat out float v_radius;
flat out float v_shape;
flat out float v_selected;
flat out vec4 v_color;

void main() {
    vec2 center = (u_view * vec3(in_center, 1.0)).xy;
    float radius = 0.5 * in_size;
    // A diamond reaches further along the axes than a circle of the same size.
    float extent = radius * 1.3 + 1.5;
    v_offset = in_corner * extent;
    v_radius = radius;
    v_shape = in_shape;
    v_selected = in_selected;
    v_color = in_color;
    gl_Position = vec4(center + v_offset * 2.0 / u_viewport, 0.0, 1.0);
}

#elif defined(FRAGMENT_SHADER)

uniform vec4 u_outline_color;   // straight RGBA
uniform vec4 u_selected_color;  // straight RGBA fill of selected markers
uniform float u_outline_width;  // pixels

in vec2 v_offset;
flat in float v_radius;
flat in float v_shape;
flat in float v_selected;
flat in vec4 v_color;

out vec4 frag_color;

float shape_distance(vec2 p, float r) {
    if (v_shape < 0.5) {
        return length(p) - r;
    }
    if (v_shape < 1.5) {
        vec2 q = abs(p) - vec2(r * 0.85);
        return length(max(q, 0.0)) + min(max(q.x, q.y), 0.0);
    }
    // Diamond: the square rotated by 45 degrees, a little larger so it reads as big.
    return (abs(p.x) + abs(p.y) - r * 1.25) * 0.70710678;
}

void main() {
    float d = shape_distance(v_offset, v_radius);
    float total = clamp(0.5 - d, 0.0, 1.0);
    if (total <= 0.0) {
        discard;
    }
    float inside = clamp(0.5 - (d + u_outline_width), 0.0, 1.0);
    vec4 fill = v_selected > 0.5 ? u_selected_color : v_color;
    // Mix premultiplied colours: a hollow marker (fill alpha 0) keeps only its outline band.
    vec4 outline = vec4(u_outline_color.rgb * u_outline_color.a, u_outline_color.a);
    vec4 body = vec4(fill.rgb * fill.a, fill.a);
    frag_color = mix(outline, body, inside) * total;
}

#endif
