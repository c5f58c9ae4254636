// The panel of plots: canvas 2D time series of the whole replay with a cursor at the timeline's
// time; a click on a plot seeks to the time under the pointer. The curves are drawn once (when
// the series change); the cursor is an element moved over them, so a time step repaints no
// canvas.
//
//   position error  |true_p - ref_p| (|est_p - ref_p| where the truth is NaN)   m
//   speed           |true_v|                                                    m/s
//   yaw rate        omega_B z                                                   rad/s
//   NMPC solve      the horizon records' solve_ms                               ms
//
// A sample that is not known (NaN) breaks the line.

function norm3(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

// The plots' series from the store: [{name, unit, t: Float64Array, y: Float64Array}].
export function plotSeries(store) {
  const n = store.pose.n;
  const t = store.poseT.data.subarray(0, n);
  const error = new Float64Array(n), speed = new Float64Array(n), yaw = new Float64Array(n);
  for (let i = 0; i < n; ++i) {
    const ref = store.poseField(i, 'ref_p', 3);
    const truth = store.poseField(i, 'true_p', 3);
    const p = truth.every(Number.isFinite) ? truth : store.poseField(i, 'est_p', 3);
    error[i] = norm3(p, ref);
    speed[i] = Math.hypot(...store.poseField(i, 'v', 3));
    yaw[i] = store.poseField(i, 'omega_B', 3)[2];
  }
  const h = store.records.horizon;
  return [
    {name: 'position error', unit: 'm', t, y: error},
    {name: 'speed', unit: 'm/s', t, y: speed},
    {name: 'yaw rate', unit: 'rad/s', t, y: yaw},
    {name: 'NMPC solve', unit: 'ms', t: Float64Array.from(h, (r) => r.t),
     y: Float64Array.from(h, (r) => r.solve_ms)},
  ];
}

export class Plots {
  constructor(container, onSeek) {
    this.container = container;
    this.onSeek = onSeek;
    this.canvases = [];
    this.series = [];
    this.span = [0, 1];
    this.t = 0;
  }

  setSeries(series, span) {
    this.series = series;
    this.span = span;
    this.drawn = [];
    while (this.canvases.length < series.length) {
      const box = document.createElement('div');
      box.className = 'plotbox';
      const cursor = document.createElement('div');
      cursor.className = 'cursor';
      const canvas = document.createElement('canvas');
      canvas.cursor = cursor;
      canvas.width = 300;
      canvas.height = 80;
      canvas.className = 'plot';
      canvas.addEventListener('click', (e) => {
        const r = canvas.getBoundingClientRect();
        const u = (e.clientX - r.left) / r.width;
        this.onSeek(this.span[0] + u * (this.span[1] - this.span[0]));
      });
      box.append(canvas, cursor);
      this.container.appendChild(box);
      this.canvases.push(canvas);
    }
    this.drawAll();
  }

  setTime(t) {
    this.t = t;
    this.drawAll();
  }

  drawAll() {
    const [t0, t1] = this.span;
    const u = Math.min(Math.max((this.t - t0) / Math.max(t1 - t0, 1e-9), 0), 1);
    this.series.forEach((s, k) => {
      const canvas = this.canvases[k];
      if (!this.drawn[k]) {
        this.drawCurve(canvas, s);
        this.drawn[k] = true;
      }
      canvas.cursor.style.transform = `translateX(${(u * canvas.width).toFixed(1)}px)`;
    });
  }

  drawCurve(canvas, s) {
    const g = canvas.getContext('2d');
    const w = canvas.width, h = canvas.height, top = 14, bottom = h - 4;
    g.fillStyle = '#fbfbfb';
    g.fillRect(0, 0, w, h);
    let lo = Infinity, hi = -Infinity;
    for (const y of s.y) if (Number.isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
    if (!(lo <= hi)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
    const [t0, t1] = this.span;
    const x = (t) => ((t - t0) / Math.max(t1 - t0, 1e-9)) * w;
    const y = (v) => bottom - ((v - lo) / (hi - lo)) * (bottom - top);
    g.strokeStyle = '#1f5fa8';
    g.lineWidth = 1;
    g.beginPath();
    let pen = false;
    for (let i = 0; i < s.t.length; ++i) {
      if (!Number.isFinite(s.y[i])) { pen = false; continue; }
      if (pen) g.lineTo(x(s.t[i]), y(s.y[i])); else g.moveTo(x(s.t[i]), y(s.y[i]));
      pen = true;
    }
    g.stroke();
    g.fillStyle = '#222';
    g.font = '11px sans-serif';
    g.fillText(`${s.name} [${s.unit}]  ${lo.toPrecision(3)} .. ${hi.toPrecision(3)}`, 4, 11);
  }
}
