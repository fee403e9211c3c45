// The run viewer in headless Chromium (Debian's, driven by playwright-core from npm): real runs
// made by the evovox program, served by `evovox serve`, drawn by the page.
//
//   EVOVOX=build/cli/evovox PLAYWRIGHT=build/web-npm/node_modules/playwright-core/index.mjs \
//   CHROMIUM=/usr/bin/chromium node --test tests/web/viewer.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import http from 'node:http';

const evovox = process.env.EVOVOX;
const { chromium } = await import(process.env.PLAYWRIGHT);
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'evovox-web-'));
let server, base, browser, page;

const run = (args) => execFileSync(evovox, args.split(' '), { cwd: work, stdio: 'pipe' });

before(async () => {
  // Two tuning runs side by side (a band), one robot, and a copy of a tuning run cut back to
  // two generations without its summary: a run "in progress".
  run('tune --generations 6 --population 8 --threads 1 --quiet --runs 2 --out tune');
  run('robot --shape 4x4x4 --generations 2 --population 4 --cycles 2 --settle 0.1 --threads 1 --quiet --out robot');
  // A cage run (chapter 3): its replay carries the walls.
  run('robot --task cage-move --shape 4x4x4 --cage 8x8x5 --aperture 3 --generations 2 --population 4 --cycles 2 --settle 0.1 ' +
      '--threads 1 --quiet --out cage');
  fs.cpSync(path.join(work, 'tune', 'seed-1'), path.join(work, 'live'), { recursive: true });
  const lines = fs.readFileSync(path.join(work, 'live', 'generations.csv'), 'utf8').trim().split('\n');
  fs.writeFileSync(path.join(work, 'live', 'generations.csv'), lines.slice(0, 3).join('\n') + '\n');
  fs.rmSync(path.join(work, 'live', 'summary.json'));
  fs.writeFileSync(path.join(work, 'rest.csv'), lines.slice(3).join('\n') + '\n');

  server = spawn(evovox, ['serve', 'tune', 'robot', 'live', 'cage', '--port', '0'], { cwd: work });
  base = await new Promise((resolve, reject) => {
    let out = '';
    server.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/at (http:\/\/[0-9.]+:\d+)\//);
      if (m) resolve(m[1]);
    });
    server.on('exit', (code) => reject(new Error(`evovox serve exited with ${code}: ${out}`)));
  });
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM,
    args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  page = await browser.newPage({ viewport: { width: 1100, height: 900 } });
  page.on('pageerror', (e) => { throw e; });
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
  fs.rmSync(work, { recursive: true, force: true });
});

async function open(id) {
  await page.goto(`${base}/?run=${id}`);
  await page.waitForFunction(() => window.evovoxViewer && window.evovoxViewer.ready, null, { timeout: 30000 });
}

// The share of the 3-D view's pixels that are not its background, and a checksum of them.
const picture = () => page.evaluate(() => {
  const view = document.getElementById('view');
  const c = document.createElement('canvas');
  c.width = view.width;
  c.height = view.height;
  const g = c.getContext('2d');
  g.drawImage(view, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let drawn = 0, sum = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 24) drawn += 1;
    sum = (sum * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) % 1000000007;
  }
  return { drawn: drawn / (d.length / 4), sum };
});

const viewer = () => page.evaluate(() => ({ ...window.evovoxViewer, selected: window.evovoxViewer.selected?.id }));

test('lists every run the server was given', async () => {
  await open('0');
  const names = await page.$$eval('#runs li', (items) => items.map((li) => li.firstChild.textContent));
  assert.deepEqual(names, ['tune/seed-1', 'tune/seed-2', 'robot', 'live', 'cage']);
});

test('a tuning run: fitness chart with a point per generation and the band of both runs, errors, layout', async () => {
  await open('0');
  const state = await viewer();
  assert.equal(state.view, 'modes');
  assert.equal(state.chartPoints, 6);
  assert.equal(await page.getAttribute('#fitness-line', 'data-points'), '6');
  assert.equal(await page.locator('#mean-line').count(), 1, 'two runs: their mean and bootstrap band');
  assert.equal(await page.locator('canvas').count(), 1);
  assert.equal(await page.locator('#modes tr').count(), 11, 'a header and ten modes');
  assert.equal(await page.locator('#stats tr').count(), 5, 'a header and the four directories');
  assert.match(await page.textContent('#stats'), /tune\s*2/);
  // The per-objective medians `evovox stats` gives: ten modes' errors of the tuning directory.
  const tables = page.locator('#objective-tables table');
  assert.equal(await tables.count(), 3, 'tune, robot and cage (live has no finished run)');
  assert.equal(await tables.nth(0).locator('tr').count(), 11, 'a header and ten modes');
  assert.match(await tables.nth(0).locator('tr').nth(1).textContent(), /^mode 1 error\s*[0-9.]+ % \[/);
  const shot = await picture();
  assert.ok(shot.drawn > 0.02, `the layout covers ${shot.drawn} of the view`);
});

test('the mode shapes animate, and another mode can be chosen', async () => {
  await open('0');
  // The picture changes while the mode plays (one oscillation per 1.5 s); looked at again until
  // it does, for up to 10 s, since a loaded machine may draw few frames.
  const a = await picture();
  let b = a;
  for (let k = 0; k < 50 && b.sum === a.sum; ++k) {
    await page.waitForTimeout(200);
    b = await picture();
  }
  assert.notEqual(a.sum, b.sum, 'the picture changes while the mode plays');
  await page.selectOption('#mode-select', '3');
  assert.equal((await viewer()).mode, 3);
  assert.equal(await page.locator('#mode-select option').count(), 10);
  await page.click('#play');  // pause: the picture holds still
  await page.waitForTimeout(100);
  const c = await picture();
  await page.waitForTimeout(300);
  assert.equal((await picture()).sum, c.sum);
});

// A replay's frames advance: looked at until `count` different frames have been seen, for up to
// 10 s (a loaded machine draws few frames).
async function framesAdvance(count) {
  const seen = new Set();
  for (let k = 0; k < 60 && seen.size < count; ++k) {
    seen.add((await viewer()).robotFrame);
    await page.waitForTimeout(170);
  }
  assert.ok(seen.size >= count, `frames advance (seen ${[...seen]})`);
}

test('a robot run replays its recorded gait', async () => {
  await open('2');
  const state = await viewer();
  assert.equal(state.view, 'robot');
  assert.equal(state.chartPoints, 2);
  await framesAdvance(3);
  assert.ok((await picture()).drawn > 0.02);
  // Frame timing in headless Chromium's own clock (reported, not a pass mark: docs/performance.md).
  const times = (await viewer()).frameTimes;
  const gaps = times.slice(1).map((t, i) => t - times[i]).sort((x, y) => x - y);
  console.log(`# robot replay: median frame interval ${gaps[gaps.length >> 1].toFixed(1)} ms`);
});

test('a cage run replays its robot inside the walls of its cage', async () => {
  await open('4');
  const state = await viewer();
  assert.equal(state.view, 'robot');
  const cage = JSON.parse(fs.readFileSync(path.join(work, 'cage', 'best_cage.json'), 'utf8'));
  assert.ok(cage.cage_voxel_centres_m.length > 0);
  assert.equal(state.cageVoxels, cage.cage_voxel_centres_m.length, 'every wall voxel drawn');
  assert.equal(await page.textContent('#view-title'), 'Best robot in its cage');
  await framesAdvance(2);
  assert.ok((await picture()).drawn > 0.02);
});

test('a run in progress updates live, and a reload keeps the run', async () => {
  await open('3');
  assert.equal((await viewer()).chartPoints, 2);
  assert.match(await page.textContent('#progress'), /in progress/);
  fs.appendFileSync(path.join(work, 'live', 'generations.csv'), fs.readFileSync(path.join(work, 'rest.csv')));
  await page.waitForFunction(() => window.evovoxViewer.chartPoints === 6, null, { timeout: 10000 });
  await page.reload();
  await page.waitForFunction(() => window.evovoxViewer.ready, null, { timeout: 30000 });
  assert.equal((await viewer()).selected, '3');
});

test('evovox report --html: the same viewer in one file, without a server', async () => {
  run('report tune robot --html report.html');
  await page.goto(`file://${path.join(work, 'report.html')}`);
  await page.waitForFunction(() => window.evovoxViewer && window.evovoxViewer.ready, null, { timeout: 30000 });
  let state = await viewer();
  assert.equal(state.view, 'modes');
  assert.equal(state.chartPoints, 6);
  assert.equal(await page.locator('#mean-line').count(), 1);
  assert.ok((await picture()).drawn > 0.02);
  await page.click('#runs li:nth-child(3)');
  await page.waitForFunction(() => window.evovoxViewer.ready && window.evovoxViewer.view === 'robot', null, { timeout: 30000 });
  state = await viewer();
  assert.equal(state.chartPoints, 2);
});

test('a gradient run: the per-mode table has the continuous optimum\'s error beside the printable one', async () => {
  run('tune --method gradient --shape 12x3 --modes 4 --budget 240 --starts 2 --threads 1 --quiet --out design');
  run('report design --html design.html');
  await page.goto(`file://${path.join(work, 'design.html')}`);
  await page.waitForFunction(() => window.evovoxViewer && window.evovoxViewer.ready, null, { timeout: 30000 });
  const summary = JSON.parse(fs.readFileSync(path.join(work, 'design', 'summary.json'), 'utf8'));
  const rows = page.locator('#modes tr');
  assert.equal(await rows.count(), 5, 'a header and four modes');
  assert.match(await rows.nth(0).textContent(), /graded error \(%\)$/);
  for (let m = 1; m <= 4; ++m) {
    const cells = await rows.nth(m).locator('td').allTextContents();
    assert.equal(cells.length, 5);
    assert.equal(cells[3], (100 * summary[`best_error_mode_${m}`]).toFixed(2));
    assert.equal(cells[4], (100 * summary.reachability.continuous_objectives[`error_mode_${m}`]).toFixed(2));
  }
});

test('a run with bands and limits: the verdicts under the mode table, as tune prints them', async () => {
  run('tune --method gradient --shape 12x3 --modes 4 --budget 240 --starts 2 --threads 1 --quiet ' +
      '--avoid 1:10000000 --max-stiff-fraction 0.5 --out banded');
  run('report banded design --html banded.html');
  await page.goto(`file://${path.join(work, 'banded.html')}`);
  await page.waitForFunction(() => window.evovoxViewer && window.evovoxViewer.ready, null, { timeout: 30000 });
  assert.equal((await viewer()).limitLines, 2);
  const lines = await page.locator('#limits li').allTextContents();
  assert.match(lines[0], /^stiff fraction 0\.\d{4} \(at most 0\.5000: met\), mass /);
  assert.match(lines[1], /^band 1-10000000 Hz: NOT met: modes 1 \(\d+\.\d Hz\), 2 /);
  // The run without bands or limits has none.
  await page.click('#runs li:nth-child(2)');
  await page.waitForFunction(() => window.evovoxViewer.ready && window.evovoxViewer.limitLines === 0, null, { timeout: 30000 });
  assert.ok(await page.locator('#limits').isHidden());
});

// A raw request, the path sent as it is (no client-side normalisation of "..").
const raw = (method, url) => new Promise((resolve, reject) => {
  const u = new URL(base);
  const req = http.request({ host: u.hostname, port: u.port, method, path: url }, (res) => {
    let body = '';
    res.on('data', (d) => { body += d; });
    res.on('end', () => resolve({ status: res.statusCode, body }));
  });
  req.on('error', reject);
  req.end(method === 'POST' ? '{}' : undefined);
});

test('path traversal, unknown runs and writes are refused with a reason', async () => {
  for (const [method, url, status] of [['GET', '/static/../../../../etc/passwd', 400], ['GET', '/static/..%2f..%2fsecret', 400],
                                        ['GET', '/api/runs/99/files/config.json', 404],
                                        ['GET', '/api/runs/0/files/checkpoint.json', 404],
                                        ['GET', '/api/runs/0/files/..%2fconfig.json', 404], ['POST', '/api/runs', 405]]) {
    const r = await raw(method, url);
    assert.equal(r.status, status, `${method} ${url}: ${r.body}`);
    assert.ok(JSON.parse(r.body).error.length > 0);
    assert.ok(!r.body.includes('root:'));
  }
});
