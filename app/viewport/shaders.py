"""GLSL sources of the viewport (OpenGL 3.3 core): skeleton, floor grid and decals, root trail."""

# Skeleton: one program for bones (capsules, a != b) and joints (spheres, a == b). The rotation
# taking the mesh's +Z onto a→b is built here per vertex: a dozen flops on a few thousand vertices,
# and it keeps the per-frame upload to the endpoints (numpy gathers them with one fancy index).
SKELETON_VS = """
#version 330 core
uniform mat4 u_view;
uniform mat4 u_proj;
in vec3 in_offset;   // unit-radius vertex relative to its end's centre
in vec3 in_normal;
in float in_end;     // 0: sits on endpoint a, 1: on endpoint b
in vec3 i_a;         // per instance: endpoints, radius, colour (sRGB)
in vec3 i_b;
in float i_radius;
in vec3 i_color;     // linear (squared sRGB)
out vec3 v_normal;   // view space
out vec3 v_pos;      // view space
out vec3 v_color;
void main() {
    vec3 axis = i_b - i_a;
    float len = length(axis);
    vec3 z = len > 1e-6 ? axis / len : vec3(0.0, 1.0, 0.0);
    // The roll's helper axis switches only for bones near +-Z (feet): a switch near Y would give
    // the near-vertical spine bones different rolls, and their low-poly caps would poke through.
    vec3 helper = abs(z.z) < 0.9 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 x = normalize(cross(helper, z));
    mat3 rot = mat3(x, cross(z, x), z);
    vec3 world = mix(i_a, i_b, in_end) + rot * (in_offset * i_radius);
    vec4 view_pos = u_view * vec4(world, 1.0);
    v_pos = view_pos.xyz;
    v_normal = mat3(u_view) * (rot * in_normal);  // the view has no scale, so no inverse-transpose
    v_color = i_color;
    gl_Position = u_proj * view_pos;
}
"""

# Lambert from a key light fixed to the camera (over the viewer's left shoulder, so the figure is
# readable from every orbit angle), a sky/ground ambient, and a rim term that separates the
# silhouette from the dark floor. Shading is on linear colour with gamma 2 (colours arrive squared
# from numpy, leave through sqrt): pow() costs llvmpipe ~40 % of this shader's time.
SKELETON_FS = """
#version 330 core
uniform vec3 u_light;       // view space, towards the light
uniform vec3 u_up;          // world up in view space, for the sky/ground ambient
uniform float u_ambient;
uniform float u_key;
uniform float u_rim;
uniform float u_alpha;      // < 1 for the ghost
uniform vec3 u_flat_color;  // linear; used instead of the instance colour when u_flat > 0
uniform float u_flat;
in vec3 v_normal;
in vec3 v_pos;
in vec3 v_color;
out vec4 f_color;
void main() {
    vec3 n = normalize(v_normal);
    vec3 to_eye = normalize(-v_pos);
    vec3 albedo = mix(v_color, u_flat_color, u_flat);
    float lambert = max(dot(n, u_light), 0.0);
    float sky = 0.55 + 0.45 * dot(n, u_up);
    float edge = 1.0 - max(dot(n, to_eye), 0.0);
    float rim = edge * edge * edge;
    vec3 linear = albedo * (u_ambient * sky + u_key * lambert) + u_rim * rim * (0.4 + 0.6 * albedo);
    f_color = vec4(sqrt(linear), u_alpha);
}
"""

# Floor grid: line geometry, not a full-screen procedural quad. Under llvmpipe a 1280x720 quad
# with a grid shader measured ~20 ms (fragment work over half the screen); lines touch a few
# thousand pixels. The floor itself is the clear colour; lines fade into it with distance.
GRID_VS = """
#version 330 core
uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec2 u_origin;      // grid shift, snapped to whole meters so lines stay put in the world
in vec2 in_xz;
in vec3 in_color;
in float in_reach;          // meters where this line has faded out; 0: u_fade (minor lines fade sooner)
out vec2 v_xz;
out vec3 v_color;
out float v_reach;
void main() {
    v_xz = in_xz + u_origin;
    v_color = in_color;
    v_reach = in_reach;
    gl_Position = u_proj * u_view * vec4(v_xz.x, 0.0, v_xz.y, 1.0);
}
"""

GRID_FS = """
#version 330 core
uniform vec2 u_focus;       // fade is centred on the camera target
uniform float u_fade;       // meters from the focus where major lines have faded out
in vec2 v_xz;
in vec3 v_color;
in float v_reach;
out vec4 f_color;
void main() {
    float d = length(v_xz - u_focus) / (v_reach > 0.0 ? v_reach : u_fade);
    f_color = vec4(v_color, 1.0 - smoothstep(0.35, 1.0, d));
}
"""

# Floor decals on a small quad: the soft contact shadow under the root (grounds the figure at a
# glance) and the ring marking the current frame on the trail.
DECAL_VS = """
#version 330 core
uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec3 u_place;       // x, z of the centre and the half size of the quad
in vec2 in_pos;             // [-1, 1]^2
out vec2 v_uv;
void main() {
    v_uv = in_pos;
    vec2 xz = u_place.xy + in_pos * u_place.z;
    gl_Position = u_proj * u_view * vec4(xz.x, 0.001, xz.y, 1.0);
}
"""

DECAL_FS = """
#version 330 core
uniform vec3 u_color;
uniform float u_ring;       // 0: gaussian shadow; > 0: a ring of this radius (in quad units)
in vec2 v_uv;
out vec4 f_color;
void main() {
    float r = length(v_uv);
    float alpha;
    if (u_ring > 0.0) {
        float px = fwidth(r);
        alpha = 1.0 - smoothstep(px, 2.0 * px, abs(r - u_ring));
    } else {
        alpha = 0.5 * exp(-r * r * 6.0) * (1.0 - smoothstep(0.8, 1.0, r));
    }
    f_color = vec4(u_color, alpha);
}
"""

# Root trail: a ribbon on the floor built once per clip; frames up to u_upto are drawn bright, the
# rest dimmed, and the ribbon edges are softened by their across-coordinate.
TRAIL_VS = """
#version 330 core
uniform mat4 u_view;
uniform mat4 u_proj;
in vec2 in_xz;
in float in_frame;
in float in_side;           // -1 / +1 across the ribbon
out float v_frame;
out float v_side;
void main() {
    v_frame = in_frame;
    v_side = in_side;
    gl_Position = u_proj * u_view * vec4(in_xz.x, 0.002, in_xz.y, 1.0);
}
"""

TRAIL_FS = """
#version 330 core
uniform vec3 u_done;
uniform vec3 u_rest;
uniform float u_upto;        // frames <= u_upto are "done"
in float v_frame;
in float v_side;
out vec4 f_color;
void main() {
    float edge = 1.0 - smoothstep(0.6, 1.0, abs(v_side));
    vec3 c = v_frame <= u_upto + 0.5 ? u_done : u_rest;
    f_color = vec4(c, edge);
}
"""
