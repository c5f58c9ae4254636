// The replay's layers as three.js objects, and how each shows the replay at a time t:
//
//   vehicle        VehicleModel at the true pose at t (the estimate where the truth is NaN)
//   path_truth,    the true, estimated and reference positions of the poses up to t, as line
//   path_estimate, segments between consecutive records where both are known (not NaN); up to
//   path_reference the last whole second under slowRoot, the rest in path_*_trail
//   frame          the latest LiDAR frame at t, raw or de-skewed (setDeskew), each point
//                  coloured by its time within the frame (dark blue first, yellow last)
//   lio_map        the map at t (the first mapPointCount(t) points of every map point)
//   occupancy      the occupied voxels at t, instanced boxes of the voxel's edge
//                  (the map, the occupancy and the paths up to the last whole second are
//                  under slowRoot, the rest under root:
//                  LayerCache redraws slowRoot only when slowKey() or the camera changed)
//   plan           the latest planned trajectory at t
//   horizon        the latest NMPC predicted horizon at t (and its reference, dashed)
//
// update(t) is cheap when t moves and nothing was appended: geometries are rebuilt only when
// their layer grew (store.version; live, at most every rebuildPeriodMs) or the record shown at t
// changed.

import * as THREE from 'three';
import {framePoints, kPose} from 'spinner/replay_format.js';
import {lastAtOrBefore} from 'spinner/replay_store.js';
import {VehicleModel} from 'spinner/vehicle_model.js';

const kPathColours = {true_p: 0x2e9d4c, est_p: 0xe07b00, ref_p: 0x5a5a5a};
const kPathNames = {true_p: 'path_truth', est_p: 'path_estimate', ref_p: 'path_reference'};

// Colour of a point at fraction u in [0, 1] of its frame: dark blue to teal to yellow.
function timeColour(u, out, i) {
  const stops = [[0.17, 0.11, 0.45], [0.13, 0.57, 0.55], [0.99, 0.91, 0.15]];
  const s = u < 0.5 ? 0 : 1, f = u < 0.5 ? 2 * u : 2 * u - 1;
  for (let c = 0; c < 3; ++c) out[i + c] = stops[s][c] + f * (stops[s + 1][c] - stops[s][c]);
}

function pointsObject(name, colour, size, vertexColors) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3), 3));
  geometry.setDrawRange(0, 0);
  const material = new THREE.PointsMaterial({color: colour, size, sizeAttenuation: false, vertexColors});
  const points = new THREE.Points(geometry, material);
  points.name = name;
  points.frustumCulled = false;
  return points;
}

function lineObject(name, colour, dashed) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3), 3));
  geometry.setDrawRange(0, 0);
  const material = dashed ? new THREE.LineDashedMaterial({color: colour, dashSize: 0.1, gapSize: 0.06})
                          : new THREE.LineBasicMaterial({color: colour});
  const line = new THREE.Line(geometry, material);
  line.name = name;
  line.frustumCulled = false;
  return line;
}

function setPositions(object, positions, count) {
  object.geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  object.geometry.setDrawRange(0, count);
  if (object.isLine && object.material.isLineDashedMaterial) object.computeLineDistances();
}

export class ReplayScene {
  constructor(store) {
    this.store = store;
    this.root = new THREE.Group();
    this.root.name = 'replay';
    this.slowRoot = new THREE.Group();  // the layers that change seldom: the map, the occupancy
    this.slowRoot.name = 'replay_slow';
    this.vehicle = new VehicleModel(store.manifest.vehicle);
    this.root.add(this.vehicle.group);
    // A path in two parts on one position buffer: up to the last whole second under slowRoot
    // (redrawn once a second), from there to t under root (the trail).
    this.paths = {};
    for (const field in kPathNames) {
      const material = new THREE.LineBasicMaterial({color: kPathColours[field]});
      const part = (name) => {
        const segments = new THREE.LineSegments(new THREE.BufferGeometry(), material);
        segments.name = name;
        segments.frustumCulled = false;
        return segments;
      };
      const path = {object: part(kPathNames[field]), trail: part(`${kPathNames[field]}_trail`),
                    segmentEnd: new Uint32Array(0), slowSegments: 0};
      this.paths[field] = path;
      this.slowRoot.add(path.object);
      this.root.add(path.trail);
    }
    this.frame = pointsObject('frame', 0xffffff, 3, true);
    this.map = pointsObject('lio_map', 0x8a939d, 1, false);
    this.plan = lineObject('plan', 0x8e44ad, false);
    this.horizon = lineObject('horizon', 0xd62728, false);
    this.horizonRef = lineObject('horizon_reference', 0xd62728, true);
    this.root.add(this.frame, this.plan, this.horizon, this.horizonRef);
    this.slowRoot.add(this.map);
    this.occupancy = null;
    this.deskew = true;
    this.t = 0;
    this.builtVersion = -1;
    // A live stream appends every few milliseconds: its paths and map are rebuilt at most this
    // often (the vehicle, the frame, the plan and the horizon follow every record regardless).
    this.rebuildPeriodMs = store.manifest.live === true ? 250 : 0;
    this.lastRebuild = -Infinity;
    this.shown = {frame: null, plan: null, horizon: null, occupancyRecords: -1};
  }

  setDeskew(on) {
    this.deskew = Boolean(on);
    this.shown.frame = null;
    this.update(this.t);
  }

  // The pose shown at t: { index, t, p, q, rotor } or null without poses.
  poseAt(t) {
    const s = this.store;
    const i = s.poseIndex(t);
    if (i < 0) return null;
    let p = s.poseField(i, 'true_p', 3), q = s.poseField(i, 'true_q', 4);
    if (!p.every(Number.isFinite) || !q.every(Number.isFinite)) {
      p = s.poseField(i, 'est_p', 3);
      q = s.poseField(i, 'est_q', 4);
    }
    return {index: i, t: s.poseT.data[i], p, q, rotor: s.poseField(i, 'rotor', 3)};
  }

  rebuild() {
    const s = this.store;
    // Paths: a segment between records i and i+1 where both are known; segmentEnd[k] = i+1.
    for (const field in this.paths) {
      const positions = new Float32Array(6 * Math.max(1, s.pose.n - 1));
      const ends = new Uint32Array(Math.max(1, s.pose.n - 1));
      let k = 0;
      const d = s.pose.data, w = s.pose.width, off = kPose[field];
      const known = (i) => Number.isFinite(d[i * w + off]) && Number.isFinite(d[i * w + off + 1]) &&
                           Number.isFinite(d[i * w + off + 2]);
      for (let i = 0; i + 1 < s.pose.n; ++i) {
        if (!known(i) || !known(i + 1)) continue;
        positions.set(d.subarray(i * w + off, i * w + off + 3), 6 * k);
        positions.set(d.subarray((i + 1) * w + off, (i + 1) * w + off + 3), 6 * k + 3);
        ends[k++] = i + 1;
      }
      const attribute = new THREE.BufferAttribute(positions, 3);
      this.paths[field].object.geometry.setAttribute('position', attribute);
      this.paths[field].trail.geometry.setAttribute('position', attribute);
      this.paths[field].segmentEnd = ends.subarray(0, k);
    }
    // The map: all points once; update() sets the draw range.
    if (s.mapPoints.n > 0) {
      this.map.geometry.setAttribute('position',
                                     new THREE.BufferAttribute(s.mapPoints.data.subarray(0, 3 * s.mapPoints.n), 3));
    }
    // Occupancy: as many instances as voxels were ever added (the most that can be shown).
    let capacity = 0, voxel = 0;
    for (const r of s.records.occupancy) { capacity += r.added.length / 3; voxel = r.voxel_m; }
    if (capacity > 0 && (!this.occupancy || this.occupancy.instanceMatrix.count < capacity)) {
      if (this.occupancy) { this.slowRoot.remove(this.occupancy); this.occupancy.dispose(); }
      this.occupancy = new THREE.InstancedMesh(new THREE.BoxGeometry(voxel, voxel, voxel),
                                               new THREE.MeshLambertMaterial({color: 0x9db4cc}),
                                               capacity);
      this.occupancy.name = 'occupancy';
      this.occupancy.count = 0;
      this.occupancy.frustumCulled = false;
      this.slowRoot.add(this.occupancy);
    }
    this.shown = {frame: null, plan: null, horizon: null, occupancyRecords: -1};
    this.builtVersion = s.version;
  }

  update(t) {
    const s = this.store;
    const now = performance.now();
    if (this.builtVersion !== s.version && !(now - this.lastRebuild < this.rebuildPeriodMs)) {
      this.rebuild();
      this.lastRebuild = now;
    }
    this.t = t;
    const pose = this.poseAt(t);
    this.vehicle.group.visible = pose !== null;
    if (pose) this.vehicle.setPose(pose.p, pose.q, pose.rotor, t);
    const upTo = pose ? pose.index : -1;
    const slowUpTo = pose ? lastAtOrBefore(s.poseT.data, s.poseT.n, Math.floor(t)) : -1;
    // The segments ending at a record <= i.
    const segments = (ends, i) => {
      let k = 0, hi = ends.length;
      while (k < hi) { const m = (k + hi) >> 1; if (ends[m] <= i) k = m + 1; else hi = m; }
      return k;
    };
    for (const field in this.paths) {
      const path = this.paths[field];
      const k = segments(path.segmentEnd, upTo), kSlow = Math.min(k, segments(path.segmentEnd, slowUpTo));
      path.slowSegments = kSlow;
      path.object.geometry.setDrawRange(0, 2 * kSlow);
      path.trail.geometry.setDrawRange(2 * kSlow, 2 * (k - kSlow));
    }
    const frame = s.latestRecord('frames', t);
    if (frame !== this.shown.frame) {
      this.shown.frame = frame;
      if (frame) {
        const colours = new Float32Array(3 * frame.n);
        for (let i = 0; i < frame.n; ++i) timeColour(frame.dt[i] / 65535, colours, 3 * i);
        setPositions(this.frame, framePoints(frame, this.deskew), frame.n);
        this.frame.geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
      } else {
        this.frame.geometry.setDrawRange(0, 0);
      }
    }
    this.map.geometry.setDrawRange(0, s.mapPointCount(t));
    const plan = s.latestRecord('plans', t);
    if (plan !== this.shown.plan) {
      this.shown.plan = plan;
      if (plan) setPositions(this.plan, new Float32Array(plan.p), plan.p.length / 3);
      else this.plan.geometry.setDrawRange(0, 0);
    }
    const horizon = s.latestRecord('horizon', t);
    if (horizon !== this.shown.horizon) {
      this.shown.horizon = horizon;
      if (horizon) {
        setPositions(this.horizon, new Float32Array(horizon.p), horizon.p.length / 3);
        setPositions(this.horizonRef, new Float32Array(horizon.ref), horizon.ref.length / 3);
      } else {
        this.horizon.geometry.setDrawRange(0, 0);
        this.horizonRef.geometry.setDrawRange(0, 0);
      }
    }
    if (this.occupancy) this.updateOccupancy(t);
  }

  updateOccupancy(t) {
    const c = this.store.times.occupancy;
    const records = lastAtOrBefore(c.data, c.n, t) + 1;
    if (records === this.shown.occupancyRecords) return;
    this.shown.occupancyRecords = records;
    const {centres} = this.store.occupancyAt(t);
    const m = new THREE.Matrix4();
    for (let i = 0; i < centres.length / 3; ++i) {
      m.makeTranslation(centres[3 * i], centres[3 * i + 1], centres[3 * i + 2]);
      this.occupancy.setMatrixAt(i, m);
    }
    this.occupancy.count = centres.length / 3;
    this.occupancy.instanceMatrix.needsUpdate = true;
  }

  // Changes whenever what slowRoot shows changes.
  slowKey() {
    const o = this.occupancy;
    const paths = Object.values(this.paths).map((p) => `${p.object.visible}${p.slowSegments}`).join(',');
    return `${this.builtVersion}|${this.map.visible}|${this.map.geometry.drawRange.count}|` +
           `${o ? o.visible : ''}|${this.shown.occupancyRecords}|${paths}`;
  }

  // What is drawn now, for the test API and the panel.
  shownCounts() {
    const range = (o) => (o.visible ? o.geometry.drawRange.count : 0);
    const frame = Number.isFinite(range(this.frame)) ? range(this.frame) : 0;
    const map = Number.isFinite(range(this.map)) ? range(this.map) : 0;
    return {frame_points: frame, map_points: map, points: frame + map,
            voxels: this.occupancy ? this.occupancy.count : 0};
  }
}
