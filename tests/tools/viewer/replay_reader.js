// The tests' own reader of a replay folder (docs/replay.md, version 1), written apart from the
// page's parser (tools/viewer/page/js/replay_format.js) so the tests check the page against the
// files: node Buffers read field by field, frames dequantized in doubles.
//
//   readReplay(dir) -> {manifest, payloads: {layer: [Buffer]}, poses, frames, lio_map,
//                       occupancy, plans, horizon}
//   the helpers at the bottom answer what the page should show at a time t.

'use strict';
const fs = require('fs');
const path = require('path');

function payloadsOf(file) {
  const b = fs.readFileSync(file);
  const out = [];
  for (let at = 0; at < b.length;) {
    const n = b.readUInt32LE(at);
    if (n % 4 !== 0 || at + 4 + n > b.length) throw new Error(`${file}: bad record at byte ${at}`);
    out.push(b.subarray(at + 4, at + 4 + n));
    at += 4 + n;
  }
  return out;
}

const floats = (b, at, n) => Array.from({length: n}, (_, i) => b.readFloatLE(at + 4 * i));
const triples = (b, at, n) => Array.from({length: n}, (_, i) => floats(b, at + 12 * i, 3));
const pad4 = (x) => Math.ceil(x / 4) * 4;

const decode = {
  poses: (b) => ({t: b.readDoubleLE(0), true_p: floats(b, 8, 3), true_q: floats(b, 20, 4),
                  est_p: floats(b, 36, 3), est_q: floats(b, 48, 4), ref_p: floats(b, 64, 3),
                  v: floats(b, 76, 3), omega_B: floats(b, 88, 3), rotor: floats(b, 100, 3)}),
  horizon: (b) => {
    const n = b.readUInt32LE(16);
    return {t: b.readDoubleLE(0), solve_ms: b.readFloatLE(8), status: b.readUInt32LE(12),
            p: triples(b, 20, n), ref: triples(b, 20 + 12 * n, n)};
  },
  frames: (b) => {
    const n = b.readUInt32LE(16), origin = floats(b, 24, 3), s = b.readFloatLE(36);
    const points = (at) => Array.from({length: n}, (_, i) =>
      [0, 1, 2].map((a) => origin[a] + s * b.readInt16LE(at + 6 * i + 2 * a)));
    const raw_at = 40, deskewed_at = pad4(raw_at + 6 * n), dt_at = pad4(deskewed_at + 6 * n);
    return {t: b.readDoubleLE(0), t_start: b.readDoubleLE(8), n, frame_index: b.readUInt32LE(20),
            raw: points(raw_at), deskewed: points(deskewed_at),
            dt: Array.from({length: n}, (_, i) => b.readUInt16LE(dt_at + 2 * i))};
  },
  lio_map: (b) => ({t: b.readDoubleLE(0), total: b.readUInt32LE(12), p: triples(b, 16, b.readUInt32LE(8))}),
  occupancy: (b) => {
    const na = b.readUInt32LE(12), nr = b.readUInt32LE(16);
    return {t: b.readDoubleLE(0), voxel_m: b.readFloatLE(8), added: triples(b, 20, na),
            removed: triples(b, 20 + 12 * na, nr)};
  },
  plans: (b) => ({t: b.readDoubleLE(0), t_begin: b.readDoubleLE(8), t_end: b.readDoubleLE(16),
                  p: triples(b, 32, b.readUInt32LE(24))}),
};

function readReplay(dir) {
  const manifest = JSON.parse(fs.readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
  const out = {manifest, payloads: {}};
  for (const name of Object.keys(decode)) {
    const layer = manifest.layers[name];
    out.payloads[name] = layer ? payloadsOf(path.join(dir, layer.file)) : [];
    out[name] = out.payloads[name].map(decode[name]);
  }
  return out;
}

// The last of `records` (in time order) with t <= time, by a linear scan; -1 if none.
function lastAt(records, time) {
  let k = -1;
  for (let i = 0; i < records.length; ++i) if (records[i].t <= time) k = i;
  return k;
}

// The pose the vehicle should be at: the latest pose at t (the first before it), the truth, or
// the estimate where the truth is not known.
function expectedPose(replay, time) {
  const r = replay.poses[Math.max(0, lastAt(replay.poses, time))];
  const known = r.true_p.concat(r.true_q).every(Number.isFinite);
  return {t: r.t, p: known ? r.true_p : r.est_p, q: known ? r.true_q : r.est_q};
}

function expectedMapPoints(replay, time) {
  let n = 0;
  for (const r of replay.lio_map) if (r.t <= time) n += r.p.length;
  return n;
}

function expectedVoxels(replay, time) {
  const set = new Set();
  for (const r of replay.occupancy) {
    if (r.t > time) break;
    for (const c of r.added) set.add(c.join(','));
    for (const c of r.removed) set.delete(c.join(','));
  }
  return set.size;
}

module.exports = {readReplay, lastAt, expectedPose, expectedMapPoints, expectedVoxels};
