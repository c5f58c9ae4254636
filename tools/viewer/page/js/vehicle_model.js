// The SPINNER model drawn from manifest.vehicle, in the body frame B (z up through the hub):
//
//   hub           a disc at the origin
//   arm k         from the hub to (arm_length_m cos a_k, arm_length_m sin a_k, 0), a_k =
//                 rotor_angles_rad[k]
//   rotor k       a translucent disc of rotor_radius_m at the arm's tip with a two-blade
//                 propeller that turns about B's z by rotor_rad_s[k] * t (the recorded speed;
//                 the sign is the recorded spin direction)
//   Mid-360       a cylinder (its 65 mm housing) at lidar_position_B, turned by
//                 lidar_quaternion_B (w, x, y, z), its axis its z
//
// setPose(p, q, rotor_rad_s, t) places the group in W.

import * as THREE from 'three';

export class VehicleModel {
  constructor(vehicle) {
    const arm = vehicle.arm_length_m;
    const radius = vehicle.rotor_radius_m > 0 ? vehicle.rotor_radius_m : 0.3 * arm;
    this.group = new THREE.Group();
    this.group.name = 'vehicle';
    const grey = new THREE.MeshLambertMaterial({color: 0x4a4f57});
    const hub = new THREE.Mesh(new THREE.CylinderGeometry(0.3 * arm, 0.3 * arm, 0.04, 24), grey);
    hub.rotation.x = Math.PI / 2;  // three's cylinders run along y; B's hub axis is z
    hub.name = 'hub';
    this.group.add(hub);
    this.propellers = [];
    vehicle.rotor_angles_rad.forEach((a, k) => {
      const tip = new THREE.Vector3(arm * Math.cos(a), arm * Math.sin(a), 0);
      const bar = new THREE.Mesh(new THREE.BoxGeometry(arm, 0.02, 0.012), grey);
      bar.position.copy(tip).multiplyScalar(0.5);
      bar.rotation.z = a;
      bar.name = `arm${k}`;
      this.group.add(bar);
      const disc = new THREE.Mesh(new THREE.CircleGeometry(radius, 32),
                                  new THREE.MeshBasicMaterial({color: 0x8fb8ff, transparent: true,
                                                               opacity: 0.25, side: THREE.DoubleSide,
                                                               depthWrite: false}));
      disc.position.set(tip.x, tip.y, 0.02);
      disc.name = `rotor${k}`;
      this.group.add(disc);
      const prop = new THREE.Mesh(new THREE.BoxGeometry(2 * radius, 0.012, 0.004),
                                  new THREE.MeshLambertMaterial({color: k === 0 ? 0xd84a3a : 0x222222}));
      prop.position.set(tip.x, tip.y, 0.022);
      prop.name = `propeller${k}`;
      this.group.add(prop);
      this.propellers.push(prop);
    });
    const lidar = new THREE.Mesh(new THREE.CylinderGeometry(0.0325, 0.0325, 0.065, 24),
                                 new THREE.MeshLambertMaterial({color: 0x1d1d1d}));
    lidar.rotation.x = Math.PI / 2;  // its axis along the lidar frame's z
    const lidarFrame = new THREE.Group();
    lidarFrame.name = 'mid360';
    const lp = vehicle.lidar_position_B || [0, 0, 0];
    const lq = vehicle.lidar_quaternion_B || [1, 0, 0, 0];
    lidarFrame.position.set(lp[0], lp[1], lp[2]);
    lidarFrame.quaternion.set(lq[1], lq[2], lq[3], lq[0]).normalize();
    lidarFrame.add(lidar);
    const window_ = new THREE.Mesh(new THREE.CylinderGeometry(0.033, 0.033, 0.02, 24),
                                   new THREE.MeshLambertMaterial({color: 0x2f6fd0}));
    window_.rotation.x = Math.PI / 2;
    window_.position.z = 0.02;
    lidarFrame.add(window_);
    this.group.add(lidarFrame);
    this.group.add(new THREE.AxesHelper(0.6 * arm));
  }

  // p [3] in W, q [4] (w, x, y, z) body to W, rotor speeds [3] rad/s, time t s.
  setPose(p, q, rotor, t) {
    this.group.position.set(p[0], p[1], p[2]);
    this.group.quaternion.set(q[1], q[2], q[3], q[0]).normalize();
    this.propellers.forEach((prop, k) => {
      const w = Number.isFinite(rotor[k]) ? rotor[k] : 0;
      prop.rotation.z = (w * t) % (2 * Math.PI);
    });
  }
}
