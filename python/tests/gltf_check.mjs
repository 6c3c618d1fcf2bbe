// SPDX-License-Identifier: BSD-3-Clause
// Independent glb checks (python/tests/test_export.py): the Khronos glTF validator's report, then
// three.js's GLTFLoader reading the file, its AnimationMixer posing the skeleton at the given
// frames, and the world position of every bone and the skinned position of every vertex
// (SkinnedMesh.getVertexPosition, three.js's own skinning) at those frames, as JSON.
// usage: node gltf_check.mjs NPM_DIR FILE.glb FPS FRAME...   (NPM_DIR holds node_modules/{three,gltf-validator})
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import path from 'node:path';
import { createRequire } from 'node:module';

const [dir, file, fpsText, ...frameTexts] = process.argv.slice(2);
const bytes = new Uint8Array(readFileSync(file));
const require = createRequire(path.join(dir, 'node_modules', 'x.js'));
const validator = require('gltf-validator');
const report = await validator.validateBytes(bytes, { uri: path.basename(file), maxIssues: 100 });

const mod = (p) => pathToFileURL(path.join(dir, 'node_modules', 'three', p)).href;
const THREE = await import(mod('build/three.module.js'));
const { GLTFLoader } = await import(mod('examples/jsm/loaders/GLTFLoader.js'));
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
let mesh = null;
gltf.scene.traverse((o) => { if (o.isSkinnedMesh) mesh = o; });
const bones = mesh.skeleton.bones;
const mixer = new THREE.AnimationMixer(gltf.scene);
const clip = gltf.animations[0];
mixer.clipAction(clip).play();
const fps = Number(fpsText);
const frames = frameTexts.map(Number);
const v = new THREE.Vector3();
const out = { issues: report.issues, names: bones.map((b) => b.name), duration: clip.duration, frames: [] };
const n = mesh.geometry.attributes.position.count;
for (const f of frames) {
  mixer.setTime(f / fps);
  gltf.scene.updateMatrixWorld(true);
  const joints = bones.map((b) => b.getWorldPosition(v).toArray());
  const verts = new Float64Array(3 * n);
  for (let i = 0; i < n; ++i) {
    mesh.getVertexPosition(i, v);
    v.applyMatrix4(mesh.matrixWorld);
    verts[3 * i] = v.x; verts[3 * i + 1] = v.y; verts[3 * i + 2] = v.z;
  }
  out.frames.push({ frame: f, joints, vertices: Array.from(verts) });
}
process.stdout.write(JSON.stringify(out));
