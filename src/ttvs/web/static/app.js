/* ttvs page: the face is animated here, in the browser, from the FAP track the server sends.
 *
 * Per display frame: t = the audio clock (audio.currentTime; a performance.now() timer when the
 * audio cannot play or there is none), FAP values = linear interpolation between the two track
 * frames around t, vertices = neutral + M @ fap (M: the face's sparse FAP -> vertex matrix), then
 * every triangle that moved is drawn from the photo with its own affine transform and clip, and a
 * dark mouth cavity with teeth is drawn inside the inner lip contour. No library, no CDN.
 */
"use strict";

const API = "/api/v1";
const $ = (id) => document.getElementById(id);
const CANVAS_SIZE = 512;
/* Inner lip contour (MPEG-4 FDPs): left corner, upper lip, right corner, lower lip. */
const INNER_LIP = ["2.4", "2.6", "2.2", "2.7", "2.5", "2.9", "2.3", "2.8"];
const OUTER_LIP = ["8.3", "8.5", "8.1", "8.6", "8.4", "8.8", "8.2", "8.7"];
/* FAP curves on the plot: number, name, colour. */
const PLOT_FAPS = [
  [3, "open_jaw", "#b8322a"], [5, "raise_b_midlip", "#1f77b4"], [4, "lower_t_midlip", "#2ca02c"],
  [6, "stretch_l_cornerlip", "#9467bd"], [12, "raise_l_cornerlip", "#8c564b"],
  [16, "push_b_lip", "#e377c2"], [17, "push_t_lip", "#17becf"],
];

const state = {
  face: null,        // normalized face (see normalizeFace)
  photo: null,       // HTMLImageElement
  result: null,      // the /speak payload (or the first streamed sentence's timeline)
  chunks: [],        // {offset, duration, track, audioUrl, urls, display, syllables, ...}
  track: null,       // the first chunk's {fps, n, k, faps, data: Float32Array, colOf}
  syllables: [],     // every chunk's syllables, global times
  total: 0,          // seconds of speech received so far
  cur: -1,           // the chunk whose audio is playing
  streamDone: false,
  playing: false,
  clock: { mode: "none", t0: 0, lastAudioT: -1, lastAudioChange: 0 },
  frameCount: 0,
  framing: null,     // the framing shown (see applyFraming): canvas = photo * scale + (ox, oy)
  scale: 1, ox: 0, oy: 0, viewOffset: [0, 0],
  currentSyllable: -1,
  error: null,
};
window.ttvs = state;  // for the end-to-end test and for curious users
/* Draw the face at one FAP vector (68 values, FAP 1..68): for tests and tools. */
state.renderFaps = (vals) => {
  state.fap.fill(0);
  vals.forEach((v, j) => { state.fap[j + 1] = v; });
  deform();
  draw();
};

/* ---------------------------------------------------------------------------------------- */
/* HTTP                                                                                        */

async function api(path, init) {
  const res = await fetch(API + path, init);
  const ctype = res.headers.get("content-type") || "";
  const body = ctype.includes("json") ? await res.json() : await res.text();
  if (!res.ok) {
    const msg = (body && body.error) || `HTTP ${res.status}`;
    throw new Error(msg);
  }
  return body;
}

function setStatus(msg, isError = false) {
  const el = $("status");
  el.textContent = msg;
  el.classList.toggle("error", isError);
  if (isError) state.error = msg;
}

/* ---------------------------------------------------------------------------------------- */
/* Face                                                                                        */

function pick(obj, ...keys) {
  for (const k of keys) if (obj && obj[k] !== undefined && obj[k] !== null) return obj[k];
  return undefined;
}

/* The server's face JSON -> typed arrays. Accepts the COO matrix as {rows, cols, vals} (or
 * row/col/data); rows 2i / 2i+1 are x / y of vertex i, columns FAP 1..68, px per FAP unit. */
function normalizeFace(doc) {
  const verts = pick(doc, "vertices", "neutral", "neutral_vertices");
  const tris = pick(doc, "triangles", "faces");
  const m = pick(doc, "matrix", "fap_matrix", "deformation", "weights") || {};
  const rows = pick(m, "rows", "row", "i") || [];
  const cols = pick(m, "cols", "col", "j") || [];
  const vals = pick(m, "vals", "values", "data", "v") || [];
  const nV = verts.length;
  const neutral = new Float64Array(2 * nV);
  verts.forEach((p, i) => { neutral[2 * i] = p[0]; neutral[2 * i + 1] = p[1]; });
  const tri = new Uint32Array(tris.length * 3);
  tris.forEach((t, i) => { tri[3 * i] = t[0]; tri[3 * i + 1] = t[1]; tri[3 * i + 2] = t[2]; });
  const fp = doc.feature_points || {};
  const contours = doc.contours || {};
  const lm = doc.landmarks || {};
  let inner = null;
  const up = contours.lip_inner_upper, lo = contours.lip_inner_lower;
  if (Array.isArray(up) && Array.isArray(lo) && up.length >= 3 && lo.length >= 3) {
    // corner -> upper lip -> corner, then back along the lower lip (corners shared)
    inner = up.concat(lo.slice(1, -1).reverse());
  } else if (INNER_LIP.every((k) => fp[k] !== undefined)) {
    inner = INNER_LIP.map((k) => fp[k]);
  }
  const innerUpper = Array.isArray(up) && up.length >= 2 ? up
    : ["2.5", "2.7", "2.2", "2.6", "2.4"].map((k) => fp[k]).filter((v) => v !== undefined);
  const mc = Array.isArray(lm.mouth_center) && lm.mouth_center.length ? lm.mouth_center[0] : null;
  let centerX = mc ? mc[0] : null;
  if (centerX === null && fp["2.2"] !== undefined) centerX = verts[fp["2.2"]][0];
  const outer = OUTER_LIP.every((k) => fp[k] !== undefined) ? OUTER_LIP.map((k) => fp[k]) : null;
  const size = doc.image_size || [doc.width, doc.height];
  return {
    id: doc.id, width: size[0], height: size[1], nV, neutral, tri,
    mRows: Int32Array.from(rows), mCols: Int32Array.from(cols), mVals: Float64Array.from(vals),
    fp, fapu: doc.fapu || {}, inner, outer, photoUrl: doc.photo_url,
    innerUpper, centerX, contours, mouth: doc.mouth || null, mouthModel: null,
    head: doc.head || null, eyes: doc.eyes || null, irises: [],
    framings: doc.framings || {}, defaultFraming: doc.default_framing || "portrait",
  };
}

function loadImage(url) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error("cannot load the face photo"));
    img.src = url;
  });
}

async function loadFace(faceId) {
  const doc = await api("/face" + (faceId ? `?face_id=${faceId}` : ""));
  const face = normalizeFace(doc);
  state.photo = await eyeTexture(await loadImage(face.photoUrl), face);
  state.face = face;
  state.moved = new Uint8Array(face.nV);
  state.verts = new Float64Array(face.neutral);
  state.fap = new Float64Array(69);  // index = FAP number
  applyFraming();
  draw();
}

/* The square of the photo the canvas shows: the server's framing ([x, y, side] in photo pixels,
 * as its videos crop it). Canvas px = (photo px - [x, y]) * scale. */
function applyFraming() {
  const f = state.face;
  if (!f) return;
  const sel = $("framing");
  const name = (sel && sel.value) || f.defaultFraming;
  const c = f.framings[name] || [0, 0, Math.max(f.width, f.height)];
  state.framing = name;
  state.scale = CANVAS_SIZE / c[2];
  state.viewOffset = [c[0], c[1]];  // photo px at the canvas origin (drawMouth reads it)
  // canvas = photo * scale + (ox, oy): a vertex lands where the server's renderer puts it,
  // (v + 0.5 - crop) * scale - 0.5, the convention the mouth interior is drawn in
  state.ox = (0.5 - c[0]) * state.scale - 0.5;
  state.oy = (0.5 - c[1]) * state.scale - 0.5;
  state.mouthRect = mouthRect(f);
}

/* The mouth region in canvas pixels (lip points at rest, extended down for the jaw). */
function mouthRect(face) {
  const idx = (face.outer || face.inner || []);
  if (!idx.length) return [CANVAS_SIZE * 0.3, CANVAS_SIZE * 0.6, CANVAS_SIZE * 0.4, CANVAS_SIZE * 0.25];
  let x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const i of idx) {
    const x = face.neutral[2 * i] * state.scale + state.ox;
    const y = face.neutral[2 * i + 1] * state.scale + state.oy;
    x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
  }
  const w = x1 - x0, h = Math.max(y1 - y0, w * 0.3);
  return [Math.max(0, x0 - 0.1 * w), Math.max(0, y0 - 0.2 * h), 1.2 * w, 2.2 * h];
}

/* vertices = neutral + M @ fap (only the matrix's non-zeros). */
function deform() {
  const f = state.face, V = state.verts, fap = state.fap;
  V.set(f.neutral);
  const R = f.mRows, C = f.mCols, W = f.mVals;
  for (let n = 0; n < R.length; n++) {
    const v = fap[C[n] + 1];
    if (v !== 0) V[R[n]] += W[n] * v;
  }
  const moved = state.moved;
  for (let i = 0; i < f.nV; i++) {
    moved[i] = (Math.abs(V[2 * i] - f.neutral[2 * i]) + Math.abs(V[2 * i + 1] - f.neutral[2 * i + 1])) > 0.02;
  }
}

/* ---------------------------------------------------------------------------------------- */
/* Drawing                                                                                     */

// read back every frame by the mouth pass: a CPU-backed canvas (and no Chromium warning)
const faceCtx = () => $("face").getContext("2d", { willReadFrequently: true });

function draw() {
  const ctx = faceCtx(), f = state.face, img = state.photo;
  if (!f || !img) return;
  const s = state.scale;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = "#333";
  ctx.fillRect(0, 0, CANVAS_SIZE, CANVAS_SIZE);
  ctx.setTransform(1, 0, 0, 1, state.ox, state.oy);  // the framing's square fills the canvas
  ctx.drawImage(img, 0, 0, f.width * s, f.height * s);
  const N = f.neutral, V = state.verts, T = f.tri, moved = state.moved;
  for (let t = 0; t < T.length; t += 3) {
    const a = T[t], b = T[t + 1], c = T[t + 2];
    if (!(moved[a] || moved[b] || moved[c])) continue;
    warpTriangle(ctx, img, s,
      N[2 * a], N[2 * a + 1], N[2 * b], N[2 * b + 1], N[2 * c], N[2 * c + 1],
      V[2 * a], V[2 * a + 1], V[2 * b], V[2 * b + 1], V[2 * c], V[2 * c + 1]);
  }
  drawEyes(ctx, s);
  ctx.setTransform(1, 0, 0, 1, state.ox, state.oy);
  drawMouth(ctx, s);
  turnHead(ctx, s);
  state.frameCount++;
}

/* The eyeballs, as the video draws them (ttvs/render/eyes.py; the face document's "eyes"): the
 * photo the mesh warps has each iris taken out (the sclera filled in behind it, drawn into the
 * texture once), and every frame each iris disc is drawn moved by its eyeball's rotation (FAPs
 * 23-26, 1e-5 rad: the centre moves R sin(angle) along the face's axes, R the eyeball radius),
 * clipped by the lids' current opening: below the upper lid's lash line (at rest, its margin
 * below the eye's own upper edge: the photo's lid rim stays over the iris) and above the lower
 * lid less its margin. */
async function eyeTexture(img, face) {
  const E = face.eyes;
  if (!E || !Array.isArray(E.eyes) || !E.eyes.length) return img;
  const tex = document.createElement("canvas");
  tex.width = img.naturalWidth; tex.height = img.naturalHeight;
  const t = tex.getContext("2d");
  t.drawImage(img, 0, 0);
  for (const e of E.eyes) {
    const [sclera, iris] = await Promise.all([loadImage(e.sclera), loadImage(e.iris)]);
    t.drawImage(sclera, e.origin[0], e.origin[1]);
    face.irises.push({ ...e, img: iris });
  }
  return tex;
}

/* np.interp with a value outside [xp[0], xp[-1]] (no edge there). */
function interpOr(x, xp, yp, outside) {
  if (x < xp[0] || x > xp[xp.length - 1]) return outside;
  return interp(x, xp, yp);
}

function drawEyes(ctx, s) {
  const f = state.face, E = f.eyes, V = state.verts;
  if (!E || !f.irises.length) return;
  const au = E.rad_per_unit || 1e-5, R = E.eyeball_radius || 0;
  const roll = faceRoll(f), c = Math.cos(roll), sn = Math.sin(roll);
  const ox = state.ox, oy = state.oy;
  const chain = (idx) => {  // a vertex chain in canvas px: [xs, ys]
    const xs = idx.map((i) => V[2 * i] * s + ox), ys = idx.map((i) => V[2 * i + 1] * s + oy);
    return [xs, ys];
  };
  for (const e of f.irises) {
    const [fy, fp] = E.gaze_faps[e.side];
    const dx = R * Math.sin(state.fap[fy] * au), dy = R * Math.sin(state.fap[fp] * au);
    // the iris centre (photo px): on the pupil vertex, turned along the face's axes
    const cx = V[2 * e.pupil] + e.offset[0] + c * dx - sn * dy;
    const cy = V[2 * e.pupil + 1] + e.offset[1] + sn * dx + c * dy;
    const [lx, ly] = chain(e.lid), [wx, wy] = chain(e.lower);
    const ext = e.lower_ext && e.lower_ext.length === wy.length ? e.lower_ext.map((d) => d * s) : null;
    const ball = e.ball ? chain(e.ball) : null;
    const mt = Math.max(e.margins[0] - 1, 0) * s, mb = Math.max(e.margins[1] - 1, 0) * s;
    const x0 = Math.max(lx[0], wx[0]), x1 = Math.min(lx[lx.length - 1], wx[wx.length - 1]);
    if (!(x1 > x0)) continue;
    // the opening, sampled every canvas pixel: top = the lash line (or the eye's own edge plus
    // the rim's margin, whichever is lower), bottom = the lower lid less its margin
    const top = [], bot = [];
    const n = Math.max(2, Math.ceil(x1 - x0) + 1);
    for (let k = 0; k < n; k++) {
      const x = x0 + (k * (x1 - x0)) / (n - 1);
      let yt = interpOr(x, lx, ly, Infinity);
      yt = ball ? Math.max(yt, interp(x, ball[0], ball[1]) + mt) : yt + mt;
      const yl = interpOr(x, lx, ly, Infinity);
      let yb = interpOr(x, wx, wy, -Infinity);
      // the photo's lower lid below the mesh's (lower_ext): never more than the gap
      if (ext) yb += Math.min(interp(x, wx, ext), Math.max(yb - yl, 0));
      yb -= mb;
      top.push([x, yt]); bot.push([x, Math.max(yb, yt)]);
    }
    ctx.save();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.beginPath();
    ctx.moveTo(top[0][0], top[0][1]);
    for (const p of top) ctx.lineTo(p[0], p[1]);
    for (let k = bot.length - 1; k >= 0; k--) ctx.lineTo(bot[k][0], bot[k][1]);
    ctx.closePath();
    ctx.clip();
    ctx.setTransform(s, 0, 0, s, ox, oy);
    ctx.drawImage(e.img, cx - e.centre[0], cy - e.centre[1]);
    ctx.restore();
  }
}

/* The head turn (FAPs 48-50, 1e-5 rad), as the video renders it: the finished face is drawn
 * again through the mesh, each vertex moved by w (R(roll) (p - pivot) + pivot - p + axes (yaw,
 * pitch) depth) with the server's head rig (weights 0 on the torso and background). */
function turnHead(ctx, s) {
  const f = state.face, h = f && f.head, box = $("motion");
  if (!h || (box && !box.checked)) return;
  const au = h.rad_per_unit || 1e-5;
  const pitch = state.fap[48] * au, yaw = state.fap[49] * au, roll = state.fap[50] * au;
  if (!pitch && !yaw && !roll) return;
  const canvas = ctx.canvas;
  if (!state.layer) state.layer = document.createElement("canvas");
  const layer = state.layer;
  if (layer.width !== canvas.width || layer.height !== canvas.height) {
    layer.width = canvas.width; layer.height = canvas.height;
  }
  const lctx = layer.getContext("2d");
  lctx.setTransform(1, 0, 0, 1, 0, 0);
  lctx.drawImage(canvas, 0, 0);
  const N = f.neutral, W = h.weights, Dp = h.depth_px, P = h.pivot, A = h.axes;
  const c = Math.cos(-roll), sn = Math.sin(-roll);
  const sx = A[0][0] * yaw + A[0][1] * pitch, sy = A[1][0] * yaw + A[1][1] * pitch;
  const n = f.nV, D = state.headVerts && state.headVerts.length === 2 * n
    ? state.headVerts : (state.headVerts = new Float64Array(2 * n));
  for (let i = 0; i < n; i++) {
    const x = N[2 * i] - P[0], y = N[2 * i + 1] - P[1], w = W[i];
    D[2 * i] = N[2 * i] + w * (c * x - sn * y - x + sx * Dp[i]);
    D[2 * i + 1] = N[2 * i + 1] + w * (sn * x + c * y - y + sy * Dp[i]);
  }
  const ox = state.ox || 0, oy = state.oy || 0;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = "#333";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.setTransform(1, 0, 0, 1, ox, oy);
  ctx.drawImage(state.photo, 0, 0, f.width * s, f.height * s);
  const T = f.tri;
  for (let t = 0; t < T.length; t += 3) {
    const a = T[t], b = T[t + 1], q = T[t + 2];
    if (!(W[a] > 0 || W[b] > 0 || W[q] > 0)) continue;
    layerTriangle(ctx, layer,
      N[2 * a] * s + ox, N[2 * a + 1] * s + oy, N[2 * b] * s + ox, N[2 * b + 1] * s + oy,
      N[2 * q] * s + ox, N[2 * q + 1] * s + oy,
      D[2 * a] * s + ox, D[2 * a + 1] * s + oy, D[2 * b] * s + ox, D[2 * b + 1] * s + oy,
      D[2 * q] * s + ox, D[2 * q + 1] * s + oy);
  }
  ctx.setTransform(1, 0, 0, 1, 0, 0);
}

/* The affine map [a, b, c, d, e, f] (canvas setTransform order) taking the source triangle (s*)
   onto the destination one (d*); null for a degenerate source. */
function triangleAffine(s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y) {
  const dx1 = s1x - s0x, dy1 = s1y - s0y, dx2 = s2x - s0x, dy2 = s2y - s0y;
  const den = dx1 * dy2 - dx2 * dy1;
  if (Math.abs(den) < 1e-9) return null;
  const D1x = d1x - d0x, D1y = d1y - d0y, D2x = d2x - d0x, D2y = d2y - d0y;
  const a = (D1x * dy2 - D2x * dy1) / den, c = (dx1 * D2x - dx2 * D1x) / den;
  const b = (D1y * dy2 - D2y * dy1) / den, d = (dx1 * D2y - dx2 * D1y) / den;
  const e = d0x - a * s0x - c * s0y, f = d0y - b * s0x - d * s0y;
  return [a, b, c, d, e, f];
}

/* One triangle of the canvas-sized layer (s*, canvas px) onto the canvas (d*, canvas px). */
function layerTriangle(ctx, src, s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y) {
  const m = triangleAffine(s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y);
  if (m === null) return;
  const [a, b, c, d, e, f] = m;
  const cx = (d0x + d1x + d2x) / 3, cy = (d0y + d1y + d2y) / 3;
  const g = (x, y) => {  // grown by ~0.7 px around the centroid to hide seams
    const vx = x - cx, vy = y - cy, L = Math.hypot(vx, vy) || 1, k = (L + 0.7) / L;
    return [cx + vx * k, cy + vy * k];
  };
  ctx.save();
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.beginPath();
  let p = g(d0x, d0y); ctx.moveTo(p[0], p[1]);
  p = g(d1x, d1y); ctx.lineTo(p[0], p[1]);
  p = g(d2x, d2y); ctx.lineTo(p[0], p[1]);
  ctx.closePath();
  ctx.clip();
  ctx.setTransform(a, b, c, d, e, f);
  const x0 = Math.max(0, Math.floor(Math.min(s0x, s1x, s2x)) - 2);
  const y0 = Math.max(0, Math.floor(Math.min(s0y, s1y, s2y)) - 2);
  const x1 = Math.min(src.width, Math.ceil(Math.max(s0x, s1x, s2x)) + 2);
  const y1 = Math.min(src.height, Math.ceil(Math.max(s0y, s1y, s2y)) + 2);
  if (x1 > x0 && y1 > y0) ctx.drawImage(src, x0, y0, x1 - x0, y1 - y0, x0, y0, x1 - x0, y1 - y0);
  ctx.restore();
}

/* Draw the photo's triangle (s*) onto the deformed triangle (d*), in photo pixels times s. */
function warpTriangle(ctx, img, s, s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y) {
  const m = triangleAffine(s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y);
  if (m === null) return;
  const [a, b, c, d, e, f] = m;
  // clip to the destination triangle, grown by ~0.7 px around its centroid to hide seams
  const cx = (d0x + d1x + d2x) / 3, cy = (d0y + d1y + d2y) / 3;
  const g = (x, y) => {
    const vx = x - cx, vy = y - cy, L = Math.hypot(vx, vy) || 1, k = (L + 0.7 / s) / L;
    return [(cx + vx * k) * s, (cy + vy * k) * s];
  };
  ctx.save();
  ctx.setTransform(1, 0, 0, 1, state.ox, state.oy);
  ctx.beginPath();
  let p = g(d0x, d0y); ctx.moveTo(p[0], p[1]);
  p = g(d1x, d1y); ctx.lineTo(p[0], p[1]);
  p = g(d2x, d2y); ctx.lineTo(p[0], p[1]);
  ctx.closePath();
  ctx.clip();
  ctx.setTransform(a * s, b * s, c * s, d * s, e * s + state.ox, f * s + state.oy);
  // only the source triangle's bounding box (plus a margin) is drawn
  const x0 = Math.max(0, Math.floor(Math.min(s0x, s1x, s2x)) - 2);
  const y0 = Math.max(0, Math.floor(Math.min(s0y, s1y, s2y)) - 2);
  const x1 = Math.min(img.naturalWidth || img.width, Math.ceil(Math.max(s0x, s1x, s2x)) + 2);
  const y1 = Math.min(img.naturalHeight || img.height, Math.ceil(Math.max(s0y, s1y, s2y)) + 2);
  if (x1 > x0 && y1 > y0) ctx.drawImage(img, x0, y0, x1 - x0, y1 - y0, x0, y0, x1 - x0, y1 - y0);
  ctx.restore();
}

/* The mouth interior: the same model as the server's renderer (ttvs/render/mouth.py), with the
 * same numbers (data/render/mouth.toml) and the face's colours sampled by the server (sclera,
 * lip) and its inner-lip vertex chains, all in the face document's "mouth". Computed per pixel
 * over the opening's bounding box with the same formulas, then blended into the canvas with
 * the same per-column coverage, so the page and the video show the same mouth (tests/web/
 * test_browser.py compares them). Lengths in MNS0 (vertical) and MW0 (horizontal) from the
 * NEUTRAL inner upper lip line. */

const clamp = (x, lo, hi) => Math.max(lo, Math.min(hi, x));

/* np.interp: xp non-decreasing, clamped at both ends. */
function interp(x, xp, fp) {
  const n = xp.length;
  if (x <= xp[0]) return fp[0];
  if (x >= xp[n - 1]) return fp[n - 1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xp[mid] <= x) lo = mid; else hi = mid;
  }
  const d = xp[hi] - xp[lo];
  return d > 0 ? fp[lo] + (fp[hi] - fp[lo]) * (x - xp[lo]) / d : fp[hi];
}

const cummax = (a) => { const o = a.slice(); for (let i = 1; i < o.length; i++) o[i] = Math.max(o[i], o[i - 1]); return o; };
const luma = (c) => 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];

/* Per face and canvas scale: the chains, the neutral lines and the colours (MouthModel.__init__). */
function mouthModel(face, s, off, place) {
  const M = face.mouth;
  if (!M || !M.geometry || !M.teeth || !M.inner_lip) return null;
  let upper = M.upper, lower = M.lower;
  if (!(Array.isArray(upper) && Array.isArray(lower) && upper.length >= 2 && lower.length >= 2)) {
    const c = face.contours || {};
    upper = c.lip_inner_upper; lower = c.lip_inner_lower;
    if (!(Array.isArray(upper) && Array.isArray(lower) && upper.length >= 2)) return null;
  }
  const N = face.neutral;
  const px = (i) => place((N[2 * i] + 0.5 - off[0]) * s - 0.5, (N[2 * i + 1] + 0.5 - off[1]) * s - 0.5);
  const byX = (ch) => (px(ch[0])[0] <= px(ch[ch.length - 1])[0] ? ch : ch.slice().reverse());
  upper = byX(upper); lower = byX(lower);
  const nu = upper.map(px), nl = lower.map(px);
  const mw = (face.fapu.MW0 || 0) * s, mns = (face.fapu.MNS0 || 0) * s;
  if (!(mw > 0 && mns > 0)) return null;
  const C = M.colors, T = M.teeth, W = M.inner_lip, fc = M.face || {};
  const sclera = fc.sclera || C.sclera_default, lip = fc.lip || C.lip_default;
  const L = luma(sclera), k = T.neutral;
  // the eye whites relit to the mouth's light (face_colors "light"), times enamel and ivory
  const lightRatio = fc.light || 1;
  const teeth = sclera.map((v, i) => (k * L + (1 - k) * v) * T.albedo * T.tint[i] * lightRatio);
  // the area any opening can reach (MouthModel.__init__): the box is clipped to it
  let mnx = 1e9, mxx = -1e9, mny = 1e9, mxy = -1e9;
  for (const [x, y] of nu.concat(nl)) { mnx = Math.min(mnx, x); mxx = Math.max(mxx, x); mny = Math.min(mny, y); mxy = Math.max(mxy, y); }
  const xa = Math.floor(mnx - 0.6 * mw), ya = Math.floor(mny - 0.6 * mns);
  const nx = Math.ceil(mxx + 0.6 * mw) + 1 - xa, ny = Math.ceil(mxy + 4.0 * mns) + 1 - ya;
  return {
    M, upper, lower, mw, mns, s, off, teeth, scleraLuma: L, xa, ya, nx, ny,
    innerLip: lip.map((v, i) => v * W.gain[i]),
    nuX: cummax(nu.map((p) => p[0])), nuY: nu.map((p) => p[1]),
    nlX: cummax(nl.map((p) => p[0])), nlY: nl.map((p) => p[1]),
    centerX: 0.5 * (nu[0][0] + nu[nu.length - 1][0]),
    bounds: M.geometry.tooth_boundaries.map((b) => b * mw),
  };
}

const SUBCOLUMNS = [-0.375, -0.125, 0.125, 0.375];

/* The face's roll (types.roll_of): the eye line from the right pupil (3.6) to the left (3.5). */
function faceRoll(face) {
  const fp = face.fp, N = face.neutral;
  if (fp["3.5"] === undefined || fp["3.6"] === undefined) return 0;
  const dx = N[2 * fp["3.5"]] - N[2 * fp["3.6"]], dy = N[2 * fp["3.5"] + 1] - N[2 * fp["3.6"] + 1];
  return dx > 0 ? Math.atan2(dy, dx) : 0;
}

const UPRIGHT_ROLL_RAD = 0.5 * Math.PI / 180;  // as render/renderer.py

function drawMouth(ctx, s) {
  const f = state.face;
  const off = state.viewOffset || [0, 0];  // photo px at the canvas origin (framing)
  const key = `${s},${off[0]},${off[1]}`;
  if (f.mouthKey !== key) {
    f.mouthKey = key;
    f.mouthModel = null;
    f.mouthPatch = null;
    const roll = faceRoll(f);
    if (Math.abs(roll) < UPRIGHT_ROLL_RAD) {
      f.mouthModel = mouthModel(f, s, off, (x, y) => [x, y]);
    } else {
      f.mouthPatch = uprightPatch(f, s, off, roll);
      if (f.mouthPatch) f.mouthModel = mouthModel(f, s, off, f.mouthPatch.toPatch);
    }
  }
  const m = f.mouthModel;
  if (!m) return;
  const V = state.verts;
  const canvasPos = (i) => [(V[2 * i] + 0.5 - off[0]) * s - 0.5, (V[2 * i + 1] + 0.5 - off[1]) * s - 0.5];
  if (!f.mouthPatch) {
    mouthInto(ctx, m, canvasPos);
    return;
  }
  // a tilted face: the interior is drawn upright in a face-aligned patch and turned back into
  // the frame over the opening, as Renderer._draw_mouth_upright does
  const P = f.mouthPatch, A = P.axes;
  const pc = P.canvas.getContext("2d", { willReadFrequently: true });
  pc.setTransform(1, 0, 0, 1, 0, 0);
  pc.clearRect(0, 0, P.w, P.h);
  // patch q' = A^T (p' - 0.5 - c) + c + 0.5 - origin (continuous coordinates)
  const tq = [0, 1].map((k) => -(A[0][k] * (0.5 + P.c[0]) + A[1][k] * (0.5 + P.c[1])) + P.c[k] + 0.5 - P.origin[k]);
  pc.setTransform(A[0][0], A[0][1], A[1][0], A[1][1], tq[0], tq[1]);
  pc.drawImage(ctx.canvas, 0, 0);
  pc.setTransform(1, 0, 0, 1, 0, 0);
  if (!mouthInto(pc, m, (i) => P.toPatch(...canvasPos(i)))) return;
  const ring = m.upper.concat(m.lower.slice().reverse()).map(canvasPos);
  let mnx = 1e9, mxx = -1e9, mny = 1e9, mxy = -1e9;
  for (const [x, y] of ring) { mnx = Math.min(mnx, x); mxx = Math.max(mxx, x); mny = Math.min(mny, y); mxy = Math.max(mxy, y); }
  const W = ctx.canvas.width, H = ctx.canvas.height;
  const x0 = Math.max(Math.floor(mnx) - 2, 0), y0 = Math.max(Math.floor(mny) - 2, 0);
  const x1 = Math.min(Math.ceil(mxx) + 3, W), y1 = Math.min(Math.ceil(mxy) + 3, H);
  const w = x1 - x0, h = y1 - y0;
  if (w <= 0 || h <= 0) return;
  if (!P.back || P.back.width !== w || P.back.height !== h) {
    P.back = document.createElement("canvas");
    P.back.width = w; P.back.height = h;
  }
  const bc = P.back.getContext("2d", { willReadFrequently: true });
  bc.setTransform(1, 0, 0, 1, 0, 0);
  bc.clearRect(0, 0, w, h);
  // box r' = A (q' - 0.5 + origin - c) + c - (x0, y0) + 0.5
  const tb = [0, 1].map((k) => A[k][0] * (-0.5 + P.origin[0] - P.c[0]) + A[k][1] * (-0.5 + P.origin[1] - P.c[1]) + P.c[k] - [x0, y0][k] + 0.5);
  bc.setTransform(A[0][0], A[1][0], A[0][1], A[1][1], tb[0], tb[1]);
  bc.drawImage(P.canvas, 0, 0);
  const drawn = bc.getImageData(0, 0, w, h).data;
  const img = ctx.getImageData(x0, y0, w, h), d = img.data;
  // the opening (pixel centres inside, even-odd), dilated by one pixel: its anti-aliased edge
  const inside = new Uint8Array(w * h);
  for (let r = 0; r < h; r++) {
    const y = y0 + r;
    for (let i = 0; i < w; i++) {
      const x = x0 + i;
      let c = false;
      for (let a = 0, b = ring.length - 1; a < ring.length; b = a++) {
        const [xa, ya] = ring[a], [xb, yb] = ring[b];
        if ((ya > y) !== (yb > y) && x < xa + (y - ya) * (xb - xa) / (yb - ya)) c = !c;
      }
      inside[r * w + i] = c ? 1 : 0;
    }
  }
  for (let r = 0; r < h; r++) {
    for (let i = 0; i < w; i++) {
      let hit = 0;
      for (let dr = -1; dr <= 1 && !hit; dr++) {
        for (let di = -1; di <= 1; di++) {
          const rr = r + dr, ii = i + di;
          if (rr >= 0 && rr < h && ii >= 0 && ii < w && inside[rr * w + ii]) { hit = 1; break; }
        }
      }
      const p = 4 * (r * w + i);
      if (hit && drawn[p + 3] > 0) { d[p] = drawn[p]; d[p + 1] = drawn[p + 1]; d[p + 2] = drawn[p + 2]; }
    }
  }
  ctx.putImageData(img, x0, y0);
}

/* The face-aligned patch around the neutral mouth (Renderer._upright_frame): 2 MW0 wide, from
 * 1.5 MNS0 above to 3.5 MNS0 below the mouth centre; toPatch maps canvas px into it. */
function uprightPatch(face, s, off, roll) {
  const M = face.mouth;
  const upper = (M && M.upper) || (face.contours || {}).lip_inner_upper;
  const lower = (M && M.lower) || (face.contours || {}).lip_inner_lower;
  if (!Array.isArray(upper) || !Array.isArray(lower)) return null;
  const N = face.neutral;
  const ring = upper.concat(lower);
  let cx = 0, cy = 0;
  for (const i of ring) {
    cx += (N[2 * i] + 0.5 - off[0]) * s - 0.5;
    cy += (N[2 * i + 1] + 0.5 - off[1]) * s - 0.5;
  }
  const c = [cx / ring.length, cy / ring.length];
  const mw = (face.fapu.MW0 || 0) * s, mns = (face.fapu.MNS0 || 0) * s;
  const co = Math.cos(roll), si = Math.sin(roll);
  const A = [[co, -si], [si, co]];  // types.rotation: the face's axes in the image
  const origin = [Math.floor(c[0] - mw), Math.floor(c[1] - 1.5 * mns)];
  const w = Math.ceil(2 * mw) + 1, h = Math.ceil(5 * mns) + 1;
  const canvas = document.createElement("canvas");
  canvas.width = w; canvas.height = h;
  // u = A^T (p - c) + c - origin
  const toPatch = (x, y) => {
    const dx = x - c[0], dy = y - c[1];
    return [A[0][0] * dx + A[1][0] * dy + c[0] - origin[0], A[0][1] * dx + A[1][1] * dy + c[1] - origin[1]];
  };
  return { axes: A, c, origin, w, h, canvas, toPatch, back: null };
}

/* Draw the interior into ctx (whose pixels the positions pos(i) are in); false if closed.
 * MouthModel.draw: the opening's box (clipped to the model's area), the contours at 4
 * sub-columns, coverage per column (sub-column by sub-column where a contour is steep), then
 * canvas + coverage x (interior - canvas). */
function mouthInto(ctx, m, pos) {
  const fap = state.fap;
  const up = m.upper.map(pos), lo = m.lower.map(pos);
  // closed lips (shoelace area of upper, then lower reversed)
  const poly = up.concat(lo.slice().reverse());
  let area = 0;
  for (let i = 0; i < poly.length; i++) {
    const [x0, y0] = poly[i], [x1, y1] = poly[(i + 1) % poly.length];
    area += x0 * y1 - x1 * y0;
  }
  if (0.5 * area < m.M.light.min_opening_px2) return false;
  const W = ctx.canvas.width, H = ctx.canvas.height;
  let mnx = 1e9, mxx = -1e9, mny = 1e9, mxy = -1e9;
  for (const [x, y] of poly) { mnx = Math.min(mnx, x); mxx = Math.max(mxx, x); mny = Math.min(mny, y); mxy = Math.max(mxy, y); }
  const x0 = Math.max(Math.floor(mnx), 0, m.xa), x1 = Math.min(Math.ceil(mxx) + 1, W, m.xa + m.nx);
  const y0 = Math.max(Math.floor(mny) - 1, 0, m.ya), y1 = Math.min(Math.ceil(mxy) + 2, H, m.ya + m.ny);
  const w = x1 - x0, h = y1 - y0;
  if (w < 2 || h < 2) return false;
  const uX = cummax(up.map((p) => p[0])), uY = up.map((p) => p[1]);
  const lX = cummax(lo.map((p) => p[0])), lY = lo.map((p) => p[1]);
  const nsub = SUBCOLUMNS.length;
  const yuS = new Float64Array(w * nsub), ylS = new Float64Array(w * nsub);
  const yu = new Float64Array(w), yl = new Float64Array(w);
  let maxOpen = -1e9;
  for (let i = 0; i < w; i++) {
    let su = 0, sl = 0;
    for (let k = 0; k < nsub; k++) {
      const x = x0 + i + SUBCOLUMNS[k], j = i * nsub + k;
      const gap = Math.max(interp(x, m.nlX, m.nlY) - interp(x, m.nuX, m.nuY), 0);
      yuS[j] = interp(x, uX, uY);
      ylS[j] = interp(x, lX, lY) - gap;
      su += yuS[j]; sl += ylS[j];
    }
    yu[i] = 0.25 * su; yl[i] = 0.25 * sl;
    maxOpen = Math.max(maxOpen, yl[i] - yu[i]);
  }
  if (maxOpen <= 0.02) return false;
  const steepPx = m.M.light.steep_px;
  const cov = new Float64Array(w * h);
  let any = false;
  for (let i = 0; i < w; i++) {
    const j0 = i * nsub, j3 = j0 + nsub - 1;
    const steep = Math.abs(yuS[j3] - yuS[j0]) > steepPx || Math.abs(ylS[j3] - ylS[j0]) > steepPx;
    for (let r = 0; r < h; r++) {
      const y = y0 + r;
      let c;
      if (steep) {
        c = 0;
        for (let k = 0; k < nsub; k++) c += clamp(Math.min(y + 0.5, ylS[j0 + k]) - Math.max(y - 0.5, yuS[j0 + k]), 0, 1);
        c /= nsub;
      } else {
        c = clamp(Math.min(y + 0.5, yl[i]) - Math.max(y - 0.5, yu[i]), 0, 1);
      }
      cov[r * w + i] = c;
      if (c > 0) any = true;
    }
  }
  if (!any) return false;
  const img = ctx.getImageData(x0, y0, w, h), d = img.data;
  shadeMouth(m, x0, y0, w, h, yu, yl, fap, (r, i, rgb) => {
    const c = cov[r * w + i];
    if (c <= 0) return;
    const p = 4 * (r * w + i);
    for (let ch = 0; ch < 3; ch++) d[p + ch] = clamp(Math.round(d[p + ch] + c * (rgb[ch] - d[p + ch])), 0, 255);
  });
  ctx.putImageData(img, x0, y0);
  return true;
}

/* MouthModel.tube: the light a protruded opening lets in (mouth.toml [tube]): the view factor
 * of an opening of half height a and half width b from depth d, the key light's level, the
 * upper lip's shadow (depth and length). All neutral without protrusion. */
function mouthTube(M, mns, prot, openH, halfWidth) {
  const U = M.tube, lipShadow = M.light.lip_shadow;
  const rounded = U ? 0.5 * prot - U.rest_push : 0;  // FAP units beyond unrounded speech's push
  if (!(rounded > 0)) return { sky: 1, lit: 1, lipShadow, shadowPx: 0 };
  const fm = mns / 1024, d = U.depth * rounded * fm;
  const a = Math.max(0.5 * openH, 0.5), b = Math.max(halfWidth, 0.5);
  const sky = a / Math.hypot(a, d) * b / Math.hypot(b, d);
  return {
    sky, lit: 1 - U.ambient * (1 - sky), lipShadow: 1 - (1 - lipShadow) * sky * sky,
    shadowPx: U.shadow_length * rounded * fm,
  };
}

/* MouthModel.shade, pixel by pixel: cavity, tongue, lower teeth, gum, upper teeth, inner lips,
 * composed front to back into the weights of the palette (the same order and formulas). */
function shadeMouth(m, x0, y0, w, h, yuA, ylA, fap, put) {
  const M = m.M, G = M.geometry, Lt = M.light, T = M.teeth, Wl = M.inner_lip, C = M.colors;
  const mns = m.mns, mw = m.mw, fm = mns / 1024, fw = mw / 1024;
  const F = (n) => fap[n] || 0;
  const jawDy = Math.max(F(3), 0) * fm, jawDx = -F(15) * fw;
  let openH = 0;
  for (let i = 0; i < w; i++) openH = Math.max(openH, Math.max(ylA[i] - yuA[i], 0));
  const prot = Math.max(F(16), 0) + Math.max(F(17), 0);
  let exposure = Math.min(Math.max(Lt.base + Lt.per_opening * openH / mns, Lt.base), Lt.max);
  const slight = Math.min(prot, 2 * ((M.tube || {}).rest_push || 0));  // unrounded speech's push
  exposure *= 1 - Lt.protrusion_drop * slight / Lt.protrusion_full;
  const halfSpan = Math.max(0.5 * (w - 1), 1), midX = x0 + 0.5 * (w - 1);
  // protruded lips: less light, the upper lip's shadow longer and deeper (MouthModel.tube)
  const tb = mouthTube(M, mns, prot, openH, halfSpan);
  exposure *= tb.lit;
  const cornerDark = 1 - (1 - Lt.corner_dark) * tb.sky;
  const everted = Wl.everted * mns * Math.min(prot / Lt.protrusion_full, 1);
  const UTE = G.upper_teeth_edge, OV = G.teeth_overlap;
  const thrust = clamp(F(45) / 600, -1, 1), roll = F(47) / 512;
  const tipW = G.tip_half_width / G.tongue_half_width * (1 + 0.25 * thrust);
  const bodyMid = G.body_drop * mns - G.body_gain * F(46) * fm;
  const rest = (UTE - OV + G.tongue_rest) * mns + G.tongue_jaw * jawDy;
  const tipH = Math.max(bodyMid + G.tip_gain * F(44) * fm, 0);
  const tipVis = Math.min(tipH / (0.15 * mns), 1);
  const retro = clamp(-F(45) / 100, 0, 1) * clamp(F(44) / 200, 0, 1);
  const idx = m.bounds.map((_, i) => i);
  const toothShade = (dx) => 1 - T.tooth_shade * (0.5 + 0.5 * Math.cos(2 * Math.PI * interp(Math.abs(dx), m.bounds, idx)));
  // the tongue's outline per column first: its edge ramp needs the outline's slope
  const lineA = new Float64Array(w), topA = new Float64Array(w), bodyA = new Float64Array(w), u2A = new Float64Array(w);
  for (let i = 0; i < w; i++) {
    const x = x0 + i, lineY = interp(x, m.nuX, m.nuY);
    const tx = (x - m.centerX - jawDx) / (G.tongue_half_width * mw), tx2 = tx * tx;
    const bodyTop = lineY + (rest + bodyMid) + (G.body_curve - 0.2 * roll) * mns * tx2;
    const u2 = tx2 / (tipW * tipW), bl = Math.max(1 - u2, 0);
    lineA[i] = lineY; bodyA[i] = bodyTop; u2A[i] = u2;
    topA[i] = bodyTop - tipH * bl * bl;
  }
  const rgb = [0, 0, 0], wts = new Float64Array(8);
  const pal = [C.cavity_edge, C.cavity_deep, C.tongue_dark, C.tongue, m.teeth, C.gum, C.shadow, m.innerLip];
  if (tb.sky < 1) {  // MouthModel._tube_palette: what lies behind the teeth, by the view factor
    const k = tb.sky;
    pal[0] = C.cavity_edge.map((v, c) => C.cavity_deep[c] + (v - C.cavity_deep[c]) * k);
    for (const j of [2, 3]) pal[j] = pal[j].map((v) => v * k);
  }
  for (let i = 0; i < w; i++) {
    const x = x0 + i, yu = yuA[i], yl = ylA[i], lineY = lineA[i], dx = x - m.centerX;
    // fixed to the skull: the arch, the teeth one by one, the gum
    const ux = clamp(dx / (G.upper_teeth_half_width * mw), -1.5, 1.5);
    const ring = 0.5 + 0.5 * Math.cos(2 * Math.PI * interp(Math.abs(dx), m.bounds, idx));
    const shade = 1 - T.tooth_shade * ring;
    const corner = ring ** 4 * T.notch * mns;
    const utEdge0 = lineY + UTE * mns * (1 - G.arch * Math.min(ux * ux, 1));
    const utTop = lineY + G.upper_teeth_top * mns, utEdge = utEdge0 - corner;
    const sideU = clamp((1 - Math.abs(ux)) * 4, 0, 1);
    const utLit = shade * (1 - T.side_dark * Math.min(ux * ux, 1));
    // with the jaw: the lower teeth, the tongue
    const lx = clamp((dx - jawDx) / (G.lower_teeth_half_width * mw), -1.5, 1.5);
    const tx = (dx - jawDx) / (G.tongue_half_width * mw), tx2 = tx * tx;
    const ltTop = lineY + ((UTE - OV) * mns + jawDy) + 0.10 * mns * lx * lx;
    const sideL = clamp((1 - Math.abs(lx)) * 4, 0, 1);
    const ltLit = T.lower_gain * toothShade(dx - jawDx) * (1 - T.side_dark * Math.min(lx * lx, 1));
    const top = topA[i], u2 = u2A[i], bl = Math.max(1 - u2, 0);
    const grad = w < 2 ? 0 : i === 0 ? topA[1] - topA[0] : i === w - 1 ? topA[w - 1] - topA[w - 2] : 0.5 * (topA[i + 1] - topA[i - 1]);
    const soft = G.tongue_soft / Math.sqrt(1 + grad * grad);
    const kRim = soft / (G.tongue_soft * G.tongue_rim * mns);
    const tX = (1 - 0.5 * Math.min(tx2, 1)) * (1 - G.retro_dark * retro * Math.min(4 * bl, 1)) * (1 - G.tip_flank * tipVis * Math.min(u2, 1));
    const aSide = clamp((1 - Math.abs(tx)) * G.tongue_side_soft, 0, 1);
    const tRef = Math.max(top, utEdge0);
    const ox = Math.min(Math.abs((x - midX) / halfSpan), 1);
    let lightX = exposure * (1 - cornerDark * ox ** 3);
    if (tb.sky < 1) lightX *= 1 - (1 - tb.sky) * ox * ox;  // the tube's side walls
    const cornerDist = Lt.corner_depth * halfSpan * (1 - ox);
    const hLoc = Math.max(yl - yu, 0);
    const wu = Math.min(Wl.upper_max * mns, Wl.frac * hLoc) + (0.3 + everted);
    const wl = Math.min(Wl.lower_max * mns, Wl.frac * hLoc) + (0.3 + everted);
    for (let r = 0; r < h; r++) {
      const y = y0 + r, dyu = y - yu, dyl = yl - y;
      // the upper teeth and the gum (MouthModel.__init__'s pictures)
      const aGum = clamp(utTop - y + 0.5, 0, 1) * sideU;
      const aUt = clamp(y - utTop + 0.5, 0, 1) * clamp(utEdge - y + 0.5, 0, 1) * sideU;
      const crown = 1 - T.crown_dark * clamp((utEdge0 - y) / (0.5 * mns), 0, 1);
      const tr = T.translucency * clamp(1 - (utEdge - y) / (T.translucent_len * mns), 0, 1);
      const utOwn = aUt * (1 - tr), utLitW = utOwn * utLit * crown;
      const gum = aGum * (1 - aUt), restV = (1 - aUt) * (1 - aGum), back = aUt * tr + restV;
      const light = (1 - tb.lipShadow * Math.exp(-Math.max(dyu - tb.shadowPx, 0) / (Lt.lip_shadow_len * mns))) * lightX;
      const deep = 1 - Math.exp(-Math.max(Math.min(dyu, dyl, cornerDist), 0) / (Lt.cavity_depth * mns));
      const aT = clamp((y - top) * soft + 0.5, 0, 1) * aSide;
      const tLit = (1 - clamp((y - tRef) * (2 / mns), 0, 1)) * tX * clamp((y - top) * kRim + 0.3, 0, 1);
      const aLt = clamp(Math.min(y - (ltTop + corner - 0.5), ltTop + (G.lower_teeth_height * mns + 0.5) - y), 0, 1) * sideL;
      const aWu = clamp(wu - dyu, 0, 1), aWl = clamp(wl - dyl, 0, 1);
      const wetU = 1 - Wl.inward_dark * clamp(dyu / wu, 0, 1);
      const wetL = 1 - Wl.inward_dark * clamp(dyl / wl, 0, 1);
      const kLips = 1 - aWu, wX = kLips * (1 - aWl);
      const wOwn = wX * utOwn, wGum = wX * gum, wLt = wX * restV * aLt;
      const wB = wX * back - wLt, wTg = wB * aT, wCav = wB - wTg;
      wts[1] = wCav * deep; wts[0] = wCav - wts[1];
      const litTg = wTg * light;
      wts[3] = litTg * tLit; wts[2] = litTg - wts[3];
      wts[4] = (wLt * ltLit + wX * utLitW) * light;
      wts[5] = wGum * light;
      wts[6] = (wOwn + wLt + wGum + wTg) * (1 - light);
      wts[7] = aWu * wetU + kLips * aWl * wetL;
      for (let c = 0; c < 3; c++) {
        let v = 0;
        for (let k = 0; k < 8; k++) v += wts[k] * pal[k][c];
        rgb[c] = v;
      }
      put(r, i, rgb);
    }
  }
}

/* ---------------------------------------------------------------------------------------- */
/* Chunks: one per /speak result or per sentence of /speak/stream                              */

function decodeTrack(tr) {
  const bin = atob(tr.data);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const data = new Float32Array(bytes.buffer);
  const colOf = new Int16Array(69).fill(-1);
  tr.faps.forEach((fapNo, j) => { colOf[fapNo] = j; });
  return { fps: tr.fps, n: tr.shape[0], k: tr.shape[1], faps: tr.faps, data, colOf };
}

function wavBlobUrl(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return URL.createObjectURL(new Blob([bytes], { type: "audio/wav" }));
}

/* Add a chunk: {offset, duration, track, audioUrl, urls, display}; times become global. */
function addChunk(ch) {
  const i = state.chunks.length;
  ch.index = i;
  const base = state.syllables.length;
  const off = ch.offset;
  ch.syllables = ch.display.syllables.map((s, j) => ({
    ...s, index: base + j, chunk: i, start_s: s.start_s + off, end_s: s.end_s + off }));
  ch.phones = ch.display.phones.map((p) => ({ ...p, start_s: p.start_s + off, end_s: p.end_s + off }));
  ch.keyframes = ch.display.keyframes.map((k) => ({ ...k, t_s: k.t_s + off }));
  state.chunks.push(ch);
  state.total = off + ch.duration;
  state.syllables.push(...ch.syllables);
  if (i === 0) state.track = ch.track;
  appendSyllables(ch.syllables);
  drawBarBase();
  drawPlotBase();
}

function resetChunks() {
  for (const ch of state.chunks) if (ch.blob) URL.revokeObjectURL(ch.audioUrl);
  state.chunks = [];
  state.syllables = [];
  state.total = 0;
  state.cur = -1;
  state.currentSyllable = -1;
  state.streamDone = false;
  $("syllables").textContent = "";
}

function duration() { return state.total || 0; }

function chunkAt(t) {
  const cs = state.chunks;
  for (let i = cs.length - 1; i >= 0; i--) if (t >= cs[i].offset) return cs[i];
  return cs[0];
}

/* FAP values at global time t (s): linear interpolation between the two track frames around
 * it, in the chunk that covers t. */
function sampleTrack(t) {
  const fap = state.fap;
  fap.fill(0);
  if (!state.chunks.length) return;
  const ch = chunkAt(t), tr = ch.track;
  if (!tr || tr.n === 0) return;
  const x = Math.max(0, Math.min(tr.n - 1, (t - ch.offset) * tr.fps));
  const k0 = Math.floor(x), k1 = Math.min(tr.n - 1, k0 + 1), w = x - k0;
  const r0 = k0 * tr.k, r1 = k1 * tr.k;
  for (let j = 0; j < tr.k; j++) {
    fap[tr.faps[j]] = tr.data[r0 + j] * (1 - w) + tr.data[r1 + j] * w;
  }
}

/* ---------------------------------------------------------------------------------------- */
/* Syllable strip, viseme bar, FAP plot                                                        */

function appendSyllables(list) {
  const box = $("syllables");
  for (const s of list) {
    const el = document.createElement("div");
    el.className = "syl";
    el.dataset.index = s.index;
    el.title = `${s.pinyin}  ${s.start_s.toFixed(2)}-${s.end_s.toFixed(2)} s  ${s.visemes.join(" ")}`;
    el.innerHTML = `<div class="hz"></div><div class="py"></div><div class="vis"></div>`;
    el.querySelector(".hz").textContent = s.text;
    el.querySelector(".py").textContent = s.pinyin_marks || s.pinyin;
    el.querySelector(".vis").textContent = s.visemes.join(" ");
    el.addEventListener("click", () => play(s.start_s));
    box.appendChild(el);
  }
}

function highlight(t) {
  let cur = -1;
  for (const s of state.syllables) {
    if (t >= s.start_s && t < s.end_s) { cur = s.index; break; }
  }
  if (cur === state.currentSyllable) return;
  state.currentSyllable = cur;
  const els = $("syllables").children;
  for (let i = 0; i < els.length; i++) {
    const s = state.syllables[i];
    els[i].classList.toggle("current", s.index === cur);
    els[i].classList.toggle("done", t >= s.end_s);
  }
  const el = cur >= 0 ? els[cur] : null;
  // Keep the current syllable visible inside the strip (it scrolls past 240 px, e.g. on a
  // phone), scrolling only the strip: scrollIntoView would also move the page away from the face.
  if (el) {
    const box = $("syllables");
    const b = box.getBoundingClientRect(), r = el.getBoundingClientRect();
    if (r.top < b.top) box.scrollTop -= b.top - r.top;
    else if (r.bottom > b.bottom) box.scrollTop += r.bottom - b.bottom;
  }
}

const KIND_COLOUR = { initial: "#f0c9a8", final: "#f6d9d3", pause: "#e6e6e6" };

function drawBarBase() {
  const cv = document.createElement("canvas");
  const bar = $("bar");
  cv.width = bar.width; cv.height = bar.height;
  const ctx = cv.getContext("2d"), W = cv.width, H = cv.height, T = duration() || 1;
  ctx.font = "11px system-ui, sans-serif";
  ctx.textBaseline = "middle";
  for (const ch of state.chunks) {
    for (const p of ch.phones) {
      const x0 = (p.start_s / T) * W, x1 = (p.end_s / T) * W;
      ctx.fillStyle = KIND_COLOUR[p.kind] || "#eee";
      ctx.fillRect(x0, 0, x1 - x0, H * 0.55);
      ctx.strokeStyle = "#fff";
      ctx.strokeRect(x0, 0, x1 - x0, H * 0.55);
      if (x1 - x0 > 14) { ctx.fillStyle = "#333"; ctx.fillText(p.label, x0 + 2, H * 0.28); }
    }
    ctx.fillStyle = "#555";
    for (const k of ch.keyframes) ctx.fillRect((k.t_s / T) * W - 0.5, H * 0.55, 1, H * 0.45);
  }
  state.barBase = cv;
}

function drawPlotBase() {
  const cv = document.createElement("canvas");
  const plot = $("plot");
  cv.width = plot.width; cv.height = plot.height;
  const ctx = cv.getContext("2d"), W = cv.width, H = cv.height, T = duration() || 1;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  const first = state.chunks[0].track;
  const shown = PLOT_FAPS.filter(([n]) => first.colOf[n] >= 0);
  let lo = 0, hi = 0;
  for (const ch of state.chunks) {
    const tr = ch.track;
    for (const [n] of shown) {
      const j = tr.colOf[n];
      for (let r = 0; r < tr.n; r++) { const v = tr.data[r * tr.k + j]; lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
  }
  if (hi - lo < 1) { hi += 1; lo -= 1; }
  const pad = 0.05 * (hi - lo);
  lo -= pad; hi += pad;
  const y = (v) => H - ((v - lo) / (hi - lo)) * H;
  ctx.strokeStyle = "#ccc"; ctx.beginPath(); ctx.moveTo(0, y(0)); ctx.lineTo(W, y(0)); ctx.stroke();
  ctx.fillStyle = "#888"; ctx.font = "11px system-ui, sans-serif";
  ctx.fillText(`${Math.round(hi)}`, 2, 11); ctx.fillText(`${Math.round(lo)}`, 2, H - 3);
  ctx.fillText("FAP units", W - 60, 11);
  for (const [n, , colour] of shown) {
    ctx.strokeStyle = colour; ctx.lineWidth = 1.5; ctx.beginPath();
    for (const ch of state.chunks) {
      const tr = ch.track, j = tr.colOf[n];
      for (let r = 0; r < tr.n; r++) {
        const px = ((ch.offset + r / tr.fps) / T) * W, py = y(tr.data[r * tr.k + j]);
        r ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
      }
    }
    ctx.stroke();
  }
  state.plotBase = cv;
  const legend = $("legend");
  legend.textContent = "";
  for (const [n, name, colour] of shown) {
    const sp = document.createElement("span");
    sp.style.setProperty("--c", colour);
    sp.textContent = `${n} ${name}`;
    legend.appendChild(sp);
  }
}

function drawCursors(t) {
  const T = duration() || 1;
  for (const [id, base] of [["bar", state.barBase], ["plot", state.plotBase]]) {
    if (!base) continue;
    const cv = $(id), ctx = cv.getContext("2d");
    ctx.drawImage(base, 0, 0);
    const x = Math.max(0, Math.min(1, t / T)) * cv.width;
    ctx.fillStyle = "#b8322a";
    ctx.fillRect(x - 1, 0, 2, cv.height);
  }
}

/* ---------------------------------------------------------------------------------------- */
/* Side view: the learner's midsagittal drawing (issue 13)                                    */
/*
 * The same model and drawing as the server's ttvs/kernel/sagittal.py (geometry) and
 * ttvs/render/side.py (SideView.frame), evaluated here from the articulator track the /speak
 * answer carries ("articulators": 12 columns per frame, ttvs.types.ARTICULATOR_COLUMNS).
 * Millimetres in a head frame whose origin is the upper incisor's edge, x toward the back of the
 * head, y up; the face looks left. The frame shown at time t is the linear interpolation of the
 * two track frames around t, as for the FAPs (sampleTrack), so the side and front views show the
 * same instant and the slow-motion control slows both. A browser test
 * (tests/web/test_browser_side.py) checks this geometry against Python's point by point, and the
 * picture against the Python render.
 */

const SIDE = {
  view: [-34.0, -50.0, 100.0],  // VIEW_MM: x0, y0, side
  rgb: {
    bg: [250, 250, 247], skin: [240, 214, 192], skin_edge: [150, 110, 90], air: [255, 255, 255],
    nasal: [226, 238, 250], bone: [222, 208, 190], tongue: [214, 92, 110],
    tongue_edge: [140, 40, 60], teeth: [255, 253, 240], teeth_edge: [120, 120, 110],
    lip: [218, 138, 130], velum: [226, 150, 150], arrow: [40, 110, 210], label: [40, 40, 40],
  },
  condyle: [78.0, 22.0],
  jawGlide: 0.2,  // JAW_GLIDE
  apexMm: 2.0, apexSpanRad: 65.0 * Math.PI / 180, curlRad: 1.3, curlApex: 0.6,  // the tip's apex
  curlSpanRad: -30.0 * Math.PI / 180,
  lipCarry: [-2.5, -2.0],
  bulgeBlade: [0.1, 0.0], bulgeDorsum: [0.5, 0.1],
  pharynxX: 62.0,
  columns: ["jaw_open_mm", "lip_aperture_mm", "lip_protrusion_mm", "lip_teeth_gap_mm",
            "tongue_tip_gap_mm", "tongue_blade_gap_mm", "tongue_dorsum_gap_mm", "tongue_tip_curl",
            "velum_open", "tongue_tip_place", "tongue_dorsum_back", "tongue_root_back"],
  // text, its baseline's start (mm), the point its leader line goes to (side.py LABELS)
  labels: [["nasal cavity", [2.0, 31.5], null], ["alveolar ridge", [-33.0, 9.0], [6.4, 10.8]],
           ["hard palate", [-33.0, 14.0], [22.0, 20.0]], ["velum", [40.0, 43.0], [52.0, 21.5]],
           ["tongue", [24.0, -6.0], null], ["teeth", [-33.0, -1.0], [0.2, 2.5]],
           ["lips", [-33.0, 4.0], [-9.0, 9.0]], ["jaw", [-33.0, -40.0], [-8.0, -34.0]],
           ["pharynx", [50.0, -44.0], null]],
};

const v2 = {
  add: (a, b) => [a[0] + b[0], a[1] + b[1]],
  sub: (a, b) => [a[0] - b[0], a[1] - b[1]],
  mul: (a, k) => [a[0] * k, a[1] * k],
  mix: (a, b, w) => [(1 - w) * a[0] + w * b[0], (1 - w) * a[1] + w * b[1]],
};
const clip = (x, lo, hi) => Math.min(hi, Math.max(lo, x));

/* Catmull-Rom curve through pts, n samples per segment (sagittal.spline; centripetal: the
 * tangents sized by the square roots of the neighbours' distances). */
function sideSpline(pts, n = 8, closed = false, centripetal = false) {
  let p;
  const L = pts.length;
  if (closed) p = [pts[L - 1], ...pts, pts[0], pts[1]];
  else p = [v2.sub(v2.mul(pts[0], 2), pts[1]), ...pts, v2.sub(v2.mul(pts[L - 1], 2), pts[L - 2])];
  const out = [];
  const dist = (a, b) => Math.max(Math.hypot(b[0] - a[0], b[1] - a[1]), 1e-9) ** 0.5;
  for (let k = 0; k + 3 < p.length; k++) {
    const p0 = p[k], p1 = p[k + 1], p2 = p[k + 2], p3 = p[k + 3];
    let m1 = null, m2 = null;
    if (centripetal) {
      const d01 = dist(p0, p1), d12 = dist(p1, p2), d23 = dist(p2, p3);
      m1 = [0, 1].map((d) => (p2[d] - p1[d]) + d12 * ((p1[d] - p0[d]) / d01 - (p2[d] - p0[d]) / (d01 + d12)));
      m2 = [0, 1].map((d) => (p2[d] - p1[d]) + d12 * ((p3[d] - p2[d]) / d23 - (p3[d] - p1[d]) / (d12 + d23)));
    }
    for (let i = 0; i < n; i++) {
      const t = i / n, t2 = t * t, t3 = t2 * t;
      if (centripetal) {
        out.push([0, 1].map((d) => (2 * t3 - 3 * t2 + 1) * p1[d] + (t3 - 2 * t2 + t) * m1[d]
          + (-2 * t3 + 3 * t2) * p2[d] + (t3 - t2) * m2[d]));
      } else {
        out.push([0, 1].map((d) => 0.5 * (2 * p1[d] + (-p0[d] + p2[d]) * t
          + (2 * p0[d] - 5 * p1[d] + 4 * p2[d] - p3[d]) * t2
          + (-p0[d] + 3 * p1[d] - 3 * p2[d] + p3[d]) * t3)));
      }
    }
  }
  if (!closed) out.push(p[p.length - 2]);
  return out;
}

/* Unit normals (t_y, -t_x) of a polyline, tangents as numpy.gradient (sagittal._normals). */
function sideNormals(c) {
  const n = c.length;
  return c.map((_, i) => {
    const a = c[Math.max(0, i - 1)], b = c[Math.min(n - 1, i + 1)];
    let dx = b[0] - a[0], dy = b[1] - a[1];
    if (i > 0 && i < n - 1) { dx /= 2; dy /= 2; }
    const L = Math.max(Math.hypot(dx, dy), 1e-12);
    return [dy / L, -dx / L];
  });
}

function sideArgmin(c, p) {
  let best = 0, bd = Infinity;
  c.forEach((q, i) => { const d = Math.hypot(q[0] - p[0], q[1] - p[1]); if (d < bd) { bd = d; best = i; } });
  return best;
}

/* The fixed contours (sagittal's module constants). */
(() => {
  SIDE.roof = sideSpline([[0.6, 0.3], [2.0, 2.6], [3.9, 5.8], [5.2, 8.6], [6.4, 10.8], [8.6, 12.3],
    [11.6, 14.4], [15.5, 17.4], [21.0, 19.6], [28.0, 20.7], [35.0, 20.6], [41.0, 19.8],
    [44.0, 19.2]], 6);
  SIDE.roofN = sideNormals(SIDE.roof);
  SIDE.tipAt = [[2.9, 4.2], [7.4, 11.6], [12.8, 15.3]].map((p) => sideArgmin(SIDE.roof, p));
  SIDE.bladeAt = sideArgmin(SIDE.roof, [18.5, 18.6]);
  SIDE.dorsumHardAt = sideArgmin(SIDE.roof, [33.0, 20.7]);
  SIDE.upperIncisor = sideSpline([[0.0, 0.0], [-0.9, 3.0], [-1.3, 6.5], [-1.1, 10.0], [1.5, 11.6],
    [4.6, 9.4], [3.9, 5.8], [2.0, 2.6], [0.6, 0.3]], 4, true);
  SIDE.palateTop = [[4.6, 9.4], [3.0, 13.5], [6.0, 17.0], [14.0, 21.5], [24.0, 24.0],
    [34.0, 24.5], [44.0, 23.4]];
  SIDE.bone = [...SIDE.roof.slice(18), ...SIDE.palateTop.slice().reverse()];
  SIDE.nasal = sideSpline([[-14.0, 24.0], [-6.0, 33.0], [15.0, 40.0], [42.0, 38.0], [58.0, 33.0],
    [61.0, 27.5], [50.0, 26.5], [40.0, 26.2], [22.0, 25.8], [6.0, 23.0]], 6, true);
  SIDE.headTop = sideSpline([[-8.0, 60.0], [-13.0, 44.0], [-22.0, 36.0], [-31.0, 27.0],
    [-27.5, 20.5], [-12.5, 17.0]], 6);
  SIDE.noseAir = sideSpline([[56.0, -10.0], [57.0, 10.0], [56.0, 30.0], [40.0, 33.0], [10.0, 32.0],
    [-12.0, 27.0], [-24.0, 22.0]], 6);
  SIDE.lowerIncisor = [[1.4, -0.6], [0.5, -3.5], [0.1, -7.0], [0.6, -10.5], [3.4, -11.6],
    [6.0, -10.0], [5.0, -6.0], [3.0, -2.0]];
  SIDE.mandible = [[-8.8, -13.5], [-11.5, -22.0], [-10.5, -29.5], [-3.0, -35.5], [12.0, -38.5],
    [32.0, -40.5], [44.0, -44.0]];
  SIDE.floor = [[6.5, -12.5], [12.0, -21.0], [28.0, -27.5], [43.0, -27.0]];
  SIDE.epiglottis = [[44.0, -28.0], [48.0, -21.0], [51.0, -14.5], [53.0, -13.5], [52.5, -16.0],
    [50.0, -24.0], [48.5, -31.0]];
})();

/* Jaw points at rest rotated about the condyle to open jawMm at the incisors. */
function sideRotJaw(pts, jawMm) {
  const C = SIDE.condyle, e = SIDE.lowerIncisor[0];
  const ang = jawMm / Math.hypot(e[0] - C[0], e[1] - C[1]);
  const c = Math.cos(ang), s = Math.sin(ang);
  return pts.map(([x, y]) => {
    const dx = x - C[0], dy = y - C[1];
    return [C[0] + (c * dx - s * dy) - SIDE.jawGlide * jawMm, C[1] + (s * dx + c * dy)];
  });
}

/* Gap -> how far below the roof a blade / dorsum control point goes (sagittal._lowered). */
function sideLowered(gap, bulge) {
  const g = Math.max(0, gap);
  return g + bulge[0] * Math.min(1, g / 0.7) + bulge[1] * g;
}

/* d turned by ang rad, counter-clockwise (sagittal._turn). */
function sideTurn(d, ang) {
  const c = Math.cos(ang), s = Math.sin(ang);
  return [c * d[0] - s * d[1], s * d[0] + c * d[1]];
}

/* The drawing's contours (mm) for one articulator row (sagittal.geometry). */
function sideGeometry(v) {
  const col = (name) => Number(v[SIDE.columns.indexOf(name)]);
  const jaw = col("jaw_open_mm");
  const lowCtrl = sideRotJaw(SIDE.lowerIncisor, jaw);
  const lowInc = sideSpline(lowCtrl, 4, true);
  const mand = sideRotJaw(SIDE.mandible, jaw);
  const floor = sideRotJaw(SIDE.floor, jaw);
  const prot = col("lip_protrusion_mm");
  const vel = clip(col("velum_open"), 0, 1);
  const vLo = v2.mix([52.0, 20.0], [48.8, 11.5], vel);
  const vTip = v2.mix([60.2, 25.6], [52.6, 4.8], vel);
  const vHi = v2.mix([54.0, 26.2], [55.8, 12.2], vel);
  const rootPt = [44.0, 19.2];
  const velum = sideSpline([rootPt, vLo, vTip, vHi, [44.0, 23.4]], 6);
  const velumOral = sideSpline([[40.0, 20.2], rootPt, vLo, vTip, vHi], 6).slice(6, 19);
  const R = SIDE.roof, RN = SIDE.roofN, T = SIDE.tipAt;
  const place = clip(col("tongue_tip_place"), 0, 2);
  const k = Math.min(Math.floor(place), 1);
  const iTip = Math.floor(T[k] + (place - k) * (T[k + 1] - T[k]) + 0.5);
  const tipGap = Math.max(0, col("tongue_tip_gap_mm"));
  const curl = clip(col("tongue_tip_curl"), 0, 1);
  const A = SIDE.apexMm * (1 + SIDE.curlApex * curl);
  const nRoof = RN[iTip];
  const dRaised = sideTurn([-nRoof[0], -nRoof[1]], -SIDE.curlRad * curl);
  let gTip = Math.min(tipGap, 3.0);
  gTip += curl * (Math.min(1, gTip / 0.7) * (0.11 + 0.03 * gTip) - 0.3 * Math.max(0, 1 - gTip / 0.3));
  const near = v2.add(v2.add(R[iTip], v2.mul(nRoof, gTip)), v2.mul(v2.add(nRoof, dRaised), A));
  const down = clip((tipGap - 3.0) / 3.0, 0, 1) * (1 - curl);
  const face = v2.sub(lowCtrl[6], lowCtrl[5]);
  const faceL = Math.hypot(face[0], face[1]);
  const faceN = [face[1] / faceL, -face[0] / faceL];
  const behindLower = v2.add(v2.add(lowCtrl[6], v2.mul(v2.sub(lowCtrl[5], lowCtrl[6]), 0.4)),
    v2.mul(faceN, 0.3));
  const tip = v2.add(near, v2.mul(v2.sub(behindLower, near), down));
  let d = v2.sub(v2.mul(dRaised, 1 - down), v2.mul(faceN, down));
  d = v2.mul(d, 1 / Math.hypot(d[0], d[1]));
  const upSide = [d[1], -d[0]];
  const centre = v2.sub(tip, v2.mul(d, A));
  const ca = Math.cos(SIDE.apexSpanRad), sa = Math.sin(SIDE.apexSpanRad);
  const span = SIDE.apexSpanRad + SIDE.curlSpanRad * curl;
  const overTip = v2.add(centre, v2.mul(v2.add(v2.mul(d, Math.cos(span)), v2.mul(upSide, Math.sin(span))), A));
  const underTip = v2.add(centre, v2.mul(v2.sub(v2.mul(d, ca), v2.mul(upSide, sa)), A));
  let blade = v2.add(R[SIDE.bladeAt], v2.mul(RN[SIDE.bladeAt], sideLowered(col("tongue_blade_gap_mm"), SIDE.bulgeBlade)));
  const back = clip(col("tongue_dorsum_back"), 0, 1);
  const upperBack = [...R.slice(SIDE.dorsumHardAt, R.length - 1), ...velumOral.slice(1)];
  const ubN = sideNormals(upperBack);
  const j = Math.floor(back * (upperBack.length - 1) * 0.72 + 0.5);
  const dorsum = v2.add(upperBack[j], v2.mul(ubN[j], sideLowered(col("tongue_dorsum_gap_mm"), SIDE.bulgeDorsum)));
  const rootBack = clip(col("tongue_root_back"), 0, 1);
  const root = [45.0 + 9.0 * rootBack, -5.0];
  const rootLow = [45.0 + 5.0 * rootBack, -18.0];
  blade = [Math.max(blade[0], overTip[0] + 3.5), blade[1]];
  const baseFront = v2.add(v2.add(lowCtrl[5], [1.2, -1.8]), v2.mul([2.5, -3.5], 1 - down));
  const flank = v2.sub(underTip, v2.mul(v2.add(v2.mul(d, sa), v2.mul(upSide, ca)), 4.0));
  const third = v2.add(underTip, v2.mul(v2.sub(baseFront, underTip), 1 / 3));
  let under2 = [Math.min(Math.max(flank[0], baseFront[0] + 0.5), Math.max(third[0], flank[0])),
                Math.max(flank[1], baseFront[1] + 2.0)];
  under2 = v2.add(under2, v2.mul(v2.sub(v2.mul(v2.add(underTip, baseFront), 0.5), under2), down));
  const ctrl = [tip, overTip, blade, dorsum, root, rootLow, floor[3], floor[2], floor[1],
                baseFront, under2, underTip];
  const nSeg = 8;
  const tongue = sideSpline(ctrl, nSeg, true, true);
  // lips (sagittal.geometry): the lower lip rides on the jaw, the upper lip's edge above it
  const lt = Math.max(0, col("lip_teeth_gap_mm"));
  const carry = sideRotJaw([SIDE.lipCarry], jaw)[0];
  const sCarry = clip((lt - 3.0) / 5.0, 0, 1);
  const carryL = Math.hypot(carry[0], carry[1]);
  const towards = v2.add(v2.mul([-0.8, -0.6], 1 - sCarry), v2.mul(carry, sCarry / carryL));
  const towardsL = Math.hypot(towards[0], towards[1]);
  const lIn = v2.add(v2.mul(towards, lt / towardsL), [-0.5 * prot, 0.2 * prot]);
  const lTop = v2.add(lIn, [-4.5 - 0.3 * prot, -0.8]);
  const ap = Math.max(0, col("lip_aperture_mm"));
  const w = Math.exp(-ap / 3.0);
  const uLow = [w * lTop[0] + (1 - w) * (-10.0 - prot), Math.min(lTop[1] + ap, 3.0)];
  const lab = sideRotJaw([[0.2, -4.0], [0.3, -9.5], [-1.5, -12.5]], jaw);
  const ls = v2.add(uLow, [-3.3 - 0.2 * prot, 6.5]);
  const nose = [-12.5, 17.0];
  const upperLip = sideSpline([nose, v2.add(v2.mul(v2.add(nose, ls), 0.5), [1.2, 0.0]), ls,
    v2.add(uLow, [-2.9 - 0.2 * prot, 3.0]), uLow, v2.add(uLow, [3.0, 0.6]),
    [Math.min(-2.2, uLow[0] + 6.5), uLow[1] + 2.0], [-1.6, Math.max(uLow[1] + 4.5, 4.5)],
    [-1.7, 10.5], [-3.5, 15.0]], 6, true, true);
  const lowerLip = sideSpline([lTop, v2.add(lTop, [-2.8 - 0.2 * prot, -2.8]),
    v2.add(lTop, [-2.4 - 0.2 * prot, -6.5]), v2.add(mand[0], [0.4, 0.4]),
    v2.add(lab[2], [-1.0, 0.0]), v2.add(lab[1], [-0.9, 0.0]), v2.add(lab[0], [-0.9, 0.0]), lIn,
    v2.add(lIn, [-2.0, 0.4])], 6, true, true);
  let run = upperLip.slice(2 * 6, 5 * 6 + 1);
  let inner = sideSpline([run[run.length - 1], v2.add(uLow, [1.2, 3.0]), v2.add(ls, [2.3, -1.0]),
    run[0]], 4);
  const upperRed = [...run, ...inner.slice(1, -1)];
  run = [...lowerLip.slice(8 * 6), ...lowerLip.slice(0, 2 * 6 + 1)];
  inner = sideSpline([run[run.length - 1], v2.add(lTop, [1.0 - 0.3 * prot, -3.5]), run[0]], 4);
  const lowerRed = [...run, ...inner.slice(1, -1)];
  const m = ctrl.length * nSeg;
  return {
    velum, velum_oral: velumOral, tongue,
    tongue_tip: [...tongue.slice(m - 2 * nSeg), ...tongue.slice(0, nSeg + 1)],
    tongue_blade: tongue.slice(nSeg + nSeg / 2, 2 * nSeg + nSeg / 2 + 1),
    tongue_dorsum: tongue.slice(2 * nSeg + nSeg / 2, 5 * nSeg + 1),
    upper_lip: upperLip, lower_lip: lowerLip, upper_red: upperRed, lower_red: lowerRed,
    upper_edge: upperLip.slice(0, 7 * 6 + 1),
    lower_edge: [...lowerLip.slice(6 * 6), ...lowerLip.slice(0, 3 * 6 + 1)],
    epiglottis: sideSpline(SIDE.epiglottis.map((p) => [p[0] + 4.0 * (rootBack - 0.5), p[1]]), 4, true),
    tongue_surface: [...tongue.slice(10 * nSeg), ...tongue.slice(0, 6 * nSeg + 1)],
    lower_incisor: lowInc, mandible: mand, floor,
    tip: [tip], blade: [blade], dorsum: [dorsum], u_low: [uLow], l_top: [lTop],
    upper_inner: upperLip.slice(4 * 6, 7 * 6 + 1),
    lower_inner: [...lowerLip.slice(6 * 6), lowerLip[0]],
  };
}

/* One frame of the side view into ctx (size px square; side.py SideView.frame). */
function drawSide(ctx, v, size = CANVAS_SIZE, labels = false) {
  const g = sideGeometry(v), C = SIDE.rgb, sc = size / SIDE.view[2];
  const ox = -SIDE.view[0], oy = SIDE.view[1] + SIDE.view[2];
  // OpenCV's pixel centres are at integers, the canvas's at +0.5; 1/16 px like cv2's shift=4
  const px = (p) => [Math.round((p[0] + ox) * sc * 16) / 16 + 0.5,
                     Math.round((oy - p[1]) * sc * 16) / 16 + 0.5];
  const css = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;
  // cv2's LINE_AA strokes cover ~0.75 px more than their thickness (measured against side.py:
  // the mean difference of the pictures falls from 2.1 to 1.3 levels)
  const width = (thick) => Math.max(1, Math.round((thick * size) / 400)) + 0.75;
  const path = (pts, closed) => {
    ctx.beginPath();
    pts.forEach((p, i) => { const q = px(p); i ? ctx.lineTo(q[0], q[1]) : ctx.moveTo(q[0], q[1]); });
    if (closed) ctx.closePath();
  };
  const fill = (pts, rgb, edge = null, thick = 1) => {
    path(pts, true);
    ctx.fillStyle = css(rgb);
    ctx.fill("evenodd");  // cv2.fillPoly's rule
    if (edge) { ctx.strokeStyle = css(edge); ctx.lineWidth = width(thick); ctx.stroke(); }
  };
  const line = (pts, rgb, thick = 1, closed = false) => {
    path(pts, closed);
    ctx.strokeStyle = css(rgb); ctx.lineWidth = width(thick); ctx.stroke();
  };
  ctx.save();
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.lineJoin = "round"; ctx.lineCap = "round";
  // the layer that never moves (SideView._static)
  ctx.fillStyle = css(C.bg);
  ctx.fillRect(0, 0, size, size);
  fill([...SIDE.headTop, [-4.0, 12.0], [-4.0, 6.0], [100.0, 6.0], [100.0, 60.0]], C.skin);
  line(SIDE.headTop, C.skin_edge, 1.5);
  fill(SIDE.nasal, C.nasal, C.skin_edge, 1.0);
  // the moving parts
  const mand = g.mandible, lo = g.lower_incisor, fl = g.floor;
  const jawLine = sideSpline([...mand, [50.0, -52.0], [46.0, -75.0]], 6);
  fill([[-12.5, 17.0], [-4.0, 12.0], [-4.0, -8.0], ...jawLine, [100.0, -75.0], [100.0, 8.0],
        [-4.0, 8.0]], C.skin);
  line(jawLine, C.skin_edge, 1.5);
  const nLo = lo.length / 8;
  fill([...g.upper_inner, [-0.9, 3.0], [0.0, 0.0], ...SIDE.roof, [SIDE.pharynxX, 26.0],
        [SIDE.pharynxX, -52.0], [50.0, -52.0], ...fl.slice().reverse(),
        ...lo.slice(6 * nLo, 7 * nLo + 1).reverse(), ...lo.slice(0, nLo + 1), ...g.lower_inner],
       C.air);
  line([[SIDE.pharynxX, 27.0], [SIDE.pharynxX, -72.0]], C.skin_edge, 2);
  fill(g.epiglottis, C.skin, C.skin_edge, 1.0);
  fill(g.tongue, C.tongue);
  line(g.tongue_surface, C.tongue_edge, 1.5);
  fill(SIDE.bone, C.bone, C.skin_edge, 1.0);
  fill(g.velum, C.velum, C.skin_edge, 1.0);
  fill(SIDE.upperIncisor, C.teeth, C.teeth_edge, 1.0);
  fill(lo, C.teeth, C.teeth_edge, 1.0);
  fill(g.upper_lip, C.skin);
  fill(g.lower_lip, C.skin);
  fill(g.upper_red, C.lip);
  fill(g.lower_red, C.lip);
  line(g.upper_edge, C.skin_edge, 1.0);
  line(g.lower_edge, C.skin_edge, 1.0);
  if (Number(v[SIDE.columns.indexOf("velum_open")]) > 0.5) {  // air through the nose
    line(SIDE.noseAir, C.arrow, 2.0);
    const e = SIDE.noseAir[SIDE.noseAir.length - 1];
    fill([e, v2.add(e, [4.0, 4.0]), v2.add(e, [5.0, -2.0])], C.arrow);
  }
  if (labels) {
    ctx.fillStyle = css(C.label);
    ctx.font = `${Math.max(9, Math.round(size / 40))}px system-ui, sans-serif`;
    for (const [text, at, to] of SIDE.labels) {
      const q = px(at);
      ctx.fillText(text, q[0], q[1]);
      if (to) {
        const start = [at[0] + (ctx.measureText(text).width + 3) / sc, at[1] + 0.8];
        line([start, to], C.label, 0.5);
      }
    }
  }
  ctx.restore();
}

function decodeArticulators(a) {
  if (!a) return null;
  const bin = atob(a.data);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return { fps: a.fps, n: a.shape[0], k: a.shape[1], columns: a.columns,
           data: new Float32Array(bytes.buffer) };
}

/* Articulator row at global time t: linear interpolation between the two frames around it. */
function sampleArticulators(t) {
  const out = new Float64Array(SIDE.columns.length);
  if (!state.chunks.length) return null;
  const ch = chunkAt(t), a = ch.arts;
  if (!a || a.n === 0) return null;
  const x = Math.max(0, Math.min(a.n - 1, (t - ch.offset) * a.fps));
  const k0 = Math.floor(x), k1 = Math.min(a.n - 1, k0 + 1), w = x - k0;
  for (let j = 0; j < a.k; j++) out[j] = a.data[k0 * a.k + j] * (1 - w) + a.data[k1 * a.k + j] * w;
  return out;
}

function viewMode() { return ($("view") && $("view").value) || "front"; }

/* Show the chosen views (front / side / both) and lay them out. */
function applyView() {
  const m = viewMode();
  $("face").hidden = m === "side";
  $("side").hidden = m === "front";
  $("stage").classList.toggle("view-both", m === "both");
}

/* The side canvas at global time t (nothing to do when it is hidden). */
function drawSideAt(t) {
  if (viewMode() === "front") return;
  const v = sampleArticulators(t);
  if (!v) return;
  drawSide($("side").getContext("2d"), v, CANVAS_SIZE, $("side-labels").checked);
  state.sideValues = v;
  state.sideCount = (state.sideCount || 0) + 1;
}

/* The views at global time t: the face (unless only the side is shown) and the side. */
function drawViews(t) {
  if (viewMode() !== "side") {
    sampleTrack(t);
    deform();
    draw();
  }
  drawSideAt(t);
}

state.side = { geometry: sideGeometry, draw: drawSide, sample: sampleArticulators };
/* Draw the side view at one articulator row (12 values): for tests and tools. */
state.renderSide = (vals, labels = false) => {
  drawSide($("side").getContext("2d"), vals, CANVAS_SIZE, labels);
};

/* ---------------------------------------------------------------------------------------- */
/* Clock and playback                                                                          */

const audio = $("audio");

function speed() { return Number($("speed").value) || 1; }

/* Global seconds into the utterance. The audio element of the current chunk is the clock while
 * it plays and advances; otherwise (no audio, autoplay refused, no audio device, the next chunk
 * still loading) a timer at the chosen speed, kept in step with the audio whenever it runs. */
function now() {
  const c = state.clock, tNow = performance.now();
  const ch = state.chunks[state.cur];
  if (c.mode === "audio" && ch && !audio.paused && !audio.ended) {
    const at = audio.currentTime;
    if (at !== c.lastAudioT) { c.lastAudioT = at; c.lastAudioChange = tNow; }
    if (tNow - c.lastAudioChange < 400) {
      const t = ch.offset + at;
      c.t0 = tNow - (t * 1000) / speed();
      return t;
    }
    c.mode = "timer";  // audio stalled: go on with the timer
    $("clock-note").textContent = "audio clock stalled: timed by the page";
  }
  return ((tNow - c.t0) / 1000) * speed();
}

function anchor(t) { state.clock.t0 = performance.now() - (t * 1000) / speed(); }

/* Make chunk i current at local time `local` (s): its audio (if any) starts there. */
async function startChunk(i, local) {
  const ch = state.chunks[i], c = state.clock;
  state.cur = i;
  setDownloads(ch.urls, state.chunks.length > 1 ? i : -1);
  c.mode = "timer";
  anchor(ch.offset + local);
  if (!ch.audioUrl) {
    $("clock-note").textContent = "engine without audio: timed by the page";
    return;
  }
  audio.muted = $("mute").checked;
  audio.preservesPitch = true;
  try {
    if (!audio.src.endsWith(ch.audioUrl)) audio.src = ch.audioUrl;
    audio.playbackRate = speed();
    audio.currentTime = local;
    await audio.play();
    if (state.cur === i && state.playing) {
      c.mode = "audio";
      c.lastAudioT = -1;
      c.lastAudioChange = performance.now();
      $("clock-note").textContent = "";
    }
  } catch (err) {
    if (state.cur === i) {
      $("clock-note").textContent = `audio could not play here: timed by the page (${err.name})`;
    }
  }
}

function tick() {
  if (!state.playing) return;
  let t = now();
  const ch = state.chunks[state.cur];
  if (ch && t >= ch.offset + ch.duration) {
    const next = state.chunks[state.cur + 1];
    if (next) {
      startChunk(state.cur + 1, Math.max(0, t - next.offset));
    } else if (state.streamDone) {
      t = duration();
      state.playing = false;
    } else {  // the next sentence is still on its way: hold the last frame
      t = ch.offset + ch.duration;
      anchor(t);
      $("clock-note").textContent = "waiting for the next sentence…";
    }
  }
  drawViews(t);
  highlight(t);
  drawCursors(t);
  state.t = t;
  if (state.playing) requestAnimationFrame(tick);
  else { $("replay").disabled = false; audio.pause(); }
}

function play(from = 0) {
  if (!state.chunks.length) return;
  const wasPlaying = state.playing;
  state.playing = true;
  const ch = chunkAt(from);
  startChunk(ch.index, Math.max(0, from - ch.offset));
  if (!wasPlaying) requestAnimationFrame(tick);
}

/* Show the frame at t (s), paused (tests, and clicking the plot). */
function seek(t) {
  state.playing = false;
  audio.pause();
  drawViews(t);
  highlight(t);
  drawCursors(t);
  state.t = t;
}
state.seek = seek;

/* The time of the widest mouth opening (largest FAP 3 open_jaw), for a still. */
state.widestOpen = () => {
  let best = 0, bestV = -Infinity;
  for (const ch of state.chunks) {
    const tr = ch.track;
    if (tr.colOf[3] < 0) continue;
    for (let r = 0; r < tr.n; r++) {
      const v = tr.data[r * tr.k + tr.colOf[3]];
      if (v > bestV) { bestV = v; best = ch.offset + r / tr.fps; }
    }
  }
  return best;
};

/* ---------------------------------------------------------------------------------------- */
/* Speak                                                                                       */

/* Texts longer than this are streamed sentence by sentence. */
const STREAM_CHARS = 120;

function requestBody() {
  const src = $("text").value.trim();
  const body = {
    engine: $("engine").value || undefined,
    interp: $("interp").value || undefined,
    fps: Number($("fps").value),
    alpha: Number($("alpha").value),
    beta0: Number($("beta0").value),
    beta0_if: Number($("beta0_if").value),
    beta0_fi: Number($("beta0_fi").value),
    rate: Number($("rate").value),
    blink: $("blink").checked,
    still: $("motion") ? !$("motion").checked : undefined,
  };
  if ($("is-pinyin").checked) body.pinyin = src; else body.text = src;
  return body;
}

function setDownloads(r, sentence = -1) {
  const own = state.face && state.face.id && state.face.id !== "default";
  let mp4 = own && r.video_url ? `${r.video_url}?face_id=${state.face.id}` : r.video_url;
  if (mp4 && state.framing && state.framing !== state.face.defaultFraming) {
    mp4 += (mp4.includes("?") ? "&" : "?") + `framing=${state.framing}`;
  }
  const links = { "dl-mp4": mp4, "dl-wav": r.audio_url, "dl-fap": r.fap_url,
                  "dl-json": r.json_url, "dl-textgrid": r.textgrid_url };
  for (const [id, url] of Object.entries(links)) {
    const a = $(id);
    if (url) {
      a.href = url + (url.includes("?") ? "&" : "?") + "download=true";
      a.classList.remove("disabled");
    }
    else { a.removeAttribute("href"); a.classList.add("disabled"); }
  }
  // every other format of the server's exporter registry (ARKit, OVR, Rhubarb, Azure, ...)
  const fixed = ["wav", "fap", "json", "TextGrid"];
  $("dl-more").replaceChildren(...(r.downloads || []).filter((d) => !fixed.includes(d.ext))
    .map((d) => Object.assign(document.createElement("a"), {
      className: "button", href: `${d.url}?download=true`, textContent: d.label,
      title: d.title, download: "" })));
  $("dl-note").textContent = sentence >= 0 ? `(sentence ${sentence + 1})` : "";
}

async function waitAudio(url) {
  if (!url) return;
  audio.src = url;
  await new Promise((resolve) => {
    let done = false;
    const fin = () => { if (!done) { done = true; resolve(); } };
    audio.addEventListener("canplaythrough", fin, { once: true });
    audio.addEventListener("error", fin, { once: true });
    setTimeout(fin, 3000);
    audio.load();
  });
}

async function speakWhole(body) {
  const r = await api("/speak", {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  });
  return showResult(r);
}

/* The user's recording and its text: the server aligns them; the face speaks the recording. */
async function speakRecording(body) {
  const file = $("recording").files[0];
  if (!file) throw new Error("choose your recording first (WAV, FLAC or OGG)");
  const form = new FormData();
  form.append("audio", file);
  delete body.engine;  // the recording is the voice
  delete body.rate;
  form.append("request", JSON.stringify(body));
  return showResult(await api("/speak/recording", { method: "POST", body: form }));
}

async function showResult(r) {
  state.result = r;
  await waitAudio(r.audio_url);
  addChunk({ offset: 0, duration: r.duration_s, track: decodeTrack(r.track),
             arts: decodeArticulators(r.articulators),
             audioUrl: r.audio_url, urls: r, display: r.display });
  state.streamDone = true;
  return r;
}

/* NDJSON from /speak/stream: play the first sentence as soon as it arrives. */
async function speakStream(body) {
  const res = await fetch(API + "/speak/stream", {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  });
  if (!res.ok) {
    let msg = `HTTP ${res.status}`;
    try { msg = (await res.json()).error || msg; } catch (e) { /* not JSON */ }
    throw new Error(msg);
  }
  const reader = res.body.getReader();
  const dec = new TextDecoder();
  let buf = "";
  const handle = (line) => {
    if (!line.trim()) return;
    const c = JSON.parse(line);
    if (c.error) throw new Error(`sentence ${c.index + 1}: ${c.error}`);
    if (c.done) { state.streamDone = true; return; }
    const ch = { offset: c.offset_s, duration: c.duration_s, track: decodeTrack(c.track),
                 arts: decodeArticulators(c.articulators),
                 audioUrl: c.audio_wav_base64 ? wavBlobUrl(c.audio_wav_base64) : null,
                 blob: !!c.audio_wav_base64, urls: c.timeline, display: c.display };
    if (!state.result) state.result = c.timeline;
    addChunk(ch);
    setStatus(`streaming: ${state.chunks.length} sentence(s), ${duration().toFixed(1)} s so far`);
    if (ch.index === 0) { $("replay").disabled = false; play(0); }
  };
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buf += dec.decode(value, { stream: true });
    let nl;
    while ((nl = buf.indexOf("\n")) >= 0) {
      handle(buf.slice(0, nl));
      buf = buf.slice(nl + 1);
    }
  }
  handle(buf);
  state.streamDone = true;
}

async function speak(event, fromRecording = false) {
  const btn = fromRecording ? $("speak-recording") : $("speak");
  btn.disabled = true;
  state.playing = false;
  audio.pause();
  state.error = null;
  state.result = null;
  resetChunks();
  setStatus(fromRecording ? "aligning your recording to the text…" : "synthesizing…");
  const t0 = performance.now();
  try {
    const body = requestBody();
    const src = body.text !== undefined ? body.text : body.pinyin;
    if (!fromRecording && src.length > STREAM_CHARS) {
      await speakStream(body);
      setStatus(`${state.syllables.length} syllables in ${state.chunks.length} sentences, ` +
                `${duration().toFixed(2)} s (streamed)`);
    } else {
      const r = fromRecording ? await speakRecording(body) : await speakWhole(body);
      const ms = Math.round(performance.now() - t0);
      setStatus(`${r.display.syllables.length} syllables, ${r.duration_s.toFixed(2)} s, ` +
                `${r.track.n_frames} frames at ${r.track.fps} fps (${ms} ms)`);
      $("replay").disabled = false;
      play(0);
    }
  } catch (err) {
    setStatus(err.message, true);
  } finally {
    btn.disabled = false;
  }
}

function refreshDownloads() {
  const ch = state.chunks[Math.max(0, state.cur)];
  if (ch) setDownloads(ch.urls, state.chunks.length > 1 ? ch.index : -1);
}

/* A photo of the user's -> POST /faces (fitted on the server) -> the page animates that face. */
async function uploadFace() {
  const file = $("photo").files[0];
  if (!file) return;
  if (state.maxUpload && file.size > state.maxUpload) {
    setStatus(`the photo is over ${Math.round(state.maxUpload / 1048576)} MB`, true);
    return;
  }
  setStatus("fitting the face mesh to your photo…");
  try {
    const form = new FormData();
    form.append("photo", file);
    const r = await api("/faces", { method: "POST", body: form });
    await loadFace(r.face_id);
    refreshDownloads();
    setStatus("your face is ready: Speak!");
  } catch (err) {
    setStatus(err.message, true);
  }
}

/* ---------------------------------------------------------------------------------------- */
/* Start                                                                                       */

async function init() {
  for (const id of ["alpha", "beta0", "beta0_if", "beta0_fi", "rate"]) {
    const inp = $(id), out = $(id + "-out");
    const show = () => { out.textContent = inp.value; };
    inp.addEventListener("input", show);
    show();
  }
  $("speak").addEventListener("click", speak);
  $("speak-recording").addEventListener("click", (ev) => speak(ev, true));
  $("replay").addEventListener("click", () => play(0));
  $("speed").addEventListener("change", () => {
    audio.playbackRate = speed();
    anchor(state.t || 0);
  });
  $("mute").addEventListener("change", () => { audio.muted = $("mute").checked; });
  for (const id of ["view", "side-labels"]) {
    $(id).addEventListener("change", () => {
      applyView();
      if (!state.playing && state.chunks.length) drawViews(state.t || 0);
    });
  }
  applyView();
  $("plot").addEventListener("click", (e) => {
    const r = e.target.getBoundingClientRect();
    if (state.chunks.length) seek(((e.clientX - r.left) / r.width) * duration());
  });
  $("text").addEventListener("keydown", (e) => {
    if (e.key === "Enter" && (e.ctrlKey || e.metaKey)) speak();
  });
  $("photo").addEventListener("change", uploadFace);
  $("framing").addEventListener("change", () => {
    applyFraming();
    draw();
    refreshDownloads();
  });
  $("default-face").addEventListener("click", async () => {
    await loadFace(null);
    refreshDownloads();
  });
  try {
    const info = await api("/info");
    const fill = (sel, names, def) => {
      sel.textContent = "";
      for (const n of names) {
        const o = document.createElement("option");
        o.value = n; o.textContent = n; o.selected = n === def;
        sel.appendChild(o);
      }
    };
    fill($("engine"), info.engines, info.default_engine);
    fill($("interp"), info.interpolators, info.defaults.interp);
    $("text").maxLength = info.limits.max_stream_chars;
    $("face-upload").hidden = !info.fit_available;
    state.maxUpload = info.limits.max_upload_bytes;
    await loadFace(null);
    setStatus("ready");
  } catch (err) {
    setStatus("cannot start: " + err.message, true);
  }
  state.ready = true;
}

init();
