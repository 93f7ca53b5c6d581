// The light every style shares, in camera space: a key light, a hemisphere fill (sky above,
// floor bounce below), a small highlight, and haze that makes far parts recede.
uniform vec3 u_light;        // towards the key light
uniform vec3 u_up_cam;       // world up
uniform vec3 u_bg;
uniform vec2 u_fog;          // distance where depth haze starts, and where it is full

vec3 shade(vec3 base, vec3 n, vec3 rd, vec3 p) {
    float diffuse = max(dot(n, u_light), 0.0);
    float hemi = 0.5 + 0.5 * dot(n, u_up_cam);
    vec3 h = normalize(u_light - rd);
    float spec = pow(max(dot(n, h), 0.0), 40.0);
    vec3 col = base * (0.22 + 0.18 * hemi + 0.68 * diffuse) + 0.12 * spec;
    float haze = smoothstep(u_fog.x, u_fog.y, -p.z) * 0.35;
    return mix(col, u_bg, haze);
}
