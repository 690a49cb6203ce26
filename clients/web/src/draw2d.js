// The top-down view on a canvas: occupancy grid, furniture, ground truth, the robot and its path,
// views and frustums, found objects, the prediction cloud with its lines of sight and the planned
// view. Batched: one path per colour, so 10,000 predictions draw in a few milliseconds.
import { DEFAULT_FRUSTUM, FRUSTUM_EDGES, frustumCorners, rotate, transform, typeColour, yaw } from './geometry.js';

const gridImages = new WeakMap(); // environment -> offscreen canvas of its occupancy grid

function gridImage(grid) {
  if (gridImages.has(grid)) return gridImages.get(grid);
  const c = document.createElement('canvas');
  c.width = grid.width;
  c.height = grid.height;
  const ctx = c.getContext('2d');
  const img = ctx.createImageData(grid.width, grid.height);
  for (let row = 0; row < grid.height; ++row) {
    for (let col = 0; col < grid.width; ++col) {
      const v = grid.cells[row * grid.width + col];
      const shade = v < 0 ? 205 : 255 - Math.round((v / 100) * 200);
      const i = ((grid.height - 1 - row) * grid.width + col) * 4; // row 0 is the bottom
      img.data[i] = img.data[i + 1] = img.data[i + 2] = shade;
      img.data[i + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
  gridImages.set(grid, c);
  return c;
}

// The world rectangle to show: the grid, or everything there is, with a margin.
export function worldBounds(environment, model, extra = []) {
  const g = environment && environment.occupancy_grid;
  if (g && g.width > 0 && g.cells && g.cells.length) {
    return { x0: g.origin[0], y0: g.origin[1], x1: g.origin[0] + g.width * g.resolution, y1: g.origin[1] + g.height * g.resolution };
  }
  const pts = [...extra];
  for (const o of (environment && environment.objects) || []) pts.push(o.pose.position);
  for (const f of (environment && environment.furniture) || []) pts.push(f.pose.position);
  for (const p of (model && model.path) || []) pts.push(p);
  for (const o of Object.values((model && model.found) || {})) pts.push(o.pose.position);
  if (!pts.length) return { x0: -2, y0: -2, x1: 2, y1: 2 };
  const xs = pts.map((p) => p[0]);
  const ys = pts.map((p) => p[1]);
  return { x0: Math.min(...xs) - 1, y0: Math.min(...ys) - 1, x1: Math.max(...xs) + 1, y1: Math.max(...ys) + 1 };
}

// The round length (1, 2 or 5 × a power of ten metres) whose bar is nearest 100 px at `scale`
// pixels per metre.
export function scaleBarMetres(scale) {
  const want = 100 / scale;
  const p = 10 ** Math.floor(Math.log10(want));
  return [1, 2, 5, 10].map((k) => k * p).reduce((a, b) => (Math.abs(b - want) < Math.abs(a - want) ? b : a));
}

export class TopDownView {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.zoom = 1;
    this.pan = [0, 0];
  }

  // World metres -> canvas pixels for `bounds` fitted into the canvas.
  setBounds(b) {
    const w = this.canvas.width;
    const h = this.canvas.height;
    const s = Math.min(w / (b.x1 - b.x0), h / (b.y1 - b.y0)) * 0.95 * this.zoom;
    const cx = (b.x0 + b.x1) / 2 + this.pan[0];
    const cy = (b.y0 + b.y1) / 2 + this.pan[1];
    this.scale = s;
    this.toPx = (x, y) => [w / 2 + (x - cx) * s, h / 2 - (y - cy) * s];
    this.toWorld = (px, py) => [(px - w / 2) / s + cx, -(py - h / 2) / s + cy];
    this.bounds = b;
  }

  draw(scene) {
    const { ctx, canvas } = this;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#f4f4f2';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    this.setBounds(scene.bounds);
    const o = scene.options;
    if (scene.environment) this.drawEnvironment(scene.environment, o.groundTruth);
    this.drawAxes();
    const m = scene.model;
    if (m) {
      if (o.predictions && m.cloud) this.drawCloud(m.cloud, m.active, o.lines);
      this.drawViews(m.views);
      this.drawPath(m.path);
      const f = m.frustum || DEFAULT_FRUSTUM;
      if (o.frustums && m.previousCameras) this.drawFrustums(m.previousCameras, f, 'rgba(90,90,90,0.6)', [4, 4]);
      if (o.frustums && m.cameras) this.drawFrustums(m.cameras, f, 'rgba(0,90,200,0.9)', []);
      if (m.planned) this.drawPlanned(m.planned, f);
      this.drawFound(Object.values(m.found));
      if (m.configuration) this.drawRobot(m.configuration);
    }
    for (const layer of scene.overlays || []) layer(this);
    this.drawLegend(scene);
    this.drawScaleBar();
  }

  // The world's x (red) and y (green) axes at the origin, 1 m long.
  drawAxes() {
    const { ctx } = this;
    const [ox, oy] = this.toPx(0, 0);
    ctx.lineWidth = 2;
    for (const [style, [x, y]] of [['rgb(200,40,40)', this.toPx(1, 0)], ['rgb(0,150,60)', this.toPx(0, 1)]]) {
      ctx.strokeStyle = style;
      ctx.beginPath();
      ctx.moveTo(ox, oy);
      ctx.lineTo(x, y);
      ctx.stroke();
    }
    ctx.lineWidth = 1;
    ctx.fillStyle = '#333';
    ctx.font = '11px sans-serif';
    ctx.fillText('x', this.toPx(1.05, 0)[0], this.toPx(1.05, 0)[1] + 4);
    ctx.fillText('y', this.toPx(0, 1.05)[0] - 3, this.toPx(0, 1.05)[1]);
  }

  // A bar of a round length (0.1, 0.2, 0.5, 1, 2, 5 … m) near 100 px, bottom left.
  drawScaleBar() {
    const { ctx, canvas } = this;
    const metres = scaleBarMetres(this.scale);
    this.scaleBar = metres;
    const px = metres * this.scale;
    const x = 12;
    const y = canvas.height - 14;
    ctx.strokeStyle = '#222';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, y - 5);
    ctx.lineTo(x, y);
    ctx.lineTo(x + px, y);
    ctx.lineTo(x + px, y - 5);
    ctx.stroke();
    ctx.lineWidth = 1;
    ctx.fillStyle = '#222';
    ctx.font = '11px sans-serif';
    ctx.fillText(metres >= 1 ? `${metres} m` : `${Math.round(metres * 100)} cm`, x + px + 6, y);
  }

  // One line per object type on the canvas (found, predicted or placed), in its colour.
  drawLegend(scene) {
    const types = new Set();
    const m = scene.model;
    for (const o of Object.values((m && m.found) || {})) types.add(o.type);
    if (m && m.cloud && scene.options.predictions) for (const t of m.cloud.types) types.add(t);
    if (scene.environment && scene.options.groundTruth) for (const o of scene.environment.objects || []) types.add(o.type);
    this.legend = [...types].sort();
    const { ctx, canvas } = this;
    ctx.font = '11px sans-serif';
    const width = Math.max(0, ...this.legend.map((t) => ctx.measureText(t).width)) + 26;
    const x = canvas.width - width - 8;
    this.legend.forEach((t, i) => {
      const y = 12 + i * 15;
      ctx.fillStyle = 'rgba(255,255,255,0.8)';
      ctx.fillRect(x - 4, y - 6, width + 4, 15);
      ctx.fillStyle = typeColour(t);
      ctx.fillRect(x, y - 3, 10, 10);
      ctx.fillStyle = '#222';
      ctx.fillText(t, x + 16, y + 6);
    });
  }

  drawEnvironment(env, groundTruth) {
    const { ctx } = this;
    const g = env.occupancy_grid;
    if (g && g.width > 0 && g.cells && g.cells.length === g.width * g.height) {
      const [px, py] = this.toPx(g.origin[0], g.origin[1] + g.height * g.resolution);
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(gridImage(g), px, py, g.width * g.resolution * this.scale, g.height * g.resolution * this.scale);
    }
    ctx.strokeStyle = '#6b4f2a';
    ctx.fillStyle = 'rgba(160,120,70,0.35)';
    for (const f of env.furniture || []) this.rectangle(f.pose, f.half_extents[0], f.half_extents[1]);
    if (groundTruth) {
      for (const obj of env.objects || []) {
        const [x, y] = this.toPx(obj.pose.position[0], obj.pose.position[1]);
        ctx.strokeStyle = typeColour(obj.type);
        ctx.lineWidth = 1.5;
        ctx.strokeRect(x - 5, y - 5, 10, 10);
      }
      ctx.lineWidth = 1;
    }
  }

  // A filled and outlined rectangle of half extents (hx, hy) about `pose`, in its xy plane.
  rectangle(pose, hx, hy) {
    const { ctx } = this;
    ctx.beginPath();
    [[1, 1], [-1, 1], [-1, -1], [1, -1]].forEach(([sx, sy], i) => {
      const p = transform(pose, [sx * hx, sy * hy, 0]);
      const [x, y] = this.toPx(p[0], p[1]);
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    ctx.closePath();
    ctx.fill();
    ctx.stroke();
  }

  drawCloud(cloud, active, lines) {
    const { ctx } = this;
    const byType = cloud.types.map(() => []);
    cloud.points.forEach((p, i) => byType[p[0]].push(i));
    if (lines) {
      const len = 0.25;
      for (const [style, wantActive] of [['rgba(0,150,60,0.35)', true], ['rgba(200,40,40,0.25)', false]]) {
        ctx.strokeStyle = style;
        ctx.beginPath();
        cloud.points.forEach((p, i) => {
          const mask = active ? active[i] : p[4];
          (cloud.lines[i] || []).forEach((dir, k) => {
            if (Boolean(mask & (1 << k)) !== wantActive) return;
            const [x0, y0] = this.toPx(p[1], p[2]);
            const [x1, y1] = this.toPx(p[1] + dir[0] * len, p[2] + dir[1] * len);
            ctx.moveTo(x0, y0);
            ctx.lineTo(x1, y1);
          });
        });
        ctx.stroke();
      }
    }
    byType.forEach((indices, t) => {
      ctx.fillStyle = typeColour(cloud.types[t], 0.55);
      ctx.beginPath();
      for (const i of indices) {
        const [x, y] = this.toPx(cloud.points[i][1], cloud.points[i][2]);
        ctx.rect(x - 1.5, y - 1.5, 3, 3);
      }
      ctx.fill();
    });
  }

  drawViews(views) {
    const { ctx } = this;
    ctx.fillStyle = 'rgba(0,90,200,0.5)';
    ctx.beginPath();
    for (const v of views) {
      const [x, y] = this.toPx(v.view.position[0], v.view.position[1]);
      ctx.moveTo(x + 3, y);
      ctx.arc(x, y, 3, 0, 2 * Math.PI);
    }
    ctx.fill();
  }

  drawPath(path) {
    if (path.length < 2) return;
    const { ctx } = this;
    ctx.strokeStyle = 'rgba(40,40,40,0.8)';
    ctx.setLineDash([6, 3]);
    ctx.beginPath();
    path.forEach((p, i) => {
      const [x, y] = this.toPx(p[0], p[1]);
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    ctx.stroke();
    ctx.setLineDash([]);
  }

  drawFrustums(cameras, frustum, style, dash) {
    const { ctx } = this;
    ctx.strokeStyle = style;
    ctx.setLineDash(dash);
    ctx.beginPath();
    for (const cam of cameras) {
      const c = frustumCorners(cam, frustum).map((p) => this.toPx(p[0], p[1]));
      for (const [a, b] of FRUSTUM_EDGES) {
        ctx.moveTo(c[a][0], c[a][1]);
        ctx.lineTo(c[b][0], c[b][1]);
      }
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }

  drawPlanned(planned, frustum) {
    const { ctx } = this;
    this.drawFrustums(planned.cameras.length ? planned.cameras : [planned.view], frustum, 'rgba(230,120,0,0.95)', [2, 2]);
    const [x, y] = this.toPx(planned.view.position[0], planned.view.position[1]);
    ctx.fillStyle = 'rgb(230,120,0)';
    ctx.beginPath();
    ctx.arc(x, y, 5, 0, 2 * Math.PI);
    ctx.fill();
  }

  drawFound(found) {
    const { ctx } = this;
    for (const o of found) {
      const [x, y] = this.toPx(o.pose.position[0], o.pose.position[1]);
      ctx.fillStyle = typeColour(o.type);
      ctx.beginPath();
      ctx.arc(x, y, 6, 0, 2 * Math.PI);
      ctx.fill();
      ctx.strokeStyle = '#000';
      ctx.stroke();
      const a = yaw(o.pose);
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + Math.cos(a) * 10, y - Math.sin(a) * 10);
      ctx.stroke();
    }
    // Labels beside them, each moved down until it overlaps none drawn before it.
    ctx.font = '11px sans-serif';
    const placed = [];
    this.labels = [];
    for (const o of found) {
      const text = o.id && o.id !== '0' ? `${o.type} ${o.id.slice(0, 6)}` : o.type;
      const [x, y] = this.toPx(o.pose.position[0], o.pose.position[1]);
      const w = ctx.measureText(text).width;
      const box = { x: x + 9, y: y - 14, w, h: 13 };
      while (placed.some((b) => box.x < b.x + b.w && b.x < box.x + box.w && box.y < b.y + b.h && b.y < box.y + box.h)) box.y += 13;
      placed.push(box);
      ctx.fillStyle = 'rgba(255,255,255,0.75)';
      ctx.fillRect(box.x - 1, box.y, w + 2, 13);
      ctx.fillStyle = '#111';
      ctx.fillText(text, box.x, box.y + 10);
      this.labels.push({ text, ...box });
    }
  }

  // MILD: a 0.6 m × 0.6 m footprint, the heading, and the PTU's pan as a line from the head.
  drawRobot(c) {
    const { ctx } = this;
    const pose = { position: [c.x, c.y, 0], orientation: [Math.cos(c.theta / 2), 0, 0, Math.sin(c.theta / 2)] };
    ctx.fillStyle = 'rgba(30,30,30,0.25)';
    ctx.strokeStyle = '#111';
    this.rectangle(pose, 0.3, 0.3);
    const [x0, y0] = this.toPx(c.x, c.y);
    const heading = rotate(pose.orientation, [0.45, 0, 0]);
    const [hx, hy] = this.toPx(c.x + heading[0], c.y + heading[1]);
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x0, y0);
    ctx.lineTo(hx, hy);
    ctx.stroke();
    const a = c.theta + c.pan;
    const [px, py] = this.toPx(c.x + Math.cos(a) * 0.7, c.y + Math.sin(a) * 0.7);
    ctx.strokeStyle = 'rgb(0,90,200)';
    ctx.beginPath();
    ctx.moveTo(x0, y0);
    ctx.lineTo(px, py);
    ctx.stroke();
    ctx.lineWidth = 1;
  }
}
