// three.js under node: BufferGeometry.computeVertexNormals and
// BufferGeometryUtils.toCreasedNormals.
//
//   node three_peer.mjs [--runs N] [--creased-max-triangles N] mesh.raw...
//
// bench-peers.sh copies this file beside the node_modules folder it installed three into, so
// that `import 'three'` resolves there. It reads the same raw mesh files as the C++ programs
// (harness.hpp: 32-byte header, float32 positions, uint32 indices) and prints the same result
// lines.
//
// What they compute (PEERS.md, and three's sources):
// - computeVertexNormals on an indexed geometry: sums unnormalised cross products, i.e. area
//   weighting, one thread. Called again on the same geometry it first zeroes the normal
//   attribute it made the first time, so runs after the first reuse that buffer.
// - toCreasedNormals(geometry, angle): de-indexes the geometry (toNonIndexed), merges corners
//   whose positions agree after quantisation to 0.01, and averages the unit face normals within
//   the crease angle: uniform weighting with a crease. The 0.01 quantum is absolute, so on a
//   unit sphere of a million triangles it would merge distinct vertices; the mesh is therefore
//   scaled to a bounding-box half-diagonal of 100 first (untimed), as PEERS.md advises. The
//   timed call includes the de-indexing, which is part of what the function does. Meshes over
//   --creased-max-triangles (default 6 M) are capped: one call on 21 M triangles takes longer
//   than the whole rest of the run.
import { readFileSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import * as THREE from 'three';
import { toCreasedNormals } from 'three/addons/utils/BufferGeometryUtils.js';

let runs = 5;
let creasedMaxTriangles = 6_000_000;
const meshPaths = [];
for (let i = 2; i < process.argv.length; ++i) {
  const a = process.argv[i];
  if (a === '--runs') runs = Math.max(1, parseInt(process.argv[++i], 10));
  else if (a === '--creased-max-triangles') creasedMaxTriangles = parseInt(process.argv[++i], 10);
  else meshPaths.push(a);
}

function readRaw(path) {
  const bytes = readFileSync(path);
  if (bytes.toString('latin1', 0, 6) !== 'NKRAW1') throw new Error(`${path}: not a raw mesh file`);
  const vertexCount = Number(bytes.readBigUInt64LE(8));
  const triangleCount = Number(bytes.readBigUInt64LE(16));
  // Copy into fresh, aligned typed arrays: a Buffer may start at any byte offset.
  const positions = new Float32Array(3 * vertexCount);
  const indices = new Uint32Array(3 * triangleCount);
  new Uint8Array(positions.buffer).set(bytes.subarray(32, 32 + 12 * vertexCount));
  new Uint8Array(indices.buffer).set(bytes.subarray(32 + 12 * vertexCount, 32 + 12 * (vertexCount + triangleCount)));
  const name = path.split('/').pop().replace(/\.raw$/, '');
  return { name, positions, indices, triangleCount };
}

function measure(prepare, work) {
  const ms = [];
  for (let r = 0; r < runs; ++r) {
    prepare();
    const start = performance.now();
    work();
    ms.push(performance.now() - start);
  }
  ms.sort((a, b) => a - b);
  const n = ms.length;
  return { median: n % 2 ? ms[(n - 1) / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]), min: ms[0], runs };
}

// The result line of harness.hpp's print_result.
function printResult(mesh, method, weighting, buildMs, timing, note = '') {
  const f = (x) => (Number.isFinite(x) ? x.toFixed(3) : 'nan');
  const fields = ['result', mesh.name, mesh.triangleCount, `three.js r${THREE.REVISION}`, method, weighting, 1,
    f(buildMs), f(timing.median), f(timing.min), timing.runs, note];
  process.stdout.write(fields.join('\t') + '\n');
}

function checksum(array) {
  let sum = 0;
  for (let i = 0; i < array.length; ++i) sum += Math.abs(array[i]);
  return sum;
}

for (const path of meshPaths) {
  const mesh = readRaw(path);

  let start = performance.now();
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(mesh.positions, 3));
  geometry.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
  let buildMs = performance.now() - start;
  const smooth = measure(() => {}, () => geometry.computeVertexNormals());
  printResult(mesh, 'computeVertexNormals', 'area', buildMs, smooth);
  process.stderr.write(`three: ${mesh.name} checksum ${checksum(geometry.getAttribute('normal').array).toPrecision(6)}\n`);

  const creasedMethod = 'toCreasedNormals 30° (incl. de-indexing)';
  if (mesh.triangleCount > creasedMaxTriangles) {
    printResult(mesh, creasedMethod, 'uniform, crease 30°', NaN, { median: NaN, min: NaN, runs: 0 },
      `capped: run up to ${creasedMaxTriangles / 1e6} M triangles (one call takes tens of seconds here)`);
    continue;
  }
  start = performance.now();
  const scaled = new THREE.BufferGeometry();
  scaled.setAttribute('position', new THREE.BufferAttribute(mesh.positions.slice(), 3));
  scaled.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
  scaled.computeBoundingBox();
  const box = scaled.boundingBox;
  const center = box.getCenter(new THREE.Vector3());
  const scale = 100 / box.getSize(new THREE.Vector3()).multiplyScalar(0.5).length();
  scaled.translate(-center.x, -center.y, -center.z);
  scaled.scale(scale, scale, scale);
  buildMs = performance.now() - start;
  let creased = null;
  const timing = measure(() => { creased = null; }, () => { creased = toCreasedNormals(scaled, Math.PI / 6); });
  printResult(mesh, creasedMethod, 'uniform, crease 30°', buildMs, timing, 'mesh scaled to half-diagonal 100 (0.01 hash quantum)');
  process.stderr.write(`three creased: ${mesh.name} checksum ${checksum(creased.getAttribute('normal').array).toPrecision(6)}\n`);
}
