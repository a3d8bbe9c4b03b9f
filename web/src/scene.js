// The three.js scene: renderer, lights, camera with orbit controls, the field the meshes stand
// in, per-instance materials, the grid layout, and render throttling.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

/** True on a software rasterizer (SwiftShader, llvmpipe), where multisampling costs too much. */
function softwareGl() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return false;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return false;
  }
}

const palette = (i, n) => new THREE.Color().setHSL((0.02 + (i * 0.61803398875) % 1) % 1, 0.55, 0.55);

export class View {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !softwareGl() });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setSize(window.innerWidth, window.innerHeight, false);

    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x10141c);
    scene.fog = new THREE.Fog(0x10141c, 50, 200);
    scene.add(new THREE.HemisphereLight(0xdde8ff, 0x2a2418, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.position.set(3, 6, 4);
    scene.add(sun);
    this.scene = scene;
    this.field = new THREE.Group();
    scene.add(this.field);
    this.grid = null;

    this.camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 1000);
    this.camera.position.set(0, 1, 4);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = true;
    this.controls.addEventListener('change', () => { this.needsRender = true; this.cameraMoving = true; });

    this.needsRender = true;
    this.cameraMoving = false;
    this.lastRenderAt = 0;
    this.laidOut = null;
    this.materials = [];
    this.raycaster = new THREE.Raycaster();

    window.addEventListener('resize', () => {
      this.camera.aspect = window.innerWidth / window.innerHeight;
      this.camera.updateProjectionMatrix();
      this.renderer.setSize(window.innerWidth, window.innerHeight, false);
      this.needsRender = true;
    });
  }

  /** Instance i's colour (the per-instance path's material, the GPU field's colour factor). */
  colorOf(i) {
    return i === 0 ? new THREE.Color(0xd94a3a) : palette(i);
  }

  /** The GPU field's material: white, each instance's colour is a factor on it (MotexGpuField.setColor). */
  gpuMaterial() {
    return new THREE.MeshStandardMaterial({ color: 0xffffff, side: THREE.DoubleSide, roughness: 0.65, metalness: 0.05 });
  }

  materialFor(i) {
    if (!this.materials[i]) {
      this.materials[i] = new THREE.MeshStandardMaterial({
        color: this.colorOf(i),
        side: THREE.DoubleSide,
        roughness: 0.65,
        metalness: 0.05,
      });
    }
    return this.materials[i];
  }

  /** Highlights the selected instance (only in a field). */
  updateSelectionLook(instances, selected) {
    instances.forEach((inst, i) => {
      const m = this.materialFor(i);
      const on = instances.length > 1 && i === selected;
      m.emissive.setHex(on ? 0x554400 : 0x000000);
    });
    this.needsRender = true;
  }

  /** Places the instances on a grid on the ground plane and frames the camera (once per layout). */
  layout(topology, instances) {
    const box = topology.boundingBox;
    const size = box.getSize(new THREE.Vector3());
    const centre = box.getCenter(new THREE.Vector3());
    const n = instances.length;
    const cols = Math.ceil(Math.sqrt(n));
    const rows = Math.ceil(n / cols);
    const extent = Math.max(size.x, size.y, size.z, 1e-6);
    const dx = Math.max(size.x * 1.3, extent * 0.5);
    const dz = Math.max(size.z * 1.6, extent * 0.9);
    instances.forEach((inst, i) => {
      if (!inst.mesh) return;
      const c = i % cols;
      const r = Math.floor(i / cols);
      inst.mesh.position.set((c - (cols - 1) / 2) * dx - centre.x, -box.min.y, ((rows - 1) / 2 - r) * dz - centre.z);
    });
    this.gpuLayout = null;
    this._frame(`${topology.textureId}@${topology.version}/${n}`, size, (cols - 1) * dx + size.x, (rows - 1) * dz + size.z, n);
  }

  /**
   * Places a MotexGpuField (its instances at offset(i) on a grid of field.spacing) centred on the
   * ground plane and frames the camera, like layout() does for meshes.
   */
  layoutGpu(field) {
    const g = field.geometry;
    g.computeBoundingBox();   // the topology's positions: one instance at the origin
    const box = g.boundingBox;
    const size = box.getSize(new THREE.Vector3());
    const centre = box.getCenter(new THREE.Vector3());
    const n = field.count;
    const cols = field.columns;
    const rows = Math.ceil(n / cols);
    const sp = field.spacing;
    field.position.set(-((cols - 1) / 2) * sp - centre.x, -box.min.y, -((rows - 1) / 2) * sp - centre.z);
    this.gpuLayout = { field, centre, size, cols, rows, sp };
    this._frame(`gpu:${field.version}/${n}`, size, (cols - 1) * sp + size.x, (rows - 1) * sp + size.z, n);
  }

  /** Frames the camera on a width × depth field of n instances of `size` (once per key). */
  _frame(key, size, width, depth, n) {
    const { camera, controls, scene } = this;
    if (this.laidOut === key) return;
    this.laidOut = key;
    const extent = Math.max(size.x, size.y, size.z, 1e-6);
    const target = new THREE.Vector3(0, size.y * 0.45, 0);
    const radius = 0.5 * Math.sqrt(width * width + depth * depth + size.y * size.y);
    const fov = THREE.MathUtils.degToRad(camera.fov);
    const fit = Math.max(radius / Math.sin(fov / 2), radius / Math.sin(Math.atan(Math.tan(fov / 2) * camera.aspect)));
    const dir = new THREE.Vector3(0.45, 0.5, 1).normalize();
    camera.position.copy(target).addScaledVector(dir, fit * (n === 1 ? 1.2 : 0.95));
    camera.near = fit / 100;
    camera.far = fit * 20;
    camera.updateProjectionMatrix();
    controls.target.copy(target);
    controls.update();
    scene.fog.near = fit * 1.5;
    scene.fog.far = fit * 6;

    const grid = this.grid;
    if (grid) { grid.removeFromParent(); grid.geometry.dispose(); grid.material.dispose(); }
    const span = Math.max(width, depth) * 1.6;
    this.grid = new THREE.GridHelper(span, Math.max(8, Math.round(span / (extent * 0.25))), 0x2c3648, 0x1b2230);
    scene.add(this.grid);
    this.needsRender = true;
  }

  /**
   * The instance whose mesh is under a click at client coordinates (x, y), or null; on the GPU
   * field ({index} of) the grid cell nearest where the ray meets the instances' mid-height plane.
   */
  pick(x, y) {
    const ndc = new THREE.Vector2((x / window.innerWidth) * 2 - 1, -(y / window.innerHeight) * 2 + 1);
    this.raycaster.setFromCamera(ndc, this.camera);
    const gl = this.gpuLayout;
    if (gl && gl.field.parent) {
      const hit = this.raycaster.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 1, 0), -gl.size.y / 2), new THREE.Vector3());
      if (!hit) return null;
      const col = Math.round((hit.x - gl.field.position.x - gl.centre.x) / gl.sp);
      const row = Math.round((hit.z - gl.field.position.z - gl.centre.z) / gl.sp);
      const i = row * gl.cols + col;
      return col >= 0 && col < gl.cols && row >= 0 && i < gl.field.count ? { index: i } : null;
    }
    const hit = this.raycaster.intersectObjects(this.field.children, false)[0];
    return hit?.object.userData.instance || null;
  }

  /**
   * Renders at most at `fps` (software WebGL is slow), except while the camera moves.
   * Returns true when it rendered.
   */
  render(now, fps, instances) {
    if (!this.needsRender || (!this.cameraMoving && now - this.lastRenderAt < 1000 / Math.max(24, fps) - 4)) return false;
    this.needsRender = false;
    this.cameraMoving = false;
    this.lastRenderAt = now;
    for (const inst of instances) inst.prepareRender();
    this.renderer.render(this.scene, this.camera);
    this.lastCalls = this.renderer.info.render.calls;   // draw calls of that frame (test hook)
    return true;
  }
}
