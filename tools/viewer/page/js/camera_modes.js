// The camera's modes, all on one OrbitControls (W is z up):
//
//   orbit   the user orbits, pans and zooms about a fixed target
//   follow  the target moves with the vehicle and the camera keeps its offset to it (the user
//           can still orbit and zoom about the vehicle)
//   top     the camera looks straight down on the vehicle from `topHeight` above it

import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

export const kCameraModes = ['orbit', 'follow', 'top'];

export class CameraModes {
  constructor(camera, element) {
    this.camera = camera;
    this.controls = new OrbitControls(camera, element);
    this.controls.enableDamping = false;
    this.mode = 'orbit';
    this.topHeight = 12;
    this.lastTarget = null;
  }

  setMode(mode) {
    if (!kCameraModes.includes(mode)) {
      throw new Error(`camera mode "${mode}" is not one of ${kCameraModes.join(', ')}`);
    }
    this.mode = mode;
    this.lastTarget = null;
  }

  // Places the camera for the vehicle at `p` (a THREE.Vector3 in W) and the mode.
  update(p) {
    const c = this.controls;
    if (this.mode === 'follow') {
      if (this.lastTarget) this.camera.position.add(new THREE.Vector3().subVectors(p, this.lastTarget));
      c.target.copy(p);
      this.lastTarget = p.clone();
    } else if (this.mode === 'top') {
      c.target.copy(p);
      this.camera.position.set(p.x, p.y - 1e-3, p.z + this.topHeight);
    }
    c.update();
  }

  // Looks at the box [lo, hi] from the south-west, above.
  frame(lo, hi) {
    const centre = new THREE.Vector3().addVectors(lo, hi).multiplyScalar(0.5);
    const size = Math.max(new THREE.Vector3().subVectors(hi, lo).length(), 2);
    this.controls.target.copy(centre);
    this.camera.position.set(centre.x - 0.6 * size, centre.y - 0.8 * size, centre.z + 0.6 * size);
    this.topHeight = Math.max(1.2 * size, 4);
    this.controls.update();
  }
}
