// The run viewer of `evovox serve`: fitness over generations (with a bootstrap band when a
// directory holds several runs), the per-mode error table of a tuning run, the best layout in
// 3-D with every mode shape animated (from best.vtu's mode vectors), and a robot's recorded gait
// replayed on the floor (best_frames.csv). Reads only the server's /api routes; a run still in
// progress is polled and redrawn as generations arrive.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';

const POLL_MS = 3000;
// What the browser tests read (and a person debugging in the console).
const state = { runs: [], selected: null, chartPoints: 0, frames: 0, frameTimes: [], view: 'none', mode: 0, ready: false, limitLines: 0 };
window.evovoxViewer = state;

// A static report (`evovox report --html`) carries every answer in the page itself.
const STATIC = window.EVOVOX_STATIC || null;

async function getJson(url) {
  if (STATIC) {
    if (!(url in STATIC)) throw new Error(`${url}: not in this report`);
    return JSON.parse(STATIC[url]);
  }
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: ${r.status} ${(await r.json().catch(() => ({}))).error || ''}`);
  return r.json();
}
async function getText(url) {
  if (STATIC) {
    if (!(url in STATIC)) throw new Error(`${url}: not in this report`);
    return STATIC[url];
  }
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: ${r.status}`);
  return r.text();
}
const fileUrl = (run, name) => `/api/runs/${run.id}/files/${name}`;

function parseCsv(text) {
  const lines = text.trim().split('\n');
  const header = lines[0].split(',');
  const rows = lines.slice(1).filter((l) => l.length).map((l) => l.split(',').map(Number));
  const column = (name) => { const k = header.indexOf(name); return k < 0 ? null : rows.map((r) => r[k]); };
  return { header, rows, column };
}

// ---- Fitness chart (SVG) -------------------------------------------------------------------

// A small deterministic generator, so the band is the same at every reload.
function lcg(seed) { let s = seed >>> 0; return () => ((s = (1664525 * s + 1013904223) >>> 0) / 4294967296); }

// Per generation: the mean over runs and its 95 % bootstrap interval (1000 resamples).
function bootstrapBand(curves) {
  const n = Math.min(...curves.map((c) => c.length));
  const rand = lcg(12345);
  const out = [];
  for (let g = 0; g < n; ++g) {
    const values = curves.map((c) => c[g]);
    const means = [];
    for (let b = 0; b < 1000; ++b) {
      let sum = 0;
      for (let k = 0; k < values.length; ++k) sum += values[Math.floor(rand() * values.length)];
      means.push(sum / values.length);
    }
    means.sort((a, b) => a - b);
    out.push({ mean: values.reduce((a, b) => a + b, 0) / values.length, lo: means[25], hi: means[974] });
  }
  return out;
}

function drawChart(series, selectedCurve, logScale) {
  const svg = document.getElementById('chart');
  const W = svg.width.baseVal.value, H = svg.height.baseVal.value, pad = 44;
  const tf = (v) => (logScale ? Math.log10(Math.max(v, 1e-300)) : v);
  const all = series.flat().map(tf);
  const n = Math.max(...series.map((c) => c.length));
  let lo = Math.min(...all), hi = Math.max(...all);
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const x = (g) => pad + (n > 1 ? (g / (n - 1)) : 0.5) * (W - 2 * pad);
  const y = (v) => H - pad + ((lo - tf(v)) / (hi - lo)) * (H - 2 * pad);
  const path = (c) => c.map((v, g) => `${g ? 'L' : 'M'}${x(g).toFixed(1)},${y(v).toFixed(1)}`).join('');
  let body = `<line class="axis" x1="${pad}" y1="${H - pad}" x2="${W - pad}" y2="${H - pad}"/>` +
             `<line class="axis" x1="${pad}" y1="${pad}" x2="${pad}" y2="${H - pad}"/>` +
             `<text class="label" x="${W / 2}" y="${H - 10}">generation (0..${n - 1})</text>` +
             `<text class="label" x="4" y="${pad - 8}">${logScale ? 'log10 ' : ''}best fitness ${hi.toPrecision(4)}</text>` +
             `<text class="label" x="4" y="${H - pad + 14}">${lo.toPrecision(4)}</text>`;
  if (series.length > 1) {
    const band = bootstrapBand(series);
    const upper = band.map((b, g) => `${g ? 'L' : 'M'}${x(g).toFixed(1)},${y(b.hi).toFixed(1)}`).join('');
    const lower = band.map((b, g) => `L${x(g).toFixed(1)},${y(b.lo).toFixed(1)}`).reverse().join('');
    body += `<path class="band" d="${upper}${lower}Z"/>`;
    for (const c of series) body += `<path class="run-line" d="${path(c)}"/>`;
    body += `<path class="mean-line" id="mean-line" d="${path(band.map((b) => b.mean))}"/>`;
  }
  body += `<path class="selected-line" id="fitness-line" data-points="${selectedCurve.length}" d="${path(selectedCurve)}"/>`;
  svg.innerHTML = body;
  state.chartPoints = selectedCurve.length;
}

async function refreshChart(run) {
  const group = state.runs.filter((r) => r.group === run.group && r.files.includes('generations.csv'));
  const curves = [];
  let selected = [];
  for (const r of group) {
    const csv = parseCsv(await getText(fileUrl(r, 'generations.csv')));
    const curve = csv.column('best_ever_fitness') || csv.column('best_fitness');
    curves.push(curve);
    if (r.id === run.id) selected = curve;
  }
  if (!selected.length) { document.getElementById('chart').innerHTML = ''; state.chartPoints = 0; return; }
  drawChart(curves, selected, run.kind === 'tune');
}

// ---- Statistics (the server's /api/stats: medians, bootstrap intervals, Mann-Whitney U) -----

async function drawStats() {
  const stats = await getJson('/api/stats');
  const fmt = (v) => (v === undefined ? '' : Number(v).toPrecision(4));
  document.getElementById('stats').innerHTML = '<tr><th>directory</th><th>finished runs</th><th>median best fitness</th>' +
    '<th>95 % CI</th></tr>' + stats.groups.map((g) => `<tr><td>${g.group}</td><td>${g.runs}</td><td>${fmt(g.median)}</td>` +
    `<td>${g.ci ? `[${fmt(g.ci[0])}, ${fmt(g.ci[1])}]` : ''}</td></tr>`).join('');
  document.getElementById('comparisons').innerHTML = stats.comparisons.length
    ? '<tr><th>A</th><th>B</th><th>p (A greater)</th><th>p two-sided</th></tr>' + stats.comparisons.map((c) =>
      `<tr><td>${c.a}</td><td>${c.b}</td><td>${fmt(c.p_a_greater)}</td><td>${fmt(c.p_two_sided)}</td></tr>`).join('')
    : '';
  // Objective by objective, as `evovox stats A B` prints them: between two directories when their
  // runs name the same objectives, else each directory's medians alone.
  const name = (q) => (q.series ? `${q.series} ${q.series_index} ${q.label}` : `best ${q.label}`) + (q.unit === '1' ? '' : ` (${q.unit})`);
  const value = (q, v) => (q.unit === '1' && q.goal === 'toward_zero' ? `${(100 * v).toFixed(3)} %` : fmt(v));
  const interval = (q, ci) => `[${value(q, ci[0])}, ${value(q, ci[1])}]`;
  const better = (q) => (q.goal === 'maximize' ? 'larger is better' : q.goal === 'toward_zero' ? 'magnitudes; smaller is better' : 'smaller is better');
  const tables = [];
  for (const c of stats.comparisons.filter((c) => c.objectives)) {
    tables.push(`<h4>${c.a} against ${c.b}, objective by objective</h4><table class="objectives">` +
      `<tr><th>objective</th><th>median ${c.a} [95 % CI]</th><th>median ${c.b} [95 % CI]</th><th>p one-sided (${c.a} better)</th>` +
      '<th>p two-sided</th></tr>' + c.objectives.map((q) => `<tr><td title="${better(q)}">${name(q)}</td><td>${value(q, q.median_a)} ` +
      `${interval(q, q.ci_a)}</td><td>${value(q, q.median_b)} ${interval(q, q.ci_b)}</td><td>${fmt(q.p_a_better)}</td>` +
      `<td>${fmt(q.p_two_sided)}</td></tr>`).join('') + '</table>');
  }
  const compared = new Set(stats.comparisons.filter((c) => c.objectives).flatMap((c) => [c.a, c.b]));
  for (const g of stats.groups.filter((g) => g.objectives && !compared.has(g.group))) {
    tables.push(`<h4>${g.group}: the best individual's objectives (${g.runs} run${g.runs === 1 ? '' : 's'})</h4>` +
      '<table class="objectives"><tr><th>objective</th><th>median [95 % CI]</th></tr>' +
      g.objectives.map((q) => `<tr><td>${name(q)}</td><td>${value(q, q.median)} ${interval(q, q.ci)}</td></tr>`).join('') + '</table>');
  }
  document.getElementById('objective-tables').innerHTML = tables.join('');
  state.objectiveTables = tables.length;
  document.getElementById('stats-box').hidden = false;
  state.statsRows = stats.groups.length;
}

// ---- Per-mode table -------------------------------------------------------------------------

function drawModeTable(summary) {
  const box = document.getElementById('table-box');
  const table = document.getElementById('modes');
  const modes = Object.keys(summary).filter((k) => k.startsWith('best_error_mode_')).map((k) => Number(k.slice(16)))
    .sort((a, b) => a - b);
  if (!modes.length) { box.hidden = true; return; }
  const f = summary.best_measurements || {};
  // A gradient run's continuous optimum (graded materials), beside the printable layout's error.
  const graded = summary.reachability?.continuous_objectives;
  let html = '<tr><th>mode</th><th>frequency (Hz)</th><th>target (Hz)</th><th>error (%)</th>' +
             (graded ? '<th>graded error (%)</th>' : '') + '</tr>';
  for (const m of modes) {
    const err = summary[`best_error_mode_${m}`];
    const hz = f[`frequency_mode_${m}`];
    const g = graded?.[`error_mode_${m}`];
    html += `<tr><td>${m}</td><td>${hz ? hz.toFixed(1) : ''}</td><td>${hz ? (hz / (1 + err)).toFixed(1) : ''}</td>` +
            `<td>${(100 * err).toFixed(2)}</td>` + (graded ? `<td>${g === undefined ? '' : (100 * g).toFixed(2)}</td>` : '') +
            '</tr>';
  }
  table.innerHTML = html;
  drawLimits(summary.limits || summary.reachability?.limits);
  box.hidden = false;
}

// The best layout against the run's bands and limits (summary.json `limits`), as `tune` prints it.
function drawLimits(limits) {
  const list = document.getElementById('limits');
  const asked = limits && (limits.max_stiff_fraction !== null || limits.max_mass_kg !== null || limits.bands.length);
  state.limitLines = 0;
  if (!asked) { list.hidden = true; list.innerHTML = ''; return; }
  const verdict = (ok) => (ok ? 'met' : '<strong>NOT met</strong>');
  const lines = [`stiff fraction ${limits.stiff_fraction.toFixed(4)}` +
    (limits.max_stiff_fraction !== null ? ` (at most ${limits.max_stiff_fraction.toFixed(4)}: ${verdict(limits.stiff_fraction_met)})` : '') +
    `, mass ${limits.mass_kg.toPrecision(6)} kg` +
    (limits.max_mass_kg !== null ? ` (at most ${limits.max_mass_kg.toPrecision(6)} kg: ${verdict(limits.mass_met)})` : '')];
  for (const b of limits.bands) {
    const band = `band ${b.low_hz}-${b.high_hz} Hz: `;
    if (b.modes_inside.length) {
      lines.push(band + `${verdict(false)}: mode${b.modes_inside.length > 1 ? 's' : ''} ` +
        b.modes_inside.map((m) => `${m.mode} (${m.frequency_hz.toFixed(1)} Hz)`).join(', ') + ' inside');
    } else if (b.nearest_mode !== undefined) {
      lines.push(band + `clear over the lowest ${limits.modes_checked} modes (nearest: mode ${b.nearest_mode} at ` +
        `${b.nearest_hz.toFixed(1)} Hz, ${b.clearance_hz.toFixed(1)} Hz ${b.nearest_hz < b.low_hz ? 'below' : 'above'} it)` +
        (b.low_hz > limits.highest_checked_hz ? `; modes above ${limits.modes_checked} were not checked` : ''));
    }
  }
  list.innerHTML = lines.map((l) => `<li>${l}</li>`).join('');
  list.hidden = false;
  state.limitLines = lines.length;
}

// ---- 3-D view -------------------------------------------------------------------------------

const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef2f7);  // white and black materials both show
const camera = new THREE.PerspectiveCamera(40, canvas.width / canvas.height, 1e-5, 100);
const controls = new OrbitControls(camera, canvas);
scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(1, -2, 3);
scene.add(sun);
let content = new THREE.Group();
scene.add(content);
let animate = null;  // per-frame update of the current view
let playing = true;

function clearView() {
  scene.remove(content);
  content.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  content = new THREE.Group();
  scene.add(content);
  animate = null;
  state.frames = 0;
  state.cageVoxels = 0;
}

function frameCamera(box) {
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length() || 1;
  camera.near = size / 1000;
  camera.far = size * 100;
  camera.position.set(centre.x + 0.2 * size, centre.y - 1.3 * size, centre.z + 0.8 * size);
  camera.up.set(0, 0, 1);
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();
}

function materialColours(library) {
  return (library.materials || []).map((m) => new THREE.Color(m.color || '#999999'));
}

// best.vtu: quadratic quads (VTK 23) or hexahedra (25), mode_NN point vectors, cell material.
function parseVtu(text) {
  const doc = new DOMParser().parseFromString(text, 'application/xml');
  const arrays = [...doc.getElementsByTagName('DataArray')];
  const numbers = (el) => el.textContent.trim().split(/\s+/).map(Number);
  const named = (name) => arrays.find((a) => a.getAttribute('Name') === name);
  const points = numbers(doc.getElementsByTagName('Points')[0].getElementsByTagName('DataArray')[0]);
  const connectivity = numbers(named('connectivity')), offsets = numbers(named('offsets')), types = numbers(named('types'));
  const material = named('material') ? numbers(named('material')) : types.map(() => 1);
  const modes = arrays.filter((a) => /^mode_\d+$/.test(a.getAttribute('Name') || '')).map((a) => numbers(a));
  const frequencies = named('frequencies_hz') ? numbers(named('frequencies_hz')) : [];
  const cells = types.map((t, c) => ({ type: t, nodes: connectivity.slice(c ? offsets[c - 1] : 0, offsets[c]), material: material[c] }));
  return { points, cells, modes, frequencies };
}

// Each face as its 8 nodes around (corner, mid-side, corner, ...), VTK's quadratic ordering.
const QUAD_FACES = [[0, 4, 1, 5, 2, 6, 3, 7]];
const HEX_FACES = [[0, 8, 1, 9, 2, 10, 3, 11], [4, 12, 5, 13, 6, 14, 7, 15], [0, 8, 1, 17, 5, 12, 4, 16],
                   [1, 9, 2, 18, 6, 13, 5, 17], [2, 10, 3, 19, 7, 14, 6, 18], [3, 11, 0, 16, 4, 15, 7, 19]];

function showModes(mesh, colours) {
  // Faces as triangle fans around their centroid, so the mid-side nodes bend the edges.
  const polygons = [];
  for (const cell of mesh.cells) {
    const faces = cell.type === 25 ? HEX_FACES : QUAD_FACES;
    for (const f of faces) polygons.push({ nodes: f.map((k) => cell.nodes[k]), material: cell.material });
  }
  const triangles = polygons.length * 8;
  const position = new Float32Array(triangles * 9), colour = new Float32Array(triangles * 9);
  polygons.forEach((p, i) => {
    const c = colours[p.material - 1] || new THREE.Color('#999');
    for (let k = 0; k < 24; ++k) colour.set([c.r, c.g, c.b], (i * 24 + k) * 3);
  });
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(position, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(colour, 3));
  const surface = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide }));
  content.add(surface);
  const p = mesh.points;
  let extent = 0;
  for (let k = 0; k < p.length; ++k) extent = Math.max(extent, Math.abs(p[k]));
  const node = new Float32Array(p.length);
  const place = (mode, phase) => {
    const u = mesh.modes[mode];
    let umax = 0;
    if (u) for (let k = 0; k < u.length; ++k) umax = Math.max(umax, Math.abs(u[k]));
    const scale = u && umax > 0 ? (0.08 * extent / umax) * Math.sin(phase) : 0;
    for (let k = 0; k < p.length; ++k) node[k] = p[k] + (u ? scale * u[k] : 0);
    let t = 0;
    for (const poly of polygons) {
      let cx = 0, cy = 0, cz = 0;
      for (const n of poly.nodes) { cx += node[3 * n]; cy += node[3 * n + 1]; cz += node[3 * n + 2]; }
      cx /= 8; cy /= 8; cz /= 8;
      for (let k = 0; k < 8; ++k) {
        const a = poly.nodes[k], b = poly.nodes[(k + 1) % 8];
        position.set([cx, cy, cz, node[3 * a], node[3 * a + 1], node[3 * a + 2], node[3 * b], node[3 * b + 1], node[3 * b + 2]], t);
        t += 9;
      }
    }
    geometry.attributes.position.needsUpdate = true;
    geometry.computeVertexNormals();
  };
  place(0, 0);
  geometry.computeBoundingBox();
  frameCamera(geometry.boundingBox);
  const select = document.getElementById('mode-select');
  select.innerHTML = mesh.modes.map((_, i) =>
    `<option value="${i}">${i + 1}${mesh.frequencies[i] ? ` (${mesh.frequencies[i].toFixed(1)} Hz)` : ''}</option>`).join('');
  document.getElementById('mode-label').hidden = mesh.modes.length === 0;
  select.onchange = () => { state.mode = Number(select.value); };
  state.mode = 0;
  let phase = 0;
  animate = (dt) => {
    if (playing) phase += dt * 2 * Math.PI / 1.5;  // one oscillation per 1.5 s on screen
    place(state.mode, phase);
  };
  state.view = 'modes';
}

// A layout file's voxels: grid coordinates and material index.
function layoutVoxels(layout) {
  const [nx, ny] = layout.size;
  const voxels = [];
  layout.layers.forEach((rows, z) => rows.forEach((row, r) => [...row].forEach((ch, x) => {
    const m = parseInt(ch, 36);
    if (m > 0) voxels.push({ x, y: ny - 1 - r, z, m });
  })));
  return { voxels, nx, ny };
}

// A cage run's walls (best_cage.json: their voxel centres where the simulator has them), drawn
// translucent gold so the robot inside stays visible.
function showCage(cage) {
  const L = cage.voxel_size_m;
  const centres = cage.cage_voxel_centres_m || [];
  const walls = new THREE.InstancedMesh(new THREE.BoxGeometry(L, L, L),
    new THREE.MeshLambertMaterial({ color: 0xd4a017, transparent: true, opacity: 0.35, depthWrite: false }), Math.max(1, centres.length));
  walls.count = centres.length;
  const m4 = new THREE.Matrix4();
  centres.forEach((p, i) => { m4.makeTranslation(p[0], p[1], p[2]); walls.setMatrixAt(i, m4); });
  walls.instanceMatrix.needsUpdate = true;
  walls.name = 'cage';
  content.add(walls);
  state.cageVoxels = centres.length;
  return walls;
}

function showRobot(layout, framesCsv, colours, cage) {
  const L = layout.voxel_size_m;
  const { voxels } = layoutVoxels(layout);
  const materialAt = new Map(voxels.map((v) => [`${v.x},${v.y},${v.z}`, v.m]));
  const csv = framesCsv ? parseCsv(framesCsv) : null;
  // frames[f] = Float32Array of xyz per simulated voxel; voxel order from the first frame.
  const frames = [], times = [], order = [];
  if (csv) {
    const [fi, ti, vi, gx, gy, gz, xi, yi, zi] = ['frame', 'time_s', 'voxel', 'grid_x', 'grid_y', 'grid_z', 'x_m', 'y_m', 'z_m']
      .map((n) => csv.header.indexOf(n));
    for (const r of csv.rows) {
      if (!frames[r[fi]]) { frames[r[fi]] = []; times[r[fi]] = r[ti]; }
      frames[r[fi]][r[vi]] = [r[xi], r[yi], r[zi]];
      if (r[fi] === 0) order[r[vi]] = materialAt.get(`${r[gx]},${r[gy]},${r[gz]}`) || 1;
    }
  }
  const count = csv ? order.length : voxels.length;
  // Only the faces open to the outside are drawn, each a square moving with its voxel: a face
  // between two voxels stays hidden as the body deforms, and software WebGL (SwiftShader, where
  // there is no GPU) pays for every triangle it rasterises (a 10^3 robot: 600 squares instead of
  // 1000 cubes; docs/performance.md).
  const grid = [];
  if (csv) {
    const [fi, vi, gx, gy, gz] = ['frame', 'voxel', 'grid_x', 'grid_y', 'grid_z'].map((n) => csv.header.indexOf(n));
    for (const r of csv.rows) if (r[fi] === 0) grid[r[vi]] = [r[gx], r[gy], r[gz]];
  } else {
    voxels.forEach((v, i) => { grid[i] = [v.x, v.y, v.z]; });
  }
  const present = new Set(grid.map((g) => g.join(',')));
  // A little over half a voxel: actuated voxels grow by up to 14 %, and the squares of two
  // neighbours must still meet, leaving no crack to see through.
  const h = 0.57 * L;
  const faces = [];     // [voxel, normal axis, sign]
  for (let i = 0; i < count; ++i) {
    const [x, y, z] = grid[i];
    for (let axis = 0; axis < 3; ++axis) for (const sign of [1, -1]) {
      const n = [x, y, z];
      n[axis] += sign;
      if (!present.has(n.join(','))) faces.push([i, axis, sign]);
    }
  }
  const positions = new Float32Array(faces.length * 12), offsets = new Float32Array(faces.length * 12);
  const tints = new Float32Array(faces.length * 12);
  const index = [];
  faces.forEach(([i, axis, sign], k) => {
    const u = (axis + 1) % 3, v = (axis + 2) % 3;
    // Corners counter-clockwise seen from outside, so the square faces outward.
    const corners = sign > 0 ? [[-1, -1], [1, -1], [1, 1], [-1, 1]] : [[-1, -1], [-1, 1], [1, 1], [1, -1]];
    // The squares never turn, so their shading is fixed: the scene's sky and sun worked out once
    // per face (an unlit material then costs SwiftShader least per pixel).
    const normal = [0, 0, 0];
    normal[axis] = sign;
    const sunDir = sun.position.clone().normalize();
    const light = 0.5 + 0.2 * normal[2] + 0.4 * Math.max(0, normal[0] * sunDir.x + normal[1] * sunDir.y + normal[2] * sunDir.z);
    const colour = (colours[(csv ? order[i] : voxels[i].m) - 1] || new THREE.Color('#999')).clone().multiplyScalar(light);
    corners.forEach(([a, b], c) => {
      const o = (4 * k + c) * 3;
      offsets[o + axis] = sign * h;
      offsets[o + u] = a * h;
      offsets[o + v] = b * h;
      tints.set([colour.r, colour.g, colour.b], o);
    });
    index.push(4 * k, 4 * k + 1, 4 * k + 2, 4 * k, 4 * k + 2, 4 * k + 3);
  });
  const geometry = new THREE.BufferGeometry();
  const position = new THREE.BufferAttribute(positions, 3);
  position.setUsage(THREE.DynamicDrawUsage);
  geometry.setAttribute('position', position);
  geometry.setAttribute('color', new THREE.BufferAttribute(tints, 3));
  geometry.setIndex(index);
  const mesh = new THREE.Mesh(geometry, new THREE.MeshBasicMaterial({ vertexColors: true }));
  const setFrame = (f) => {
    for (let k = 0; k < faces.length; ++k) {
      const i = faces[k][0];
      const p = csv ? frames[f][i] : [(voxels[i].x + 0.5) * L, (voxels[i].y + 0.5) * L, (voxels[i].z + 0.5) * L];
      for (let c = 0; c < 4; ++c) {
        const o = (4 * k + c) * 3;
        positions[o] = p[0] + offsets[o];
        positions[o + 1] = p[1] + offsets[o + 1];
        positions[o + 2] = p[2] + offsets[o + 2];
      }
    }
    position.needsUpdate = true;
    geometry.computeBoundingSphere();
  };
  state.drawnFaces = faces.length;
  setFrame(0);
  content.add(mesh);
  // One line every 3 voxels: enough to read the motion by, and each line costs software WebGL.
  const floor = new THREE.GridHelper(L * 60, 20, 0x999999, 0xdddddd);
  floor.rotation.x = Math.PI / 2;
  content.add(floor);
  const box = new THREE.Box3().setFromObject(mesh);
  if (cage) box.union(new THREE.Box3().setFromObject(showCage(cage)));
  box.expandByScalar(L * 4);
  frameCamera(box);
  if (csv && frames.length > 1) {
    let t = 0;
    const duration = times[times.length - 1];
    let f = 0;
    animate = (dt) => {
      if (playing) t = (t + dt) % duration;
      while (f + 1 < frames.length && times[f + 1] <= t) ++f;
      if (times[f] > t) f = 0;
      setFrame(f);
      state.robotFrame = f;
    };
  }
  state.view = 'robot';
}

async function showDesign(run) {
  clearView();
  document.getElementById('mode-label').hidden = true;
  let library = { materials: [] };
  try { library = await getJson(`/api/runs/${run.id}/materials`); } catch (e) { /* grey voxels */ }
  const colours = materialColours(library);
  if (run.kind === 'tune' && run.files.includes('best.vtu')) {
    document.getElementById('view-title').textContent = 'Best layout and its mode shapes';
    showModes(parseVtu(await getText(fileUrl(run, 'best.vtu'))), colours);
  } else if (run.files.includes('best_robot.json') || run.files.includes('best_layout.json')) {
    const name = run.files.includes('best_robot.json') ? 'best_robot.json' : 'best_layout.json';
    const frames = run.files.includes('best_frames.csv') ? await getText(fileUrl(run, 'best_frames.csv')) : null;
    const cage = run.files.includes('best_cage.json') ? await getJson(fileUrl(run, 'best_cage.json')) : null;
    document.getElementById('view-title').textContent = cage ? 'Best robot in its cage' : frames ? 'Best robot walking' : 'Best design';
    showRobot(await getJson(fileUrl(run, name)), frames, colours, cage);
  }
}

let last = performance.now();
function loop(now) {
  const dt = Math.min(0.1, (now - last) / 1000);
  last = now;
  if (animate) animate(dt);
  controls.update();
  renderer.render(scene, camera);
  state.frames += 1;
  state.frameTimes.push(now);
  if (state.frameTimes.length > 240) state.frameTimes.shift();
  requestAnimationFrame(loop);
}
requestAnimationFrame(loop);
document.getElementById('play').onclick = () => {
  playing = !playing;
  document.getElementById('play').textContent = playing ? 'pause' : 'play';
};

// ---- Runs -----------------------------------------------------------------------------------

function drawRunList() {
  const list = document.getElementById('runs');
  list.innerHTML = '';
  for (const r of state.runs) {
    const li = document.createElement('li');
    li.dataset.id = r.id;
    li.className = state.selected && state.selected.id === r.id ? 'selected' : '';
    li.innerHTML = `${r.name}<small>${r.kind}, ${r.generations} generations${r.finished ? '' : ', running'}</small>`;
    li.onclick = () => select(r.id);
    list.appendChild(li);
  }
}

async function select(id) {
  const run = state.runs.find((r) => r.id === id);
  if (!run) return;
  state.ready = false;
  state.selected = run;
  if (!STATIC) history.replaceState(null, '', `?run=${id}`);
  drawRunList();
  document.getElementById('title').textContent = `${run.name} (${run.kind})`;
  document.getElementById('progress').textContent = run.finished ? '' : 'in progress: updates live';
  await refreshChart(run);
  await drawStats();
  if (run.files.includes('summary.json')) drawModeTable(await getJson(fileUrl(run, 'summary.json')));
  else document.getElementById('table-box').hidden = true;
  await showDesign(run);
  state.ready = true;
}

async function poll() {
  try {
    const runs = await getJson('/api/runs');
    const before = state.selected && state.runs.find((r) => r.id === state.selected.id);
    state.runs = runs;
    drawRunList();
    const now = state.selected && runs.find((r) => r.id === state.selected.id);
    if (now && before && (now.generations !== before.generations || now.finished !== before.finished)) {
      state.selected = now;
      await refreshChart(now);
      if (now.finished && !before.finished) await select(now.id);
    }
    document.getElementById('status').textContent = '';
  } catch (e) {
    document.getElementById('status').textContent = `server unreachable: ${e.message}`;
  }
}

(async () => {
  state.runs = await getJson('/api/runs');
  const wanted = new URLSearchParams(location.search).get('run');
  await select(wanted && state.runs.some((r) => r.id === wanted) ? wanted : (state.runs[0] || {}).id);
  if (!STATIC) setInterval(poll, POLL_MS);
})();
