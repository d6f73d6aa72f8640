// Eigenpack GPU reconstruction: one source for OpenGL 3.3 core, OpenGL ES 3.0 and WebGL2
// (GLSL ES 3.00 subset), plus a compute variant (GL 4.3 / ES 3.1).
//
// The loader prepends, in this order:
//   the version line   "#version 330 core" | "#version 300 es" | "#version 430 core" (compute)
//   one stage define   EP_RECONSTRUCT_VS, EP_RECONSTRUCT_FS, EP_RECONSTRUCT_CS,
//                      EP_QUAD_VS, EP_QUAD_FS, EP_GROUND_VS, EP_GROUND_FS, EP_GRID_VS, EP_GRID_FS
//   EP_PER_CHANNEL     when the pack is per-channel (R16F / R8_SNORM / R16UI basis); joint RGBA otherwise
//   EP_NIBBLE          when the basis is Nibble4 (RGBA16UI / R16UI bit fields, RGBA32F coefficients)
// Nothing else differs between the platforms.
//
// Texture layout and the meaning of every uniform: player/include/eigenpack/player/GpuLayout.h.
// The reconstruction of pixel p of a block, channel c:
//   value = sum_r coefficient[block.coefOffset + r] * basis[block.basisTexel + ((p / T) * rows + r) * T + p % T]
// with T = 4 texels a tile (joint RGBA: a texel is one pixel's 4 channels) or 16 (per channel).
// The result is premultiplied RGBA, clamped to [0, 1].

#ifdef GL_ES
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DArray;
precision highp usampler2D;
#endif

#if defined(EP_RECONSTRUCT_FS) || defined(EP_RECONSTRUCT_CS)
#ifdef EP_NIBBLE
#ifdef GL_ES
precision highp usampler2DArray;
#endif
uniform highp usampler2DArray uBasis; // RGBA16UI / R16UI: 16-bit words of bit fields (GpuLayout.h)
uniform highp sampler2D uCoefficients; // RGBA32F: per block its constant (x), then (factor, field) pairs
#else
uniform highp sampler2DArray uBasis;  // RGBA16F / R16F / RGBA8_SNORM / R8_SNORM, texelFetch only
uniform highp sampler2D uCoefficients; // R32F, one float a basis row (the per-view upload)
#endif
uniform highp usampler2D uBlockTable;  // RGBA32UI (basisTexel, coefOffset, rows, scoreOffset)
uniform highp usampler2D uCellMap;     // R32UI, block of (cell, channel); 0xffffffff: none
uniform ivec4 uImage;  // image width, height (pixels), cell size (pixels), blocks per cell
uniform ivec4 uLayout; // log2 basis width, basis layer height, log2 coefficient width, log2 block table width

#ifdef EP_NIBBLE
uvec4 basisTexel(int linear) {
    int row = linear >> uLayout.x;
    return texelFetch(uBasis, ivec3(linear & ((1 << uLayout.x) - 1), row % uLayout.y, row / uLayout.y), 0);
}
vec4 coefficient4(int i) { return texelFetch(uCoefficients, ivec2(i & ((1 << uLayout.z) - 1), i >> uLayout.z), 0); }
#else
vec4 basisTexel(int linear) {
    int row = linear >> uLayout.x;
    return texelFetch(uBasis, ivec3(linear & ((1 << uLayout.x) - 1), row % uLayout.y, row / uLayout.y), 0);
}
float coefficient(int i) { return texelFetch(uCoefficients, ivec2(i & ((1 << uLayout.z) - 1), i >> uLayout.z), 0).r; }
#endif

uvec4 blockEntry(int slot, ivec2 cell) {
    uint b = texelFetch(uCellMap, ivec2(cell.x * uImage.w + slot, cell.y), 0).r;
    if (b == 0xffffffffu) return uvec4(0u);
    int bi = int(b);
    return texelFetch(uBlockTable, ivec2(bi & ((1 << uLayout.w) - 1), bi >> uLayout.w), 0);
}

// Pixel `px` of the image (x right, y down, top row 0).
vec4 reconstructPixel(ivec2 px) {
    ivec2 cell = px / uImage.z;
    ivec2 origin = cell * uImage.z;
    int width = min(uImage.z, uImage.x - origin.x);
    int p = (px.y - origin.y) * width + (px.x - origin.x);
#ifdef EP_PER_CHANNEL
    vec4 value = vec4(0.0);
    for (int c = 0; c < 4; ++c) {
        uvec4 block = blockEntry(c, cell);
#ifdef EP_NIBBLE
        int rows = int(block.z & 0xffffu), pairs = int(block.z >> 16u);
#else
        int rows = int(block.z);
#endif
        int at = int(block.x) + (p >> 4) * rows * 16 + (p & 15);
        int coef = int(block.y);
#ifdef EP_NIBBLE
        float sum = coefficient4(coef).x; // the block's constant (texel 0: zero, no block)
        for (int i = 1; i <= pairs; ++i) {
            vec4 k = coefficient4(coef + i);
            uvec2 m = uvec2(k.yw);
            uint w = basisTexel(at + int(m.x >> 10u) * 16).r;
            uvec2 f = (uvec2(w) >> (m & 31u)) & ((uvec2(1u) << ((m >> 5u) & 31u)) - 1u);
            sum += k.x * float(f.x) + k.z * float(f.y);
        }
#else
        float sum = 0.0;
        for (int r = 0; r < rows; ++r) sum += coefficient(coef + r) * basisTexel(at + r * 16).r;
#endif
        value[c] = sum;
    }
#else
    uvec4 block = blockEntry(0, cell);
#ifdef EP_NIBBLE
    int rows = int(block.z & 0xffffu), pairs = int(block.z >> 16u);
#else
    int rows = int(block.z);
#endif
    int at = int(block.x) + (p >> 2) * rows * 4 + (p & 3);
    int coef = int(block.y);
#ifdef EP_NIBBLE
    vec4 value = vec4(coefficient4(coef).x); // the block's constant (texel 0: zero, no block)
    for (int i = 1; i <= pairs; ++i) {
        vec4 k = coefficient4(coef + i);
        uvec2 m = uvec2(k.yw);
        uvec4 w = basisTexel(at + int(m.x >> 10u) * 4);
        uvec2 shift = m & 31u, mask = (uvec2(1u) << ((m >> 5u) & 31u)) - 1u;
        value += k.x * vec4((w >> shift.x) & mask.x) + k.z * vec4((w >> shift.y) & mask.y);
    }
#else
    vec4 value = vec4(0.0);
    for (int r = 0; r < rows; ++r) value += coefficient(coef + r) * basisTexel(at + r * 4);
#endif
#endif
    return clamp(value, 0.0, 1.0);
}
#endif

#ifdef EP_RECONSTRUCT_VS
// A full-screen triangle from gl_VertexID (no vertex buffer); the viewport is the image.
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
#endif

#ifdef EP_RECONSTRUCT_FS
out vec4 fragColor;
// The target's row 0 is the image's bottom row (GL convention), so texture coordinate v = 1 is
// the image's top.
void main() {
    ivec2 frag = ivec2(gl_FragCoord.xy);
    fragColor = reconstructPixel(ivec2(frag.x, uImage.y - 1 - frag.y));
}
#endif

#ifdef EP_RECONSTRUCT_CS
#ifdef GL_ES
precision highp image2D;
#endif
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba8, binding = 0) writeonly uniform highp image2D uOutput;
void main() {
    ivec2 frag = ivec2(gl_GlobalInvocationID.xy);
    if (frag.x >= uImage.x || frag.y >= uImage.y) return;
    imageStore(uOutput, frag, reconstructPixel(ivec2(frag.x, uImage.y - 1 - frag.y)));
}
#endif

#ifdef EP_QUAD_VS
// The camera-facing quad: centre and half-extents (world units) along the camera's right and up.
uniform mat4 uViewProjection;
uniform vec3 uCenter;
uniform vec3 uRight; // camera right * half width
uniform vec3 uUp;    // camera up * half height
out vec2 vUv;
void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)); // triangle strip
    vUv = corner;
    vec3 world = uCenter + (corner.x * 2.0 - 1.0) * uRight + (corner.y * 2.0 - 1.0) * uUp;
    gl_Position = uViewProjection * vec4(world, 1.0);
}
#endif

#ifdef EP_QUAD_FS
uniform sampler2D uImageTexture; // the reconstruction, linear premultiplied RGBA
uniform float uErrorOverlay;     // > 0: show |reconstruction - reference| * gain instead
uniform sampler2D uReference;    // stored render (premultiplied), when uErrorOverlay > 0
in vec2 vUv;
out vec4 fragColor;
// Premultiplied output: blend with ONE, ONE_MINUS_SRC_ALPHA.
void main() {
    vec4 c = texture(uImageTexture, vUv);
    if (uErrorOverlay > 0.0) {
        vec4 e = abs(c - texture(uReference, vUv)) * uErrorOverlay;
        float m = clamp(max(max(e.r, e.g), max(e.b, e.a)), 0.0, 1.0);
        c = vec4(m, m * 0.35, 1.0 - m, 1.0) * 0.85;
    } else if (c.a > 0.0) {
        // The pack is linear; the framebuffer is display (sRGB) values: un-premultiply, encode,
        // premultiply again.
        vec3 s = clamp(c.rgb / c.a, 0.0, 1.0);
        s = mix(s * 12.92, 1.055 * pow(s, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), s));
        c.rgb = s * c.a;
    }
    fragColor = c;
}
#endif

#ifdef EP_GROUND_VS
out vec2 vNdc;
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vNdc = corner * 2.0 - 1.0;
    gl_Position = vec4(vNdc, 0.999, 1.0);
}
#endif

#ifdef EP_GROUND_FS
// Background: a sky gradient and a ground plane (y = uGroundY) with a 1-unit grid, found by
// intersecting each pixel's camera ray with the plane.
uniform mat4 uInverseViewProjection;
uniform vec3 uEye;
uniform float uGroundY;
in vec2 vNdc;
out vec4 fragColor;
void main() {
    vec4 far = uInverseViewProjection * vec4(vNdc, 1.0, 1.0);
    vec3 dir = normalize(far.xyz / far.w - uEye);
    vec3 sky = mix(vec3(0.20, 0.22, 0.26), vec3(0.45, 0.50, 0.58), clamp(dir.y * 0.5 + 0.5, 0.0, 1.0));
    vec3 color = sky;
    if (dir.y < -1e-4) {
        float t = (uGroundY - uEye.y) / dir.y;
        vec2 g = (uEye + t * dir).xz;
        vec2 w = fwidth(g);
        vec2 line = abs(fract(g - 0.5) - 0.5) / max(w, vec2(1e-4));
        float grid = 1.0 - min(min(line.x, line.y), 1.0);
        float fade = exp(-0.04 * t);
        vec3 ground = mix(vec3(0.16, 0.17, 0.18), vec3(0.55, 0.57, 0.60), grid * fade);
        color = mix(sky, ground, clamp(-dir.y * 40.0, 0.0, 1.0));
    }
    fragColor = vec4(color, 1.0);
}
#endif

#ifdef EP_GRID_VS
// The ground as geometry (a plane and its 1-unit grid lines in world space): a few hundred
// vertices and flat fills, far cheaper per pixel than EP_GROUND_FS's per-pixel ray cast on
// software rasterisers (llvmpipe, SwiftShader).
uniform mat4 uViewProjection;
layout(location = 0) in vec3 aPosition;
void main() { gl_Position = uViewProjection * vec4(aPosition, 1.0); }
#endif

#ifdef EP_GRID_FS
uniform vec4 uColor;
out vec4 fragColor;
void main() { fragColor = uColor; }
#endif
