// The light every style shares, in camera space: a key light (LIGHT, compiled in), a
// hemisphere fill (sky above, floor bounce below), a small highlight, and haze that makes far
// parts recede. ``lighting`` is the part that needs no colour (the body works it out per
// vertex), ``lit`` puts it on one. What changes with the camera comes as arguments: a
// fragment shader has it as flat inputs from its vertex shader (on a CPU rasteriser every use
// of a uniform costs every pixel, a flat input next to nothing).

// (how much light, highlight, haze) at point p with unit normal n, seen along unit ray rd;
// up: world up in camera space; fog: the distances where depth haze starts and is full
vec3 lighting(vec3 n, vec3 rd, vec3 p, vec3 up, vec2 fog) {
    float diffuse = max(dot(n, LIGHT), 0.0);
    float hemi = 0.5 + 0.5 * dot(n, up);
    vec3 h = normalize(LIGHT - rd);
    float s = max(dot(n, h), 0.0), s2 = s * s, s8 = s2 * s2 * s2 * s2;
    float spec = s8 * s8 * s8 * s8 * s8;     // s^40 by products: pow costs a log and an exp
    return vec3(0.22 + 0.18 * hemi + 0.68 * diffuse, 0.12 * spec, smoothstep(fog.x, fog.y, -p.z) * 0.35);
}

// ``light`` (from lighting) on the colour ``base``, hazed towards the background ``bg``
vec3 lit(vec3 base, vec3 light, vec3 bg) {
    return mix(base * light.x + light.y, bg, light.z);
}
