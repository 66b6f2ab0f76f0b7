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

// Points, a line or line segments over a position buffer that is refilled
// in place (fill) on every result: the objects of the scene stay, only the
// numbers change. The buffer grows (a new geometry) when a layer outgrows it.
function layerObject(kind, material) {
  const Kind = { points: THREE.Points, line: THREE.Line, segments: THREE.LineSegments }[kind];
  const o = new Kind(new THREE.BufferGeometry(), material);
  o.frustumCulled = false;  // the buffers change; no bounding sphere to keep up to date
  o.geometry.setDrawRange(0, 0);
  return o;
}

const pointsMaterial = (color, size, opacity = 1) => new THREE.PointsMaterial({
  color, size, sizeAttenuation: false, transparent: opacity < 1, opacity, depthWrite: opacity >= 1,
});
const lineMaterial = (color, opacity = 1) => new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });

// Writes n points into o's buffer with write(array) (3 floats per point).
function fill(o, n, write) {
  let attr = o.geometry.getAttribute('position');
  if (!attr || attr.count < n) {
    const g = new THREE.BufferGeometry();
    attr = new THREE.BufferAttribute(new Float32Array(3 * Math.max(n + (n >> 2), 64)), 3);
    attr.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('position', attr);
    o.geometry.dispose();
    o.geometry = g;
  } else {
    attr.clearUpdateRanges();
    attr.addUpdateRange(0, 3 * n);
    attr.needsUpdate = true;
  }
  write(attr.array);
  o.geometry.setDrawRange(0, n);
}

// Columns {x, y, z} (rows `pick`, or all of them) into a buffer, minus offset.
const writeColumns = (c, offset = [0, 0, 0], pick = null) => (out) => {
  const n = pick ? pick.length : c.x.length;
  for (let j = 0; j < n; j += 1) {
    const i = pick ? pick[j] : j;
    out[3 * j] = c.x[i] - offset[0];
    out[3 * j + 1] = c.y[i] - offset[1];
    out[3 * j + 2] = c.z[i] - offset[2];
  }
};

// The row of a (possibly decimated) layer that holds sample i, or -1.
export function rowOf(layer, i) {
  const idx = layer.index;
  if (!idx) return i < layer.t.length ? i : -1;
  let lo = 0;
  let hi = idx.length - 1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (idx[mid] === i) return mid;
    if (idx[mid] < i) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

function cubeMesh(edge) {
  const colors = [0xd94040, 0x40a040, 0x4060d0, 0xd0a020, 0x20a0a0, 0xa040a0];
  const mats = colors.map((c) => new THREE.MeshLambertMaterial({ color: c }));
  const mesh = new THREE.Mesh(new THREE.BoxGeometry(edge, edge, edge), mats);
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry),
    new THREE.LineBasicMaterial({ color: 0x202020 })));
  return mesh;
}

// True when WebGL runs on a software renderer (SwiftShader, llvmpipe):
// multisampling then costs most of a frame, so the view goes without it,
// and the input points are drawn from a cache (InputCache).
function softwareWebGL() {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return false;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}

// The take's input points, rendered once per camera, size or input into a
// texture with its depth; every other render copies both onto the screen
// (one full-screen quad) and draws the rest of the scene over them. The
// input does not change with the parameters, and on a software renderer its
// tens of thousands of points cost most of a frame. The input object lives
// on layer 1, which the scene's camera does not draw. The texture holds the
// screen's (sRGB) values, so the copy converts nothing: the input's colour
// and the background are given to it pre-encoded (encoded()).
const INPUT_LAYER = 1;

// The colour whose working-space (linear) components are the sRGB ones of c.
function encoded(c) {
  const rgb = c.getRGB({ r: 0, g: 0, b: 0 }, THREE.SRGBColorSpace);
  return new THREE.Color().setRGB(rgb.r, rgb.g, rgb.b, THREE.LinearSRGBColorSpace);
}

class InputCache {
  constructor() {
    this.target = new THREE.WebGLRenderTarget(1, 1, {
      minFilter: THREE.NearestFilter,
      magFilter: THREE.NearestFilter,
      depthTexture: new THREE.DepthTexture(1, 1),
    });
    const copy = new THREE.ShaderMaterial({
      uniforms: { tColor: { value: this.target.texture }, tDepth: { value: this.target.depthTexture } },
      vertexShader: 'varying vec2 vUv;\nvoid main() { vUv = uv; gl_Position = vec4(position.xy, 0.0, 1.0); }',
      fragmentShader: [
        'uniform sampler2D tColor;',
        'uniform sampler2D tDepth;',
        'varying vec2 vUv;',
        'void main() {',
        '  gl_FragColor = texture2D(tColor, vUv);',
        '  gl_FragDepth = texture2D(tDepth, vUv).x;',
        '}',
      ].join('\n'),
      depthFunc: THREE.AlwaysDepth,
    });
    const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), copy);
    quad.frustumCulled = false;
    this.scene = new THREE.Scene();
    this.scene.add(quad);
    this.camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.size = new THREE.Vector2();
    this.key = null;
    this.version = 0;  // bumped when the input's points change
  }

  // What the cached picture depends on.
  keyOf(renderer, camera, input) {
    renderer.getDrawingBufferSize(this.size);
    camera.updateMatrixWorld();
    input.updateMatrixWorld();
    return [this.size.x, this.size.y, this.version, ...camera.matrixWorld.elements,
      ...camera.projectionMatrix.elements, ...input.matrixWorld.elements].join(',');
  }

  render(renderer, scene, camera, input) {
    const key = this.keyOf(renderer, camera, input);
    if (key !== this.key) {
      if (this.target.width !== this.size.x || this.target.height !== this.size.y) {
        this.target.setSize(this.size.x, this.size.y);
      }
      const { material } = input;
      const [color, background] = [material.color.clone(), scene.background];
      material.color.copy(encoded(color));
      scene.background = encoded(background);
      camera.layers.set(INPUT_LAYER);
      renderer.setRenderTarget(this.target);
      renderer.render(scene, camera);
      renderer.setRenderTarget(null);
      camera.layers.set(0);
      material.color.copy(color);
      scene.background = background;
      this.key = key;
    }
    renderer.render(this.scene, this.camera);
    renderer.autoClear = false;
    renderer.render(scene, camera);
    renderer.autoClear = true;
  }
}

export class View3D {
  constructor(container) {
    this.container = container;
    const software = softwareWebGL();
    this.renderer = new THREE.WebGLRenderer({ antialias: !software });
    this.inputCache = software ? new InputCache() : null;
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
    const L = {
      input: layerObject('points', pointsMaterial(COLORS.input, 2)),
      reproduced: layerObject('line', lineMaterial(COLORS.reproduced)),
      optimized: layerObject('points', pointsMaterial(COLORS.optimized, 2)),
      tangents: layerObject('segments', lineMaterial(COLORS.tangent)),
      keyframes: layerObject('points', pointsMaterial(COLORS.keyframe, 6)),
      starts: layerObject('points', pointsMaterial(COLORS.start, 7)),
      ends: layerObject('points', pointsMaterial(COLORS.end, 5)),
      ghostReproduced: layerObject('line', lineMaterial(COLORS.ghost, 0.45)),
      ghostKeyframes: layerObject('points', pointsMaterial(COLORS.ghost, 7, 0.6)),
    };
    // The curve, handles and marks stay visible over the dense sample points.
    [L.reproduced, L.tangents, L.keyframes, L.starts, L.ends].forEach((o, i) => {
      o.material.depthTest = false;
      o.renderOrder = 1 + i;
    });
    const names = {
      input: 'input', reproduced: 'reproduced', optimized: 'optimized', tangents: 'tangents', keyframes: 'keyframes',
      starts: 'section-starts', ends: 'section-ends', ghostReproduced: 'ghost-reproduced', ghostKeyframes: 'ghost-keyframes',
    };
    for (const [key, o] of Object.entries(L)) o.name = names[key];
    this.layers.add(L.input, L.reproduced, L.optimized, L.tangents, L.keyframes, L.starts, L.ends);
    this.ghost.add(L.ghostReproduced, L.ghostKeyframes);
    this.ghost.visible = false;
    this.objects = L;
    if (this.inputCache) L.input.layers.set(INPUT_LAYER);
    this.inputCount = 0;
    this.shown = null;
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

  // The raw samples of a take (drawn once per take; they do not change
  // with the parameters).
  setInput(samples) {
    const n = samples.x.length;
    fill(this.objects.input, n, writeColumns(samples));
    this.inputCount = n;
    if (this.inputCache) this.inputCache.version += 1;
  }

  // Draws `result` over the take's samples (setInput); `previous` (may be
  // null) as ghost. The layers are refilled in place; when `previous` is
  // the result drawn last, its curve and keyframes move to the ghost as
  // they are (the two objects swap buffers).
  show(result, previous) {
    const L = this.objects;
    const offset = result.relative ? result.origin : [0, 0, 0];
    L.input.position.set(-offset[0], -offset[1], -offset[2]);
    if (previous && previous === this.shown) {
      for (const [live, ghost] of [[L.reproduced, L.ghostReproduced], [L.keyframes, L.ghostKeyframes]]) {
        [live.geometry, ghost.geometry] = [ghost.geometry, live.geometry];
      }
    } else if (previous) {
      fill(L.ghostReproduced, previous.reproduced.t.length, writeColumns(previous.reproduced));
      fill(L.ghostKeyframes, previous.keyframes.t.length, writeColumns(previous.keyframes));
    }
    this.ghost.visible = Boolean(previous);
    this.shown = result;

    const o = result.optimized;
    const r = result.reproduced;
    const k = result.keyframes;
    fill(L.optimized, o.t.length, writeColumns(o));
    fill(L.reproduced, r.t.length, writeColumns(r));
    fill(L.keyframes, k.t.length, writeColumns(k));
    fill(L.tangents, 4 * k.t.length, (out) => {
      for (let i = 0; i < k.t.length; i += 1) {
        const [hin, hout] = handles(k, i);
        const P = [k.x[i], k.y[i], k.z[i]];
        out.set([...hin, ...P, ...P, ...hout], 12 * i);
      }
    });
    // Section marks: the first and last optimised sample of each fitted
    // section (rows the server always sends).
    const startRows = result.sections.map((s) => rowOf(o, s.first)).filter((j) => j >= 0);
    const endRows = result.sections.map((s) => rowOf(o, s.first + s.samples - 1)).filter((j) => j >= 0);
    fill(L.starts, startRows.length, writeColumns(o, [0, 0, 0], startRows));
    fill(L.ends, endRows.length, writeColumns(o, [0, 0, 0], endRows));

    // Samples each layer stands for, and the points drawn for it.
    this.counts = {
      input: this.inputCount,
      outliers: result.outliers.length,
      sectionMarks: startRows.length + endRows.length,
      optimized: o.count ?? o.t.length,
      keyframes: k.t.length,
      tangentHandles: 2 * k.t.length,
      reproduced: r.count ?? r.t.length,
    };
    this.drawn = Object.fromEntries(Object.entries(L).map(([name, obj]) => [name, obj.geometry.drawRange.count]));
    if (!this.framed) this.frame(r);
    if (!previous && !this.warmedUp) this.warmUp(result);
    this.render();
  }

  // Draws the ghost once, out of sight, with the first result: the renderer
  // prepares a layer's shaders when it first draws it (over a hundred ms on
  // a software renderer), which would otherwise fall on the first change.
  warmUp(result) {
    const L = this.objects;
    fill(L.ghostReproduced, result.reproduced.t.length, writeColumns(result.reproduced));
    fill(L.ghostKeyframes, result.keyframes.t.length, writeColumns(result.keyframes));
    this.ghost.visible = true;
    this.draw();
    this.ghost.visible = false;
    this.warmedUp = true;
  }

  draw() {
    if (this.inputCache) this.inputCache.render(this.renderer, this.scene, this.camera, this.objects.input);
    else this.renderer.render(this.scene, this.camera);
  }

  frame(c) {
    const xyz = new Float32Array(3 * c.t.length);
    writeColumns(c)(xyz);
    const box = new THREE.Box3().setFromArray(xyz);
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

  // Renders once after the current task, however many changes it made
  // (a new result and the cube moved to the playhead are one render).
  render() {
    if (this.renderQueued) return;
    this.renderQueued = true;
    queueMicrotask(() => {
      this.renderQueued = false;
      this.draw();
    });
  }
}
