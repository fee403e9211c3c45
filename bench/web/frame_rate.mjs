// Frame timing of the run viewer in headless Chromium: a robot run's recorded gait replayed
// (issue 16's goal: 60 frames per second for a 10 x 10 x 10 robot), and the interactive grid's
// first paint and next iteration, for shapes and for beams. Chromium's own frame clock (requestAnimationFrame times).
//
//   node bench/web/frame_rate.mjs build/cli/evovox build/web-npm/node_modules/playwright-core/index.mjs /usr/bin/chromium
import { execFileSync, spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const [evovoxArg, playwright, chromiumPath] = process.argv.slice(2);
const evovox = path.resolve(evovoxArg);
const { chromium } = await import(path.resolve(playwright));
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'evovox-fps-'));
execFileSync(evovox, 'robot --shape 10x10x10 --generations 1 --population 2 --cycles 4 --threads 2 --quiet --out robot'.split(' '),
             { cwd: work });
const server = spawn(evovox, ['serve', 'robot', '--interactive', 'session', '--port', '0'], { cwd: work });
const base = await new Promise((resolve) => {
  let out = '';
  server.stdout.on('data', (d) => { out += d; const m = out.match(/at (http:\/\/[0-9.]+:\d+)\//); if (m) resolve(m[1]); });
});
const browser = await chromium.launch({ executablePath: chromiumPath,
  args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const page = await browser.newPage({ viewport: { width: 1100, height: 900 } });
await page.goto(`${base}/?run=0`);
await page.waitForFunction(() => window.evovoxViewer && window.evovoxViewer.ready, null, { timeout: 60000 });
await page.waitForTimeout(4000);
const times = await page.evaluate(() => window.evovoxViewer.frameTimes);
await page.close();  // its animation would share the browser with the grid's
const gaps = times.slice(1).map((t, i) => t - times[i]).sort((a, b) => a - b);
const voxels = (fs.readFileSync(path.join(work, 'robot', 'best_frames.csv'), 'utf8').match(/\n0,/g) || []).length;
const mean = (1000 * (times.length - 1)) / (times[times.length - 1] - times[0]);
console.log(`robot replay, ${voxels} voxels: median frame interval ${gaps[gaps.length >> 1].toFixed(2)} ms ` +
            `(${(1000 / gaps[gaps.length >> 1]).toFixed(1)} frames/s), 95th percentile ${gaps[Math.floor(gaps.length * 0.95)].toFixed(2)} ms, ` +
            `${mean.toFixed(1)} frames/s over the last ${times.length} frames`);
// The ceiling this browser sets: a bare WebGL canvas of the same size that only clears itself
// each frame (no three.js, no scene), on the same clock.
const bare = await browser.newPage({ viewport: { width: 1100, height: 900 } });
await bare.goto(`${base}/static/viewer.css`);  // any page of the server: a blank document to draw in
const bareGaps = await bare.evaluate(() => new Promise((resolve) => {
  document.body.innerHTML = '<canvas width="720" height="420"></canvas>';
  const gl = document.querySelector('canvas').getContext('webgl2');
  const times = [];
  const tick = (now) => {
    gl.clearColor((times.length % 60) / 60, 0.5, 0.5, 1);
    gl.clear(gl.COLOR_BUFFER_BIT);
    times.push(now);
    if (times.length < 150) requestAnimationFrame(tick);
    else resolve(times.slice(1).map((t, i) => t - times[i]).sort((a, b) => a - b));
  };
  requestAnimationFrame(tick);
}));
await bare.close();
console.log(`bare WebGL canvas (clears only): median frame interval ${bareGaps[bareGaps.length >> 1].toFixed(2)} ms ` +
            `(${(1000 / bareGaps[bareGaps.length >> 1]).toFixed(1)} frames/s)`);
// Three sessions' first paint and first iteration (the pointer resting on the middle design).
async function iterations(url, label) {
  for (let k = 0; k < 3; ++k) {
    const p = await browser.newPage({ viewport: { width: 1200, height: 760 } });
    await p.goto(`${url}/interactive`);
    await p.waitForFunction(() => window.evovoxInteractive && window.evovoxInteractive.ready, null, { timeout: 60000 });
    const first = await p.evaluate(() => window.evovoxInteractive.timings);
    await p.mouse.move(600, 400);
    await p.waitForFunction(() => window.evovoxInteractive.iterations === 1, null, { timeout: 20000 });
    const next = await p.evaluate(() => window.evovoxInteractive.timings);
    console.log(`${label}: first paint ${first.firstPaintMs.toFixed(0)} ms after navigation; next iteration ` +
                `${next.lastIterationMs.toFixed(0)} ms after the dwell ended (server ${next.lastRequestMs.toFixed(0)} ms, ` +
                `drawing ${next.lastBuildMs.toFixed(0)} ms)`);
    await p.close();
  }
}
await iterations(base, 'interactive grid of shapes (15 surfaces)');
// A session of beams: each set needs 15 modal solves (40 x 10, 3 modes) on the server.
const beams = spawn(evovox, ['serve', '--interactive', 'beams', '--kind', 'beams', '--port', '0'], { cwd: work });
const beamsBase = await new Promise((resolve) => {
  let out = '';
  beams.stdout.on('data', (d) => { out += d; const m = out.match(/interactive evolution at (http:\/\/[0-9.]+:\d+)\//); if (m) resolve(m[1]); });
});
await iterations(beamsBase, 'interactive beams (15 modal solves on the server)');
beams.kill('SIGTERM');
await browser.close();
server.kill('SIGTERM');
fs.rmSync(work, { recursive: true, force: true });
