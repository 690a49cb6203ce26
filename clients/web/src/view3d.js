// The 3D view (three.js, served from /ui/vendor): the same model as the top-down view, with
// orbit controls. Rebuilt from the model when it changes; the cloud is one Points object and the
// lines of sight one LineSegments, so 10,000 predictions stay interactive.
import * as THREE from './vendor/three.module.js';
import { OrbitControls } from './vendor/OrbitControls.js';
import { DEFAULT_FRUSTUM, FRUSTUM_EDGES, frustumCorners, typeColour } from './geometry.js';

function colour(type) {
  return new THREE.Color(typeColour(type).replace(/hsla\(([^,]+), ([^,]+), ([^,]+), [^)]+\)/, 'hsl($1, $2, $3)'));
}

function segments(points, colourHex) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: colourHex }));
}

export class SceneView3d {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f4f2);
    this.camera = new THREE.PerspectiveCamera(50, 760 / 560, 0.05, 200);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-4, -6, 6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.8));
    const sun = new THREE.DirectionalLight(0xffffff, 0.8);
    sun.position.set(3, -2, 8);
    this.scene.add(sun);
    this.static = new THREE.Group();
    this.dynamic = new THREE.Group();
    this.scene.add(this.static, this.dynamic);
    this.environment = undefined;
    this.visible = true;
    new ResizeObserver(() => this.resize()).observe(container);
  }

  setVisible(v) {
    this.visible = v;
    if (v) this.resize();
  }

  resize() {
    const w = this.container.clientWidth || 760;
    const h = this.container.clientHeight || 560;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  setEnvironment(env) {
    if (env === this.environment) return;
    this.environment = env;
    this.static.clear();
    if (!env) return;
    const g = env.occupancy_grid;
    if (g && g.width > 0 && g.cells && g.cells.length === g.width * g.height) {
      const data = new Uint8Array(g.width * g.height * 4);
      g.cells.forEach((v, i) => {
        const shade = v < 0 ? 205 : 255 - Math.round((v / 100) * 200);
        data.set([shade, shade, shade, 255], i * 4);
      });
      const tex = new THREE.DataTexture(data, g.width, g.height);
      tex.needsUpdate = true;
      const plane = new THREE.Mesh(new THREE.PlaneGeometry(g.width * g.resolution, g.height * g.resolution), new THREE.MeshBasicMaterial({ map: tex }));
      plane.position.set(g.origin[0] + (g.width * g.resolution) / 2, g.origin[1] + (g.height * g.resolution) / 2, 0);
      this.static.add(plane);
      this.controls.target.set(plane.position.x, plane.position.y, 0.5);
      this.camera.position.set(plane.position.x - 3, plane.position.y - 5, 6);
      this.controls.update();
    }
    for (const f of env.furniture || []) {
      const h = f.half_extents;
      const box = new THREE.Mesh(new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]), new THREE.MeshLambertMaterial({ color: 0xb08a5a, transparent: true, opacity: 0.6 }));
      box.position.set(...f.pose.position);
      const q = f.pose.orientation;
      box.quaternion.set(q[1], q[2], q[3], q[0]);
      this.static.add(box);
    }
    this.truth = new THREE.Group();
    for (const o of env.objects || []) {
      const m = new THREE.Mesh(new THREE.BoxGeometry(0.08, 0.08, 0.08), new THREE.MeshBasicMaterial({ color: colour(o.type), wireframe: true }));
      m.position.set(...o.pose.position);
      this.truth.add(m);
    }
    this.static.add(this.truth);
  }

  update(env, model, options) {
    if (!this.visible) return;
    this.setEnvironment(env);
    if (this.truth) this.truth.visible = options.groundTruth;
    this.dynamic.clear();
    if (model) this.addModel(model, options);
    this.render();
  }

  addModel(m, options) {
    const f = m.frustum || DEFAULT_FRUSTUM;
    if (options.predictions && m.cloud) {
      const pos = new Float32Array(m.cloud.points.length * 3);
      const col = new Float32Array(m.cloud.points.length * 3);
      const colours = m.cloud.types.map(colour);
      m.cloud.points.forEach((p, i) => {
        pos.set([p[1], p[2], p[3]], i * 3);
        const c = colours[p[0]];
        col.set([c.r, c.g, c.b], i * 3);
      });
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
      g.setAttribute('color', new THREE.BufferAttribute(col, 3));
      this.dynamic.add(new THREE.Points(g, new THREE.PointsMaterial({ size: 0.03, vertexColors: true })));
      if (options.lines) {
        const on = [];
        const off = [];
        m.cloud.points.forEach((p, i) => {
          const mask = m.active ? m.active[i] : p[4];
          (m.cloud.lines[i] || []).forEach((d, k) => {
            (mask & (1 << k) ? on : off).push(p[1], p[2], p[3], p[1] + d[0] * 0.2, p[2] + d[1] * 0.2, p[3] + d[2] * 0.2);
          });
        });
        this.dynamic.add(segments(on, 0x00963c), segments(off, 0xc82828));
      }
    }
    if (m.path.length > 1) {
      const g = new THREE.BufferGeometry().setFromPoints(m.path.map((p) => new THREE.Vector3(p[0], p[1], 0.02)));
      this.dynamic.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0x333333 })));
    }
    const frusta = (cams, hex) => {
      const pts = [];
      for (const cam of cams) {
        const c = frustumCorners(cam, f);
        for (const [a, b] of FRUSTUM_EDGES) pts.push(...c[a], ...c[b]);
      }
      this.dynamic.add(segments(pts, hex));
    };
    if (options.frustums && m.cameras) frusta(m.cameras, 0x005ac8);
    if (options.frustums && m.previousCameras) frusta(m.previousCameras, 0x888888);
    if (m.planned) frusta(m.planned.cameras.length ? m.planned.cameras : [m.planned.view], 0xe67800);
    for (const o of Object.values(m.found)) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(0.05, 12, 8), new THREE.MeshLambertMaterial({ color: colour(o.type) }));
      s.position.set(...o.pose.position);
      this.dynamic.add(s);
    }
    if (m.configuration) {
      const c = m.configuration;
      const robot = new THREE.Mesh(new THREE.BoxGeometry(0.6, 0.6, 1.2), new THREE.MeshLambertMaterial({ color: 0x444444, transparent: true, opacity: 0.5 }));
      robot.position.set(c.x, c.y, 0.6);
      robot.rotation.z = c.theta;
      this.dynamic.add(robot);
    }
  }

  render() {
    if (this.visible) this.renderer.render(this.scene, this.camera);
  }
}
