// SPDX-License-Identifier: MIT
// Loads a .gltf or .glb with three.js's GLTFLoader, plays its first clip
// with an AnimationMixer and prints, as one JSON object, the world position
// and quaternion of the object named NAME at each time (glTF seconds).
// Usage: node three_sample.mjs <dir holding node_modules/three> FILE NAME T0 T1 ...
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";

const [prefix, file, name, ...times] = process.argv.slice(2);
const mod = (p) => pathToFileURL(join(prefix, "node_modules", "three", p)).href;
const THREE = await import(mod("build/three.module.js"));
const { GLTFLoader } = await import(mod("examples/jsm/loaders/GLTFLoader.js"));
// GLTFLoader reports progress of data-URI buffers with ProgressEvent.
globalThis.ProgressEvent ??= class ProgressEvent {
  constructor(type, init = {}) {
    Object.assign(this, { type, ...init });
  }
};
const bytes = readFileSync(file);
const data = file.endsWith(".glb")
  ? bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength)
  : bytes.toString("utf8");
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(data, "", resolve, reject));
const obj = gltf.scene.getObjectByName(name);
if (!obj) throw new Error(`no object named ${name}`);
const mixer = new THREE.AnimationMixer(gltf.scene);
const action = mixer.clipAction(gltf.animations[0]);
action.setLoop(THREE.LoopOnce);
action.clampWhenFinished = true;
action.play();
const p = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
const samples = [];
const duration = gltf.animations[0].duration;
for (const t of times.map(Number)) {
  // glTF holds the end pose after the clip; a finished LoopOnce action is
  // paused, so wake it before seeking.
  action.paused = false;
  action.enabled = true;
  mixer.setTime(Math.min(t, duration));
  gltf.scene.updateMatrixWorld(true);
  obj.matrixWorld.decompose(p, q, s);
  samples.push([p.x, p.y, p.z, q.w, q.x, q.y, q.z]);
}
process.stdout.write(JSON.stringify({
  scene: gltf.scene.name, parent: obj.parent ? obj.parent.name : null,
  is_scene: obj === gltf.scene, clip: gltf.animations[0].name, samples,
}) + "\n");
