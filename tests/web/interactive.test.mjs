// Chapter 8's interactive evolution in headless Chromium: the 3 x 5 grid, looking time (the
// pointer's dwell) ending an iteration at 1.5 s, clicks, S and Q, and a session that survives a
// page reload and a server restart, webcam gaze (webgazer over Chromium's fake camera) with its
// calibration, sessions of robots and beams, and a design's closer look with its files. Run as viewer.test.mjs is (tests/CMakeLists.txt).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const evovox = process.env.EVOVOX;
const { chromium } = await import(process.env.PLAYWRIGHT);
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'evovox-interactive-'));
const sessionDir = path.join(work, 'session');
let server, base, browser, page;
const outside = [];  // requests that left the machine (there must be none: no CDN)

// `evovox serve --interactive` with `args`; resolves to [process, its address].
function spawnSession(args) {
  const proc = spawn(evovox, ['serve', '--interactive', ...args, '--port', '0']);
  return new Promise((resolve, reject) => {
    let out = '';
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/interactive evolution at (http:\/\/[0-9.]+:\d+)\//);
      if (m) resolve([proc, m[1]]);
    });
    proc.on('exit', (code) => reject(new Error(`evovox serve exited with ${code}: ${out}`)));
  });
}

async function startServer() {
  let url;
  [server, url] = await spawnSession([sessionDir, '--grid', '8x8x8']);
  return url;
}

before(async () => {
  base = await startServer();
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM,
    args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--use-fake-device-for-media-stream', '--use-fake-ui-for-media-stream'],
  });
  const context = await browser.newContext({ viewport: { width: 1200, height: 760 }, acceptDownloads: true });
  await context.grantPermissions(['camera']);
  page = await context.newPage();
  page.on('request', (r) => { if (!/^(http:\/\/127\.0\.0\.1|blob:|data:)/.test(r.url())) outside.push(r.url()); });
  page.on('pageerror', (e) => { throw e; });
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
  fs.rmSync(work, { recursive: true, force: true });
});

async function open() {
  await page.goto(`${base}/interactive`);
  await page.waitForFunction(() => window.evovoxInteractive && window.evovoxInteractive.ready, null, { timeout: 30000 });
}
const ui = () => page.evaluate(() => {
  const u = window.evovoxInteractive;
  return { run: u.state.run, iteration: u.state.iteration, ids: u.state.designs.map((d) => d.id),
           parents: u.state.designs.map((d) => d.parents), iterations: u.iterations, timings: u.timings };
});
const session = () => JSON.parse(fs.readFileSync(path.join(sessionDir, 'session.json'), 'utf8'));

// The centre of grid cell k (row-major, 3 rows of 5) in page coordinates.
async function cellCentre(k) {
  const box = await page.locator('#designs').boundingBox();
  return { x: box.x + ((k % 5) + 0.5) * box.width / 5, y: box.y + (Math.floor(k / 5) + 0.5) * box.height / 3 };
}

test('the grid shows 15 designs', async () => {
  await open();
  const state = await ui();
  assert.equal(state.ids.length, 15);
  assert.deepEqual(state.ids.slice(0, 2), ['0-0-0', '0-0-1']);
  const drawn = await page.evaluate(() => {
    const view = document.getElementById('designs');
    const c = document.createElement('canvas');
    c.width = view.width; c.height = view.height;
    const g = c.getContext('2d');
    g.drawImage(view, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] + d[i + 1] + d[i + 2] > 60) lit += 1;
    return lit / (d.length / 4);
  });
  assert.ok(drawn > 0.03, `designs cover ${drawn} of the black grid`);
  console.log(`# first paint ${state.timings.firstPaintMs.toFixed(0)} ms after navigation, 15 surfaces built in ${state.timings.firstBuildMs.toFixed(0)} ms`);
});

test('looking at one design for 1.5 s ends the iteration and the next descends from it', async () => {
  const target = await cellCentre(7);
  const t0 = Date.now();
  await page.mouse.move(target.x, target.y);
  await page.waitForFunction(() => window.evovoxInteractive.iterations === 1, null, { timeout: 15000 });
  const elapsed = Date.now() - t0;
  await page.mouse.move(5, 5);  // off the grid: no more looking time
  assert.ok(elapsed >= 1400, `the iteration ended after ${elapsed} ms`);
  const state = await ui();
  assert.equal(state.iteration, 1);
  assert.deepEqual(state.parents[0], ['0-0-7'], 'the looked-at design is kept');
  const shown = session().history[0].designs;
  assert.ok(shown[7].fitness >= 1.5, `its fitness is its looking time (${shown[7].fitness} s)`);
  for (let k = 0; k < 15; ++k) if (k !== 7) assert.equal(shown[k].fitness, 0, `design ${k} was not looked at`);
  console.log(`# next iteration on screen ${state.timings.lastIterationMs.toFixed(0)} ms after the dwell ended (server ${state.timings.lastRequestMs.toFixed(0)} ms)`);
});

test('clicks: right-click adds to the preferred set, left-click chooses and advances', async () => {
  await page.selectOption('#signal', 'clicks');
  for (const k of [1, 3]) {
    const c = await cellCentre(k);
    await page.mouse.click(c.x, c.y, { button: 'right' });
  }
  const chosen = await cellCentre(4);
  await page.mouse.click(chosen.x, chosen.y);
  await page.waitForFunction(() => window.evovoxInteractive.iterations === 2, null, { timeout: 15000 });
  const entry = session().history[1];
  assert.equal(entry.signal, 'clicks');
  assert.deepEqual(entry.designs.map((d) => d.fitness), [0, 1, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
});

test('S saves the set: its picture and every genome', async () => {
  await page.keyboard.press('s');
  const file = path.join(sessionDir, 'saved', 'run-0-iteration-2');
  await page.waitForFunction(() => /saved run-0-iteration-2/.test(document.getElementById('note').textContent), null,
                             { timeout: 10000 });
  const png = fs.readFileSync(`${file}.png`);
  assert.equal(png.subarray(1, 4).toString(), 'PNG');
  assert.equal(JSON.parse(fs.readFileSync(`${file}.json`, 'utf8')).designs.length, 15);
});

test('a reload and a server restart resume the session', async () => {
  const before = await ui();
  await page.reload();
  await page.waitForFunction(() => window.evovoxInteractive.ready, null, { timeout: 30000 });
  assert.deepEqual((await ui()).ids, before.ids);
  server.kill('SIGTERM');
  await new Promise((resolve) => server.on('exit', resolve));
  base = await startServer();
  await open();
  const after = await ui();
  assert.equal(after.iteration, 2);
  assert.deepEqual(after.ids, before.ids);
  assert.deepEqual(after.parents, before.parents);
});

test('Q ends the run and starts a new one', async () => {
  await page.keyboard.press('q');
  await page.waitForFunction(() => window.evovoxInteractive.state.run === 1, null, { timeout: 10000 });
  const state = await ui();
  assert.equal(state.iteration, 0);
  assert.equal(state.ids[0], '1-0-0');
  assert.equal(session().history.at(-1).ended, true);
});

test('B branches from the pointed design, L shows its lineage, E downloads it as a layout', async () => {
  await page.selectOption('#signal', 'clicks');  // pointing without gathering looking time
  const c4 = await cellCentre(4);
  await page.mouse.move(c4.x, c4.y);
  const runBefore = (await ui()).run;
  await page.keyboard.press('b');
  await page.waitForFunction((r) => window.evovoxInteractive.state.run === r + 1, runBefore, { timeout: 10000 });
  const state = await ui();
  const origin = `${runBefore}-0-4`;
  assert.ok(state.parents.every((p) => p.length === 1 && p[0] === origin), 'every design descends from the branch point');
  const c0 = await cellCentre(0);
  await page.mouse.move(c0.x, c0.y);
  await page.waitForFunction((o) => document.getElementById('note').textContent.includes(`starts from ${o}`), origin,
                             { timeout: 10000 });
  await page.keyboard.press('l');
  const expected = `${state.ids[0]} <- ${origin}`;
  await page.waitForFunction((e) => document.getElementById('note').textContent.startsWith(e), expected, { timeout: 10000 });
  const [download] = await Promise.all([page.waitForEvent('download'), page.keyboard.press('e')]);
  assert.equal(download.suggestedFilename(), `design-${state.ids[0]}.json`);
  const layout = JSON.parse(fs.readFileSync(await download.path(), 'utf8'));
  assert.equal(layout.format, 'evovox-layout');
  assert.equal(layout.materials, 'shapes');
  assert.deepEqual(layout.size, [8, 8, 8]);
  await page.mouse.move(5, 5);
});

test('webcam gaze: webgazer from this server, a 9-point calibration, then the gaze point gathers looking time', async () => {
  await page.selectOption('#signal', 'gaze');
  await page.waitForFunction(() => !document.getElementById('calibration').hidden ||
                             /unavailable/.test(document.getElementById('note').textContent), null, { timeout: 60000 });
  assert.equal(await page.locator('#calibration .dot').count(), 9, await page.textContent('#note'));
  // Clicks dispatched straight to the dots: webgazer's face mesh over the fake camera slows every
  // frame, and a pointer click would wait for the page to settle each time.
  for (let k = 0; k < 9; ++k) {
    for (let c = 0; c < 5; ++c) await page.locator('#calibration .dot').nth(k).dispatchEvent('click');
  }
  await page.waitForFunction(() => window.evovoxInteractive.gazeCalibrated, null, { timeout: 5000 });
  assert.equal(await page.locator('#calibration').isHidden(), true);
  // Chromium's fake camera shows no face, so webgazer predicts nothing: its loop is paused and the
  // test gives the listener the predictions a tracker would, on design 2.
  await page.evaluate(() => window.webgazer.pause());
  const before = (await ui()).iterations;
  const target = await cellCentre(2);
  const feeding = setInterval(() => page.evaluate((p) => window.evovoxInteractive.onGaze(p), target).catch(() => {}), 50);
  await page.waitForFunction((n) => window.evovoxInteractive.iterations === n + 1, before, { timeout: 15000 });
  clearInterval(feeding);
  const entry = session().history.at(-1);
  assert.equal(entry.signal, 'gaze');
  assert.ok(entry.designs[2].fitness >= 1.5);
  assert.deepEqual(outside, [], 'nothing was fetched from outside this server');
});

// A second server with a session of another kind; resolves to [process, its address].
const startKind = (kind, grid) => spawnSession([path.join(work, kind), '--kind', kind, '--grid', grid]);

// D on a design: the closer look opens with its files; returns what the page reports of it.
async function openDetail(k) {
  const c = await cellCentre(k);
  await page.mouse.move(c.x, c.y);
  await page.keyboard.press('d');
  await page.waitForFunction(() => window.evovoxInteractive.detail, null, { timeout: 60000 });
  return page.evaluate(() => { const d = window.evovoxInteractive.detail; return { id: d.id, files: d.files, modes: d.modes, frames: d.frames }; });
}

// Clicks the detail panel's link `label` and returns the downloaded file's name and bytes.
async function downloadFile(label) {
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#detail-files a', { hasText: label }).click()]);
  return { name: download.suggestedFilename(), bytes: fs.readFileSync(await download.path()) };
}

test('a session of robots: each design walks through its simulated gait, and looking time picks among them', async () => {
  const [robots, url] = await startKind('robots', '4x4x4');
  try {
    await page.goto(`${url}/interactive`);
    await page.waitForFunction(() => window.evovoxInteractive && window.evovoxInteractive.ready, null, { timeout: 60000 });
    const state = await page.evaluate(() => window.evovoxInteractive.state);
    assert.equal(state.kind, 'robots');
    assert.equal(state.designs.length, 15);
    const walking = state.designs.filter((d) => d.look && d.look.frames.length > 1);
    assert.ok(walking.length >= 10, `${walking.length} designs carry a simulated gait`);
    // The robots move: some robot's frame changes (waited for, as a loaded machine draws slowly).
    const a = await page.evaluate(() => window.evovoxInteractive.robotFrames());
    await page.waitForFunction((before) => window.evovoxInteractive.robotFrames().some((f, k) => f !== undefined && f !== before[k]),
                               a, { timeout: 10000 });
    const target = await cellCentre(3);
    await page.mouse.move(target.x, target.y);
    await page.waitForFunction(() => window.evovoxInteractive.iterations === 1, null, { timeout: 60000 });
    await page.mouse.move(5, 5);
    const next = await page.evaluate(() => window.evovoxInteractive.state);
    assert.equal(next.iteration, 1);
    assert.deepEqual(next.designs[0].parents, ['0-0-3']);
    assert.ok(next.designs[0].look.frames.length > 1);

    // D: the robot simulated for the whole evaluation (0.5 s settling, 10 cycles at 4 Hz, 30
    // frames/s: 91 frames, against 27 on the grid) walks in the panel, and its 3MF and VXA files
    // download.
    await page.selectOption('#signal', 'clicks');
    const walker = next.designs.findIndex((d) => d.look && d.look.frames.length > 1);
    const detail = await openDetail(walker);
    assert.equal(detail.id, next.designs[walker].id);
    assert.ok(detail.frames >= 85, `${detail.frames} frames`);
    const f0 = await page.evaluate(() => window.evovoxInteractive.detail.frame());
    await page.waitForFunction((f) => window.evovoxInteractive.detail.frame() !== f, f0, { timeout: 10000 });  // it walks
    assert.ok(detail.files.includes('3MF (one object per material)') && detail.files.includes('VXA (VoxCad, evosoro)'));
    const threeMf = await downloadFile('3MF');
    assert.equal(threeMf.name, `design-${detail.id}.3mf`);
    assert.equal(threeMf.bytes.subarray(0, 2).toString(), 'PK', '3MF is a zip package');
    const vxa = await downloadFile('VXA');
    assert.match(vxa.bytes.toString(), /<VXA Version=/);
    await page.keyboard.press('Escape');
    assert.equal(await page.evaluate(() => window.evovoxInteractive.detail), null);
  } finally {
    robots.kill('SIGTERM');
  }
});

test('a session of beams: each beam vibrates in its mode shapes, a mode can be chosen, and D shows ten with its STL files', async () => {
  const [beams, url] = await startKind('beams', '20x5x1');
  try {
    await page.goto(`${url}/interactive`);
    await page.waitForFunction(() => window.evovoxInteractive && window.evovoxInteractive.ready, null, { timeout: 60000 });
    const state = await page.evaluate(() => window.evovoxInteractive.state);
    assert.equal(state.kind, 'beams');
    assert.deepEqual(state.grid, [20, 5, 1]);
    for (const d of state.designs) {
      assert.equal(d.voxels, 100, 'a beam fills its grid');
      assert.equal(d.look.modes.length, 3);
      assert.equal(d.look.modes[0].shape.length, 300);
      const f = d.look.modes.map((m) => m.frequency_hz);
      assert.ok(f[0] > 0 && f[0] <= f[1] && f[1] <= f[2], `ascending frequencies ${f}`);
    }
    // Different layouts, different frequencies: the grid offers a choice.
    assert.ok(new Set(state.designs.map((d) => d.look.modes[0].frequency_hz.toFixed(3))).size > 1);
    // The mode animation changes the picture; choosing mode 2 shows it in every cell.
    const shot = async () => (await page.locator('#designs').screenshot()).toString('base64');
    const a = await shot();
    let b = a;
    for (let k = 0; k < 30 && b === a; ++k) {
      await page.waitForTimeout(300);
      b = await shot();
    }
    assert.notEqual(b, a, 'the beams vibrate');
    await page.selectOption('#mode', '2');
    await page.waitForFunction(() => window.evovoxInteractive.beamModes().every((m) => m === 1), null, { timeout: 5000 });
    // Looking time picks the parent of the next set, as for shapes.
    const target = await cellCentre(6);
    await page.mouse.move(target.x, target.y);
    await page.waitForFunction(() => window.evovoxInteractive.iterations === 1, null, { timeout: 30000 });
    await page.mouse.move(5, 5);
    assert.deepEqual((await page.evaluate(() => window.evovoxInteractive.state)).designs[0].parents, ['0-0-6']);

    await page.selectOption('#signal', 'clicks');
    const detail = await openDetail(0);
    assert.equal(detail.modes, 10);
    await page.selectOption('#detail-mode', '4');
    await page.waitForFunction(() => window.evovoxInteractive.detail.mode() === 4, null, { timeout: 5000 });
    // Binary STL: 80-byte header, a triangle count, 50 bytes per triangle.
    const stl = detail.files.filter((f) => f.startsWith('STL: '));
    assert.ok(stl.length >= 1 && stl.length <= 2, stl.join(', '));
    const file = await downloadFile(stl[0]);
    assert.match(file.name, /^design-0-1-0-[12]\.stl$/);
    const triangles = file.bytes.readUInt32LE(80);
    assert.ok(triangles > 0);
    assert.equal(file.bytes.length, 84 + 50 * triangles);
    // While the panel covers the grid, the keys for a design under the pointer do nothing.
    await page.keyboard.press('b');
    await page.waitForTimeout(500);
    assert.equal(await page.evaluate(() => window.evovoxInteractive.state.run), 0, 'B did not branch behind the panel');
    await page.keyboard.press('Escape');
  } finally {
    beams.kill('SIGTERM');
  }
});
