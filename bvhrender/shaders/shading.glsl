// The light every style shares, in camera space: a key light, a hemisphere fill (sky above,
// floor bounce below), a small highlight, and haze that makes far parts recede. ``lighting``
// is the part that needs no colour (the body works it out per vertex), ``lit`` puts it on one.
uniform vec3 u_light;        // towards the key light
uniform vec3 u_up_cam;       // world up
uniform vec3 u_bg;
uniform vec2 u_fog;          // distance where depth haze starts, and where it is full

// (how much light, highlight, haze) at point p with unit normal n, seen along unit ray rd
vec3 lighting(vec3 n, vec3 rd, vec3 p) {
    float diffuse = max(dot(n, u_light), 0.0);
    float hemi = 0.5 + 0.5 * dot(n, u_up_cam);
    vec3 h = normalize(u_light - rd);
    float spec = pow(max(dot(n, h), 0.0), 40.0);
    return vec3(0.22 + 0.18 * hemi + 0.68 * diffuse, 0.12 * spec, smoothstep(u_fog.x, u_fog.y, -p.z) * 0.35);
}

vec3 lit(vec3 base, vec3 light) {
    return mix(base * light.x + light.y, u_bg, light.z);
}

vec3 shade(vec3 base, vec3 n, vec3 rd, vec3 p) {
    return lit(base, lighting(n, rd, p));
}
