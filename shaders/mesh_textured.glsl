// Textured 2-D mesh. UV (0, 0) is the bottom-left of the image (the image is uploaded
// bottom row first), so a UV equal to the normalized vertex position shows it upright.
// The texture is the colour, stored premultiplied (clean filtered edges); u_color.a
// carries the opacity. The onion-skin tint is a
// mode: u_tint.a > 0 mixes towards u_tint.rgb. Output is premultiplied alpha.

#if defined(VERTEX_SHADER)

uniform mat3 u_view;
uniform mat3 u_model;

in vec2 in_pos;
in vec2 in_uv;

out vec2 v_uv;

void main() {
    vec3 world = u_model * vec3(in_pos, 1.0);
    gl_Position = vec4((u_view * world).xy, 0.0, 1.0);
    v_uv = in_uv;
}

#elif defined(FRAGMENT_SHADER)

uniform sampler2D u_texture;    // premultiplied RGBA
uniform vec4 u_color;
uniform vec4 u_tint;

in vec2 v_uv;

out vec4 frag_color;

void main() {
    vec4 texel = texture(u_texture, v_uv);
    vec3 rgb = mix(texel.rgb, u_tint.rgb * texel.a, u_tint.a);
    frag_color = vec4(rgb, texel.a) * u_color.a;
}

#endif
