#version 330
// Copy the cached background back over a rectangle; depth is reset by
// the far-plane triangle drawn with an always-passing depth test.
uniform sampler2D u_background;
out vec4 f_color;

void main() {
    f_color = texelFetch(u_background, ivec2(gl_FragCoord.xy), 0);
}
