// The 3D preview: the glTF of the evaluated scene (exported by the Rust server, the same
// code as `inbetween render --format gltf`), an orbit camera, scrubbing and playback, and the
// cages of the lattices that deform the objects (toggleable), whose control points are dragged
// in the plane facing the camera (the edit is reported through `onCagePoint`).
import * as THREE from './vendor/three.module.min.js';
import { OrbitControls } from './vendor/addons/controls/OrbitControls.js';
import { GLTFLoader } from './vendor/addons/loaders/GLTFLoader.js';

export class Preview {
  constructor(canvas, onCagePoint) {
    this.canvas = canvas;
    this.onCagePoint = onCagePoint;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setSize(canvas.width, canvas.height, false);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x141517);
    this.camera = new THREE.PerspectiveCamera(45, canvas.width / canvas.height, 0.05, 2000);
    this.camera.position.set(8, 6, 12);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x333344, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5); sun.position.set(5, 10, 7); this.scene.add(sun);
    this.scene.add(new THREE.GridHelper(20, 20, 0x444444, 0x2a2a2a));
    this.root = null; this.mixer = null; this.fps = 24; this.start = 1; this.frame = 1;
    this.cages = []; this.cageFrames = []; this.cagesVisible = true;
    this.loader = new GLTFLoader();
    this.pick = null; // the dragged control point
    // Capture phase: a press on a control point is the point's, not the orbit camera's.
    canvas.addEventListener('pointerdown', (e) => this.down(e), true);
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    this.render();
  }

  // The canvas point of a pointer event in normalized device coordinates.
  ndc(e) {
    const r = this.canvas.getBoundingClientRect();
    return new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  }

  // The control point of a visible cage within 8 pixels of the pointer (the nearest).
  down(e) {
    if (e.button !== 0 || !this.cagesVisible) return;
    const r = this.canvas.getBoundingClientRect();
    let best = null, bd = 8;
    for (const c of this.cages) {
      c.line.updateWorldMatrix(true, false);
      const a = c.line.geometry.getAttribute('position');
      for (let i = 0; i < a.count; i++) {
        const w = c.line.localToWorld(new THREE.Vector3(a.getX(i), a.getY(i), a.getZ(i)));
        const p = w.clone().project(this.camera);
        const d = Math.hypot((p.x + 1) / 2 * r.width - (e.clientX - r.left), (1 - p.y) / 2 * r.height - (e.clientY - r.top));
        if (p.z < 1 && d < bd) { bd = d; best = { cage: c, index: i, world: w, local: new THREE.Vector3(a.getX(i), a.getY(i), a.getZ(i)) }; }
      }
    }
    if (!best) return;
    e.stopImmediatePropagation(); e.preventDefault();
    this.controls.enabled = false;
    this.canvas.setPointerCapture(e.pointerId);
    const n = this.camera.getWorldDirection(new THREE.Vector3());
    best.plane = new THREE.Plane().setFromNormalAndCoplanarPoint(n, best.world);
    best.to = best.local.clone();
    this.pick = best;
  }

  move(e) {
    const k = this.pick;
    if (!k) return;
    const ray = new THREE.Raycaster();
    ray.setFromCamera(this.ndc(e), this.camera);
    const hit = ray.ray.intersectPlane(k.plane, new THREE.Vector3());
    if (!hit) return;
    k.to = k.cage.line.worldToLocal(hit);
    const a = k.cage.line.geometry.getAttribute('position');
    a.setXYZ(k.index, k.to.x, k.to.y, k.to.z);
    a.needsUpdate = true;
    this.render();
  }

  up(e) {
    const k = this.pick;
    if (!k) return;
    this.pick = null;
    this.controls.enabled = true;
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
    const d = k.to.clone().sub(k.local);
    if (d.length() > 1e-9 && this.onCagePoint) this.onCagePoint(k.cage.name, k.index, [d.x, d.y, d.z]);
  }

  load(buffer, settings) {
    return new Promise((resolve, reject) => {
      this.loader.parse(buffer, '', (gltf) => {
        if (this.root) this.scene.remove(this.root);
        for (const c of this.cages) c.line.removeFromParent();
        this.cages = [];
        this.root = gltf.scene;
        // Objects without geometry get a small marker so their motion is visible.
        const marker = new THREE.BoxGeometry(0.4, 0.4, 0.4);
        const mat = new THREE.MeshStandardMaterial({ color: 0xe8735a });
        const nodes = [];
        this.root.traverse((o) => { if (o !== this.root && !o.isMesh && !o.isCamera && o.children.every((c) => !c.isMesh)) nodes.push(o); });
        for (const o of nodes) if (o.name !== 'camera') o.add(new THREE.Mesh(marker, mat));
        this.scene.add(this.root);
        this.fps = settings.fps; this.start = settings.start;
        this.mixer = new THREE.AnimationMixer(this.root);
        for (const clip of gltf.animations) this.mixer.clipAction(clip).play();
        this.render();
        resolve();
      }, reject);
    });
  }

  // Lattice cages (from /api/cages): one LineSegments per cage, a child of its object's node
  // (the cage is in the object's local space), its points replaced at each frame.
  setCages(data) {
    for (const c of this.cages) c.line.removeFromParent();
    this.cages = [];
    this.cageFrames = data.frames;
    const mat = new THREE.LineBasicMaterial({ color: 0xf2c94c, depthTest: false, transparent: true, opacity: 0.85 });
    for (const c of data.cages) {
      let parent = this.root;
      if (c.object && this.root) this.root.traverse((o) => { if (o.name === c.object && parent === this.root) parent = o; });
      const geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(c.points[0]), 3));
      geo.setIndex(c.edges);
      const line = new THREE.LineSegments(geo, mat);
      line.name = `cage:${c.name}`;
      line.renderOrder = 10;
      line.frustumCulled = false;
      line.visible = this.cagesVisible;
      (parent || this.scene).add(line);
      this.cages.push({ name: c.name, line, points: c.points });
    }
    this.setFrame(this.frame);
  }

  showCages(on) {
    this.cagesVisible = on;
    for (const c of this.cages) c.line.visible = on;
    this.render();
  }

  setFrame(frame) {
    this.frame = frame;
    if (this.mixer) this.mixer.setTime(Math.max(0, (frame - this.start) / this.fps));
    if (this.cages.length) {
      const fs = this.cageFrames;
      const i = Math.max(0, Math.min(fs.length - 1, Math.round(frame - fs[0])));
      for (const c of this.cages) {
        const pos = c.line.geometry.getAttribute('position');
        pos.array.set(c.points[i]);
        pos.needsUpdate = true;
        c.line.geometry.computeBoundingSphere();
      }
    }
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }
}
