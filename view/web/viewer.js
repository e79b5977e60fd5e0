// mocap's viewer: a capture folder (/api/capture.json, served by `mocap view`) or the live rig
// (the same document, then frames over the /ws WebSocket, `mocap live --web`) in 3D: the floor,
// the world axes, the cameras' frusta, the markers by state, the figure, the twin's truth; a
// timeline; a side panel of metrics, pictures and each camera's view. window.mocap is the hook
// the browser tests read (docs/viewer.md).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const STATES = ['missing', 'measured', 'filled'];  // io::MarkerSampleState's numbers
const COLOURS = { measured: 0x3ddc84, filled: 0xffb020, missing: 0x8a8f98 };
const MARKER_RADIUS_M = 0.0125;
const FRUSTUM_DEPTH_M = 0.35;

const doc = await (await fetch('api/capture.json')).json();
const labels = doc.labels;
const live = doc.live;
document.getElementById('title').textContent =
  `${doc.name} · ${doc.kind}${live ? '' : ` · ${doc.frameCount} frames`} · ${labels.length} markers · ${doc.cameras.length} cameras` +
  (doc.camerasFrom ? ` (${doc.camerasFrom})` : '');

// ---- The capture's frames: a folder's whole track, or the latest live message. ----

// Where each marker was last known, per frame (missing markers are drawn there, faded).
function lastKnownIndex(positions, frames, n) {
  const last = new Int32Array(frames * n).fill(-1);
  for (let f = 0; f < frames; ++f) {
    for (let k = 0; k < n; ++k) {
      const i = f * n + k;
      if (positions[3 * i] !== null) last[i] = f;
      else if (f > 0) last[i] = last[i - n];
    }
  }
  return last;
}

const track = live ? null : {
  positions: doc.markers.positions,
  states: doc.markers.states,
  last: lastKnownIndex(doc.markers.positions, doc.frameCount, labels.length),
  truth: doc.truth ? doc.truth.positions : null,
};
let liveFrame = null;     // the latest message shown
let liveLastKnown = null; // per marker, its last position seen live
let liveUpdates = 0;

// The markers of the frame shown: label, state, position (null when missing) and where it is
// drawn (its last known place when missing), and the truth where there is one.
function markersAt(frame) {
  const out = [];
  for (let k = 0; k < labels.length; ++k) {
    let state, position = null, shownAt = null, truth = null;
    if (live) {
      if (!liveFrame) break;
      state = STATES[liveFrame.states[k]];
      if (liveFrame.positions[3 * k] !== null) position = liveFrame.positions.slice(3 * k, 3 * k + 3);
      shownAt = position ?? (liveLastKnown ? liveLastKnown[k] : null);
    } else {
      const i = frame * labels.length + k;
      state = STATES[track.states[i]];
      if (track.positions[3 * i] !== null) position = track.positions.slice(3 * i, 3 * i + 3);
      const f = track.last[i];
      shownAt = f >= 0 ? track.positions.slice(3 * (f * labels.length + k), 3 * (f * labels.length + k) + 3) : null;
      if (track.truth && track.truth[3 * i] !== null) truth = track.truth.slice(3 * i, 3 * i + 3);
    }
    out.push({ label: labels[k], state, position, shownAt, truth });
  }
  return out;
}

function centresAt(frame) {
  if (live) return liveFrame && liveFrame.centres.length ? liveFrame.centres : null;
  if (!doc.figure) return null;
  const s = doc.figure.segments.length;
  const c = doc.figure.centres.slice(3 * s * frame, 3 * s * (frame + 1));
  return c[0] === null ? null : c;
}

// ---- The 3D scene (world Z up, metres). ----

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const sceneBox = document.getElementById('scene');
// Multisampling only on a GPU: on a software rasterizer (SwiftShader, llvmpipe) it halved the
// page's frame rate (bench/viewer_bench.mjs: 30 against 60 fps at 1280 x 720).
function softwareGl() {
  const gl = document.createElement('canvas').getContext('webgl2');
  const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : '';
  gl?.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}
const renderer = new THREE.WebGLRenderer({ antialias: !softwareGl() });
renderer.setPixelRatio(window.devicePixelRatio);
sceneBox.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x14161a);
const view = new THREE.PerspectiveCamera(45, 1, 0.01, 200);
const controls = new OrbitControls(view, renderer.domElement);
let sceneDirty = true;
controls.addEventListener('change', () => { sceneDirty = true; });
scene.add(new THREE.AmbientLight(0xffffff, 1.4));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(3, -4, 6);
scene.add(sun);

const grid = new THREE.GridHelper(10, 20, 0x4a505c, 0x2a2e36);
grid.rotation.x = Math.PI / 2;  // GridHelper lies in XZ; the floor is XY
scene.add(grid);
scene.add(new THREE.AxesHelper(0.5));  // X red, Y green, Z blue

// Cameras: a frustum each (the image corners' rays, distortion removed), named.
const labelBox = document.getElementById('labels');
const cameraObjects = doc.cameras.map((c) => {
  const o = new THREE.Vector3(...c.centre);
  const corners = c.corners.map((d) => new THREE.Vector3(...d).multiplyScalar(FRUSTUM_DEPTH_M).add(o));
  const points = [];
  for (let i = 0; i < 4; ++i) points.push(o, corners[i], corners[i], corners[(i + 1) % 4]);
  const material = new THREE.LineBasicMaterial({ color: 0x8fb8ff });
  const lines = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(points), material);
  scene.add(lines);
  const label = document.createElement('div');
  label.className = 'cam-label';
  label.textContent = c.name;
  labelBox.append(label);
  return { camera: c, centre: o, lines, label, lost: false, calibration: 'in_calibration' };
});

// Markers: a sphere each, coloured by state; the truth as a wire ghost beside it.
const sphere = new THREE.SphereGeometry(MARKER_RADIUS_M, 16, 12);
const markerMeshes = labels.map((label, k) => {
  const m = new THREE.Mesh(sphere, new THREE.MeshLambertMaterial({ color: COLOURS.measured, transparent: true }));
  m.userData.index = k;
  m.visible = false;
  scene.add(m);
  return m;
});
// Translucent and inside the marker's own size: hidden by the marker where the two agree, seen beside it where not.
const ghostMaterial = new THREE.MeshBasicMaterial({ color: 0xc9a7ff, transparent: true, opacity: 0.45, depthWrite: false });
const ghostMeshes = labels.map(() => {
  const m = new THREE.Mesh(sphere, ghostMaterial);
  m.scale.setScalar(0.9);
  m.visible = false;
  scene.add(m);
  return m;
});

// The figure: bones from each segment's joint centre to its parent's, and the joints.
const segments = doc.figure ? doc.figure.segments : [];
const parents = doc.figure ? doc.figure.parents : [];
const boneGeometry = new THREE.BufferGeometry();
boneGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * Math.max(1, segments.length)), 3));
const bones = new THREE.LineSegments(boneGeometry, new THREE.LineBasicMaterial({ color: 0x3d8bff }));
bones.visible = false;
scene.add(bones);
const jointGeometry = new THREE.BufferGeometry();
jointGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * Math.max(1, segments.length)), 3));
const joints = new THREE.Points(jointGeometry, new THREE.PointsMaterial({ color: 0x9cc3ff, size: 0.03 }));
joints.visible = false;
scene.add(joints);

// Look at the capture: the volume the cameras surround, from outside it.
{
  // The subject's middle (the first frame with markers; another system's files need not be
  // centred on the origin), else the volume's.
  const centre = new THREE.Vector3(0, 0, 1);
  if (track) {
    const n = labels.length, p = track.positions;
    for (let f = 0, seen = 0; f < doc.frameCount && !seen; ++f) {
      const sum = new THREE.Vector3();
      for (let k = 0; k < n; ++k) {
        const i = 3 * (f * n + k);
        if (p[i] !== null) { sum.add(new THREE.Vector3(p[i], p[i + 1], p[i + 2])); ++seen; }
      }
      if (seen) centre.copy(sum.divideScalar(seen));
    }
  }
  const box = new THREE.Box3(centre.clone().subScalar(1), centre.clone().addScalar(1));
  for (const c of cameraObjects) box.expandByPoint(c.centre);
  const size = box.getSize(new THREE.Vector3()).length();
  view.position.set(centre.x + 0.28 * size, centre.y - 0.4 * size, centre.z + 0.16 * size);
  controls.target.copy(centre);
  controls.update();
}

// ---- Drawing one frame. ----

let shown = 0;  // frame index shown (a folder's), or the live frame's id
function drawFrame() {
  const markers = markersAt(shown);
  markers.forEach((m, k) => {
    const mesh = markerMeshes[k];
    mesh.visible = m.shownAt !== null;
    if (mesh.visible) {
      mesh.position.set(...m.shownAt);
      mesh.material.color.setHex(COLOURS[m.state]);
      mesh.material.opacity = m.state === 'missing' ? 0.35 : 1;
    }
    ghostMeshes[k].visible = m.truth !== null;
    if (m.truth) ghostMeshes[k].position.set(...m.truth);
  });
  const centres = centresAt(shown);
  bones.visible = joints.visible = centres !== null;
  if (centres) {
    const b = boneGeometry.attributes.position.array;
    for (let s = 0; s < segments.length; ++s) {
      const p = parents[s] >= 0 ? parents[s] : s;
      for (let a = 0; a < 3; ++a) {
        b[6 * s + a] = centres[3 * s + a];
        b[6 * s + 3 + a] = centres[3 * p + a];
      }
    }
    boneGeometry.attributes.position.needsUpdate = true;
    jointGeometry.attributes.position.array.set(centres);
    jointGeometry.attributes.position.needsUpdate = true;
  }
  for (const c of cameraObjects) {
    c.lines.material.color.setHex(c.lost ? 0xff5c5c : c.calibration !== 'in_calibration' ? 0xffb020 : 0x8fb8ff);
    c.label.className = 'cam-label' + (c.lost ? ' lost' : c.calibration !== 'in_calibration' ? ' out' : '');
    c.label.textContent = c.camera.name + (c.lost ? ' (lost)' : c.calibration !== 'in_calibration' ? ` (${c.calibration})` : '');
  }
  updateClock();
  cameraPanelDirty = true;
  sceneDirty = true;
}

function resize() {
  sceneDirty = true;
  const w = sceneBox.clientWidth, h = sceneBox.clientHeight;
  renderer.setSize(w, h, false);
  view.aspect = w / Math.max(1, h);
  view.updateProjectionMatrix();
}
new ResizeObserver(resize).observe(sceneBox);
resize();

function placeCameraLabels() {
  const w = sceneBox.clientWidth, h = sceneBox.clientHeight;
  for (const c of cameraObjects) {
    const p = c.centre.clone().project(view);
    const behind = p.z > 1;
    c.label.style.display = behind ? 'none' : '';
    c.label.style.left = `${((p.x + 1) / 2) * w}px`;
    c.label.style.top = `${((1 - p.y) / 2) * h}px`;
  }
}

// ---- Hover: a marker's label, state, position and its error against the truth. ----

const tooltip = document.getElementById('tooltip');
const raycaster = new THREE.Raycaster();
renderer.domElement.addEventListener('pointermove', (e) => {
  const r = renderer.domElement.getBoundingClientRect();
  const pointer = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(pointer, view);
  const hit = raycaster.intersectObjects(markerMeshes.filter((m) => m.visible))[0];
  tooltip.hidden = !hit;
  if (!hit) return;
  const m = markersAt(shown)[hit.object.userData.index];
  const at = m.position ?? m.shownAt;
  let text = `${m.label}  ${m.state}${m.position ? '' : ' (last known place)'}\n` +
             `x ${(at[0] * 1000).toFixed(1)}  y ${(at[1] * 1000).toFixed(1)}  z ${(at[2] * 1000).toFixed(1)} mm`;
  if (m.truth && m.position) {
    const err = Math.hypot(m.position[0] - m.truth[0], m.position[1] - m.truth[1], m.position[2] - m.truth[2]);
    text += `\nerror ${(err * 1000).toFixed(2)} mm against the truth`;
  }
  tooltip.textContent = text;
  tooltip.style.left = `${e.clientX - r.left + 14}px`;
  tooltip.style.top = `${e.clientY - r.top + 10}px`;
});

// ---- The timeline: play, pause, speed, scrub, frame step, at the capture's rate. ----

const playButton = document.getElementById('play');
const scrub = document.getElementById('scrub');
const speedSelect = document.getElementById('speed');
const clock = document.getElementById('clock');
let playing = false;
let playhead = 0;  // in frames, fractional
let displayFps = 0;

function frameCount() { return live ? (liveFrame ? 1 : 0) : doc.frameCount; }
function seek(k) {
  if (live) return;
  shown = Math.max(0, Math.min(doc.frameCount - 1, Math.round(k)));
  playhead = shown;
  scrub.value = shown;
  drawFrame();
}
function setPlaying(on) {
  playing = on && (live || doc.frameCount > 1);
  if (playing && !live && shown >= doc.frameCount - 1) seek(0);
  playButton.textContent = playing ? 'pause' : 'play';
}
function updateClock() {
  const rate = doc.fps;
  if (live) {
    const id = liveFrame ? liveFrame.frame : 0;
    clock.textContent = `live · frame ${id} · ${(liveFrame ? liveFrame.time : 0).toFixed(3)} s · captured at ${rate} fps, ` +
                        `${liveRate.toFixed(0)} updates/s, drawn at ${displayFps.toFixed(0)} fps`;
    return;
  }
  const id = doc.firstFrame + shown;
  clock.textContent = `frame ${id} (${shown + 1}/${doc.frameCount}) · ${(id / rate).toFixed(3)} s · captured at ${rate} fps` +
                      (playing ? `, played x${speedSelect.value}, drawn at ${displayFps.toFixed(0)} fps` : '');
}
scrub.max = Math.max(0, doc.frameCount - 1);
scrub.addEventListener('input', () => { setPlaying(false); seek(Number(scrub.value)); });
playButton.addEventListener('click', () => setPlaying(!playing));
document.getElementById('first').addEventListener('click', () => { setPlaying(false); seek(0); });
document.getElementById('back').addEventListener('click', () => { setPlaying(false); seek(shown - 1); });
document.getElementById('forward').addEventListener('click', () => { setPlaying(false); seek(shown + 1); });
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT') return;
  if (e.key === ' ') { setPlaying(!playing); e.preventDefault(); }
  if (e.key === 'ArrowLeft') { setPlaying(false); seek(shown - 1); }
  if (e.key === 'ArrowRight') { setPlaying(false); seek(shown + 1); }
});
if (live) for (const id of ['first', 'back', 'forward', 'scrub', 'speed']) document.getElementById(id).hidden = true;

// ---- The side panel. ----

for (const b of document.querySelectorAll('#panel nav button')) {
  b.addEventListener('click', () => {
    for (const o of document.querySelectorAll('#panel nav button')) o.classList.toggle('on', o === b);
    for (const t of document.querySelectorAll('.tab')) t.hidden = t.id !== `tab-${b.dataset.tab}`;
    cameraPanelDirty = true;
  });
}

// metrics.json as rows of dotted keys; a null figure shows the reason beside it.
function metricRows(value, prefix, rows) {
  if (value !== null && typeof value === 'object' && !Array.isArray(value)) {
    for (const [k, v] of Object.entries(value)) metricRows(v, prefix ? `${prefix}.${k}` : k, rows);
  } else {
    rows.push([prefix, value]);
  }
  return rows;
}
function showMetrics(metrics, file) {
  const table = document.getElementById('metrics');
  table.replaceChildren();
  if (!metrics) {
    table.insertRow().insertCell().textContent = live ? 'live: see the Live tab' : 'no metrics file in the folder';
    return;
  }
  const caption = table.createCaption();
  caption.textContent = file;
  for (const [key, value] of metricRows(metrics, '', [])) {
    const row = table.insertRow();
    row.insertCell().textContent = key;
    const cell = row.insertCell();
    const text = typeof value === 'number' ? (Number.isInteger(value) ? String(value) : value.toPrecision(6)) : JSON.stringify(value);
    cell.textContent = text;
    if (value === null) cell.className = 'null';
  }
}
showMetrics(doc.metrics, doc.metricsFile);

{
  const box = document.getElementById('tab-pictures');
  if (!doc.pictures.length) box.textContent = 'no pictures in the folder';
  for (const name of doc.pictures) {
    const figure = document.createElement('figure');
    const img = document.createElement('img');
    img.src = `api/files/${encodeURIComponent(name)}`;
    img.alt = name;
    img.loading = 'lazy';
    img.addEventListener('click', () => window.open(img.src, '_blank'));
    const caption = document.createElement('figcaption');
    caption.textContent = name;
    figure.append(img, caption);
    box.append(figure);
  }
}

// Each camera's view of the frame shown: its detections (crosses) and the markers reprojected
// through its calibration (circles by state), as camera_frame.png draws them.
const cameraSelect = document.getElementById('camera-select');
const cameraCanvas = document.getElementById('camera-view');
const cameraNote = document.getElementById('camera-note');
doc.cameras.forEach((c, i) => cameraSelect.add(new Option(c.name, i)));
cameraSelect.addEventListener('change', () => { cameraPanelDirty = true; });
let cameraPanelDirty = true;
let cameraFetching = false;
let cameraFetchedAt = 0;

function drawCameraView(v) {
  const c = doc.cameras[v.camera];
  cameraCanvas.width = c.width;
  cameraCanvas.height = c.height;
  const g = cameraCanvas.getContext('2d');
  g.fillStyle = '#050607';
  g.fillRect(0, 0, c.width, c.height);
  g.strokeStyle = '#fff';
  g.lineWidth = 1.5;
  for (const [u, w] of v.detections) {
    g.beginPath();
    g.moveTo(u - 5, w); g.lineTo(u + 5, w); g.moveTo(u, w - 5); g.lineTo(u, w + 5);
    g.stroke();
  }
  g.font = '11px system-ui';
  for (const m of v.markers) {
    g.strokeStyle = `#${COLOURS[STATES[m.state]].toString(16).padStart(6, '0')}`;
    g.setLineDash(m.seen ? [] : [3, 3]);
    g.beginPath();
    g.arc(m.u, m.v, 7, 0, 2 * Math.PI);
    g.stroke();
    g.fillStyle = '#9aa1ad';
    g.fillText(m.label, m.u + 9, m.v - 6);
  }
  g.setLineDash([]);
  cameraNote.textContent = `${c.name}, frame ${v.frame}: ${v.detections.length} detections` +
    (v.hasDetections ? '' : ' (the folder holds no blob recording)') +
    `, ${v.markers.length} markers reprojected (dashed: this camera did not see it)`;
}

async function refreshCameraPanel(now) {
  if (document.getElementById('tab-camera').hidden || !cameraPanelDirty || cameraFetching || !doc.cameras.length) return;
  if (playing && now - cameraFetchedAt < 100) return;
  const camera = Number(cameraSelect.value || 0);
  cameraPanelDirty = false;
  if (live) {
    if (!liveFrame) return;
    const markers = (liveFrame.projected[camera] || []).map(([k, u, v]) => ({
      label: labels[k], u, v, state: liveFrame.states[k], seen: true }));
    drawCameraView({ camera, frame: liveFrame.frame, detections: liveFrame.blobs[camera] || [], markers, hasDetections: true });
    return;
  }
  cameraFetching = true;
  cameraFetchedAt = now;
  try {
    const r = await fetch(`api/camera?camera=${camera}&frame=${doc.firstFrame + shown}`);
    if (r.ok) drawCameraView({ ...(await r.json()), camera });
  } finally {
    cameraFetching = false;
  }
}

// ---- Live: frames over the WebSocket, the rig's standing, record start and stop. ----

let socket = null;
let liveRate = 0;
const liveArrivals = [];
function showLiveStatus(status) {
  const table = document.getElementById('live-status');
  table.replaceChildren();
  const add = (k, v) => { const r = table.insertRow(); r.insertCell().textContent = k; r.insertCell().textContent = v; };
  add('frames processed', status.frames);
  add('frame sets lost', status.framesLost);
  add('subject measured', status.subjectMeasured ? 'yes' : 'not yet');
  if (status.health) add('cameras', status.health);
  for (const [stage, ms] of Object.entries(status.stagesMs)) add(`${stage} (ms)`, ms.toFixed(3));
  status.cameras.forEach((c, i) => add(doc.cameras[i] ? doc.cameras[i].name : `camera ${i}`,
    c.lost ? 'lost' : c.calibration.replaceAll('_', ' ')));
  add('updates per second', liveRate.toFixed(1));
  document.getElementById('recording').textContent = status.recording ? 'recording blobs' : 'not recording';
}
if (live) {
  document.getElementById('live-tab').hidden = false;
  socket = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  socket.addEventListener('message', (e) => {
    const m = JSON.parse(e.data);
    if (m.type !== 'frame') return;
    ++liveUpdates;
    const now = performance.now();
    liveArrivals.push(now);
    while (liveArrivals.length && now - liveArrivals[0] > 1000) liveArrivals.shift();
    liveRate = liveArrivals.length;
    if (!playing) return;  // paused: the view holds its frame
    liveFrame = m;
    liveLastKnown ??= labels.map(() => null);
    for (let k = 0; k < labels.length; ++k) if (m.positions[3 * k] !== null) liveLastKnown[k] = m.positions.slice(3 * k, 3 * k + 3);
    m.status.cameras.forEach((c, i) => { if (cameraObjects[i]) { cameraObjects[i].lost = c.lost; cameraObjects[i].calibration = c.calibration; } });
    shown = m.frame;
    liveDirty = true;
    liveStatus = m.status;
    if (window.mocap.onFrame) window.mocap.onFrame(window.mocap.snapshot());
  });
  const send = (on) => socket.send(JSON.stringify({ type: 'record', on }));
  document.getElementById('record-start').addEventListener('click', () => send(true));
  document.getElementById('record-stop').addEventListener('click', () => send(false));
  setPlaying(true);
}
let liveDirty = false;
let liveStatus = null;

// ---- The loop: advance the playhead at the capture's rate, draw at the display's. ----

let lastTime = performance.now();
let renders = 0;
const frameTimes = [];
function tick(now) {
  const dt = (now - lastTime) / 1000;
  lastTime = now;
  while (frameTimes.length && now - frameTimes[0] > 1000) frameTimes.shift();
  displayFps = frameTimes.length;
  if (live) {
    if (liveDirty) {
      drawFrame();
      if (liveStatus) showLiveStatus(liveStatus);
      liveDirty = false;
    }
  } else if (playing) {
    playhead += dt * doc.fps * Number(speedSelect.value);
    const next = Math.min(doc.frameCount - 1, Math.floor(playhead));
    if (next !== shown) { shown = next; scrub.value = shown; drawFrame(); }
    if (shown >= doc.frameCount - 1) setPlaying(false);
  }
  updateClock();
  refreshCameraPanel(now);
  controls.update();
  // Drawn only when something changed (a frame, the view, the window): an idle page costs nothing.
  if (sceneDirty) {
    renderer.render(scene, view);
    placeCameraLabels();
    sceneDirty = false;
    ++renders;
    frameTimes.push(now);
  }
  requestAnimationFrame(tick);
}
drawFrame();
requestAnimationFrame(tick);

// ---- The testing hook. ----

window.mocap = {
  get frameCount() { return frameCount(); },
  get frame() { return live ? (liveFrame ? liveFrame.frame : null) : shown; },   // index (folder) or frame id (live)
  get frameId() { return live ? (liveFrame ? liveFrame.frame : null) : doc.firstFrame + shown; },
  get playing() { return playing; },
  get displayFps() { return displayFps; },
  get renders() { return renders; },         // times the 3D view was drawn
  get updates() { return liveUpdates; },     // live messages received
  get live() { return live; },
  seek(k) { seek(k); return shown; },
  play() { setPlaying(true); },
  pause() { setPlaying(false); },
  // The markers shown now: label, state, position (metres, world frame; null when missing).
  markers() { return markersAt(shown).map(({ label, state, position }) => ({ label, state, position })); },
  // The frame shown and its markers in one read (live frames change between two calls).
  snapshot() { return { frameId: this.frameId, markers: this.markers() }; },
  onFrame: null,  // live: called with snapshot() as each frame is taken in
  cameras() {
    return cameraObjects.map((c) => ({ name: c.camera.name, centre: c.camera.centre, lost: c.lost, calibration: c.calibration }));
  },
  ready: true,
};
