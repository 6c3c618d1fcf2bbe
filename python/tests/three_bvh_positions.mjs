// SPDX-License-Identifier: BSD-3-Clause
// Independent BVH check (python/tests/test_mocap.py): parse a BVH with three.js's BVHLoader and print
// the bone names, frame count, frame time and the world position of every bone in every frame as JSON.
// usage: node three_bvh_positions.mjs THREE_DIR FILE.bvh   (THREE_DIR holds node_modules/three)
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import path from 'node:path';

const [dir, file] = process.argv.slice(2);
const mod = (p) => pathToFileURL(path.join(dir, 'node_modules', 'three', p)).href;
const THREE = await import(mod('build/three.module.js'));
const { BVHLoader } = await import(mod('examples/jsm/loaders/BVHLoader.js'));
const { skeleton, clip } = new BVHLoader().parse(readFileSync(file, 'utf8'));
const bones = skeleton.bones.filter((b) => b.name !== 'ENDSITE');
const byName = new Map(bones.map((b) => [b.name, b]));
const tracks = clip.tracks.map((t) => {
  const [name, prop] = t.name.split('.');
  return { bone: byName.get(name), prop, values: t.values, times: t.times };
});
const frames = tracks[0].times.length;
const positions = [];
const v = new THREE.Vector3();
for (let f = 0; f < frames; ++f) {
  for (const t of tracks) {
    if (t.prop === 'position') t.bone.position.fromArray(t.values, 3 * f);
    else if (t.prop === 'quaternion') t.bone.quaternion.fromArray(t.values, 4 * f);
  }
  skeleton.bones[0].updateMatrixWorld(true);
  positions.push(bones.map((b) => b.getWorldPosition(v).toArray()));
}
const frameTime = frames > 1 ? tracks[0].times[1] - tracks[0].times[0] : 0;
process.stdout.write(JSON.stringify({ names: bones.map((b) => b.name), frames, frame_time: frameTime, positions }));
