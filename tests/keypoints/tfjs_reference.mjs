// SPDX-License-Identifier: BSD-3-Clause
// TF.js's own execution of a TF.js graph model: the independent reference of
// tests/keypoints/movenet_tfjs_test.cpp (and bench/ with --backend wasm).
//
//   node tfjs_reference.mjs --tfjs DIR --model MODEL.json --input IN.bin --shape N,H,W,C
//        --out OUT.bin [--backend cpu|wasm] [--nodes a,b,...] [--repeat R]
//
// IN.bin: N·H·W·C little-endian int32 (the model's own input dtype). Each of the N images runs
// on its own (the graphs are built for batch 1). OUT.bin: for each image, each requested output
// (default: the model's outputs) as little-endian float32 (int32 outputs are converted), in
// order. A line of JSON on stdout gives the outputs' shapes and, with --repeat, the seconds per
// image (for the benchmark).
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['tfjs', 'model', 'input', 'shape', 'out'])
  if (!args[k]) { console.error(`tfjs_reference.mjs: --${k} is required`); process.exit(2); }
const require = createRequire(path.join(path.resolve(args.tfjs), 'package.json'));
const tf = require('@tensorflow/tfjs-core');
const tfc = require('@tensorflow/tfjs-converter');
const backend = args.backend || 'cpu';
if (backend === 'wasm') {
  const wasm = require('@tensorflow/tfjs-backend-wasm');
  const dist = path.dirname(require.resolve('@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm.wasm'));
  wasm.setWasmPaths(dist + path.sep);
  if (args.threads) wasm.setThreadsCount(Number(args.threads));
} else {
  require('@tensorflow/tfjs-backend-cpu');
}
await tf.setBackend(backend);
await tf.ready();

const modelPath = path.resolve(args.model);
const json = JSON.parse(fs.readFileSync(modelPath, 'utf8'));
const shards = json.weightsManifest.flatMap((g) => g.paths).map((p) => fs.readFileSync(path.join(path.dirname(modelPath), p)));
const all = Buffer.concat(shards);
const handler = {
  load: async () => ({
    modelTopology: json.modelTopology, format: json.format, generatedBy: json.generatedBy,
    convertedBy: json.convertedBy, signature: json.signature, userDefinedMetadata: json.userDefinedMetadata,
    weightSpecs: json.weightsManifest.flatMap((g) => g.weights),
    weightData: all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength),
  }),
};
const model = await tfc.loadGraphModel(handler);

const shape = args.shape.split(',').map(Number);
const [n, ...one] = shape;
const per = one.reduce((a, b) => a * b, 1);
const raw = fs.readFileSync(args.input);
if (raw.length !== n * per * 4) { console.error(`tfjs_reference.mjs: ${args.input} has ${raw.length} bytes, expected ${n * per * 4}`); process.exit(1); }
const data = new Int32Array(raw.buffer.slice(raw.byteOffset, raw.byteOffset + raw.length));
const names = args.nodes ? args.nodes.split(',') : model.outputs.map((o) => o.name);
const repeat = Number(args.repeat || 0);
const chunks = [];
let shapes = null;
let seconds = 0;
for (let b = 0; b < n; ++b) {
  const x = tf.tensor(data.subarray(b * per, (b + 1) * per), [1, ...one], 'int32');
  let outs = model.execute(x, names);
  if (!Array.isArray(outs)) outs = [outs];
  shapes = outs.map((t) => t.shape);
  for (const t of outs) chunks.push(Buffer.from(new Float32Array(await t.data()).buffer));
  tf.dispose(outs);
  if (repeat > 0) {
    const t0 = process.hrtime.bigint();
    for (let r = 0; r < repeat; ++r) { const o = model.execute(x, names); await (Array.isArray(o) ? o[0] : o).data(); tf.dispose(o); }
    seconds += Number(process.hrtime.bigint() - t0) / 1e9 / repeat;
  }
  x.dispose();
}
fs.writeFileSync(args.out, Buffer.concat(chunks));
console.log(JSON.stringify({ names, shapes, backend, seconds_per_image: repeat > 0 ? seconds / n : null }));
