// WebGL2 drawing: the background (sky + ground grid) and the reconstructed view (premultiplied
// RGBA8, in an output texture with its own framebuffer so tests can read it back unblended) on a
// camera-facing quad at the volume's place. Both come from the shared shader
// (shaders/reconstruct.glsl, stages EP_GROUND_* and EP_QUAD_*), the same source the desktop
// player compiles; when it cannot be loaded, the small built-in pair below draws instead.
// The reconstruction itself is either the GPU pass (gpu-reconstructor.js) or the CPU fallback's
// image uploaded with uploadImage(). Texel row 0 of the output is the image's bottom row (GL's
// convention, which the shared reconstruction pass writes).
import { orbitCamera } from './camera.js';

export const kShaderUrl = 'shaders/reconstruct.glsl';

// A stage of the shared shader: the version line, the stage's define, then the source.
export function sharedStage(source, stage, defines = []) {
  return ['#version 300 es', `#define ${stage}`, ...defines.map((d) => `#define ${d}`), source].join('\n');
}

export async function fetchSharedShader() {
  const response = await fetch(kShaderUrl);
  if (!response.ok) throw new Error(`${kShaderUrl}: HTTP ${response.status}`);
  return response.text();
}

const kBackgroundVs = `#version 300 es
out vec2 vUv;
void main() {
  // One triangle covering the screen (no vertex buffer).
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  vUv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}`;

// Fallback background: a dim vertical gradient with a faint checkerboard.
const kBackgroundFs = `#version 300 es
precision highp float;
in vec2 vUv;
uniform vec2 uResolution;
out vec4 outColor;
void main() {
  vec3 top = vec3(0.16, 0.18, 0.22), bottom = vec3(0.05, 0.05, 0.07);
  vec3 c = mix(bottom, top, vUv.y);
  vec2 cell = floor(gl_FragCoord.xy / 32.0);
  c += 0.015 * mod(cell.x + cell.y, 2.0);
  outColor = vec4(c, 1.0);
}`;

const kQuadVs = `#version 300 es
uniform vec2 uHalfSize; // quad half extent in clip units
out vec2 vUv;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  vUv = corner; // texel row 0 is the image's bottom row
  gl_Position = vec4((corner * 2.0 - 1.0) * uHalfSize, 0.0, 1.0);
}`;

const kQuadFs = `#version 300 es
precision highp float;
in vec2 vUv;
uniform sampler2D uImage;
out vec4 outColor;
void main() { outColor = texture(uImage, vUv); } // premultiplied: blended with ONE, ONE_MINUS_SRC_ALPHA
`;

export function compileProgram(gl, vsSource, fsSource, label) {
  const shader = (type, source) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS))
      throw new Error(`${label}: shader compile failed: ${gl.getShaderInfoLog(s)}`);
    return s;
  };
  const p = gl.createProgram();
  gl.attachShader(p, shader(gl.VERTEX_SHADER, vsSource));
  gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fsSource));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`${label}: link failed: ${gl.getProgramInfoLog(p)}`);
  return p;
}

export class Renderer {
  // sharedSource: the text of shaders/reconstruct.glsl, or null for the built-in fallback pair.
  constructor(canvas, sharedSource) {
    const gl = canvas.getContext('webgl2', { premultipliedAlpha: true, alpha: false, antialias: false,
                                            preserveDrawingBuffer: true });
    if (!gl) throw new Error('this browser has no WebGL2');
    this.gl = gl;
    this.canvas = canvas;
    this.shared = !!sharedSource;
    if (sharedSource) {
      // The ground as geometry (EP_GRID_*: a plane and 1-unit lines), as the desktop player draws
      // it: a per-pixel ray cast (EP_GROUND_*) costs a software rasteriser several ms a frame.
      this.grid = compileProgram(gl, sharedStage(sharedSource, 'EP_GRID_VS'),
                                 sharedStage(sharedSource, 'EP_GRID_FS'), `${kShaderUrl} (grid)`);
      this.gridU = { uViewProjection: gl.getUniformLocation(this.grid, 'uViewProjection'),
                     uColor: gl.getUniformLocation(this.grid, 'uColor') };
      const e = 24, v = [-e, 0, -e, e, 0, -e, e, 0, e, -e, 0, -e, e, 0, e, -e, 0, e];
      for (let i = -e; i <= e; ++i) v.push(i, 0, -e, i, 0, e, -e, 0, i, e, 0, i);
      this.gridLineVertices = v.length / 3 - 6;
      this.gridVao = gl.createVertexArray();
      gl.bindVertexArray(this.gridVao);
      const buffer = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(v), gl.STATIC_DRAW);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 12, 0);
      gl.bindVertexArray(null);
      this.background = null;
      this.quad = compileProgram(gl, sharedStage(sharedSource, 'EP_QUAD_VS'),
                                 sharedStage(sharedSource, 'EP_QUAD_FS'), `${kShaderUrl} (quad)`);
    } else {
      this.background = compileProgram(gl, kBackgroundVs, kBackgroundFs, 'background');
      this.quad = compileProgram(gl, kQuadVs, kQuadFs, 'quad');
    }
    this.uniforms = (program, names) => Object.fromEntries(names.map((n) => [n, gl.getUniformLocation(program, n)]));
    this.groundU = this.background
      ? this.uniforms(this.background, ['uInverseViewProjection', 'uEye', 'uGroundY', 'uResolution']) : null;
    this.quadU = this.uniforms(this.quad, ['uViewProjection', 'uCenter', 'uRight', 'uUp', 'uImageTexture',
                                           'uErrorOverlay', 'uHalfSize', 'uImage']);
    this.vao = gl.createVertexArray(); // attribute-less draws still need one bound
    this.output = null;
    this.outputBytes = 0;
    this.flipBuffer = null;
  }

  get maxTextureSize() { return this.gl.getParameter(this.gl.MAX_TEXTURE_SIZE); }

  // (Re)allocates the output texture: the pack's image size, RGBA8, with a framebuffer.
  setImageSize(width, height) {
    const gl = this.gl;
    if (this.output) {
      gl.deleteTexture(this.output.texture);
      gl.deleteFramebuffer(this.output.framebuffer);
    }
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, width, height);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    const framebuffer = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    this.output = { texture, framebuffer, width, height };
    this.outputBytes = width * height * 4;
    this.flipBuffer = new Uint8Array(width * height * 4);
  }

  // CPU path: the reconstructed RGBA8 image (top row first) into the output texture, rows
  // flipped into GL's bottom-first order.
  uploadImage(pixels) {
    const gl = this.gl, o = this.output;
    flipRows(pixels, this.flipBuffer, o.width * 4, o.height);
    gl.bindTexture(gl.TEXTURE_2D, o.texture);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, o.width, o.height, gl.RGBA, gl.UNSIGNED_BYTE, this.flipBuffer);
  }

  // Waits until the GPU has finished the work submitted so far (readPixels of one pixel).
  drain() {
    const gl = this.gl;
    if (!this.drainPixel) this.drainPixel = new Uint8Array(4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.output ? this.output.framebuffer : null);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, this.drainPixel);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  // The output texture's pixels, top row first (what the reconstruction wrote, before blending).
  readOutput() {
    const gl = this.gl, o = this.output;
    const raw = new Uint8Array(o.width * o.height * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, o.framebuffer);
    gl.pixelStorei(gl.PACK_ALIGNMENT, 1);
    gl.readPixels(0, 0, o.width, o.height, gl.RGBA, gl.UNSIGNED_BYTE, raw);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    const pixels = new Uint8Array(raw.length);
    flipRows(raw, pixels, o.width * 4, o.height);
    return pixels;
  }

  // Background, then the view on a camera-facing quad at the origin (one world unit half
  // height); zoom 1 frames the quad in 90 % of the canvas height.
  drawScene(azimuthDeg, elevationDeg, zoom) {
    const gl = this.gl, c = this.canvas, o = this.output;
    const fovY = 30;
    const distance = 1 / (0.9 * Math.tan((fovY * Math.PI) / 360)) / zoom;
    const cam = orbitCamera(azimuthDeg, elevationDeg, distance, c.width / c.height, fovY);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, c.width, c.height);
    gl.disable(gl.BLEND);
    if (this.grid) {
      // Sky, then the ground plane lifted to y = -1.05 and its grid lines.
      gl.clearColor(0.30, 0.34, 0.40, 1);
      gl.clear(gl.COLOR_BUFFER_BIT);
      const vp = cam.viewProjection.slice();
      for (let r = 0; r < 4; ++r) vp[12 + r] += -1.05 * vp[4 + r]; // vp * translate(0, -1.05, 0)
      gl.useProgram(this.grid);
      gl.uniformMatrix4fv(this.gridU.uViewProjection, false, vp);
      gl.bindVertexArray(this.gridVao);
      gl.uniform4f(this.gridU.uColor, 0.17, 0.18, 0.19, 1);
      gl.drawArrays(gl.TRIANGLES, 0, 6);
      gl.uniform4f(this.gridU.uColor, 0.42, 0.44, 0.47, 1);
      gl.drawArrays(gl.LINES, 6, this.gridLineVertices);
    } else {
      gl.useProgram(this.background);
      const g = this.groundU;
      if (g.uInverseViewProjection) gl.uniformMatrix4fv(g.uInverseViewProjection, false, cam.inverseViewProjection);
      if (g.uEye) gl.uniform3fv(g.uEye, cam.eye);
      if (g.uGroundY) gl.uniform1f(g.uGroundY, -1.05);
      if (g.uResolution) gl.uniform2f(g.uResolution, c.width, c.height);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    }
    gl.bindVertexArray(this.vao);
    if (!o) return;
    const halfH = 1, halfW = o.width / o.height;
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.useProgram(this.quad);
    const q = this.quadU;
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, o.texture);
    if (this.shared) {
      gl.uniformMatrix4fv(q.uViewProjection, false, cam.viewProjection);
      gl.uniform3f(q.uCenter, 0, 0, 0);
      gl.uniform3fv(q.uRight, cam.right.map((v) => v * halfW));
      gl.uniform3fv(q.uUp, cam.up.map((v) => v * halfH));
      gl.uniform1i(q.uImageTexture, 0);
      gl.uniform1f(q.uErrorOverlay, 0);
    } else {
      gl.uniform2f(q.uHalfSize, 0.9 * zoom * halfW * (c.height / c.width), 0.9 * zoom);
      gl.uniform1i(q.uImage, 0);
    }
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    gl.disable(gl.BLEND);
  }
}

function flipRows(src, dst, rowBytes, rows) {
  for (let y = 0; y < rows; ++y) dst.set(src.subarray(y * rowBytes, (y + 1) * rowBytes), (rows - 1 - y) * rowBytes);
}
