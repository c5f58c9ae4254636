// Draws the layers that seldom change (the map, the occupancy, the ground) once into an
// offscreen colour and depth buffer, and each frame only copies them to the screen before the
// layers that move (the vehicle, the frame, the paths, the horizon) are drawn on top, depth
// tested against the copied depth. On software rendering the map's hundreds of thousands of
// points cost far more than the copy.
//
//   draw(renderer, slowScene, fastScene, camera, slowKey):
//     if the camera moved (its matrices or the canvas size changed) since the last frame:
//       render slowScene and fastScene to the screen directly, and forget the target
//     else if the target is stale or slowKey (what the slow layers show) changed:
//       render slowScene into the target (colour + depth texture)
//     clear the screen; draw a full-screen triangle: colour = the target's colour (to the output
//       colour space), gl_FragDepth = the target's depth
//     render fastScene on top (no clear)
//
// The depth copied is the same camera's, so the fast layers hide behind and in front of the
// slow ones as if drawn in one pass (up to the depth texture's precision).

import * as THREE from 'three';

const kVertex = `
varying vec2 vUv;
void main() {
  vUv = uv;
  gl_Position = vec4(position.xy, 0.0, 1.0);
}`;

const kFragment = `
uniform sampler2D colourTexture;
uniform sampler2D depthTexture;
varying vec2 vUv;
void main() {
  gl_FragColor = texture2D(colourTexture, vUv);
  gl_FragDepth = texture2D(depthTexture, vUv).x;
  #include <colorspace_fragment>
}`;

export class LayerCache {
  constructor() {
    this.target = null;
    this.lastKey = null;     // the slowKey the target holds, null: stale
    this.lastCamera = null;  // the camera of the last frame
    this.redraws = 0;  // how often the target was drawn
    this.direct = 0;   // frames drawn directly (the camera moved)
    // A triangle that covers the screen: (-1,-1), (3,-1), (-1,3).
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute([-1, -1, 0, 3, -1, 0, -1, 3, 0], 3));
    geometry.setAttribute('uv', new THREE.Float32BufferAttribute([0, 0, 2, 0, 0, 2], 2));
    this.material = new THREE.ShaderMaterial({
      vertexShader: kVertex, fragmentShader: kFragment,
      uniforms: {colourTexture: {value: null}, depthTexture: {value: null}},
      depthTest: true, depthWrite: true, depthFunc: THREE.AlwaysDepth,
    });
    this.quad = new THREE.Mesh(geometry, this.material);
    this.quad.frustumCulled = false;
    this.quadScene = new THREE.Scene();
    this.quadScene.add(this.quad);
    this.quadCamera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
  }

  draw(renderer, slowScene, fastScene, camera, slowKey) {
    const size = renderer.getDrawingBufferSize(new THREE.Vector2());
    if (!this.target || this.target.width !== size.x || this.target.height !== size.y) {
      if (this.target) this.target.dispose();
      this.target = new THREE.WebGLRenderTarget(size.x, size.y, {
        depthTexture: new THREE.DepthTexture(size.x, size.y, THREE.UnsignedIntType),
      });
      this.material.uniforms.colourTexture.value = this.target.texture;
      this.material.uniforms.depthTexture.value = this.target.depthTexture;
      this.lastKey = null;
    }
    camera.updateMatrixWorld();
    // To 1e-6: OrbitControls.update() moves a still camera by rounding errors.
    const digits = (m) => m.elements.map((x) => x.toFixed(6)).join(',');
    const cameraKey = `${digits(camera.matrixWorld)}|${digits(camera.projectionMatrix)}|${size.x}x${size.y}`;
    const autoClear = renderer.autoClear;
    if (cameraKey !== this.lastCamera) {
      // A moving camera: the cache would be redrawn and copied every frame; draw directly.
      this.lastCamera = cameraKey;
      this.lastKey = null;
      this.direct += 1;
      renderer.autoClear = false;
      renderer.clear();
      renderer.render(slowScene, camera);
      renderer.render(fastScene, camera);
      renderer.autoClear = autoClear;
      return;
    }
    if (slowKey !== this.lastKey) {
      renderer.setRenderTarget(this.target);
      renderer.clear();
      renderer.render(slowScene, camera);
      renderer.setRenderTarget(null);
      this.lastKey = slowKey;
      this.redraws += 1;
    }
    renderer.autoClear = false;
    renderer.clear();
    renderer.render(this.quadScene, this.quadCamera);
    renderer.render(fastScene, camera);
    renderer.autoClear = autoClear;
  }
}
