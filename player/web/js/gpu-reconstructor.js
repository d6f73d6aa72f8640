// The GPU path: the pack's texture plan (GpuLayout, computed by the player library in wasm)
// uploaded once, and the shared shader's reconstruction pass (shaders/reconstruct.glsl,
// EP_RECONSTRUCT_VS/FS, the same source as the desktop player) drawn into the output texture.
// Per view only the coefficients texture (one float a basis row; RGBA a texel row for Nibble4) is uploaded; the scores it is
// filled from are decoded (and blended) on the CPU by the player library.
import { compileProgram, fetchSharedShader, sharedStage, kShaderUrl } from './renderer.js';

const kPhoneTextureSide = 4096; // the common mobile limit; the plan never exceeds it

export class GpuReconstructor {
  static async create(renderer, pack, format) {
    if (!pack.hasGpuLayout) throw new Error('this WebAssembly build has no GPU layout');
    const source = renderer.sharedSource ?? await fetchSharedShader();
    return new GpuReconstructor(renderer, pack, source, format);
  }

  constructor(renderer, pack, source, format) {
    const gl = renderer.gl;
    this.renderer = renderer;
    this.gl = gl;
    const side = Math.min(kPhoneTextureSide, gl.getParameter(gl.MAX_TEXTURE_SIZE),
                          gl.getParameter(gl.MAX_3D_TEXTURE_SIZE));
    const plan = pack.buildGpuLayout(format, side);
    if (plan.basis[2] > gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS))
      throw new Error(`${pack.name}: the basis needs ${plan.basis[2]} texture layers, this GPU has fewer`);
    this.plan = plan;
    this.name = `gpu (WebGL2, ${plan.format})`;
    const perChannel = plan.texelChannels === 1;
    const nibble = plan.format.startsWith('nibble4'); // nibble4, nibble4w
    const defines = [...(perChannel ? ['EP_PER_CHANNEL'] : []), ...(nibble ? ['EP_NIBBLE'] : [])];
    this.program = compileProgram(gl, sharedStage(source, 'EP_RECONSTRUCT_VS', defines),
                                  sharedStage(source, 'EP_RECONSTRUCT_FS', defines), `${kShaderUrl} (reconstruct)`);

    // Basis: a 2D array of RGBA16F / R16F, RGBA8_SNORM / R8_SNORM or (Nibble4) RGBA16UI / R16UI texels.
    const [bw, bh, layers] = plan.basis;
    const fp16 = plan.format === 'fp16';
    let internal = fp16 ? (perChannel ? gl.R16F : gl.RGBA16F) : (perChannel ? gl.R8_SNORM : gl.RGBA8_SNORM);
    let pixelFormat = perChannel ? gl.RED : gl.RGBA;
    let type = fp16 ? gl.HALF_FLOAT : gl.BYTE;
    if (nibble) {
      internal = perChannel ? gl.R16UI : gl.RGBA16UI;
      pixelFormat = perChannel ? gl.RED_INTEGER : gl.RGBA_INTEGER;
      type = gl.UNSIGNED_SHORT;
    }
    this.basis = this.texture(gl.TEXTURE_2D_ARRAY);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, internal, bw, bh, layers);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, 0, bw, bh, layers, pixelFormat, type, pack.gpuBasis());
    pack.releaseGpuBasis(); // the GPU holds it now

    const [cw, ch] = plan.coefficients;
    this.coefficients = this.texture(gl.TEXTURE_2D);
    this.coefficientFormat = plan.coefficientChannels === 4 ? gl.RGBA : gl.RED;
    gl.texStorage2D(gl.TEXTURE_2D, 1, plan.coefficientChannels === 4 ? gl.RGBA32F : gl.R32F, cw, ch);
    const [tw, th] = plan.blockTable;
    this.blockTable = this.texture(gl.TEXTURE_2D);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32UI, tw, th);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, tw, th, gl.RGBA_INTEGER, gl.UNSIGNED_INT, pack.gpuBlockTable());
    const [mw, mh] = plan.cellMap;
    this.cellMap = this.texture(gl.TEXTURE_2D);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.R32UI, mw, mh);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, mw, mh, gl.RED_INTEGER, gl.UNSIGNED_INT, pack.gpuCellMap());

    const u = (n) => gl.getUniformLocation(this.program, n);
    gl.useProgram(this.program);
    gl.uniform1i(u('uBasis'), 0);
    gl.uniform1i(u('uCoefficients'), 1);
    gl.uniform1i(u('uBlockTable'), 2);
    gl.uniform1i(u('uCellMap'), 3);
    gl.uniform4i(u('uImage'), plan.imageWidth, plan.imageHeight, plan.cellSize, plan.blocksPerCell);
    gl.uniform4i(u('uLayout'), plan.basisWidthLog2, bh, Math.log2(cw), Math.log2(tw));
    const error = gl.getError();
    if (error !== gl.NO_ERROR) throw new Error(`${pack.name}: GPU upload failed (GL error 0x${error.toString(16)})`);
  }

  texture(target) {
    const gl = this.gl;
    const t = gl.createTexture();
    gl.bindTexture(target, t);
    // texelFetch only, but a texture is incomplete with a mipmapping filter and no mipmaps.
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    return t;
  }

  // GPU memory this path holds: the plan's textures, output included (GpuLayout::gpuBytes).
  get gpuBytes() { return this.plan.gpuBytes; }

  // Uploads the current scores' coefficients and runs the reconstruction pass.
  reconstruct(pack) {
    const gl = this.gl, o = this.renderer.output, [cw, ch] = this.plan.coefficients;
    const coefficients = pack.gpuCoefficients();
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, this.coefficients);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, cw, ch, this.coefficientFormat, gl.FLOAT, coefficients);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, this.basis);
    gl.activeTexture(gl.TEXTURE2);
    gl.bindTexture(gl.TEXTURE_2D, this.blockTable);
    gl.activeTexture(gl.TEXTURE3);
    gl.bindTexture(gl.TEXTURE_2D, this.cellMap);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, o.framebuffer);
    gl.viewport(0, 0, o.width, o.height);
    gl.disable(gl.BLEND);
    gl.useProgram(this.program);
    gl.bindVertexArray(this.renderer.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  dispose() {
    const gl = this.gl;
    for (const t of [this.basis, this.coefficients, this.blockTable, this.cellMap]) gl.deleteTexture(t);
    gl.deleteProgram(this.program);
  }
}
