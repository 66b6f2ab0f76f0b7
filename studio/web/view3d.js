// SPDX-License-Identifier: MIT
// The 3-D view: input points grey, section start/end marks orange/green,
// optimised points pink, keyframes red with both tangent handles, the
// reproduced curve light blue, the previous result as a faded ghost, and
// the wand cube at the playhead. Coordinates are the result's (mm, relative
// to the origin unless the take is processed in world coordinates).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { handles } from './curve.js';

export const COLORS = {
  input: 0x9a9a9a,
  start: 0xff9a1f,
  end: 0x2fbf4f,
  optimized: 0xff5fb4,
  keyframe: 0xe01b24,
  tangent: 0xa01018,
  reproduced: 0x8fd3ff,
  ghost: 0x6a7a8a,
};

function pointsObject(positions, color, size, opacity = 1) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const m = new THREE.PointsMaterial({
    color, size, sizeAttenuation: false, transparent: opacity < 1, opacity, depthWrite: opacity >= 1,
  });
  return new THREE.Points(g, m);
}

function lineObject(positions, color, opacity = 1, segments = false) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const m = new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  return segments ? new THREE.LineSegments(g, m) : new THREE.Line(g, m);
}

const columns = (c, offset = [0, 0, 0], pick = null) => {
  const idx = pick ?? c.x.map((_, i) => i);
  const out = new Float32Array(idx.length * 3);
  idx.forEach((i, j) => {
    out[3 * j] = c.x[i] - offset[0];
    out[3 * j + 1] = c.y[i] - offset[1];
    out[3 * j + 2] = c.z[i] - offset[2];
  });
  return out;
};

function cubeMesh(edge) {
  const colors = [0xd94040, 0x40a040, 0x4060d0, 0xd0a020, 0x20a0a0, 0xa040a0];
  const mats = colors.map((c) => new THREE.MeshLambertMaterial({ color: c }));
  const mesh = new THREE.Mesh(new THREE.BoxGeometry(edge, edge, edge), mats);
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry),
    new THREE.LineBasicMaterial({ color: 0x202020 })));
  return mesh;
}

export class View3D {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xfcfcfd);
    this.camera = new THREE.PerspectiveCamera(45, 1, 1, 1e6);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(1, -2, 3);
    this.scene.add(sun);
    this.layers = new THREE.Group();
    this.ghost = new THREE.Group();
    this.scene.add(this.layers, this.ghost);
    this.cube = cubeMesh(50);
    this.scene.add(this.cube);
    this.counts = {};
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = this.container.clientWidth;
    const h = this.container.clientHeight;
    if (w === 0 || h === 0) return;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  static clear(group) {
    for (const o of [...group.children]) {
      group.remove(o);
      o.geometry?.dispose();
      o.material?.dispose?.();
    }
  }

  // Draws `result` over the raw `samples`; `previous` (may be null) as ghost.
  show(samples, result, previous) {
    const offset = result.relative ? result.origin : [0, 0, 0];
    View3D.clear(this.layers);
    const outliers = new Set(result.outliers);
    const inputIdx = samples.x.map((_, i) => i);
    const input = pointsObject(columns(samples, offset, inputIdx), COLORS.input, 2);
    const optimized = pointsObject(columns(result.optimized), COLORS.optimized, 2);
    const reproduced = lineObject(columns(result.reproduced), COLORS.reproduced);
    const k = result.keyframes;
    const keyframes = pointsObject(columns(k), COLORS.keyframe, 6);
    const tangents = new Float32Array(k.t.length * 12);
    for (let i = 0; i < k.t.length; i += 1) {
      const [hin, hout] = handles(k, i);
      const P = [k.x[i], k.y[i], k.z[i]];
      tangents.set([...hin, ...P, ...P, ...hout], 12 * i);
    }
    const tangentLines = lineObject(tangents, COLORS.tangent, 1, true);
    const o = result.optimized;
    const startIdx = result.sections.map((s) => s.first);
    const endIdx = result.sections.map((s) => s.first + s.samples - 1);
    const starts = pointsObject(columns(o, [0, 0, 0], startIdx), COLORS.start, 7);
    const ends = pointsObject(columns(o, [0, 0, 0], endIdx), COLORS.end, 5);
    // The curve, handles and marks stay visible over the dense sample points.
    for (const [i, o] of [reproduced, tangentLines, keyframes, starts, ends].entries()) {
      o.material.depthTest = false;
      o.renderOrder = 1 + i;
    }
    input.name = 'input';
    starts.name = 'section-starts';
    ends.name = 'section-ends';
    optimized.name = 'optimized';
    keyframes.name = 'keyframes';
    tangentLines.name = 'tangents';
    reproduced.name = 'reproduced';
    this.layers.add(input, reproduced, optimized, tangentLines, keyframes, starts, ends);
    this.counts = {
      input: inputIdx.length,
      outliers: outliers.size,
      sectionMarks: startIdx.length + endIdx.length,
      optimized: o.t.length,
      keyframes: k.t.length,
      tangentHandles: 2 * k.t.length,
      reproduced: result.reproduced.t.length,
    };
    View3D.clear(this.ghost);
    if (previous) {
      const g1 = lineObject(columns(previous.reproduced), COLORS.ghost, 0.45);
      const g2 = pointsObject(columns(previous.keyframes), COLORS.ghost, 7, 0.6);
      g1.name = 'ghost-reproduced';
      g2.name = 'ghost-keyframes';
      this.ghost.add(g1, g2);
    }
    if (!this.framed) this.frame(result.reproduced);
    this.render();
  }

  frame(c) {
    const box = new THREE.Box3().setFromArray(columns(c));
    const centre = box.getCenter(new THREE.Vector3());
    const size = Math.max(box.getSize(new THREE.Vector3()).length(), 100);
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).add(new THREE.Vector3(0.6, -1.1, 0.7).multiplyScalar(size));
    this.camera.near = size / 100;
    this.camera.far = size * 100;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.framed = true;
  }

  setCube(p, q) {
    this.cube.position.set(p[0], p[1], p[2]);
    this.cube.quaternion.set(q[1], q[2], q[3], q[0]);
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}
