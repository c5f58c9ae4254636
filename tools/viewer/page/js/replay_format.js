// The replay format (docs/replay.md, version 1) read in the browser: the manifest's checks, the
// records of a layer's .bin file, and each layer's payload decoded into plain objects whose
// arrays are typed-array views (no copies, no text parsing).
//
//   file    = { u32 payload_bytes (a multiple of 4), payload }*    little-endian
//   payload = f64 t, then the layer's fields; arrays start 4-byte aligned
//
// Typed-array views read the platform's byte order: every platform a browser runs on is
// little-endian, as the format is. Every decoder checks the payload's size against its counts
// and throws an Error naming the layer, the record and both sizes.

export const kFormat = 'spinner-replay';
export const kVersion = 1;

// The layers by live-stream code (docs/replay.md "Live") and by manifest name.
export const kLayerNames = {1: 'poses', 2: 'horizon', 3: 'frames', 4: 'lio_map', 5: 'occupancy', 6: 'plans'};

// Floats of a pose record after its f64 time, and where each field starts among them.
export const kPoseFloats = 26;
export const kPose = {true_p: 0, true_q: 3, est_p: 7, est_q: 10, ref_p: 14, v: 17, omega_B: 20, rotor: 23};

// Throws unless `manifest` is a replay this reader knows, naming what is wrong.
export function checkManifest(manifest) {
  if (manifest === null || typeof manifest !== 'object') {
    throw new Error('manifest.json is not a JSON object');
  }
  if (manifest.format !== kFormat) {
    throw new Error(`manifest.json: format "${manifest.format}" is not "${kFormat}"`);
  }
  if (manifest.version !== kVersion) {
    throw new Error(`manifest.json: version ${manifest.version} of ${kFormat} is not known ` +
                    `(this viewer reads version ${kVersion})`);
  }
  const v = manifest.vehicle;
  if (!v || !Array.isArray(v.rotor_angles_rad) || !(v.arm_length_m > 0)) {
    throw new Error('manifest.json: vehicle needs rotor_angles_rad and a positive arm_length_m');
  }
  if (typeof manifest.layers !== 'object' || manifest.layers === null) {
    throw new Error('manifest.json: no "layers" object');
  }
}

// The payloads of a .bin file as DataViews over `buffer`, in order.
export function splitRecords(buffer, fileName) {
  const out = [];
  const all = new DataView(buffer);
  let at = 0;
  while (at < buffer.byteLength) {
    if (at + 4 > buffer.byteLength) {
      throw new Error(`${fileName}: ends inside a length prefix at byte ${at}`);
    }
    const n = all.getUint32(at, true);
    if (n % 4 !== 0 || n < 8) {
      throw new Error(`${fileName}: record ${out.length} at byte ${at} has payload_bytes ${n} ` +
                      '(needs a multiple of 4, at least 8)');
    }
    if (at + 4 + n > buffer.byteLength) {
      throw new Error(`${fileName}: record ${out.length} at byte ${at} needs ${n} bytes, ` +
                      `the file has ${buffer.byteLength - at - 4} left`);
    }
    out.push(new DataView(buffer, at + 4, n));
    at += 4 + n;
  }
  return out;
}

const align4 = (x) => (x + 3) & ~3;

function need(layer, view, bytes) {
  if (view.byteLength < bytes) {
    throw new Error(`${layer} record at t=${view.getFloat64(0, true)}: payload is ` +
                    `${view.byteLength} bytes, its counts need ${bytes}`);
  }
}

function f32(view, offset, count) {
  return new Float32Array(view.buffer, view.byteOffset + offset, count);
}

// { t, f: Float32Array(26) } (fields at kPose's offsets).
export function decodePose(view) {
  need('poses', view, 8 + 4 * kPoseFloats);
  return {t: view.getFloat64(0, true), f: f32(view, 8, kPoseFloats)};
}

export function decodeHorizon(view) {
  need('horizon', view, 20);
  const n = view.getUint32(16, true);
  need('horizon', view, 20 + 24 * n);
  return {t: view.getFloat64(0, true), solve_ms: view.getFloat32(8, true),
          status: view.getUint32(12, true), p: f32(view, 20, 3 * n), ref: f32(view, 20 + 12 * n, 3 * n)};
}

// The points stay quantized: W = origin + scale * q (framePoints() dequantizes).
export function decodeFrame(view) {
  need('frames', view, 40);
  const n = view.getUint32(16, true);
  const raw_at = 40, deskewed_at = align4(raw_at + 6 * n), dt_at = align4(deskewed_at + 6 * n);
  need('frames', view, align4(dt_at + 2 * n));
  const base = view.byteOffset;
  return {
    t: view.getFloat64(0, true), t_start: view.getFloat64(8, true), n,
    frame_index: view.getUint32(20, true), origin: f32(view, 24, 3), scale: view.getFloat32(36, true),
    raw: new Int16Array(view.buffer, base + raw_at, 3 * n),
    deskewed: new Int16Array(view.buffer, base + deskewed_at, 3 * n),
    dt: new Uint16Array(view.buffer, base + dt_at, n),
  };
}

// The frame's points in W (Float32Array, 3 a point), raw or de-skewed.
export function framePoints(frame, deskewed) {
  const q = deskewed ? frame.deskewed : frame.raw;
  const out = new Float32Array(q.length);
  const s = frame.scale, o = frame.origin;
  for (let i = 0; i < q.length; i += 3) {
    out[i] = o[0] + s * q[i];
    out[i + 1] = o[1] + s * q[i + 1];
    out[i + 2] = o[2] + s * q[i + 2];
  }
  return out;
}

export function decodeMap(view) {
  need('lio_map', view, 16);
  const n = view.getUint32(8, true);
  need('lio_map', view, 16 + 12 * n);
  return {t: view.getFloat64(0, true), total: view.getUint32(12, true), p: f32(view, 16, 3 * n)};
}

export function decodeOccupancy(view) {
  need('occupancy', view, 20);
  const na = view.getUint32(12, true), nr = view.getUint32(16, true);
  need('occupancy', view, 20 + 12 * (na + nr));
  return {t: view.getFloat64(0, true), voxel_m: view.getFloat32(8, true),
          added: f32(view, 20, 3 * na), removed: f32(view, 20 + 12 * na, 3 * nr)};
}

export function decodePlan(view) {
  need('plans', view, 32);
  const n = view.getUint32(24, true);
  need('plans', view, 32 + 12 * n);
  return {t: view.getFloat64(0, true), t_begin: view.getFloat64(8, true),
          t_end: view.getFloat64(16, true), p: f32(view, 32, 3 * n)};
}

export const kDecoders = {poses: decodePose, horizon: decodeHorizon, frames: decodeFrame,
                          lio_map: decodeMap, occupancy: decodeOccupancy, plans: decodePlan};
