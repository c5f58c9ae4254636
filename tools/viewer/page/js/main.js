// The viewer page: loads a replay (?replay=URL of a replay folder, default "replay/"; the
// inlined files of a self-contained page; or ?live=ws://... a live stream), builds the scene,
// the timeline, the camera modes and the plots, and draws once an animation frame.
//
// window.spinnerViewer is the page's test API (tools/viewer/README.md): `ready` turns true once
// the replay is shown, `error` holds the message shown when it could not be.

import * as THREE from 'three';
import {CameraModes, kCameraModes} from 'spinner/camera_modes.js';
import {LayerCache} from 'spinner/layer_cache.js';
import {Plots, plotSeries} from 'spinner/plots.js';
import {ReplayScene} from 'spinner/replay_scene.js';
import {connectLive, hasInlineReplay, loadReplay} from 'spinner/replay_source.js';
import {Timeline} from 'spinner/timeline.js';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);

const $ = (id) => document.getElementById(id);
// When the loading's phases ended, ms since the navigation started (performance.now()).
const phases = {modules: performance.now()};
const api = {ready: false, error: null};
window.spinnerViewer = api;

function showError(message) {
  api.error = message;
  const box = $('message');
  box.textContent = message;
  box.hidden = false;
}

class Viewer {
  constructor(store, live) {
    this.store = store;
    this.live = live;
    this.renderer = new THREE.WebGLRenderer({antialias: false});
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(0xf2f3f5);
    $('view').appendChild(this.renderer.domElement);
    // Two scenes: the layers that move (scene) and those that change seldom (slowScene, drawn
    // through the LayerCache), each with the same lights.
    this.scene = new THREE.Scene();
    this.slowScene = new THREE.Scene();
    for (const s of [this.scene, this.slowScene]) {
      s.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
      const sun = new THREE.DirectionalLight(0xffffff, 1.2);
      sun.position.set(3, -4, 8);
      s.add(sun);
    }
    const grid = new THREE.GridHelper(40, 40, 0xb8bcc4, 0xd6d9de);
    grid.rotation.x = Math.PI / 2;  // three's grid lies in x-z; W's ground is x-y
    grid.name = 'ground';
    this.slowScene.add(grid);
    this.replay = new ReplayScene(store);
    this.scene.add(this.replay.root);
    this.slowScene.add(this.replay.slowRoot);
    this.cache = new LayerCache();
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.02, 500);
    this.cameras = new CameraModes(this.camera, this.renderer.domElement);
    this.timeline = new Timeline({playButton: $('play'), speedSelect: $('speed'), slider: $('slider'),
                                  label: $('time')}, (t) => this.show(t));
    this.plots = new Plots($('plots'), (t) => { this.timeline.following = false; this.timeline.seek(t); });
    for (const m of kCameraModes) {
      const option = document.createElement('option');
      option.value = m;
      option.textContent = m;
      $('camera').appendChild(option);
    }
    $('camera').addEventListener('change', () => this.cameras.setMode($('camera').value));
    $('deskew').addEventListener('change', () => this.replay.setDeskew($('deskew').checked));
    window.addEventListener('resize', () => this.resize());
    this.resize();
    this.frames = [];  // the animation frames' times over the last second
    this.tickMs = [];  // and the milliseconds each spent in this page's code (the JS side)
    this.plotVersion = -1;
    this.refreshSpan();
    this.frameCamera();
    this.timeline.seek(live ? this.timeline.span[1] : this.timeline.span[0]);
    this.timeline.following = live;
    this.timeline.live = live;
    const loop = (now) => {
      this.tick(now);
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  resize() {
    const w = window.innerWidth, h = window.innerHeight;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  refreshSpan() {
    const [t0, t1] = this.store.span();
    this.timeline.setSpan(t0, t1);
    if (this.plotVersion !== this.store.version) {
      this.plots.setSeries(plotSeries(this.store), [t0, t1]);
      this.plotVersion = this.store.version;
    }
  }

  frameCamera() {
    const s = this.store, lo = new THREE.Vector3(Infinity, Infinity, Infinity);
    const hi = new THREE.Vector3(-Infinity, -Infinity, -Infinity);
    for (let i = 0; i < s.pose.n; ++i) {
      for (const field of ['true_p', 'est_p', 'ref_p']) {
        const p = s.poseField(i, field, 3);
        if (!p.every(Number.isFinite)) continue;
        lo.min(new THREE.Vector3(...p));
        hi.max(new THREE.Vector3(...p));
      }
    }
    if (lo.x > hi.x) { lo.set(-2, -2, 0); hi.set(2, 2, 2); }
    this.cameras.frame(lo, hi);
  }

  show(t) {
    this.replay.update(t);
    this.plots.setTime(t);
  }

  render() {
    this.cameras.update(this.replay.vehicle.group.position);
    this.cache.draw(this.renderer, this.slowScene, this.scene, this.camera,
                    `${this.replay.slowKey()}|${this.slowScene.getObjectByName('ground').visible}`);
  }

  tick(now) {
    if (this.live && this.spanVersion !== this.store.version && now - (this.lastRefresh || 0) > 250) {
      this.refreshSpan();
      this.spanVersion = this.store.version;
      this.lastRefresh = now;
      if (!this.framedLive && this.store.pose.n > 0) {  // the first poses of a stream: look at them
        this.frameCamera();
        this.framedLive = true;
      }
    }
    this.timeline.tick(now);
    if (this.replay.builtVersion !== this.store.version) this.replay.update(this.timeline.t);
    this.render();
    this.frames.push(now);
    this.tickMs.push(performance.now() - now);
    while (this.frames.length > 0 && now - this.frames[0] > 1000) { this.frames.shift(); this.tickMs.shift(); }
  }
}

function exposeApi(viewer) {
  phases.shown = performance.now();
  const loadMs = phases.shown;
  const v = viewer;
  Object.assign(api, {
    setTime(t) {
      v.timeline.following = false;
      v.timeline.pause();
      v.timeline.seek(t);
      v.render();
      return v.timeline.t;
    },
    time: () => v.timeline.t,
    span: () => v.store.span(),
    vehiclePose() {
      const g = v.replay.vehicle.group, pose = v.replay.poseAt(v.timeline.t);
      return {t: pose ? pose.t : null, index: pose ? pose.index : -1, p: g.position.toArray(),
              q: [g.quaternion.w, g.quaternion.x, g.quaternion.y, g.quaternion.z]};
    },
    setDeskew(on) {
      $('deskew').checked = Boolean(on);
      v.replay.setDeskew(on);
      v.render();
    },
    deskew: () => v.replay.deskew,
    framePositions() {
      const f = v.replay.shown.frame, geometry = v.replay.frame.geometry;
      if (!f) return null;
      const n = geometry.drawRange.count;
      return {frame_index: f.frame_index, t: f.t, deskew: v.replay.deskew,
              positions: Array.from(geometry.getAttribute('position').array.subarray(0, 3 * n))};
    },
    objectNames() {
      const names = [];
      for (const s of [v.scene, v.slowScene]) s.traverse((o) => { if (o.name) names.push(o.name); });
      return names;
    },
    stats() {
      const s = v.store, records = {poses: s.count('poses')};
      for (const name in s.records) records[name] = s.count(name);
      const n = v.frames.length;
      const fps = n > 1 ? (1000 * (n - 1)) / (v.frames[n - 1] - v.frames[0]) : 0;
      const tickMs = n > 0 ? v.tickMs.reduce((x, y) => x + y, 0) / n : 0;
      return {loadMs, phases, records, shown: v.replay.shownCounts(), fps, tickMs, slowRedraws: v.cache.redraws, directFrames: v.cache.direct, live: v.live,
              following: v.timeline.following};
    },
    // Shows or hides the scene's object of that name (objectNames()).
    setVisible(name, on) {
      const o = v.scene.getObjectByName(name) || v.slowScene.getObjectByName(name);
      if (!o) throw new Error(`no object "${name}" in the scene`);
      o.visible = Boolean(on);
      v.render();
    },
    // Puts the camera at `position` looking at `target` (W, metres); orbit mode.
    lookAt(position, target) {
      v.cameras.setMode('orbit');
      $('camera').value = 'orbit';
      v.camera.position.set(...position);
      v.cameras.controls.target.set(...target);
      v.render();
    },
    cameraPose() {
      return {mode: v.cameras.mode, position: v.camera.position.toArray(), target: v.cameras.controls.target.toArray()};
    },
    speed: () => v.timeline.speed,
    setCamera(mode) { v.cameras.setMode(mode); $('camera').value = mode; v.render(); },
    play() { v.timeline.play(); },
    pause() { v.timeline.pause(); },
    setSpeed(s) { v.timeline.setSpeed(s); },
    playing: () => v.timeline.playing,
    render() { v.render(); },
  });
  api.ready = true;
}

async function start() {
  const params = new URLSearchParams(window.location.search);
  const live = params.get('live');
  if (live && !hasInlineReplay()) {
    $('source').textContent = `live ${live}`;
    let viewer = null;
    connectLive(live, {
      onStore: (store) => {
        viewer = new Viewer(store, true);
        exposeApi(viewer);
      },
      onRecord: () => {},
      onError: showError,
    });
    return;
  }
  const base = params.get('replay') || 'replay/';
  $('source').textContent = hasInlineReplay() ? 'replay (inlined)' : base;
  const store = await loadReplay(base.endsWith('/') ? base : `${base}/`);
  phases.loaded = performance.now();
  const viewer = new Viewer(store, false);
  phases.built = performance.now();
  viewer.render();
  exposeApi(viewer);
}

start().catch((e) => showError(e.message));
