// Chapter 8's interactive evolution in the browser: 15 CPPN designs in a 3 x 5 grid on black,
// each a coloured voxel object smoothed by marching cubes and turning slowly (or, for a session
// of robots, each robot walking through its simulated gait; of beams, each beam vibrating in its
// mode shapes). The time the
// pointer rests on each design is its fitness; the iteration ends when one has gathered the
// session's dwell limit (1.5 s), and the server's CPPN-NEAT breeds the next 15 (8.6.2). With
// clicks (8.6.4), right-click adds a design to the preferred set and left-click chooses one and
// advances: chosen and preferred designs get the maximal fitness, the others the minimal. Keys:
// S saves the set (picture and genomes), Q ends the run and starts a new one. Webcam gaze
// (webgazer, opt-in) replaces the seed's eye tracker: a 9-point calibration, then the gaze
// point's cell gathers the looking time instead of the pointer's. With the pointer on a design:
// L shows its lineage, E downloads it as a layout file (for `evovox export` to STL, 3MF, VXA),
// B starts a new run from it and its mutants, D opens it for a closer look (a robot's whole
// evaluation, a beam's ten modes) with its STL, 3MF and VXA files.

import * as THREE from 'three';
import { MarchingCubes } from 'three/addons/MarchingCubes.js';

const COLS = 5, ROWS = 3;
const MAX_FITNESS = 1.0, MIN_FITNESS = 0.0;
// What the browser tests read.
const ui = { state: null, dwell: [], preferred: new Set(), ready: false, iterations: 0, timings: {}, hovered: -1,
             gazeCalibrated: false };
window.evovoxInteractive = ui;

const canvas = document.getElementById('designs');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setScissorTest(true);
const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 20);
camera.position.set(0, -4.2, 2.2);
camera.up.set(0, 0, 1);
camera.lookAt(0, 0, 0);
let cells = [];  // per design: scene, mesh

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) renderer.setSize(w, h, false);
  camera.aspect = (w / COLS) / (h / ROWS);
  camera.updateProjectionMatrix();
}

// One design's smoothed surface: the presence field padded with "absent" so every surface closes
// (two cells a side: three's MarchingCubes skips the outermost layer of its field).
function designMesh(design, grid, colours) {
  const [nx, ny, nz] = grid;
  const size = Math.max(nx, ny, nz) + 4;
  const material = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
  // At most 5 triangles per cell of the field.
  const mc = new MarchingCubes(size, material, false, true, 5 * size ** 3);
  mc.isolation = 0;
  mc.field.fill(-1);
  const palette = colours.map((c) => new THREE.Color(c));
  for (let z = 0; z < nz; ++z) for (let y = 0; y < ny; ++y) for (let x = 0; x < nx; ++x) {
    const v = x + nx * (y + ny * z);
    const cell = (x + 2) + size * ((y + 2) + size * (z + 2));
    mc.field[cell] = design.presence[v];
    const c = palette[Number(design.tints[v]) - 1] || palette[0];
    mc.palette.set([c.r, c.g, c.b], cell * 3);
  }
  mc.update();
  return mc;
}

// A robot design (kind robots): its voxels as cubes moving through its simulated gait, on a floor,
// scaled and centred so the grid's extent fills the cell.
function robotMesh(design, grid, colours) {
  const look = design.look || {};
  const group = new THREE.Group();
  const frames = look.frames || [];
  const voxels = look.voxels || [];
  const L = look.voxel_size_m || 0.01;
  const scale = 1.2 / (Math.max(...grid) * L);
  const mesh = new THREE.InstancedMesh(new THREE.BoxGeometry(L * 0.95, L * 0.95, L * 0.95), new THREE.MeshLambertMaterial(),
                                       Math.max(1, voxels.length));
  mesh.count = voxels.length;
  voxels.forEach((v, i) => mesh.setColorAt(i, new THREE.Color(colours[v[3] - 1] || '#999')));
  const floor = new THREE.GridHelper(L * 40, 40, 0x555555, 0x333333);
  floor.rotation.x = Math.PI / 2;
  group.add(floor, mesh);
  group.scale.setScalar(scale);
  const m4 = new THREE.Matrix4();
  let cx = 0, cy = 0;
  if (frames.length) {
    for (let i = 0; i < voxels.length; ++i) { cx += frames[0][3 * i]; cy += frames[0][3 * i + 1]; }
    cx /= Math.max(1, voxels.length); cy /= Math.max(1, voxels.length);
  }
  group.position.set(-cx * scale, -cy * scale, -0.5);
  const show = (f) => {
    const p = frames[f];
    for (let i = 0; i < voxels.length; ++i) {
      m4.makeTranslation(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      mesh.setMatrixAt(i, m4);
    }
    mesh.instanceMatrix.needsUpdate = true;
  };
  if (frames.length) show(0);
  let t = 0;
  const interval = look.frame_interval_s || 0.05;
  group.userData.advance = (dt) => {
    if (frames.length < 2) return;
    t = (t + dt) % (frames.length * interval);
    const f = Math.min(frames.length - 1, Math.floor(t / interval));
    show(f);
    group.userData.frame = f;
  };
  group.geometry = mesh.geometry;  // for dispose()
  return group;
}

// A beam design (kind beams): its voxels as cubes in the plane of the page's view (the beam's y
// drawn upwards), vibrating in one of its mode shapes; `mode()` says which (0-based).
function beamMesh(design, grid, colours, mode) {
  const look = design.look || {};
  const voxels = look.voxels || [];
  const modes = look.modes || [];
  const L = look.voxel_size_m || 0.001;
  const [nx, ny, nz] = grid;
  const group = new THREE.Group();
  const mesh = new THREE.InstancedMesh(new THREE.BoxGeometry(L * 0.97, L * 0.97, L * 0.97), new THREE.MeshLambertMaterial(),
                                       Math.max(1, voxels.length));
  mesh.count = voxels.length;
  voxels.forEach((v, i) => mesh.setColorAt(i, new THREE.Color(colours[v[3] - 1] || '#999')));
  group.add(mesh);
  const scale = 2.1 / (Math.max(nx, ny, nz) * L);
  group.scale.setScalar(scale);
  group.position.set(-0.5 * nx * L * scale, 0.5 * nz * L * scale, -0.5 * ny * L * scale);
  // The largest displacement drawn: 7 % of the beam's length.
  const amplitude = 0.07 * Math.max(nx, ny, nz) * L;
  const m4 = new THREE.Matrix4();
  const show = (k, phase) => {
    const shape = modes[k] ? modes[k].shape : null;
    const a = shape ? amplitude * Math.sin(phase) : 0;
    for (let i = 0; i < voxels.length; ++i) {
      const [x, y, z] = voxels[i];
      const ux = shape ? shape[3 * i] : 0, uy = shape ? shape[3 * i + 1] : 0, uz = shape ? shape[3 * i + 2] : 0;
      // grid (x, y, z) drawn at (x, -z, y): the beam's plane faces the camera.
      m4.makeTranslation((x + 0.5) * L + a * ux, -((z + 0.5) * L + a * uz), (y + 0.5) * L + a * uy);
      mesh.setMatrixAt(i, m4);
    }
    mesh.instanceMatrix.needsUpdate = true;
  };
  show(0, 0);
  let t = 0;
  group.userData.advance = (dt) => {
    t += dt;
    const k = Math.min(modes.length - 1, mode(t));
    show(k, 2 * Math.PI * t);  // every mode at one oscillation per second, so its shape reads
    group.userData.mode = k;
  };
  group.userData.background = 0x5a5a5a;  // black and white materials both read on grey
  group.geometry = mesh.geometry;  // for dispose()
  return group;
}

// The mode a beam cell shows at time t: the one chosen above the grid, or modes 1-3 in turn.
function gridMode(t) {
  const chosen = document.getElementById('mode').value;
  return chosen === 'cycle' ? Math.floor(t / 2.5) % 3 : Number(chosen) - 1;
}

function meshFor(kind, design, grid, colours, mode) {
  if (kind === 'robots') return robotMesh(design, grid, colours);
  if (kind === 'beams') return beamMesh(design, grid, colours, mode);
  return designMesh(design, grid, colours);
}

function build(state) {
  const t0 = performance.now();
  for (const c of cells) c.mesh.geometry.dispose();
  cells = state.designs.map((design) => {
    const scene = new THREE.Scene();
    scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(2, -3, 4);
    scene.add(sun);
    const mesh = meshFor(state.kind, design, state.grid, state.colours, gridMode);
    scene.add(mesh);
    return { scene, mesh };
  });
  ui.timings.lastBuildMs = performance.now() - t0;
  ui.robotFrames = () => cells.map((c) => c.mesh.userData.frame);
  ui.beamModes = () => cells.map((c) => c.mesh.userData.mode);
  document.getElementById('modes').hidden = state.kind !== 'beams';
  ui.state = state;
  ui.dwell = state.designs.map(() => 0);
  ui.preferred = new Set();
  document.getElementById('where').textContent = `run ${state.run}, iteration ${state.iteration}`;
  document.getElementById('goal').textContent = state.goal ? `goal: ${state.goal}` : 'open-ended';
}

// The grid cell under a point of the canvas, or -1.
function cellAt(px, py) {
  const r = canvas.getBoundingClientRect();
  const col = Math.floor(((px - r.left) / r.width) * COLS), row = Math.floor(((py - r.top) / r.height) * ROWS);
  return col >= 0 && col < COLS && row >= 0 && row < ROWS ? row * COLS + col : -1;
}

let last = performance.now(), busy = false;
function frame(now) {
  // Looking time is wall-clock time, even when frames come slowly (webgazer's face mesh is heavy);
  // a gap of more than half a second (the tab was hidden) does not count.
  const elapsed = (now - last) / 1000;
  const dt = Math.min(0.1, elapsed);
  last = now;
  resize();
  const w = canvas.width / COLS, h = canvas.height / ROWS;
  cells.forEach((cell, k) => {
    const row = Math.floor(k / COLS), col = k % COLS;
    const x = col * w, y = (ROWS - 1 - row) * h;  // WebGL counts rows from the bottom
    renderer.setViewport(x, y, w, h);
    renderer.setScissor(x, y, w, h);
    const picked = ui.preferred.has(k);
    renderer.setClearColor(picked ? 0x203040 : cell.mesh.userData.background || 0x000000);
    if (cell.mesh.userData.advance) cell.mesh.userData.advance(dt);  // a robot walks, a beam vibrates
    else cell.mesh.rotation.z += dt * 0.35;  // a shape turns slowly, so it reads
    renderer.render(cell.scene, camera);
  });
  if (detail) renderDetail(dt);
  // Looking time: the pointer's cell gathers time while the page is visible (8.6.2) and no
  // design is open for a closer look.
  const signal = document.getElementById('signal').value;
  const looking = !detail && (signal === 'dwell' || (signal === 'gaze' && ui.gazeCalibrated));
  if (looking && ui.hovered >= 0 && !busy && ui.state && document.visibilityState === 'visible') {
    ui.dwell[ui.hovered] += Math.min(0.5, elapsed);
    if (ui.dwell[ui.hovered] >= ui.state.dwell_limit_s) submit(ui.dwell.slice(), signal);
  }
  requestAnimationFrame(frame);
}

async function post(url, body, type) {
  const r = await fetch(url, { method: 'POST', body, headers: { 'Content-Type': type } });
  const reply = await r.json();
  if (!r.ok) throw new Error(reply.error || r.status);
  return reply;
}

async function submit(fitness, signal) {
  if (busy) return;
  busy = true;
  const t0 = performance.now();
  try {
    const next = await post('/api/session/fitness', JSON.stringify({ iteration: ui.state.iteration, fitness, signal }),
                            'application/json');
    ui.timings.lastRequestMs = performance.now() - t0;
    build(next);
    ui.timings.lastIterationMs = performance.now() - t0;
    ui.iterations += 1;
  } catch (e) {
    document.getElementById('note').textContent = e.message;
    ui.state = await (await fetch('/api/session')).json();
    build(ui.state);
  } finally {
    busy = false;
  }
}

function picture() {
  return new Promise((resolve) => canvas.toBlob((b) => resolve(b), 'image/png'));
}

async function saveOrQuit(route, verb) {
  if (busy) return;
  busy = true;
  try {
    const reply = await post(`/api/session/${route}?iteration=${ui.state.iteration}`, await picture(), 'image/png');
    document.getElementById('note').textContent = `${verb} ${reply.written}`;
    if (route === 'quit') build(reply);
    else ui.state.saved = reply.saved;
  } catch (e) {
    document.getElementById('note').textContent = e.message;
  } finally {
    busy = false;
  }
}

const signalNow = () => document.getElementById('signal').value;
canvas.addEventListener('pointermove', (e) => { if (signalNow() === 'dwell') ui.hovered = cellAt(e.clientX, e.clientY); });
canvas.addEventListener('pointerleave', () => { if (signalNow() === 'dwell') ui.hovered = -1; });

// ---- Webcam gaze (webgazer, served by evovox with its face-mesh model: no CDN) ----------------

// webgazer's prediction, in page coordinates, each frame it finds a face.
function onGaze(data) {
  if (signalNow() !== 'gaze') return;
  ui.hovered = data ? cellAt(data.x, data.y) : -1;
}
ui.onGaze = onGaze;

function loadScript(src) {
  return new Promise((resolve, reject) => {
    const s = document.createElement('script');
    s.src = src;
    s.onload = resolve;
    s.onerror = () => reject(new Error(`cannot load ${src}`));
    document.head.appendChild(s);
  });
}

// The seed's calibration (8.6.2): nine positions; webgazer learns from each click where the eyes were.
function calibrate() {
  const box = document.getElementById('calibration');
  box.querySelectorAll('.dot').forEach((d) => d.remove());
  let remaining = 9;
  for (const fy of [0.1, 0.5, 0.9]) for (const fx of [0.1, 0.5, 0.9]) {
    const dot = document.createElement('div');
    dot.className = 'dot';
    dot.style.left = `${fx * 100}%`;
    dot.style.top = `${fy * 100}%`;
    let clicks = 0;
    dot.addEventListener('click', () => {
      if (++clicks === 5) {
        dot.classList.add('done');
        if (--remaining === 0) {
          box.hidden = true;
          ui.gazeCalibrated = true;
          document.getElementById('note').textContent = 'gaze calibrated';
        }
      }
    });
    box.appendChild(dot);
  }
  box.hidden = false;
}

async function startGaze() {
  ui.gazeCalibrated = false;
  ui.hovered = -1;
  try {
    if (!window.webgazer) await loadScript('/static/webgazer/webgazer.js');
    const wg = window.webgazer;
    wg.params.faceMeshSolutionPath = '/static/webgazer/mediapipe/face_mesh';
    wg.saveDataAcrossSessions(false);
    wg.setGazeListener(onGaze);
    await wg.begin();  // asks for the camera
    wg.showVideoPreview(true).showPredictionPoints(true);
    ui.gazeStarted = true;
    calibrate();
  } catch (e) {
    document.getElementById('note').textContent = `webcam gaze unavailable: ${e.message || e}`;
    document.getElementById('signal').value = 'dwell';
  }
}

document.getElementById('signal').addEventListener('change', () => {
  if (signalNow() === 'gaze') startGaze();
  else if (window.webgazer && ui.gazeStarted) { window.webgazer.pause(); ui.hovered = -1; }
});
canvas.addEventListener('contextmenu', (e) => {
  e.preventDefault();
  if (document.getElementById('signal').value !== 'clicks') return;
  const k = cellAt(e.clientX, e.clientY);
  if (k < 0) return;
  if (ui.preferred.has(k)) ui.preferred.delete(k); else ui.preferred.add(k);
});
canvas.addEventListener('click', (e) => {
  if (document.getElementById('signal').value !== 'clicks') return;
  const k = cellAt(e.clientX, e.clientY);
  if (k < 0) return;
  const chosen = new Set(ui.preferred).add(k);
  submit(ui.state.designs.map((_, i) => (chosen.has(i) ? MAX_FITNESS : MIN_FITNESS)), 'clicks');
});
// The design under the pointer (not the gaze: these keys are for the hand on the mouse).
let pointed = -1;
canvas.addEventListener('pointermove', (e) => {
  pointed = cellAt(e.clientX, e.clientY);
  // A beam's frequencies, for the one under the pointer.
  const design = pointed >= 0 && ui.state && ui.state.kind === 'beams' ? ui.state.designs[pointed] : null;
  if (design && design.look && design.look.modes) {
    document.getElementById('note').textContent =
      `${design.id}: ${design.look.modes.map((m) => `${Math.round(m.frequency_hz)} Hz`).join(', ')}`;
  }
});

async function lineage(k) {
  const id = ui.state.designs[k].id;
  const ancestors = await (await fetch(`/api/session/lineage/${id}`)).json();
  ui.lineage = ancestors;
  const near = ancestors.slice(0, 8).map((a) => a.id).join(' <- ');
  document.getElementById('note').textContent =
    ancestors.length ? `${id} <- ${near}${ancestors.length > 8 ? ` ... (${ancestors.length} ancestors)` : ''}` : `${id}: a first design`;
}

async function download(k) {
  const id = ui.state.designs[k].id;
  const design = await (await fetch(`/api/session/design/${id}`)).json();
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([JSON.stringify(design.layout, null, 1)], { type: 'application/json' }));
  a.download = `design-${id}.json`;
  document.body.appendChild(a);
  a.click();
  a.remove();
  document.getElementById('note').textContent = `${a.download}: evovox export ${a.download} --format stl,3mf`;
}

// ---- A closer look at one design (key D): larger, for robots the whole evaluation's gait, for
// beams ten modes to choose from; and its files (layout, 3MF, STL per material, VXA). ----------
let detail = null;  // { renderer, scene, mesh, camera }
const detailCanvas = document.getElementById('detail-view');

async function openDetail(k) {
  const design = ui.state.designs[k];
  const note = document.getElementById('note');
  note.textContent = `${design.id}: ${ui.state.kind === 'robots' ? 'simulating' : 'preparing'} ...`;
  const reply = await (await fetch(`/api/session/detail/${design.id}`)).json();
  if (reply.error) { note.textContent = reply.error; return; }
  closeDetail();
  const panel = document.getElementById('detail');
  panel.hidden = false;
  const select = document.getElementById('detail-mode');
  const modes = (reply.look && reply.look.modes) || [];
  select.innerHTML = modes.map((m, i) => `<option value="${i}">mode ${m.mode}: ${m.frequency_hz.toFixed(1)} Hz</option>`).join('');
  select.hidden = modes.length === 0;
  const look = reply.look || {};
  document.getElementById('detail-title').textContent = ui.state.kind === 'robots'
    ? `${design.id}: ${look.status || ''}, ${(look.displacement_voxels || 0).toFixed(2)} voxel lengths`
    : `${design.id}: ${reply.voxels} voxels`;
  const files = document.getElementById('detail-files');
  files.innerHTML = '';
  for (const f of reply.files) {
    const a = document.createElement('a');
    a.href = f.url;
    a.textContent = f.label;
    a.setAttribute('download', '');
    files.appendChild(a);
  }
  const r = new THREE.WebGLRenderer({ canvas: detailCanvas, antialias: true });
  r.setPixelRatio(1);
  r.setSize(detailCanvas.clientWidth, detailCanvas.clientHeight, false);
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(2, -3, 4);
  scene.add(sun);
  const shown = { ...design, look: reply.look };
  const mesh = meshFor(ui.state.kind, shown, ui.state.grid, ui.state.colours, () => Number(select.value || 0));
  scene.add(mesh);
  const cam = camera.clone();
  cam.aspect = detailCanvas.clientWidth / detailCanvas.clientHeight;
  cam.updateProjectionMatrix();
  detail = { renderer: r, scene, mesh, camera: cam, id: design.id, files: reply.files };
  ui.detail = { id: design.id, files: reply.files.map((f) => f.label), modes: modes.length,
                frames: (look.frames || []).length, frame: () => detail && detail.mesh.userData.frame,
                mode: () => detail && detail.mesh.userData.mode };
  note.textContent = `${design.id}: Esc closes`;
}

function renderDetail(dt) {
  const { renderer: r, scene, mesh, camera: cam } = detail;
  if (mesh.userData.advance) mesh.userData.advance(dt); else mesh.rotation.z += dt * 0.35;
  r.setClearColor(mesh.userData.background || 0x000000);
  r.render(scene, cam);
}

function closeDetail() {
  if (!detail) return;
  detail.mesh.geometry.dispose();
  detail.renderer.dispose();
  detail = null;
  ui.detail = null;
  document.getElementById('detail').hidden = true;
}
document.getElementById('detail-close').addEventListener('click', closeDetail);

async function branch(k) {
  if (busy) return;
  busy = true;
  try {
    const id = ui.state.designs[k].id;
    build(await post(`/api/session/branch?id=${id}`, '', 'text/plain'));
    document.getElementById('note').textContent = `run ${ui.state.run} starts from ${id}`;
  } catch (e) {
    document.getElementById('note').textContent = e.message;
  } finally {
    busy = false;
  }
}

window.addEventListener('keydown', (e) => {
  const key = e.key.toLowerCase();
  if (key === 's') saveOrQuit('save', 'saved');
  if (key === 'q') saveOrQuit('quit', 'ended the run; saved');
  if (key === 'escape') closeDetail();
  // The keys for the design under the pointer wait while a closer look covers the grid.
  if (pointed < 0 || !ui.state || detail) return;
  if (key === 'l') lineage(pointed);
  if (key === 'e') download(pointed);
  if (key === 'b') branch(pointed);
  if (key === 'd') openDetail(pointed);
});

(async () => {
  const t0 = performance.now();
  build(await (await fetch('/api/session')).json());
  ui.timings.firstBuildMs = performance.now() - t0;
  requestAnimationFrame((now) => {
    last = now;
    frame(now);
    ui.timings.firstPaintMs = performance.now();  // ms since navigation started
    ui.ready = true;
  });
})();
