// In-page checks driven by tests/web (and by hand): results are written as JSON into
// <pre id="result"> so a headless browser's --dump-dom carries them out.

// ?test=SPEC.json: SPEC = { tolerance, cases: [{ name, view | (azimuth, elevation, blend),
// reference }] }, reference: the raw RGBA8 image (top row first) the native C++ player
// reconstructs for the same case. Each case is reconstructed by the page's path, read back from
// the output texture with readPixels and compared per channel.
export async function runConformance(player, specUrl, resultElement) {
  const result = { ok: false, path: player.reconstructor.name, cases: [] };
  try {
    const spec = await (await fetch(specUrl)).json();
    const base = new URL(specUrl, location.href);
    result.tolerance = spec.tolerance;
    let ok = true;
    for (const c of spec.cases) {
      const views = c.view !== undefined
        ? player.pack.setView(c.view)
        : player.pack.setDirection(c.azimuth, c.elevation, c.blend === 'nearest' ? 0 : 1);
      player.reconstructor.reconstruct(player.pack);
      const got = player.renderer.readOutput();
      const response = await fetch(new URL(c.reference, base));
      if (!response.ok) throw new Error(`${c.reference}: HTTP ${response.status}`);
      const want = new Uint8Array(await response.arrayBuffer());
      const diff = compareImages(got, want);
      const pass = diff.sizeMatches && diff.maxDiff <= spec.tolerance;
      ok = ok && pass;
      result.cases.push({ name: c.name, views, pass, ...diff });
    }
    result.ok = ok;
  } catch (e) {
    result.error = e.message;
  }
  resultElement.textContent = JSON.stringify(result);
  await report(result);
}

function compareImages(got, want) {
  if (got.length !== want.length) return { sizeMatches: false, maxDiff: 255, over: got.length, meanDiff: 255 };
  let maxDiff = 0, over1 = 0, sum = 0, nonZero = 0;
  for (let i = 0; i < got.length; ++i) {
    const d = Math.abs(got[i] - want[i]);
    if (d > maxDiff) maxDiff = d;
    if (d > 1) ++over1;
    if (want[i]) ++nonZero;
    sum += d;
  }
  return { sizeMatches: true, maxDiff, valuesOver1: over1, meanDiff: sum / got.length, nonZeroValues: nonZero };
}

// ?bench=N: N frames of an orbit (azimuth +1° a frame, blended), each a full frame (blend,
// reconstruct, draw), back to back; the GPU is drained (readPixels of one pixel) at the end so
// the time covers the work, not just its submission.
export async function runBench(player, frames, resultElement) {
  const gl = player.renderer.gl;
  const o = player.orbit;
  const drain = () => gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
  const frame = (i) => {
    const az = o.azimuth + i, el = o.elevation + 10 * Math.sin(i * 0.05);
    player.renderDirection(az, el, player.mode);
    player.renderer.drawScene(az, el, o.zoom);
  };
  for (let i = 0; i < 10; ++i) frame(i); // warm-up: shader compilation, first uploads
  drain();
  const times = [];
  const t0 = performance.now();
  for (let i = 0; i < frames; ++i) {
    const f0 = performance.now();
    frame(i);
    drain(); // per-frame sync: a frame's time is its own work, as a vsynced frame would be
    times.push(performance.now() - f0);
  }
  const total = performance.now() - t0;
  times.sort((a, b) => a - b);
  // Where a frame goes, each stage drained on its own (so the sum exceeds a pipelined frame).
  const stages = { blendMs: 0, reconstructMs: 0, drawMs: 0 };
  const stageFrames = Math.min(frames, 60);
  for (let i = 0; i < stageFrames; ++i) {
    const az = o.azimuth + i, el = o.elevation;
    let t = performance.now();
    player.pack.setDirection(az, el, player.mode);
    stages.blendMs += performance.now() - t;
    t = performance.now();
    player.reconstructor.reconstruct(player.pack);
    drain();
    stages.reconstructMs += performance.now() - t;
    t = performance.now();
    player.renderer.drawScene(az, el, o.zoom);
    drain();
    stages.drawMs += performance.now() - t;
  }
  for (const k of Object.keys(stages)) stages[k] /= stageFrames;
  const result = {
    ok: true, path: player.reconstructor.name, frames, canvas: [player.canvas.width, player.canvas.height],
    image: [player.pack.width, player.pack.height], totalMs: total, meanMs: total / frames,
    medianMs: times[Math.floor(frames / 2)], p95Ms: times[Math.floor(frames * 0.95)], fps: 1000 * frames / total,
    stages, gpuBytes: player.reconstructor.gpuBytes, renderer: gl.getParameter(gl.RENDERER),
  };
  resultElement.textContent = JSON.stringify(result);
  await report(result);
}

// ?report=PATH: also POST the result there (tests/web/bench_web_player.py's server). Timings need
// it: --dump-dom only waits for the page under --virtual-time-budget, which freezes
// performance.now().
async function report(result) {
  const path = new URLSearchParams(location.search).get('report');
  if (path) await fetch(path, { method: 'POST', body: JSON.stringify(result) });
}
