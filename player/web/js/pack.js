// The pack, as the C++ player library (compiled to WebAssembly) reads it. No pack parsing
// happens in JavaScript: every byte of the file goes through PlayerPack::fromBytes, and errors
// come back as the library's one-line message ("engine.epk: section QSCR: checksum mismatch").
import createEigenpackModule from '../eigenpack_player.js';

let modulePromise = null;

// The WebAssembly module, loaded once per page.
export function loadPlayerModule() {
  if (!modulePromise) modulePromise = createEigenpackModule();
  return modulePromise;
}

export class PackError extends Error {}

export const BlendMode = Object.freeze({ Nearest: 0, Bilinear: 1 });

export class Pack {
  constructor(mod, handle, name) {
    this.mod = mod;
    this.handle = handle;
    this.name = name;
    this.info = JSON.parse(mod.UTF8ToString(mod._epw_info(handle)));
    this.gpu = null;
  }

  // Parses `bytes` (an ArrayBuffer or Uint8Array). basisFp32: keep the runtime basis in fp32.
  static open(mod, bytes, name, { basisFp32 = false } = {}) {
    const data = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
    const dataPtr = mod._malloc(Math.max(1, data.length));
    const nameLen = mod.lengthBytesUTF8(name) + 1;
    const namePtr = mod._malloc(nameLen);
    try {
      mod.HEAPU8.set(data, dataPtr);
      mod.stringToUTF8(name, namePtr, nameLen);
      const handle = mod._epw_open(dataPtr, data.length, namePtr, basisFp32 ? 1 : 0);
      if (!handle) throw new PackError(lastError(mod, name));
      return new Pack(mod, handle, name);
    } finally {
      mod._free(dataPtr);
      mod._free(namePtr);
    }
  }

  close() {
    if (this.handle) this.mod._epw_close(this.handle);
    this.handle = 0;
  }

  get width() { return this.info.width; }
  get height() { return this.info.height; }
  get viewCount() { return this.info.viewCount; }

  // Blends the scores for a direction (degrees). Returns the stored views it used.
  setDirection(azimuthDeg, elevationDeg, mode) {
    const n = this.mod._epw_set_direction(this.handle, azimuthDeg, elevationDeg, mode);
    if (!n) throw new PackError(lastError(this.mod, this.name));
    return this.blendedViews(n);
  }

  // One stored view's scores, unblended.
  setView(view) {
    if (!this.mod._epw_set_view(this.handle, view)) throw new PackError(lastError(this.mod, this.name));
    return this.blendedViews(1);
  }

  blendedViews(n) {
    const views = [];
    for (let i = 0; i < n; ++i)
      views.push({ index: this.mod._epw_blend_view(this.handle, i), weight: this.mod._epw_blend_weight(this.handle, i) });
    return views;
  }

  // CPU fallback: the current scores reconstructed in wasm, RGBA8 premultiplied, top row first.
  // The returned view aliases the module's heap: upload it before the next call.
  reconstructCpu() {
    const ptr = this.mod._epw_reconstruct_rgba8(this.handle);
    if (!ptr) throw new PackError(lastError(this.mod, this.name));
    return new Uint8Array(this.mod.HEAPU8.buffer, ptr, this.width * this.height * 4);
  }

  get hasGpuLayout() { return this.mod._epw_has_gpu_layout() === 1; }

  // The texture plan (GpuLayout): sizes and formats; format 'fp16', 'snorm8', 'nibble4' or 'nibble4w'.
  buildGpuLayout(format, maxTextureSide) {
    const code = { fp16: 0, snorm8: 1, nibble4: 2, nibble4w: 3 }[format];
    if (code === undefined) throw new PackError(`${this.name}: unknown GPU basis format '${format}'`);
    const ptr = this.mod._epw_gpu_build(this.handle, code, maxTextureSide);
    if (!ptr) throw new PackError(lastError(this.mod, this.name));
    this.gpu = JSON.parse(this.mod.UTF8ToString(ptr));
    return this.gpu;
  }

  // Texel data of the plan, as views into the module's heap (upload before the next call).
  gpuBasis() {
    const g = this.gpu;
    const count = g.basis[0] * g.basis[1] * g.basis[2] * g.texelChannels;
    const ptr = this.mod._epw_gpu_basis(this.handle);
    // fp16 bits and Nibble4's words are 16 bits a value, SNORM8 levels one byte.
    if (g.format === 'snorm8') return new Int8Array(this.mod.HEAPU8.buffer, ptr, count);
    return new Uint16Array(this.mod.HEAPU8.buffer, ptr, count);
  }
  gpuBlockTable() {
    const [w, h] = this.gpu.blockTable;
    return new Uint32Array(this.mod.HEAPU8.buffer, this.mod._epw_gpu_block_table(this.handle), w * h * 4);
  }
  gpuCellMap() {
    const [w, h] = this.gpu.cellMap;
    return new Uint32Array(this.mod.HEAPU8.buffer, this.mod._epw_gpu_cell_map(this.handle), w * h);
  }
  releaseGpuBasis() { this.mod._epw_gpu_release_basis(this.handle); }
  // CPU bytes the player keeps now (drops once the GPU holds the basis).
  get cpuBytes() { return this.mod._epw_cpu_bytes(this.handle); }
  // The per-view upload for the current scores.
  gpuCoefficients() {
    const [w, h] = this.gpu.coefficients;
    const ptr = this.mod._epw_gpu_coefficients(this.handle);
    if (!ptr) throw new PackError(lastError(this.mod, this.name));
    return new Float32Array(this.mod.HEAPU8.buffer, ptr, w * h * this.gpu.coefficientChannels);
  }
}

function lastError(mod, name) {
  const message = mod.UTF8ToString(mod._epw_last_error());
  return message || `${name}: unknown error`;
}
