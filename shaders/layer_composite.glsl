// A cached overlay layer laid over the frame: one full-screen triangle that copies the
// layer's texels one to one (texelFetch: no filtering, so the pixels are the layer's
// own). The layer holds premultiplied alpha; the caller's blend lays it "over".

#if defined(VERTEX_SHADER)

void main() {
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}

#elif defined(FRAGMENT_SHADER)

uniform sampler2D u_layer;

out vec4 frag_color;

void main() {
    frag_color = texelFetch(u_layer, ivec2(gl_FragCoord.xy), 0);
}

#endif
