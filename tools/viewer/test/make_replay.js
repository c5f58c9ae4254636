#!/usr/bin/env node
// An independent writer of docs/replay.md (version 1) for the viewer's tests and measurements,
// until a study's replay can be used: a synthetic spinning flight in a courtyard.
//
//   node make_replay.js OUT [--seconds S] [--pose-hz 100] [--frame-hz 10] [--frame-points 2000]
//                           [--map-points-per-s 1000] [--horizon-hz 20] [--horizon-nodes 20]
//                           [--plan-period-s 0.5] [--plan-samples 40] [--voxel-m 0.5]
//
// writes OUT/replay/ (manifest.json and the six layers' .bin files). The flight:
//
//   truth      p(t) = (R cos wt, R sin wt, h + 0.2 sin 2wt), R = 2 m, w = 2 pi / 10 s, h = 1.5 m;
//              q(t) = tilt (0.12 rad about the radial axis) * yaw (Omega t), Omega = 9 rad/s: the
//              vehicle spins about its z as SPINNER does
//   estimate   the truth plus a slow 5 cm drift, NaN before t = 0.5 s (no estimate yet)
//   reference  the circle without the bob; NaN before t = 0.3 s
//   frames     the Mid-360 (tilted 25 degrees about B's x) casts rays into a 12 x 12 m courtyard
//              (4 m walls, open to the sky) with a pillar; each point at its own time t_i within the frame [t - 0.1 s, t]:
//              de-skewed = the hit point in W, raw = the hit placed with the pose at t alone
//              (o(t) + R(t) R(t_i)^T (hit - o(t_i))): the smear a spinning sensor makes
//   lio_map    each map period, the de-skewed points of the frames in it, thinned to the budget
//   occupancy  the voxels of the map's new points off the ground (added); the previous record's voxels above
//              z = 3.5 m are removed again
//   plans      every plan period, 3 s of the circle ahead, 0.1 m outside it
//   horizon    the predicted positions converge from the truth onto the reference; solve_ms a
//              deterministic 2-4 ms
//
// Quantization of a frame as docs/replay.md defines it: scale = max |p - origin|_inf / 32767,
// q = round((p - origin) / scale); dt = round(65535 (t_i - t_start) / (t - t_start)).

'use strict';
const fs = require('fs');
const path = require('path');

function parseArgs(argv) {
  const o = {seconds: 6, pose_hz: 100, frame_hz: 10, frame_points: 2000, map_points_per_s: 1000,
             horizon_hz: 20, horizon_nodes: 20, plan_period_s: 0.5, plan_samples: 40, voxel_m: 0.5};
  const rest = [];
  for (let i = 0; i < argv.length; ++i) {
    if (argv[i].startsWith('--')) {
      const key = argv[i].slice(2).replace(/-/g, '_');
      if (!(key in o)) throw new Error(`make_replay: unknown option ${argv[i]}`);
      const v = Number(argv[++i]);
      if (!Number.isFinite(v) || v <= 0) throw new Error(`make_replay: ${argv[i - 1]} needs a positive number, got "${argv[i]}"`);
      o[key] = v;
    } else {
      rest.push(argv[i]);
    }
  }
  if (rest.length !== 1) throw new Error('usage: make_replay.js OUT [--seconds S] [...]');
  if (o.frame_points % 2 !== 0) throw new Error('make_replay: --frame-points must be even');
  o.out = rest[0];
  return o;
}

// Quaternions (w, x, y, z).
const qmul = (a, b) => [a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]];
const qaxis = (axis, angle) => {
  const s = Math.sin(angle / 2);
  return [Math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s];
};
const qconj = (q) => [q[0], -q[1], -q[2], -q[3]];
const qrot = (q, v) => qmul(qmul(q, [0, v[0], v[1], v[2]]), qconj(q)).slice(1);
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];

const R = 2, W = (2 * Math.PI) / 10, H = 1.5, OMEGA = 9;
const kLidarP = [0.0, 0.0, 0.05];
const kLidarQ = qaxis([1, 0, 0], (25 * Math.PI) / 180);

function truth(t) {
  const p = [R * Math.cos(W * t), R * Math.sin(W * t), H + 0.2 * Math.sin(2 * W * t)];
  const v = [-R * W * Math.sin(W * t), R * W * Math.cos(W * t), 0.4 * W * Math.cos(2 * W * t)];
  const radial = [Math.cos(W * t), Math.sin(W * t), 0];
  const q = qmul(qaxis(radial, 0.12), qaxis([0, 0, 1], OMEGA * t));
  return {p, q, v};
}
const reference = (t) => (t < 0.3 ? [NaN, NaN, NaN] : [R * Math.cos(W * t), R * Math.sin(W * t), H]);

// The lidar's origin and attitude in W at t.
function sensor(t) {
  const {p, q} = truth(t);
  return {o: add(p, qrot(q, kLidarP)), q: qmul(q, kLidarQ)};
}

// The distance along the unit ray (o, d) to the courtyard's floor and walls (a box without a
// top) or the pillar (a vertical cylinder of radius 0.4 m at (3, 1)), whichever is nearer;
// Infinity for a ray into the sky.
function cast(o, d) {
  let best = Infinity;
  const lo = [-6, -6, 0], hi = [6, 6, 4];
  for (let a = 0; a < 3; ++a) {
    if (a === 2 && d[a] > 0) continue;  // no ceiling
    if (d[a] > 1e-12) best = Math.min(best, (hi[a] - o[a]) / d[a]);
    if (d[a] < -1e-12) best = Math.min(best, (lo[a] - o[a]) / d[a]);
  }
  const cx = o[0] - 3, cy = o[1] - 1, a2 = d[0] * d[0] + d[1] * d[1];
  if (a2 > 1e-12) {
    const b = cx * d[0] + cy * d[1], c = cx * cx + cy * cy - 0.16, disc = b * b - a2 * c;
    if (disc >= 0) {
      const s = (-b - Math.sqrt(disc)) / a2;
      if (s > 0 && s < best && o[2] + s * d[2] <= hi[2]) best = s;
    }
  }
  if (best < Infinity && o[2] + best * d[2] > hi[2] + 1e-9) return Infinity;  // over a wall
  return best;
}

// A deterministic generator in [0, 1) (mulberry32).
function random(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6D2B79F5) >>> 0;
    let x = a;
    x = Math.imul(x ^ (x >>> 15), x | 1);
    x ^= x + Math.imul(x ^ (x >>> 7), x | 61);
    return ((x ^ (x >>> 14)) >>> 0) / 4294967296;
  };
}

// A layer's file under construction: records of little-endian fields.
class LayerFile {
  constructor() { this.chunks = []; this.records = 0; this.bytes = 0; }
  add(payload) {
    if (payload.length % 4 !== 0) throw new Error('payload not a multiple of 4');
    const prefix = Buffer.alloc(4);
    prefix.writeUInt32LE(payload.length, 0);
    this.chunks.push(prefix, payload);
    this.records += 1;
    this.bytes += 4 + payload.length;
  }
}

// A payload writer: f64, f32, u32, i16, u16 at a moving offset.
class Payload {
  constructor(bytes) { this.b = Buffer.alloc(bytes); this.at = 0; }
  f64(v) { this.b.writeDoubleLE(v, this.at); this.at += 8; return this; }
  f32(...vs) { for (const v of vs.flat()) { this.b.writeFloatLE(v, this.at); this.at += 4; } return this; }
  u32(v) { this.b.writeUInt32LE(v, this.at); this.at += 4; return this; }
  i16(v) { this.b.writeInt16LE(v, this.at); this.at += 2; return this; }
  u16(v) { this.b.writeUInt16LE(v, this.at); this.at += 2; return this; }
  done() {
    if (this.at !== this.b.length) throw new Error(`payload written ${this.at} of ${this.b.length} bytes`);
    return this.b;
  }
}

function makeFrame(o, t, index, rng) {
  const period = 1 / o.frame_hz, t_start = t - Math.min(0.1, period), n = o.frame_points;
  const end = sensor(t), hits = [], raws = [], times = [];
  for (let i = 0; i < n; ++i) {
    const ti = t_start + ((t - t_start) * i) / (n - 1);
    const s = sensor(ti);
    let d, range = Infinity;
    for (let tries = 0; range === Infinity && tries < 100; ++tries) {  // the sky returns nothing
      const az = 2 * Math.PI * rng(), el = ((-7 + 59 * rng()) * Math.PI) / 180;
      d = qrot(s.q, [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)]);
      range = cast(s.o, d);
    }
    if (range === Infinity) throw new Error(`make_replay: no return at t=${ti}`);
    const hit = add(s.o, scale(d, range));
    const local = qrot(qconj(s.q), sub(hit, s.o));
    hits.push(hit);
    raws.push(add(end.o, qrot(end.q, local)));
    times.push(ti);
  }
  let m = 0;
  for (const p of hits.concat(raws)) for (let a = 0; a < 3; ++a) m = Math.max(m, Math.abs(p[a] - end.o[a]));
  const unit = m > 0 ? m / 32767 : 1e-6;
  const pay = new Payload(40 + 14 * n).f64(t).f64(t_start).u32(n).u32(index).f32(end.o).f32(unit);
  const quant = (p, a) => Math.max(-32767, Math.min(32767,
    Math.round((Math.fround(p[a]) - Math.fround(end.o[a])) / Math.fround(unit))));
  for (const p of raws) for (let a = 0; a < 3; ++a) pay.i16(quant(p, a));
  for (const p of hits) for (let a = 0; a < 3; ++a) pay.i16(quant(p, a));
  for (const ti of times) pay.u16(Math.min(65535, Math.max(0, Math.round((65535 * (ti - t_start)) / (t - t_start)))));
  return {payload: pay.done(), hits};
}

function main() {
  const o = parseArgs(process.argv.slice(2));
  const rng = random(17);
  const layers = {poses: new LayerFile(), horizon: new LayerFile(), frames: new LayerFile(),
                  lio_map: new LayerFile(), occupancy: new LayerFile(), plans: new LayerFile()};
  const t1 = o.seconds;
  // Poses.
  const np = Math.round(t1 * o.pose_hz);
  for (let i = 0; i <= np; ++i) {
    const t = i / o.pose_hz, tr = truth(t), drift = [0.05 * Math.sin(0.3 * t), 0.03 * Math.cos(0.2 * t), 0.02];
    const est_p = t < 0.5 ? [NaN, NaN, NaN] : add(tr.p, drift);
    const est_q = t < 0.5 ? [NaN, NaN, NaN, NaN] : tr.q;
    const rotor = [900 + 40 * Math.sin(t), -(900 + 40 * Math.sin(t + 2)), 900 + 40 * Math.sin(t + 4)];
    layers.poses.add(new Payload(112).f64(t).f32(tr.p, tr.q, est_p, est_q, reference(t), tr.v,
                                                [0.02 * Math.sin(3 * t), 0.02 * Math.cos(3 * t), OMEGA], rotor).done());
  }
  // Horizon.
  const nh = Math.round(t1 * o.horizon_hz), nodes = o.horizon_nodes, dt_node = 0.05;
  for (let i = 0; i <= nh; ++i) {
    const t = i / o.horizon_hz, pay = new Payload(20 + 24 * nodes);
    pay.f64(t).f32(2 + Math.abs(Math.sin(1.7 * t)) * 2).u32(0).u32(nodes);
    const refs = [];
    for (let k = 0; k < nodes; ++k) refs.push(reference(Math.max(t + k * dt_node, 0.3)));
    const now = truth(t).p;
    for (let k = 0; k < nodes; ++k) pay.f32(add(refs[k], scale(sub(now, refs[0]), Math.exp(-k / 5))));
    for (let k = 0; k < nodes; ++k) pay.f32(refs[k]);
    layers.horizon.add(pay.done());
  }
  // Frames, the map and occupancy.
  const nf = Math.floor(t1 * o.frame_hz);
  let pending = [], total = 0, nextMap = 1;
  const occupied = new Set();
  let lastAdded = [];
  const key = (c) => c.join(',');
  const flushMap = (t) => {
    const want = Math.max(2, Math.round(o.map_points_per_s * (t - (nextMap - 1))));
    const stride = Math.max(1, pending.length / want);
    const added = [];
    for (let k = 0; k < pending.length && added.length < want; k = Math.floor((added.length + 1) * stride)) added.push(pending[k]);
    total += added.length;
    const pay = new Payload(16 + 12 * added.length).f64(t).u32(added.length).u32(total);
    for (const p of added) pay.f32(p);
    layers.lio_map.add(pay.done());
    const v = o.voxel_m, fresh = [];
    for (const p of added) {
      if (p[2] < 0.25) continue;  // the ground is no obstacle
      const c = p.map((x) => (Math.floor(x / v) + 0.5) * v);
      if (!occupied.has(key(c))) { occupied.add(key(c)); fresh.push(c); }
    }
    const removed = lastAdded.filter((c) => c[2] > 3.5 && occupied.has(key(c)));
    for (const c of removed) occupied.delete(key(c));
    const occ = new Payload(20 + 12 * (fresh.length + removed.length)).f64(t).f32(v).u32(fresh.length).u32(removed.length);
    for (const c of fresh) occ.f32(c);
    for (const c of removed) occ.f32(c);
    layers.occupancy.add(occ.done());
    lastAdded = fresh;
    pending = [];
    nextMap += 1;
  };
  for (let i = 1; i <= nf; ++i) {
    const t = i / o.frame_hz;
    const {payload, hits} = makeFrame(o, t, i - 1, rng);
    layers.frames.add(payload);
    pending.push(...hits);
    if (t + 1e-9 >= nextMap) flushMap(t);
  }
  // Plans.
  for (let t = o.plan_period_s; t <= t1 + 1e-9; t += o.plan_period_s) {
    const n = o.plan_samples, pay = new Payload(32 + 12 * n).f64(t).f64(t).f64(t + 3).u32(n).u32(0);
    for (let k = 0; k < n; ++k) {
      const s = t + (3 * k) / (n - 1);
      pay.f32([(R + 0.1) * Math.cos(W * s), (R + 0.1) * Math.sin(W * s), H]);
    }
    layers.plans.add(pay.done());
  }
  const dir = path.join(o.out, 'replay');
  fs.mkdirSync(dir, {recursive: true});
  const manifest = {
    format: 'spinner-replay', version: 1, study: 'make_replay', t0: 0, t1,
    frame: 'W: world, z up, metres; quaternions (w, x, y, z) rotate body to W',
    vehicle: {rotors: 3, arm_length_m: 0.2, rotor_radius_m: 0.0635,
              rotor_angles_rad: [0, (2 * Math.PI) / 3, (4 * Math.PI) / 3],
              lidar_position_B: kLidarP, lidar_quaternion_B: kLidarQ},
    layers: {},
  };
  for (const name in layers) {
    const file = `${name}.bin`;
    fs.writeFileSync(path.join(dir, file), Buffer.concat(layers[name].chunks));
    manifest.layers[name] = {file, records: layers[name].records, bytes: layers[name].bytes};
  }
  manifest.layers.frames.point_budget = o.frame_points;
  fs.writeFileSync(path.join(dir, 'manifest.json'), JSON.stringify(manifest, null, 2) + '\n');
  let bytes = 0;
  for (const name in layers) bytes += layers[name].bytes;
  console.log(`make_replay: ${dir}: ${t1} s, ${bytes} bytes in layers, map ${total} points`);
}

try {
  main();
} catch (e) {
  console.error(e.message);
  process.exit(1);
}
