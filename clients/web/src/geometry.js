// Poses as the API writes them: {position: [x, y, z], orientation: [w, x, y, z]} (metres, unit
// quaternion, world frame). Cameras look along their x axis; y spans the horizontal field of view.

export function rotate(q, v) {
  const [w, x, y, z] = q;
  // v + 2w(u × v) + 2u × (u × v), u = (x, y, z)
  const cx = y * v[2] - z * v[1];
  const cy = z * v[0] - x * v[2];
  const cz = x * v[1] - y * v[0];
  return [
    v[0] + 2 * (w * cx + (y * cz - z * cy)),
    v[1] + 2 * (w * cy + (z * cx - x * cz)),
    v[2] + 2 * (w * cz + (x * cy - y * cx)),
  ];
}

export function transform(pose, v) {
  const r = rotate(pose.orientation, v);
  return [r[0] + pose.position[0], r[1] + pose.position[1], r[2] + pose.position[2]];
}

// The yaw (about z) of a pose's x axis.
export function yaw(pose) {
  const f = rotate(pose.orientation, [1, 0, 0]);
  return Math.atan2(f[1], f[0]);
}

// The frustum's 8 corners in the world: near rectangle then far rectangle.
export function frustumCorners(pose, frustum) {
  const tx = Math.tan((frustum.fovx_deg * Math.PI) / 360);
  const ty = Math.tan((frustum.fovy_deg * Math.PI) / 360);
  const out = [];
  for (const d of [frustum.ncp_m, frustum.fcp_m]) {
    for (const [sy, sz] of [[1, 1], [-1, 1], [-1, -1], [1, -1]]) {
      out.push(transform(pose, [d, sy * d * tx, sz * d * ty]));
    }
  }
  return out;
}

// The frustum's 12 edges as corner index pairs.
export const FRUSTUM_EDGES = [
  [0, 1], [1, 2], [2, 3], [3, 0],
  [4, 5], [5, 6], [6, 7], [7, 4],
  [0, 4], [1, 5], [2, 6], [3, 7],
];

// The MILD default (asr-ros) when a session did not report its frustum.
export const DEFAULT_FRUSTUM = { fovx_deg: 30, fovy_deg: 20, ncp_m: 0.4, fcp_m: 1.5 };

// A colour per object type, stable across sessions (a hash of the name on the hue circle).
export function typeColour(type, alpha = 1) {
  let h = 0;
  for (let i = 0; i < type.length; ++i) h = (h * 31 + type.charCodeAt(i)) >>> 0;
  return `hsla(${h % 360}, 70%, 45%, ${alpha})`;
}
