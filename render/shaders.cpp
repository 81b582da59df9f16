// SPDX-License-Identifier: MIT
// GLSL sources. View space throughout: the camera looks down -z; normals are stored as n/2+1/2 in
// an RGB10_A2 target whose alpha holds the material (1/3 grain, 2/3 plate, 0 background).
#include "render/shaders.h"

namespace pilelab::render::shaders {
namespace {

const char* header = "#version 330 core\n";

} // namespace

// A camera-facing quad that covers the sphere's silhouette; the fragment shader intersects the
// eye ray with the sphere and writes the exact depth. Writing gl_FragDepth turns llvmpipe's depth
// test into a late test (the shader runs for every covered pixel), so with u_cull = 1 a sphere
// whose nearest point lies behind the max-depth pyramid u_hiz (built from the proxies of
// proxy_vs) over its screen rectangle is dropped before rasterisation.
std::string sphere_vs() {
    return std::string(header) + R"(
uniform samplerBuffer u_xyzr;  // centre (m), radius (m) of sphere gl_VertexID / 4
uniform usamplerBuffer u_rgba; // RGBA8, alpha = material
uniform mat4 u_view;
uniform mat4 u_proj;
uniform int u_ortho;
uniform int u_cull;
uniform sampler2D u_hiz; // level l: max depth over 2^(l+1) x 2^(l+1) pixels
uniform int u_hiz_levels;
uniform ivec2 u_hiz_size[12];
uniform vec2 u_viewport;
out vec3 v_pos;
flat out vec4 v_sphere;
flat out vec4 v_color;
bool occluded(vec3 c, float r, vec3 x, vec3 y, float s) {
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    for (int i = 0; i < 4; ++i) {
        vec2 k = vec2((i & 1) == 0 ? -1.0 : 1.0, (i & 2) == 0 ? -1.0 : 1.0);
        vec4 q = u_proj * vec4(c + s * (k.x * x + k.y * y), 1.0);
        if (q.w <= 0.0) return false;
        lo = min(lo, q.xy / q.w);
        hi = max(hi, q.xy / q.w);
    }
    lo = clamp((lo * 0.5 + 0.5) * u_viewport, vec2(0.0), u_viewport - 1.0);
    hi = clamp((hi * 0.5 + 0.5) * u_viewport, vec2(0.0), u_viewport - 1.0);
    // the level where the rectangle spans at most 4 x 4 texels
    float size = max(max(hi.x - lo.x, hi.y - lo.y), 1.0);
    int l = max(0, int(ceil(log2(size / 3.0))) - 1);
    if (l >= u_hiz_levels) return false;
    float scale = 1.0 / float(1 << (l + 1));
    ivec2 lim = u_hiz_size[l] - 1;
    ivec2 a = min(ivec2(lo * scale), lim), b = min(ivec2(hi * scale), lim);
    float zmax = 0.0;
    for (int j = a.y; j <= b.y; ++j)
        for (int i = a.x; i <= b.x; ++i) zmax = max(zmax, texelFetch(u_hiz, ivec2(i, j), l).r);
    vec4 f = u_proj * vec4(c.xy, c.z + r, 1.0); // nearest depth of the sphere
    return f.z / f.w * 0.5 + 0.5 > zmax;
}
void main() {
    vec2 k = vec2((gl_VertexID & 1) == 0 ? -1.0 : 1.0, (gl_VertexID & 2) == 0 ? -1.0 : 1.0);
    vec4 a_sphere = texelFetch(u_xyzr, gl_VertexID >> 2);
    uint col = texelFetch(u_rgba, gl_VertexID >> 2).r;
    vec4 a_color = vec4(float(col & 255u), float((col >> 8) & 255u), float((col >> 16) & 255u),
                        float(col >> 24)) / 255.0;
    vec3 c = (u_view * vec4(a_sphere.xyz, 1.0)).xyz;
    float r = a_sphere.w;
    vec3 x = vec3(1.0, 0.0, 0.0), y = vec3(0.0, 1.0, 0.0);
    float s = r;
    vec3 base = c + vec3(0.0, 0.0, r);
    if (u_ortho != 1) {
        float d = length(c);
        vec3 a = -c / d;
        x = normalize(abs(a.y) < 0.99 ? cross(vec3(0.0, 1.0, 0.0), a)
                                      : cross(vec3(1.0, 0.0, 0.0), a));
        y = cross(a, x);
        // the silhouette cone cuts the plane through c (normal a) in a circle of this radius
        s = d > r ? r * d / sqrt(d * d - r * r) : 0.0;
        base = c;
    }
    v_sphere = vec4(c, r);
    v_color = a_color;
    if (s == 0.0 || (u_cull == 1 && occluded(base, r, x, y, s))) {
        v_pos = vec3(0.0);
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec3 p = base + s * (k.x * x + k.y * y);
    v_pos = p;
    gl_Position = u_proj * vec4(p, 1.0);
}
)";
}

// Proxies: a disk per sphere in the plane through its centre facing the eye (or the light), of
// radius u_scale * r shrunk by u_shrink_px pixels of the target (a quad with discard outside the
// disk). With u_scale <= 1 it lies inside the sphere, so its depth is never in front of the true
// surface: a conservative occluder drawn with llvmpipe's early depth test (discard alone keeps it;
// gl_FragDepth would not). Shrunk by 0.8 px it covers every pixel it touches completely, so a
// half-resolution target holds an upper bound of the visible depth over each 2x2 block. With
// u_scale = 1 and no shrink it casts the sphere's shadow.
std::string proxy_vs() {
    return std::string(header) + R"(
uniform samplerBuffer u_xyzr;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform int u_ortho;
uniform float u_scale;
uniform float u_shrink_px;
uniform float u_half_height_px;
out vec2 v_k;
void main() {
    vec2 k = vec2((gl_VertexID & 1) == 0 ? -1.0 : 1.0, (gl_VertexID & 2) == 0 ? -1.0 : 1.0);
    vec4 sph = texelFetch(u_xyzr, gl_VertexID >> 2);
    vec3 c = (u_view * vec4(sph.xyz, 1.0)).xyz;
    float px_per_m = u_half_height_px * u_proj[1][1] / (u_ortho == 1 ? 1.0 : -c.z);
    float r = sph.w * u_scale - u_shrink_px / px_per_m;
    v_k = k;
    if (r <= 0.0) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec3 x = vec3(1.0, 0.0, 0.0), y = vec3(0.0, 1.0, 0.0);
    if (u_ortho != 1) {
        vec3 a = -normalize(c);
        x = normalize(abs(a.y) < 0.99 ? cross(vec3(0.0, 1.0, 0.0), a)
                                      : cross(vec3(1.0, 0.0, 0.0), a));
        y = cross(a, x);
    }
    gl_Position = u_proj * vec4(c + r * (k.x * x + k.y * y), 1.0);
}
)";
}

std::string proxy_fs(bool write_depth) {
    return std::string(header) + (write_depth ? "out float o_z;\n" : "") + R"(
in vec2 v_k;
void main() {
    if (dot(v_k, v_k) > 1.0) discard;
)" + (write_depth ? "    o_z = gl_FragCoord.z;\n" : "") +
           "}\n";
}

// One level of the max-depth pyramid (level 0: the half-resolution proxy depth): the maximum over
// the 2x2 source texels (3 wide at the last row or column of an odd-sized source, so nothing is
// skipped).
std::string hiz_fs() {
    return std::string(header) + R"(
uniform sampler2D u_src;
uniform int u_src_level;
out float o_z;
void main() {
    ivec2 d = ivec2(gl_FragCoord.xy);
    ivec2 n = textureSize(u_src, u_src_level);
    ivec2 dn = textureSize(u_src, u_src_level) / 2;
    ivec2 e = ivec2(d.x == max(dn.x, 1) - 1 && (n.x & 1) == 1 ? 2 : 1,
                    d.y == max(dn.y, 1) - 1 && (n.y & 1) == 1 ? 2 : 1);
    float z = 0.0;
    for (int j = 0; j <= e.y; ++j)
        for (int i = 0; i <= e.x; ++i)
            z = max(z, texelFetch(u_src, min(2 * d + ivec2(i, j), n - 1), u_src_level).r);
    o_z = z;
}
)";
}

std::string sphere_fs() {
    return std::string(header) + R"(
in vec3 v_pos;
flat in vec4 v_sphere;
flat in vec4 v_color;
uniform mat4 u_proj;
uniform int u_ortho;
layout(location = 0) out vec4 o_albedo;
layout(location = 1) out vec4 o_normal;
void main() {
    vec3 ro = u_ortho == 1 ? vec3(v_pos.xy, 0.0) : vec3(0.0);
    vec3 rd = u_ortho == 1 ? vec3(0.0, 0.0, -1.0) : normalize(v_pos);
    vec3 oc = ro - v_sphere.xyz;
    float b = dot(oc, rd);
    vec3 h = oc - b * rd; // centre-to-ray offset, free of cancellation
    float r = v_sphere.w;
    float disc = r * r - dot(h, h);
    if (disc < 0.0) discard;
    float q = sqrt(disc);
    vec3 hit = ro + (-b - q) * rd;
    vec4 clip = u_proj * vec4(hit, 1.0);
    gl_FragDepth = clip.z / clip.w * 0.5 + 0.5;
    vec3 n = (h - q * rd) / r;
    o_albedo = vec4(v_color.rgb, 1.0);
    o_normal = vec4(n * 0.5 + 0.5, v_color.a > 0.75 ? 1.0 / 3.0 : 2.0 / 3.0);
}
)";
}

// Body-frame vertices moved by the instance's position and orientation (read from a texture
// buffer: two RGBA32UI texels per instance). Cut-away instances are sent outside the clip volume.
std::string poly_vs() {
    return std::string(header) + R"(
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec4 a_normal;
layout(location = 2) in uint a_inst;
uniform usamplerBuffer u_inst;
uniform mat4 u_view;
uniform mat4 u_proj;
out vec3 v_normal;
flat out vec4 v_color;
vec3 qrot(vec4 q, vec3 v) {
    vec3 u = q.yzw;
    return v + 2.0 * cross(u, cross(u, v) + q.x * v);
}
void main() {
    int i = int(a_inst) * 2;
    uvec4 t0 = texelFetch(u_inst, i);
    if ((t0.w >> 24) == 0u) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        v_normal = vec3(0.0, 0.0, 1.0);
        v_color = vec4(0.0);
        return;
    }
    vec4 q = uintBitsToFloat(texelFetch(u_inst, i + 1));
    vec3 wp = uintBitsToFloat(t0.xyz) + qrot(q, a_pos);
    v_normal = mat3(u_view) * qrot(q, a_normal.xyz);
    uint c = t0.w;
    v_color = vec4(float(c & 255u), float((c >> 8) & 255u), float((c >> 16) & 255u),
                   float(c >> 24)) / 255.0;
    gl_Position = u_proj * (u_view * vec4(wp, 1.0));
}
)";
}

std::string poly_fs(bool shadow_pass) {
    if (shadow_pass) return std::string(header) + "void main() {}\n";
    return std::string(header) + R"(
in vec3 v_normal;
flat in vec4 v_color;
layout(location = 0) out vec4 o_albedo;
layout(location = 1) out vec4 o_normal;
void main() {
    vec3 n = normalize(v_normal);
    o_albedo = vec4(v_color.rgb, 1.0);
    o_normal = vec4(n * 0.5 + 0.5, v_color.a > 0.75 ? 1.0 / 3.0 : 2.0 / 3.0);
}
)";
}

std::string fullscreen_vs() {
    return std::string(header) + R"(
void main() {
    vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
)";
}

// Normal-oriented obscurance from N depth samples on a spiral of radius u_radius_m, computed at
// half resolution (AO pixel (i, j) samples full-resolution pixel (2i, 2j)); the spiral is rotated
// in a 2x2 pattern that the lighting pass averages with one bilinear fetch.
std::string ao_fs() {
    return std::string(header) + R"(
uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform mat4 u_inv_proj;
uniform vec2 u_size;
uniform float u_radius_m;
uniform float u_px_per_m; // orthographic: px per m; perspective: px per m at 1 m depth
uniform int u_ortho;
out float o_ao;
const int N = 10;
vec3 view_pos(vec2 frag, float d) {
    vec4 v = u_inv_proj * vec4(frag / u_size * 2.0 - 1.0, d * 2.0 - 1.0, 1.0);
    return v.xyz / v.w;
}
void main() {
    ivec2 ia = ivec2(gl_FragCoord.xy);
    ivec2 ip = 2 * ia;
    vec2 frag = vec2(ip) + 0.5;
    float d = texelFetch(u_depth, ip, 0).r;
    if (d >= 1.0) discard; // the target is cleared to 1 (no occlusion)
    vec3 P = view_pos(frag, d);
    vec3 n = normalize(texelFetch(u_normal, ip, 0).xyz * 2.0 - 1.0);
    float rpx = u_radius_m * u_px_per_m / (u_ortho == 1 ? 1.0 : -P.z);
    if (rpx < 1.5) {
        o_ao = 1.0;
        return;
    }
    rpx = min(rpx, 200.0);
    int k = (ia.x & 1) * 2 + (ia.y & 1);
    float phi = float(k) * 1.9635;
    float jit = (float(k) + 0.5) * 0.25;
    float r2 = u_radius_m * u_radius_m;
    float occ = 0.0;
    ivec2 lim = ivec2(u_size) - 1;
    for (int i = 0; i < N; ++i) {
        float a = (float(i) + jit) / float(N);
        float ang = a * 7.0 * 3.14159265 + phi;
        vec2 q = frag + rpx * a * vec2(cos(ang), sin(ang));
        ivec2 iq = clamp(ivec2(q), ivec2(0), lim);
        vec3 Q = view_pos(vec2(iq) + 0.5, texelFetch(u_depth, iq, 0).r);
        vec3 v = Q - P;
        float vv = dot(v, v);
        float c = dot(v, n) * inversesqrt(vv + 1e-12 * r2);
        occ += max(0.0, c - 0.1) * max(0.0, 1.0 - vv / r2);
    }
    o_ao = clamp(1.0 - 2.2 * occ / float(N), 0.0, 1.0);
}
)";
}

// Lighting: hemispherical ambient and an unshadowed fill light times AO, a directional key light
// with a shadow-map lookup (four hardware 2x2 PCF taps), and a soft specular highlight. AO and
// shadows are compile-time switches: llvmpipe runs both sides of a branch, so a disabled feature
// must not be in the shader at all.
std::string composite_fs(bool ao, bool shadows) {
    std::string d = std::string(header) + (ao ? "#define USE_AO 1\n" : "#define USE_AO 0\n") +
                    (shadows ? "#define USE_SHADOW 1\n" : "#define USE_SHADOW 0\n");
    return d + R"(
uniform sampler2D u_albedo;
uniform sampler2D u_normal;
uniform sampler2D u_depth;
uniform sampler2D u_ao;
uniform sampler2DShadow u_shadow;
uniform mat4 u_inv_proj;
uniform mat4 u_view_to_light;
uniform vec2 u_size;
uniform vec3 u_light;
uniform vec3 u_fill;
uniform vec3 u_up;
uniform vec3 u_background;
uniform int u_ortho;
uniform float u_shadow_offset_m;
uniform float u_shadow_texel;
out vec4 o_color;
vec3 view_pos(vec2 frag, float d) {
    vec4 v = u_inv_proj * vec4(frag / u_size * 2.0 - 1.0, d * 2.0 - 1.0, 1.0);
    return v.xyz / v.w;
}
void main() {
    ivec2 ip = ivec2(gl_FragCoord.xy);
    float d = texelFetch(u_depth, ip, 0).r;
    // background: the target is cleared to it; a block of discarded pixels skips the rest
    if (d >= 1.0) discard;
    vec3 albedo = texelFetch(u_albedo, ip, 0).rgb;
    vec4 nm = texelFetch(u_normal, ip, 0);
    vec3 n = normalize(nm.xyz * 2.0 - 1.0);
    bool plate = nm.a > 0.5;
    vec3 P = view_pos(gl_FragCoord.xy, d);
    vec3 V = u_ortho == 1 ? vec3(0.0, 0.0, 1.0) : normalize(-P);
    float ndl = dot(n, u_light);
    float sh = 1.0;
#if USE_SHADOW
    vec4 L = u_view_to_light * vec4(P + (n + u_light) * u_shadow_offset_m, 1.0);
    vec3 s = L.xyz / L.w * 0.5 + 0.5;
    bool inside = all(greaterThan(s.xy, vec2(0.0))) && all(lessThan(s.xy, vec2(1.0)));
    float t = u_shadow_texel; // four bilinear PCF taps: a soft 3x3-texel footprint
    float pcf = texture(u_shadow, vec3(s.xy + vec2(-t, -t), s.z)) +
                texture(u_shadow, vec3(s.xy + vec2(t, -t), s.z)) +
                texture(u_shadow, vec3(s.xy + vec2(-t, t), s.z)) +
                texture(u_shadow, vec3(s.xy + vec2(t, t), s.z));
    sh = inside ? 0.25 * pcf : 1.0;
#endif
    float ao = 1.0;
#if USE_AO
    // the corner between four half-resolution AO texels: the mean of the four rotations
    ao = texture(u_ao, (floor(gl_FragCoord.xy * 0.5) + 1.0) / vec2(textureSize(u_ao, 0))).r;
#endif
    float hemi = 0.5 + 0.5 * dot(n, u_up);
    vec3 ambient = mix(vec3(0.46, 0.47, 0.50), vec3(1.0, 1.0, 0.98), hemi);
    vec3 H = normalize(u_light + V);
    float spec = pow(max(dot(n, H), 0.0), 40.0) * (plate ? 0.04 : 0.22);
    float fill = max(dot(n, u_fill), 0.0);
    vec3 c = albedo * ((0.42 * ambient + 0.22 * fill) * ao + 0.68 * max(ndl, 0.0) * sh) +
             vec3(spec * sh);
    o_color = vec4(c, 1.0);
}
)";
}

// The last pass writes the output image top row first (so glReadPixels needs no flip):
// mode 0 a copy; mode 1 an edge blend (the subpixel part of FXAA from the 4 direct neighbours:
// the pixel is mixed towards the neighbour across the strongest luma edge, by how much its luma
// departs from the neighbourhood mean; 5 unfiltered fetches, as texture fetches dominate a pass
// on llvmpipe); mode 2 the 2x2 mean of a double-size image.
std::string present_fs(int mode) {
    return std::string(header) + "#define MODE " + std::to_string(mode) + "\n" + R"(
uniform sampler2D u_color;
uniform vec2 u_dst_size;
out vec4 o_color;
float luma(vec3 c) {
    return dot(c, vec3(0.299, 0.587, 0.114));
}
void main() {
    vec2 p = vec2(gl_FragCoord.x, u_dst_size.y - gl_FragCoord.y);
#if MODE == 2
    o_color = vec4(texture(u_color, p / u_dst_size).rgb, 1.0);
#elif MODE == 1
    ivec2 ip = ivec2(p);
    ivec2 lim = ivec2(u_dst_size) - 1;
    vec3 m = texelFetch(u_color, ip, 0).rgb;
    vec3 cn = texelFetch(u_color, min(ip + ivec2(0, 1), lim), 0).rgb;
    vec3 cs = texelFetch(u_color, max(ip - ivec2(0, 1), ivec2(0)), 0).rgb;
    vec3 ce = texelFetch(u_color, min(ip + ivec2(1, 0), lim), 0).rgb;
    vec3 cw = texelFetch(u_color, max(ip - ivec2(1, 0), ivec2(0)), 0).rgb;
    float lm = luma(m), ln = luma(cn), ls = luma(cs), le = luma(ce), lw = luma(cw);
    float lmin = min(lm, min(min(ln, ls), min(le, lw)));
    float lmax = max(lm, max(max(ln, ls), max(le, lw)));
    float range = lmax - lmin;
    float f = clamp(abs(0.25 * (ln + ls + le + lw) - lm) / max(range, 1e-4), 0.0, 1.0);
    f = smoothstep(0.0, 1.0, f);
    f = range < max(0.05, 0.12 * lmax) ? 0.0 : 0.5 * f * f;
    bool horizontal = abs(ln + ls - 2.0 * lm) >= abs(le + lw - 2.0 * lm);
    vec3 across = horizontal ? (abs(ln - lm) >= abs(ls - lm) ? cn : cs)
                             : (abs(le - lm) >= abs(lw - lm) ? ce : cw);
    o_color = vec4(mix(m, across, f), 1.0);
#else
    o_color = vec4(texelFetch(u_color, ivec2(p), 0).rgb, 1.0);
#endif
}
)";
}

} // namespace pilelab::render::shaders
