// World-aligned grid and axes as one full-screen pass (no vertex buffer: a single
// triangle from gl_VertexID). Minor and major lines are one pixel wide with a smooth
// edge; minor lines fade out as they get dense. Output is premultiplied alpha.

#if defined(VERTEX_SHADER)

out vec2 v_ndc;

void main() {
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    v_ndc = p;
    gl_Position = vec4(p, 0.0, 1.0);
}

#elif defined(FRAGMENT_SHADER)

uniform mat3 u_ndc_to_world;
uniform float u_pixels_per_unit;
uniform float u_minor;          // world units between minor lines
uniform float u_major;          // world units between major lines
uniform vec4 u_minor_color;     // straight RGBA
uniform vec4 u_major_color;
uniform vec4 u_x_axis_color;    // the line y = 0
uniform vec4 u_y_axis_color;    // the line x = 0

in vec2 v_ndc;

out vec4 frag_color;

// Coverage of the nearest line of a family spaced `spacing` apart, one pixel wide.
float line_coverage(vec2 world, float spacing, float width) {
    vec2 cell = abs(fract(world / spacing + 0.5) - 0.5) * spacing * u_pixels_per_unit;
    float d = min(cell.x, cell.y);
    return clamp(0.5 * width + 0.5 - d, 0.0, 1.0);
}

vec4 over(vec4 top, vec4 bottom) {
    // Both premultiplied.
    return top + bottom * (1.0 - top.a);
}

void main() {
    vec2 world = (u_ndc_to_world * vec3(v_ndc, 1.0)).xy;
    float minor_px = u_minor * u_pixels_per_unit;
    float minor_fade = clamp((minor_px - 4.0) / 12.0, 0.0, 1.0);
    vec4 result = vec4(0.0);
    float a = line_coverage(world, u_minor, 1.0) * u_minor_color.a * minor_fade;
    result = over(vec4(u_minor_color.rgb * a, a), result);
    a = line_coverage(world, u_major, 1.0) * u_major_color.a;
    result = over(vec4(u_major_color.rgb * a, a), result);
    vec2 axis_px = abs(world) * u_pixels_per_unit;
    a = clamp(1.5 - axis_px.y, 0.0, 1.0) * u_x_axis_color.a;
    result = over(vec4(u_x_axis_color.rgb * a, a), result);
    a = clamp(1.5 - axis_px.x, 0.0, 1.0) * u_y_axis_color.a;
    result = over(vec4(u_y_axis_color.rgb * a, a), result);
    if (result.a <= 0.0) {
        discard;
    }
    frag_color = result;
}

#endif
