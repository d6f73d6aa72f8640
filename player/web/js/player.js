// The web player: loads the WebAssembly player library, opens a pack (drag-and-drop, or
// ?pack=URL), orbits it and reconstructs the current direction on the GPU (the shared shader)
// or, as the fallback, in WebAssembly. Query options:
//   pack=URL  (default: the pack player-config.json names, as export-web writes it)
//   az=DEG el=DEG zoom=Z  blend=nearest|bilinear  path=gpu|cpu  format=auto|fp16|snorm8|nibble4|nibble4w
//   test=URL  (tests/web: renders the cases a JSON spec lists, compares with reference images)
//   bench=N   (renders N frames of an orbit back to back and reports the frame time)
import { loadPlayerModule, Pack, BlendMode } from './pack.js';
import { Renderer, fetchSharedShader } from './renderer.js';
import { CpuReconstructor } from './cpu-reconstructor.js';
import { GpuReconstructor } from './gpu-reconstructor.js';
import { OrbitControls } from './orbit.js';
import { runConformance, runBench } from './page-tests.js';

const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);

class Player {
  constructor(canvas, sharedSource) {
    this.canvas = canvas;
    this.renderer = new Renderer(canvas, sharedSource);
    this.renderer.sharedSource = sharedSource;
    this.pack = null;
    this.reconstructor = null;
    this.mode = params.get('blend') === 'nearest' ? BlendMode.Nearest : BlendMode.Bilinear;
    this.dirty = true;
    this.views = [];
    this.frameMs = 0;
    this.reconstructMs = 0;
    this.lastFrame = 0;
    this.orbit = new OrbitControls(canvas, {
      azimuth: Number(params.get('az') ?? 30), elevation: Number(params.get('el') ?? 15),
      zoom: Number(params.get('zoom') ?? 0.8), onChange: () => { this.dirty = true; },
    });
    this.resize();
    window.addEventListener('resize', () => { this.resize(); this.dirty = true; });
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    this.canvas.width = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    this.canvas.height = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
  }

  async open(bytes, name) {
    const mod = await loadPlayerModule();
    const pack = Pack.open(mod, bytes, name);
    if (this.reconstructor) this.reconstructor.dispose();
    if (this.pack) this.pack.close();
    this.pack = pack;
    this.renderer.setImageSize(pack.width, pack.height);
    this.reconstructor = await this.chooseReconstructor(pack);
    this.dirty = true;
    showError('');
  }

  // The GPU path when the module has the texture plan, the shader loads and compiles; else the
  // CPU path, with the reason in the HUD.
  async chooseReconstructor(pack) {
    if (params.get('path') !== 'cpu' && this.renderer.sharedSource) {
      this.fallbackReason = '';
      try {
        // format=auto (the default): the smallest basis format that keeps this pack's quality
        // (chooseGpuBasisFormat in the player library); fp16 / snorm8 / nibble4 / nibble4w force one.
        const asked = params.get('format') ?? 'auto';
        const format = asked === 'auto' ? (pack.info.recommendedFormat ?? 'fp16') : asked;
        return await GpuReconstructor.create(this.renderer, pack, format);
      } catch (e) {
        this.fallbackReason = e.message;
        if (params.get('path') === 'gpu') throw e; // asked for the GPU path: say why it failed
        console.warn(`GPU path unavailable, using the CPU path: ${e.message}`);
      }
    }
    return new CpuReconstructor(this.renderer);
  }

  // Blends the scores for a direction and reconstructs it; returns the reconstruction's ms.
  // With sync, waits for the GPU (a one-pixel readPixels), so the figure is the work done rather
  // than its submission; WebGL2 has no portable timer query (SwiftShader exposes none).
  renderDirection(azimuth, elevation, mode, sync = false) {
    const t0 = performance.now();
    this.views = this.pack.setDirection(azimuth, elevation, mode);
    this.reconstructor.reconstruct(this.pack);
    if (sync) this.renderer.drain();
    return performance.now() - t0;
  }

  frame(now) {
    if (this.lastFrame) this.frameMs = 0.9 * this.frameMs + 0.1 * (now - this.lastFrame);
    this.lastFrame = now;
    if (this.pack && this.dirty) {
      try {
        this.reconstructMs = this.renderDirection(this.orbit.azimuth, this.orbit.elevation, this.mode, true);
      } catch (e) {
        showError(e.message);
      }
      this.dirty = false;
    }
    this.renderer.drawScene(this.orbit.azimuth, this.orbit.elevation, this.orbit.zoom);
    this.updateHud();
  }

  updateHud() {
    const hud = $('hud');
    if (!this.pack) {
      hud.textContent = 'drop a .epk pack here, or open ?pack=URL';
      return;
    }
    const p = this.pack, info = p.info, o = this.orbit;
    // The view that weighs most (the nearest one), then every blended view's weight.
    const first = this.views.reduce((best, v) => (!best || v.weight > best.weight ? v : best), null);
    const [az0, el0] = first ? info.views[first.index] : [0, 0];
    const weights = this.views.map((v) => `${v.index}:${v.weight.toFixed(2)}`).join(' ');
    const mode = this.mode === BlendMode.Nearest ? 'nearest' : 'bilinear';
    hud.textContent = [
      `${p.name}  ${info.width}×${info.height}, ${info.viewCount} views, cell ${info.cellSize}, k ≤ ${info.maxK}`,
      `frame ${this.frameMs.toFixed(1)} ms  reconstruction ${this.reconstructMs.toFixed(1)} ms  ${this.reconstructor.name}`,
      `GPU ${mib(this.reconstructor.gpuBytes)}  CPU ${mib(this.pack.cpuBytes)}  file ${mib(info.fileBytes)}`,
      `camera az ${o.azimuth.toFixed(1)}°  el ${o.elevation.toFixed(1)}°  zoom ${o.zoom.toFixed(2)}`,
      first ? `view #${first.index} (${az0.toFixed(1)}°, ${el0.toFixed(1)}°)  ${mode} (B)` : '',
      `weights ${weights}`,
      ...(this.fallbackReason ? [`GPU path off: ${this.fallbackReason}`] : []),
    ].join('\n');
  }

  toggleBlend() {
    this.mode = this.mode === BlendMode.Nearest ? BlendMode.Bilinear : BlendMode.Nearest;
    this.dirty = true;
  }
}

function mib(bytes) { return `${(bytes / (1024 * 1024)).toFixed(2)} MiB`; }

function showError(message) {
  const e = $('error');
  e.textContent = message;
  e.hidden = !message;
}

async function fetchPack(url) {
  const name = decodeURIComponent(new URL(url, location.href).pathname.split('/').pop() || url);
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    throw new Error(`${name}: cannot fetch (${e.message})`);
  }
  if (!response.ok) throw new Error(`${name}: HTTP ${response.status} ${response.statusText}`);
  return { bytes: await response.arrayBuffer(), name };
}

// The pack `eigenpack export-web` wrote beside the page (player-config.json), if any.
async function configuredPack() {
  try {
    const response = await fetch('player-config.json');
    return response.ok ? (await response.json()).pack ?? null : null;
  } catch {
    return null;
  }
}

async function main() {
  let player, sharedSource = null, shaderError = '';
  try {
    sharedSource = await fetchSharedShader();
  } catch (e) {
    shaderError = e.message; // the CPU path and the built-in background still work
  }
  try {
    player = new Player($('view'), sharedSource);
    if (shaderError) player.fallbackReason = shaderError;
  } catch (e) {
    showError(e.message);
    $('result').textContent = JSON.stringify({ ok: false, error: e.message });
    return;
  }
  window.eigenpackPlayer = player; // for the console and for tests
  window.addEventListener('keydown', (e) => { if (e.key === 'b' || e.key === 'B') player.toggleBlend(); });
  document.addEventListener('dragover', (e) => e.preventDefault());
  document.addEventListener('drop', async (e) => {
    e.preventDefault();
    const file = e.dataTransfer.files[0];
    if (!file) return;
    try {
      await player.open(await file.arrayBuffer(), file.name);
    } catch (err) {
      showError(err.message);
    }
  });

  const packUrl = params.get('pack') ?? await configuredPack();
  if (packUrl) {
    try {
      const { bytes, name } = await fetchPack(packUrl);
      await player.open(bytes, name);
    } catch (e) {
      showError(e.message);
      $('result').textContent = JSON.stringify({ ok: false, error: e.message });
      return;
    }
  }
  if (params.get('test')) {
    await runConformance(player, params.get('test'), $('result'));
  } else if (params.get('bench')) {
    await runBench(player, Number(params.get('bench')), $('result'));
  }
  // ?ready=PATH: orbit into the requested direction over 60 real frames (so the HUD's figures are
  // measured ones), then POST to PATH -- tests/web/bench_web_player.py takes its screenshot then.
  const ready = params.get('ready');
  const target = { azimuth: player.orbit.azimuth, elevation: player.orbit.elevation };
  let frames = 0;
  const loop = (now) => {
    if (ready && frames <= 60) player.orbit.set(target.azimuth - (60 - frames) * 0.5, target.elevation);
    player.frame(now);
    if (ready && ++frames === 64) fetch(ready, { method: 'POST', body: '{}' });
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}

main();
