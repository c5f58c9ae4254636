// The replay in memory: per layer the decoded records in time order, appendable (a live stream
// adds one record at a time), and the questions the scene asks of them at a time t.
//
//   the pose at t         the latest pose record with time <= t (sample and hold; the first
//                         record before the replay's first time)
//   the frame, horizon,   the latest record with time <= t, or none
//   plan at t
//   the map at t          the union of the lio_map records with time <= t
//   the occupancy at t    the added voxels minus the removed ones of the records with time <= t
//
// `version` counts appends, so the scene rebuilds what depends on a layer only when it grew.

import {kDecoders, kPose, kPoseFloats} from 'spinner/replay_format.js';

// The index of the last element of the ascending `times` (length n) that is <= t; -1 if none.
export function lastAtOrBefore(times, n, t) {
  let lo = 0, hi = n;  // invariant: times[< lo] <= t < times[>= hi]
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid + 1; else hi = mid;
  }
  return lo - 1;
}

// A growable column of floats (or doubles).
class Column {
  constructor(Type, width) {
    this.Type = Type;
    this.width = width;
    this.data = new Type(width * 64);
    this.n = 0;
  }
  // Appends values.length / width rows.
  push(values) {
    const end = this.n * this.width + values.length;
    if (end > this.data.length) {
      const grown = new this.Type(Math.max(end, this.data.length * 2));
      grown.set(this.data.subarray(0, this.n * this.width));
      this.data = grown;
    }
    this.data.set(values, this.n * this.width);
    this.n += values.length / this.width;
  }
}

export class ReplayStore {
  constructor(manifest) {
    this.manifest = manifest;
    this.version = 0;
    this.poseT = new Column(Float64Array, 1);
    this.pose = new Column(Float32Array, kPoseFloats);
    this.records = {horizon: [], frames: [], lio_map: [], occupancy: [], plans: []};
    this.times = {};
    for (const name in this.records) this.times[name] = new Column(Float64Array, 1);
    this.mapPoints = new Column(Float32Array, 3);  // every map point, in record order
    this.mapCount = [];                            // points in the map after each record
  }

  // Decodes one payload (a DataView) of layer `name` and appends it. Records older than the
  // layer's latest are refused by name: the format keeps a layer in increasing time.
  append(name, view) {
    const decode = kDecoders[name];
    if (!decode) throw new Error(`unknown replay layer "${name}"`);
    const r = decode(view);
    const times = name === 'poses' ? this.poseT : this.times[name];
    if (times.n > 0 && r.t < times.data[times.n - 1]) {
      throw new Error(`${name}: record at t=${r.t} is older than the previous one ` +
                      `(t=${times.data[times.n - 1]})`);
    }
    times.push([r.t]);
    if (name === 'poses') {
      this.pose.push(r.f);
    } else {
      this.records[name].push(r);
      if (name === 'lio_map') {
        this.mapPoints.push(r.p);
        this.mapCount.push(this.mapPoints.n);
      }
    }
    this.version += 1;
  }

  count(name) { return name === 'poses' ? this.poseT.n : this.records[name].length; }

  // The time span of what is here: the manifest's (a replay's; not a live stream's, which
  // grows), widened to the records'.
  span() {
    const fixed = this.manifest.live !== true;
    let t0 = fixed && Number.isFinite(this.manifest.t0) ? this.manifest.t0 : Infinity;
    let t1 = fixed && Number.isFinite(this.manifest.t1) ? this.manifest.t1 : -Infinity;
    const widen = (c) => {
      if (c.n > 0) { t0 = Math.min(t0, c.data[0]); t1 = Math.max(t1, c.data[c.n - 1]); }
    };
    widen(this.poseT);
    for (const name in this.times) widen(this.times[name]);
    if (!(t0 <= t1)) return [0, 0];
    return [t0, t1];
  }

  // The latest time of any record (live mode follows it).
  latest() { return this.span()[1]; }

  poseIndex(t) {
    if (this.poseT.n === 0) return -1;
    return Math.max(0, lastAtOrBefore(this.poseT.data, this.poseT.n, t));
  }

  // Field `field` (kPose's names) of pose record i, as an array of `width` numbers.
  poseField(i, field, width) {
    const at = i * kPoseFloats + kPose[field];
    return Array.from(this.pose.data.subarray(at, at + width));
  }

  latestRecord(name, t) {
    const c = this.times[name];
    const i = lastAtOrBefore(c.data, c.n, t);
    return i < 0 ? null : this.records[name][i];
  }

  // Points of the map at t (the first that many of mapPoints).
  mapPointCount(t) {
    const c = this.times.lio_map;
    const i = lastAtOrBefore(c.data, c.n, t);
    return i < 0 ? 0 : this.mapCount[i];
  }

  // The occupied voxels at t: { voxel_m, centres: Float32Array (3 a voxel) }.
  occupancyAt(t) {
    const c = this.times.occupancy;
    const last = lastAtOrBefore(c.data, c.n, t);
    const voxels = new Map();
    let voxel_m = 0;
    const key = (a, i) => `${a[i]},${a[i + 1]},${a[i + 2]}`;
    for (let k = 0; k <= last; ++k) {
      const r = this.records.occupancy[k];
      voxel_m = r.voxel_m;
      for (let i = 0; i < r.added.length; i += 3) voxels.set(key(r.added, i), r.added.subarray(i, i + 3));
      for (let i = 0; i < r.removed.length; i += 3) voxels.delete(key(r.removed, i));
    }
    const centres = new Float32Array(3 * voxels.size);
    let j = 0;
    for (const p of voxels.values()) { centres.set(p, j); j += 3; }
    return {voxel_m, centres, records: last + 1};
  }
}
