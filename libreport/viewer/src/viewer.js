// The 3D view of a gridwalk run report: the final map's occupied cells, the scene's solids, the
// robot's path and footsteps, and the robot's link boxes at the time the slider picks.
// The run's data is the JSON in <script id="gridwalk-data">; the view goes into #view3d.
// After the first frame the page records in <body data-rendered-pixels> how many pixels differ
// from the background (the report's browser test reads it) and in data-errors any error.
import * as THREE from 'three';
import {OrbitControls} from 'three/examples/jsm/controls/OrbitControls.js';

const errors = [];
function fail(message) {
  errors.push(String(message));
  document.body.dataset.errors = errors.join(' | ');
  const status = document.getElementById('view3d-status');
  if (status) status.textContent = 'The 3D view failed: ' + errors.join('; ');
}
window.addEventListener('error', (e) => fail(e.message));
const consoleError = console.error.bind(console);
console.error = (...args) => {
  fail(args.join(' '));
  consoleError(...args);
};

const BACKGROUND = 0xf4f4f0;

function boxMesh(min, max, material) {
  const size = [max[0] - min[0], max[1] - min[1], max[2] - min[2]];
  const mesh = new THREE.Mesh(new THREE.BoxGeometry(size[0], size[1], size[2]), material);
  mesh.position.set((min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2);
  return mesh;
}

function addMap(scene, map) {
  const n = map.cells.length / 3;
  if (n === 0) return;
  const r = map.resolution;
  const geometry = new THREE.BoxGeometry(r, r, r);
  const material = new THREE.MeshLambertMaterial({color: 0xffffff});
  const cells = new THREE.InstancedMesh(geometry, material, n);
  const m = new THREE.Matrix4();
  const colour = new THREE.Color();
  const zTop = Math.max(map.max[2], 1e-6);
  for (let i = 0; i < n; ++i) {
    const x = map.cells[3 * i], y = map.cells[3 * i + 1], z = map.cells[3 * i + 2];
    m.makeTranslation(x, y, z);
    cells.setMatrixAt(i, m);
    // Occupied cells in red, darker low down, so that height reads at a glance.
    colour.setRGB(0.55 + 0.45 * Math.min(1, z / zTop), 0.12, 0.10);
    cells.setColorAt(i, colour);
  }
  cells.instanceMatrix.needsUpdate = true;
  if (cells.instanceColor) cells.instanceColor.needsUpdate = true;
  scene.add(cells);
  // The map's bounds as a wire box.
  const bounds = new THREE.Box3(new THREE.Vector3(...map.min), new THREE.Vector3(...map.max));
  scene.add(new THREE.Box3Helper(bounds, 0x888888));
}

function addScene(scene, solids) {
  const material = new THREE.MeshLambertMaterial({
    color: 0x6f8fb0, transparent: true, opacity: 0.35, depthWrite: false});
  for (const s of solids) scene.add(boxMesh(s.min, s.max, material));
}

function addPath(scene, path, footsteps) {
  if (path.length > 1) {
    const points = path.map((p) => new THREE.Vector3(p[1], p[2], 0.005));
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(points),
                                new THREE.LineBasicMaterial({color: 0x1b7f3a}));
    scene.add(line);
  }
  const left = new THREE.MeshLambertMaterial({color: 0x2c6fbb});
  const right = new THREE.MeshLambertMaterial({color: 0xd08a1c});
  for (const f of footsteps) {
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(f.length, f.width, 0.004),
                                f.foot === 'left' ? left : right);
    mesh.position.set(f.x, f.y, 0.002);
    mesh.rotation.z = f.yaw;
    scene.add(mesh);
  }
}

function addRobot(scene, postures) {
  const group = new THREE.Group();
  const material = new THREE.MeshLambertMaterial({color: 0xd9d9d9});
  const meshes = postures.links.map((link) => {
    const h = link.half;
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]), material);
    group.add(mesh);
    return mesh;
  });
  scene.add(group);
  return (k) => {
    const pose = postures.poses[k];
    for (let i = 0; i < meshes.length; ++i) {
      const p = pose[i];
      meshes[i].position.set(p[0], p[1], p[2]);
      meshes[i].quaternion.set(p[3], p[4], p[5], p[6]);
    }
  };
}

function countRenderedPixels(renderer) {
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const pixels = new Uint8Array(4 * w * h);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  const bg = [(BACKGROUND >> 16) & 255, (BACKGROUND >> 8) & 255, BACKGROUND & 255];
  let n = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    if (Math.abs(pixels[i] - bg[0]) + Math.abs(pixels[i + 1] - bg[1]) +
            Math.abs(pixels[i + 2] - bg[2]) > 12)
      ++n;
  }
  return n;
}

function start() {
  const container = document.getElementById('view3d');
  const data = JSON.parse(document.getElementById('gridwalk-data').textContent);
  const width = container.clientWidth || 960, height = container.clientHeight || 540;
  const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  renderer.setSize(width, height);
  renderer.setClearColor(BACKGROUND);
  container.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.add(new THREE.AmbientLight(0xffffff, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(-3, -4, 8);
  scene.add(sun);
  scene.add(new THREE.GridHelper(30, 30, 0xbbbbbb, 0xdddddd).rotateX(Math.PI / 2));

  addMap(scene, data.map);
  addScene(scene, data.solids);
  addPath(scene, data.path, data.footsteps);

  const camera = new THREE.PerspectiveCamera(40, width / height, 0.05, 200);
  camera.up.set(0, 0, 1);
  const target = new THREE.Vector3(...data.view.target);
  camera.position.set(...data.view.eye);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();

  const slider = document.getElementById('time-slider');
  const label = document.getElementById('time-label');
  let setPosture = null;
  if (data.postures && data.postures.times.length > 0) {
    setPosture = addRobot(scene, data.postures);
    slider.max = String(data.postures.times.length - 1);
    slider.value = slider.max;  // the robot where the run ended, over the final map
  } else {
    slider.disabled = true;
    label.textContent = 'no postures recorded';
  }
  const draw = () => renderer.render(scene, camera);
  const pick = () => {
    if (!setPosture) return;
    const k = Number(slider.value);
    setPosture(k);
    label.textContent = 't = ' + data.postures.times[k].toFixed(1) + ' s';
    draw();
  };
  slider.addEventListener('input', pick);
  controls.addEventListener('change', draw);
  pick();
  draw();
  document.body.dataset.renderedPixels = String(countRenderedPixels(renderer));
  document.body.dataset.cells = String(data.map.cells.length / 3);
  const status = document.getElementById('view3d-status');
  if (status && errors.length === 0)
    status.textContent = (data.map.cells.length / 3) + ' occupied cells; drag to turn, ' +
        'scroll to zoom, the slider moves the robot';
}

try {
  if (document.readyState === 'loading')
    document.addEventListener('DOMContentLoaded', () => { try { start(); } catch (e) { fail(e); } });
  else
    start();
} catch (e) {
  fail(e && e.stack ? e.stack : e);
}
