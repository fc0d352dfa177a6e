// The page script of `morphoseg view`: reads the panels the Rust side embedded as JSON in
// <script id="morphoseg-data">, draws each with three.js (orbit, zoom, pan), and shows a region's
// id, area and face count on hover or click. Bundled with three.js into one classic script by
// tools/view/bundle.sh, so the page needs no network and works from a file URL.

import {
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  DoubleSide,
  HemisphereLight,
  Mesh,
  MeshLambertMaterial,
  PerspectiveCamera,
  Raycaster,
  Scene,
  Vector2,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// Hover picking casts one ray through every triangle; above this many it runs on click only.
const HOVER_TRIANGLES = 150000;
const LEGEND_ROWS = 40;
const CLICK_SLOP_PX = 4;

function decode(base64, Type) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  return new Type(bytes.buffer);
}

function percent(share) {
  const p = 100 * share;
  return p >= 10 ? p.toFixed(0) + ' %' : p >= 1 ? p.toFixed(1) + ' %' : p.toFixed(2) + ' %';
}

function plural(n, word) {
  return n.toLocaleString('en') + ' ' + word + (n === 1 ? '' : 's');
}

function regionName(region) {
  return region.id === null ? 'unassigned faces' : 'region ' + region.id;
}

function describe(region) {
  return regionName(region) + ' · ' + percent(region.area) + ' of the area · ' + plural(region.faces, 'face');
}

function element(tag, className, text) {
  const e = document.createElement(tag);
  if (className) e.className = className;
  if (text !== undefined) e.textContent = text;
  return e;
}

class Panel {
  constructor(data, index, parent) {
    this.data = data;
    this.index = index;
    this.regions = data.regions;
    // groups[r] = [first index, index count] of region r's triangles (indices sorted by region).
    this.groups = data.groups;
    this.selected = -1;
    this.hovered = -1;

    const section = element('section', 'panel');
    section.id = 'panel-' + index;
    const header = element('header');
    header.append(element('h2', '', data.title), element('p', 'subtitle', data.subtitle));
    this.stage = element('div', 'stage');
    this.info = element('p', 'info', 'Hover or click a region.');
    this.info.id = 'info-' + index;
    this.legend = element('ol', 'legend');
    section.append(header, this.stage, this.info, this.legend);
    parent.append(section);

    this.renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.canvas = this.renderer.domElement;
    this.stage.append(this.canvas);

    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(decode(data.positions, Float32Array), 3));
    geometry.setIndex(new BufferAttribute(decode(data.indices, Uint32Array), 1));
    this.materials = this.regions.map(
      (r) => new MeshLambertMaterial({ color: new Color(r.colour), side: DoubleSide, flatShading: true }),
    );
    this.groups.forEach(([start, count], r) => geometry.addGroup(start, count, r));
    geometry.computeBoundingSphere();
    this.mesh = new Mesh(geometry, this.materials);

    this.scene = new Scene();
    this.scene.background = new Color('#f4f4f2');
    this.scene.add(this.mesh, new HemisphereLight(0xffffff, 0x8a8a8a, 1.6));
    this.camera = new PerspectiveCamera(35, 1, 1e-3, 1e3);
    const headlight = new DirectionalLight(0xffffff, 1.6);
    this.camera.add(headlight);
    this.scene.add(this.camera);
    this.frame(geometry.boundingSphere, data.up);

    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.copy(geometry.boundingSphere.center);
    this.controls.addEventListener('change', () => this.draw());
    this.raycaster = new Raycaster();
    this.listen();
    this.fillLegend();
    new ResizeObserver(() => this.resize()).observe(this.stage);
    this.resize();
  }

  // Camera on a slanted view of the bounding sphere, the mesh's upright axis up.
  frame(sphere, up) {
    const axis = (i) => new Vector3(i === 0 ? 1 : 0, i === 1 ? 1 : 0, i === 2 ? 1 : 0);
    const side = axis((up + 1) % 3);
    const depth = axis((up + 2) % 3);
    this.camera.up.copy(axis(up));
    const radius = Math.max(sphere.radius, 1e-9);
    const distance = radius / Math.sin(((this.camera.fov / 2) * Math.PI) / 180) * 1.08;
    const direction = side.multiplyScalar(0.35).add(depth).add(axis(up).multiplyScalar(0.36)).normalize();
    this.camera.position.copy(sphere.center).addScaledVector(direction, distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 100;
    this.camera.lookAt(sphere.center);
  }

  resize() {
    const width = Math.max(this.stage.clientWidth, 1);
    const height = Math.max(this.stage.clientHeight, 1);
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.draw();
  }

  draw() {
    this.renderer.render(this.scene, this.camera);
  }

  // Region index under a point in client coordinates, or -1.
  regionAt(clientX, clientY) {
    const box = this.canvas.getBoundingClientRect();
    const ndc = new Vector2(
      ((clientX - box.left) / box.width) * 2 - 1,
      -((clientY - box.top) / box.height) * 2 + 1,
    );
    this.raycaster.setFromCamera(ndc, this.camera);
    const hit = this.raycaster.intersectObject(this.mesh, false)[0];
    return hit === undefined ? -1 : this.regionOfTriangle(hit.faceIndex);
  }

  regionOfTriangle(triangle) {
    const at = triangle * 3;
    let low = 0;
    let high = this.groups.length - 1;
    while (low < high) {
      const mid = (low + high + 1) >> 1;
      if (this.groups[mid][0] <= at) low = mid;
      else high = mid - 1;
    }
    return low;
  }

  // A client point where region `id` is in front (for tests and links), or null.
  pointOfRegion(id) {
    const r = this.regions.findIndex((region) => region.id === id);
    if (r < 0) return null;
    const [start, count] = this.groups[r];
    const index = this.mesh.geometry.index.array;
    const position = this.mesh.geometry.attributes.position;
    const box = this.canvas.getBoundingClientRect();
    const triangles = count / 3;
    const step = Math.max(1, Math.floor(triangles / 400));
    const p = new Vector3();
    const centre = new Vector3();
    for (let t = 0; t < triangles; t += step) {
      centre.set(0, 0, 0);
      for (let k = 0; k < 3; k++) centre.add(p.fromBufferAttribute(position, index[start + 3 * t + k]));
      centre.divideScalar(3).project(this.camera);
      if (Math.abs(centre.x) > 0.95 || Math.abs(centre.y) > 0.95) continue;
      const x = box.left + ((centre.x + 1) / 2) * box.width;
      const y = box.top + ((1 - centre.y) / 2) * box.height;
      if (this.regionAt(x, y) === r) return { x, y };
    }
    return null;
  }

  listen() {
    let down = null;
    let pending = null;
    this.canvas.addEventListener('pointerdown', (e) => {
      down = [e.clientX, e.clientY];
    });
    this.canvas.addEventListener('pointerup', (e) => {
      if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) <= CLICK_SLOP_PX) {
        this.select(this.regionAt(e.clientX, e.clientY));
      }
      down = null;
    });
    if (this.mesh.geometry.index.count / 3 > HOVER_TRIANGLES) {
      this.info.textContent = 'Click a region (hover is off above ' + plural(HOVER_TRIANGLES, 'triangle') + ').';
      return;
    }
    this.canvas.addEventListener('pointermove', (e) => {
      if (down) return;
      const point = [e.clientX, e.clientY];
      if (pending === null) {
        requestAnimationFrame(() => {
          this.hover(this.regionAt(pending[0], pending[1]));
          pending = null;
        });
      }
      pending = point;
    });
    this.canvas.addEventListener('pointerleave', () => this.hover(-1));
  }

  hover(r) {
    if (r === this.hovered) return;
    this.hovered = r;
    this.highlight();
    const shown = r >= 0 ? r : this.selected;
    this.info.textContent = shown >= 0 ? describe(this.regions[shown]) : 'Hover or click a region.';
  }

  select(r) {
    this.selected = r;
    this.highlight();
    this.info.textContent = r >= 0 ? describe(this.regions[r]) : 'Hover or click a region.';
    this.legend.querySelectorAll('li').forEach((li) => {
      li.classList.toggle('selected', Number(li.dataset.region) === r);
    });
  }

  highlight() {
    this.materials.forEach((m, i) => {
      const lit = i === this.selected ? 0x4a4a4a : i === this.hovered ? 0x262626 : 0x000000;
      m.emissive.setHex(lit);
    });
    this.draw();
  }

  fillLegend() {
    const order = this.regions.map((_, i) => i).sort((a, b) => this.regions[b].area - this.regions[a].area);
    for (const r of order.slice(0, LEGEND_ROWS)) {
      const region = this.regions[r];
      const li = element('li');
      li.dataset.region = String(r);
      const swatch = element('span', 'swatch');
      swatch.style.background = region.colour;
      li.append(swatch, element('span', 'name', regionName(region)), element('span', 'share', percent(region.area)));
      li.addEventListener('click', () => this.select(r));
      this.legend.append(li);
    }
    if (order.length > LEGEND_ROWS) {
      this.legend.append(element('li', 'more', '… and ' + plural(order.length - LEGEND_ROWS, 'smaller region')));
    }
  }
}

function start() {
  const data = JSON.parse(document.getElementById('morphoseg-data').textContent);
  const parent = document.getElementById('panels');
  const api = { panels: [] };
  window.morphoseg = api;
  try {
    data.panels.forEach((p, i) => api.panels.push(new Panel(p, i, parent)));
    api.regionAt = (panel, x, y) => {
      const r = api.panels[panel].regionAt(x, y);
      return r < 0 ? null : api.panels[panel].regions[r].id;
    };
    api.pointOfRegion = (panel, id) => api.panels[panel].pointOfRegion(id);
    requestAnimationFrame(() => {
      document.body.dataset.ready = 'true';
    });
  } catch (error) {
    const message = element('p', 'error', 'Cannot draw the mesh here: ' + error.message + ' (the page needs WebGL).');
    parent.prepend(message);
    document.body.dataset.ready = 'error';
  }
}

start();
