// procc serve: the live preview page.  The server sends its state (procc/serve.py, Page) as
// Server-Sent Events on every change; this shows it: the still, the problems, the stats and
// the scene's mesh (glTF) in a three.js view with orbit controls.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const $ = (id) => document.getElementById(id);
const body = document.body;
let shown = { still: null, mesh: null, frames: 1 };

// ---- the state ------------------------------------------------------------------------------

function apply(state) {
  body.dataset.version = state.version;
  setStatus(state.status);
  $('file').textContent = state.file;
  document.title = `${state.file} · procc serve`;
  $('times').textContent = times(state.times);
  showStill(state);
  showFrames(state);
  showProblems(state.problems);
  showStats(state.stats);
  if (view && state.camera) view.still = state.camera;
  showMesh(state.mesh);
}

function setStatus(status) {
  body.dataset.status = status;
  $('status').textContent = status;
}

function times(t) {
  const parts = [];
  if (t.preview !== undefined) parts.push(`preview ${t.preview.toFixed(1)} s`);
  if (t.still !== undefined) parts.push(`still ${t.still.toFixed(1)} s`);
  if (t.mesh !== undefined) parts.push(`mesh ${t.mesh.toFixed(1)} s`);
  return parts.join(' · ');
}

function showStill(state) {
  const img = $('still');
  const broken = state.status === 'error' || state.status === 'building';
  img.classList.toggle('stale', broken && state.still !== null);
  if (state.size) {           // a preview is shown at the full still's size
    img.style.width = `${state.size[0]}px`;
    img.style.aspectRatio = `${state.size[0]} / ${state.size[1]}`;
  }
  const note = [];
  if (state.still && state.still.preview) note.push('preview');
  if (state.frames > 1 && state.still) note.push(`frame ${state.still.frame}`);
  if (broken && state.still) note.push('out of date');
  $('still-note').textContent = note.join(', ');
  if (!state.still || state.still.url === shown.still) return;
  shown.still = state.still.url;
  const version = String(state.version);
  img.onload = () => { img.dataset.loaded = version; img.dataset.preview = state.still.preview; };
  img.src = state.still.url;
}

function showFrames(state) {
  const box = $('frames');
  box.hidden = !(state.frames > 1);
  if (box.hidden) return;
  const slider = $('frame');
  slider.max = String(state.frames - 1);
  $('frame-count').textContent = String(state.frames - 1);
  if (document.activeElement !== slider) {
    slider.value = String(state.frame);
    $('frame-value').textContent = String(state.frame);
  }
}

let frameTimer = null;
$('frame').addEventListener('input', (ev) => {
  const k = ev.target.value;
  $('frame-value').textContent = k;
  clearTimeout(frameTimer);            // a dragged slider asks for the frame it stops on
  frameTimer = setTimeout(() => fetch('/frame', { method: 'POST', body: k }), 120);
});

function showProblems(problems) {
  const box = $('problems');
  $('problems-panel').hidden = problems.length === 0;
  box.replaceChildren(...problems.map((p) => {
    const pre = document.createElement('pre');
    pre.className = p.error ? 'problem error' : 'problem warning';
    pre.textContent = p.text;
    return pre;
  }));
}

function short(v) {
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : String(+v.toPrecision(6));
  if (Array.isArray(v)) return `[${v.map(short).join(', ')}]`;
  if (v === null) return '-';
  return String(v);
}

function row(name, kind, details) {
  const tr = document.createElement('tr');
  for (const [text, cls] of [[name, 'name'], [kind, 'kind'], [details, 'details']]) {
    const td = document.createElement('td');
    td.className = cls;
    td.textContent = text;
    tr.append(td);
  }
  return tr;
}

function detail(obj, skip) {
  return Object.entries(obj).filter(([k]) => !skip.includes(k))
    .map(([k, v]) => `${k} ${short(v)}`).join(', ');
}

function showStats(stats) {
  const tbody = $('stats').tBodies[0];
  if (!stats) { tbody.replaceChildren(); $('totals').textContent = ''; return; }
  const rows = stats.objects.map((o) => row(o.name, o.kind, detail(o, ['name', 'kind'])));
  for (const s of stats.solids) {
    if (s.meshed) rows.push(row(s.name, 'solid', detail(s, ['name', 'meshed'])));
  }
  tbody.replaceChildren(...rows);
  $('totals').textContent = stats.bbox === null ? 'nothing placed in this scene'
    : `scene: ${stats.placements.length} placed, world bbox ${short(stats.bbox)}`;
}

// ---- the 3D view ----------------------------------------------------------------------------

const canvas = $('view');
let view = null;
try {
  view = makeView(canvas);
} catch (err) {
  viewMessage(`no 3D view: ${err.message || err}`);
}

function viewMessage(text) {
  $('view-message').hidden = !text;
  $('view-message').textContent = text || '';
}

function makeView(canvas) {
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe8e8e4);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(3, 5, 4);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(40, canvas.clientWidth / canvas.clientHeight,
                                             0.01, 1000);
  const controls = new OrbitControls(camera, canvas);
  const v = { renderer, scene, camera, controls, model: null, framed: false, still: null,
              grid: null,
              draw: () => renderer.render(scene, camera) };
  controls.addEventListener('change', v.draw);
  return v;
}

// The view starts where the still's camera is (its horizontal angle over the canvas's width),
// or, without one, looks at the whole mesh from the front, above and to the side.
function frameModel(v) {
  const box = new THREE.Box3().setFromObject(v.model);
  if (box.isEmpty()) return;
  const center = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1e-3);
  const aspect = v.camera.aspect;
  let target = center, dist;
  if (v.still && !v.still.orthographic) {
    const half = THREE.MathUtils.degToRad(Math.min(Math.max(v.still.angle, 1), 170) / 2);
    v.camera.fov = THREE.MathUtils.radToDeg(2 * Math.atan(Math.tan(half) / aspect));
    v.camera.position.fromArray(v.still.at);
    target = new THREE.Vector3().fromArray(v.still.look_at);
    dist = v.camera.position.distanceTo(target) + radius;
  } else {
    v.camera.fov = 40;
    dist = radius / Math.sin(THREE.MathUtils.degToRad(20)) * 1.05;
    v.camera.position.copy(center).add(new THREE.Vector3(0.55, 0.45, -0.7).normalize()
                                         .multiplyScalar(dist));
  }
  v.camera.near = Math.max(dist / 1000, 1e-4);
  v.camera.far = dist * 100;
  v.camera.updateProjectionMatrix();
  v.controls.target.copy(target);
  v.controls.update();
  v.framed = true;
  placeGrid(v, center, radius);
}

// a grid on the ground (y = 0) under the mesh, for orientation
function placeGrid(v, center, radius) {
  if (v.grid) { v.scene.remove(v.grid); v.grid.geometry.dispose(); }
  const step = Math.pow(10, Math.floor(Math.log10(radius)));
  const cells = Math.min(Math.ceil(4 * radius / step), 200);
  v.grid = new THREE.GridHelper(cells * step, cells, 0x9a9a90, 0xc8c8c0);
  v.grid.position.set(Math.round(center.x / step) * step, 0, Math.round(center.z / step) * step);
  v.scene.add(v.grid);
}

$('reset-view').addEventListener('click', () => {
  if (view && view.model) { frameModel(view); view.draw(); }
});

async function showMesh(mesh) {
  if (!view) return;
  if (!mesh) return;                      // being made: the last one stays
  if (mesh.error) {
    shown.mesh = null;
    viewMessage(`no 3D view of this scene: ${mesh.error}`);
    return;
  }
  if (mesh.url === shown.mesh) return;
  shown.mesh = mesh.url;
  try {
    const data = await (await fetch(mesh.url)).arrayBuffer();
    if (shown.mesh !== mesh.url) return;  // a newer mesh came meanwhile
    const gltf = await new GLTFLoader().parseAsync(data, '');
    if (shown.mesh !== mesh.url) return;
    if (view.model) {
      view.scene.remove(view.model);
      view.model.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    }
    view.model = gltf.scene;
    view.model.traverse((o) => {
      if (o.isMesh) {
        o.material = new THREE.MeshStandardMaterial({ color: 0xc9c3b8, roughness: 0.75,
                                                      metalness: 0.0, side: THREE.DoubleSide });
      }
    });
    view.scene.add(view.model);
    if (!view.framed) frameModel(view);   // later meshes keep the view the user chose
    view.draw();
    viewMessage('');
    canvas.dataset.loaded = mesh.url;
  } catch (err) {
    viewMessage(`the mesh did not load: ${err.message || err}`);
  }
}

// ---- the live connection --------------------------------------------------------------------

const events = new EventSource('/events');
events.addEventListener('state', (ev) => apply(JSON.parse(ev.data)));
events.addEventListener('error', () => {
  if (events.readyState !== EventSource.OPEN) setStatus('disconnected');
});
