// The fallback path: reconstruction in WebAssembly (the player library's scalar loop over the
// runtime basis), the image uploaded into the renderer's output texture. Used when the GPU path
// is unavailable (no shader, no float textures) or asked for with ?path=cpu.
export class CpuReconstructor {
  constructor(renderer) {
    this.renderer = renderer;
    this.name = 'cpu (wasm)';
  }

  // GPU memory this path holds: the output texture only.
  get gpuBytes() { return this.renderer.outputBytes; }

  // Reconstructs the pack's current scores into the output texture.
  reconstruct(pack) {
    this.renderer.uploadImage(pack.reconstructCpu());
  }

  dispose() {}
}
