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
  result: null,      // the /speak payload
  track: null,       // {fps, n, k, data: Float32Array, colOf: Int16Array(69)}
  syllables: [],
  playing: false,
  clock: { mode: "none", t0: 0, lastAudioT: -1, lastAudioChange: 0 },
  frameCount: 0,
  currentSyllable: -1,
  error: null,
};
window.ttvs = state;  // for the end-to-end test and for curious users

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
  const innerFromDoc = pick(doc.landmarks || {}, "inner_lip", "inner_lips", "mouth_inner");
  let inner = null;
  if (Array.isArray(innerFromDoc) && innerFromDoc.length >= 4 && Number.isInteger(innerFromDoc[0])) {
    inner = innerFromDoc;
  } else if (INNER_LIP.every((k) => fp[k] !== undefined)) {
    inner = INNER_LIP.map((k) => fp[k]);
  }
  const outer = OUTER_LIP.every((k) => fp[k] !== undefined) ? OUTER_LIP.map((k) => fp[k]) : null;
  const size = doc.image_size || [doc.width, doc.height];
  return {
    id: doc.id, width: size[0], height: size[1], nV, neutral, tri,
    mRows: Int32Array.from(rows), mCols: Int32Array.from(cols), mVals: Float64Array.from(vals),
    fp, fapu: doc.fapu || {}, inner, outer, photoUrl: doc.photo_url,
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
  state.photo = await loadImage(face.photoUrl);
  state.face = face;
  state.scale = CANVAS_SIZE / Math.max(face.width, face.height);
  state.moved = new Uint8Array(face.nV);
  state.verts = new Float64Array(face.neutral);
  state.fap = new Float64Array(69);  // index = FAP number
  state.mouthRect = mouthRect(face);
  draw();
}

/* The mouth region in canvas pixels (lip points at rest, extended down for the jaw). */
function mouthRect(face) {
  const idx = (face.outer || face.inner || []);
  if (!idx.length) return [CANVAS_SIZE * 0.3, CANVAS_SIZE * 0.6, CANVAS_SIZE * 0.4, CANVAS_SIZE * 0.25];
  let x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const i of idx) {
    const x = face.neutral[2 * i] * state.scale, y = face.neutral[2 * i + 1] * state.scale;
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

const faceCtx = () => $("face").getContext("2d");

function draw() {
  const ctx = faceCtx(), f = state.face, img = state.photo;
  if (!f || !img) return;
  const s = state.scale;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = "#333";
  ctx.fillRect(0, 0, CANVAS_SIZE, CANVAS_SIZE);
  ctx.drawImage(img, 0, 0, f.width * s, f.height * s);
  const N = f.neutral, V = state.verts, T = f.tri, moved = state.moved;
  for (let t = 0; t < T.length; t += 3) {
    const a = T[t], b = T[t + 1], c = T[t + 2];
    if (!(moved[a] || moved[b] || moved[c])) continue;
    warpTriangle(ctx, img, s,
      N[2 * a], N[2 * a + 1], N[2 * b], N[2 * b + 1], N[2 * c], N[2 * c + 1],
      V[2 * a], V[2 * a + 1], V[2 * b], V[2 * b + 1], V[2 * c], V[2 * c + 1]);
  }
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  drawMouth(ctx, s);
  state.frameCount++;
}

/* Draw the photo's triangle (s*) onto the deformed triangle (d*), in photo pixels times s. */
function warpTriangle(ctx, img, s, s0x, s0y, s1x, s1y, s2x, s2y, d0x, d0y, d1x, d1y, d2x, d2y) {
  const dx1 = s1x - s0x, dy1 = s1y - s0y, dx2 = s2x - s0x, dy2 = s2y - s0y;
  const den = dx1 * dy2 - dx2 * dy1;
  if (Math.abs(den) < 1e-9) return;
  const D1x = d1x - d0x, D1y = d1y - d0y, D2x = d2x - d0x, D2y = d2y - d0y;
  const a = (D1x * dy2 - D2x * dy1) / den, c = (dx1 * D2x - dx2 * D1x) / den;
  const b = (D1y * dy2 - D2y * dy1) / den, d = (dx1 * D2y - dx2 * D1y) / den;
  const e = d0x - a * s0x - c * s0y, f = d0y - b * s0x - d * s0y;
  // clip to the destination triangle, grown by ~0.7 px around its centroid to hide seams
  const cx = (d0x + d1x + d2x) / 3, cy = (d0y + d1y + d2y) / 3;
  const g = (x, y) => {
    const vx = x - cx, vy = y - cy, L = Math.hypot(vx, vy) || 1, k = (L + 0.7 / s) / L;
    return [(cx + vx * k) * s, (cy + vy * k) * s];
  };
  ctx.save();
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.beginPath();
  let p = g(d0x, d0y); ctx.moveTo(p[0], p[1]);
  p = g(d1x, d1y); ctx.lineTo(p[0], p[1]);
  p = g(d2x, d2y); ctx.lineTo(p[0], p[1]);
  ctx.closePath();
  ctx.clip();
  ctx.setTransform(a * s, b * s, c * s, d * s, e * s, f * s);
  // only the source triangle's bounding box (plus a margin) is drawn
  const x0 = Math.max(0, Math.floor(Math.min(s0x, s1x, s2x)) - 2);
  const y0 = Math.max(0, Math.floor(Math.min(s0y, s1y, s2y)) - 2);
  const x1 = Math.min(img.naturalWidth, Math.ceil(Math.max(s0x, s1x, s2x)) + 2);
  const y1 = Math.min(img.naturalHeight, Math.ceil(Math.max(s0y, s1y, s2y)) + 2);
  if (x1 > x0 && y1 > y0) ctx.drawImage(img, x0, y0, x1 - x0, y1 - y0, x0, y0, x1 - x0, y1 - y0);
  ctx.restore();
}

/* A dark cavity inside the inner lip contour, upper teeth fixed to the skull, lower teeth moving
 * with the jaw; brighter as the mouth opens. */
function drawMouth(ctx, s) {
  const f = state.face;
  if (!f.inner) return;
  const V = state.verts, N = f.neutral;
  const pts = f.inner.map((i) => [V[2 * i] * s, V[2 * i + 1] * s]);
  let area = 0;
  for (let i = 0; i < pts.length; i++) {
    const [x0, y0] = pts[i], [x1, y1] = pts[(i + 1) % pts.length];
    area += x0 * y1 - x1 * y0;
  }
  if (Math.abs(area) / 2 < 1.5) return;
  let minX = 1e9, maxX = -1e9, minY = 1e9, maxY = -1e9;
  for (const [x, y] of pts) {
    minX = Math.min(minX, x); maxX = Math.max(maxX, x); minY = Math.min(minY, y); maxY = Math.max(maxY, y);
  }
  const mw = (f.fapu.MW0 || (maxX - minX)) * s;
  const open = maxY - minY;
  ctx.save();
  ctx.beginPath();
  pts.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  ctx.closePath();
  ctx.clip();
  const grad = ctx.createLinearGradient(0, minY, 0, maxY);
  grad.addColorStop(0, "#2a0a0c");
  grad.addColorStop(0.6, "#4a1416");
  grad.addColorStop(1, "#240809");
  ctx.fillStyle = grad;
  ctx.fillRect(minX - 2, minY - 2, maxX - minX + 4, maxY - minY + 4);
  const light = Math.min(1, 0.35 + open / (0.25 * mw));
  const teethH = 0.10 * mw;
  const ci = (k) => f.fp[k];
  const yTop = ci("2.2") !== undefined ? N[2 * ci("2.2") + 1] * s : minY;
  const half = 0.36 * (maxX - minX);
  const cx = (minX + maxX) / 2;
  ctx.globalAlpha = light;
  ctx.fillStyle = "#ebe6da";
  ctx.fillRect(cx - half, yTop - 1, 2 * half, teethH);       // upper teeth: fixed to the skull
  let jaw = 0;
  if (ci("2.1") !== undefined) jaw = V[2 * ci("2.1") + 1] * s - N[2 * ci("2.1") + 1] * s;
  const yLowTeeth = yTop + jaw + 0.02 * mw;
  ctx.fillStyle = "#d9d3c5";
  ctx.fillRect(cx - half * 0.9, yLowTeeth, 1.8 * half, teethH * 0.9);  // lower teeth: with the jaw
  ctx.globalAlpha = light * 0.9;
  ctx.fillStyle = "#a3373a";                                  // tongue, resting low
  ctx.beginPath();
  ctx.ellipse(cx, maxY + 0.02 * mw, 0.3 * (maxX - minX), Math.max(2, 0.35 * open), 0, Math.PI, 2 * Math.PI);
  ctx.fill();
  ctx.restore();
}

/* ---------------------------------------------------------------------------------------- */
/* Track, syllables, plots                                                                     */

function decodeTrack(tr) {
  const bin = atob(tr.data);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const data = new Float32Array(bytes.buffer);
  const colOf = new Int16Array(69).fill(-1);
  tr.faps.forEach((fapNo, j) => { colOf[fapNo] = j; });
  return { fps: tr.fps, n: tr.shape[0], k: tr.shape[1], faps: tr.faps, data, colOf };
}

/* FAP values at time t (s): linear interpolation between frames floor(t*fps) and the next. */
function sampleTrack(t) {
  const tr = state.track, fap = state.fap;
  fap.fill(0);
  if (!tr || tr.n === 0) return;
  const x = Math.max(0, Math.min(tr.n - 1, t * tr.fps));
  const k0 = Math.floor(x), k1 = Math.min(tr.n - 1, k0 + 1), w = x - k0;
  const r0 = k0 * tr.k, r1 = k1 * tr.k;
  for (let j = 0; j < tr.k; j++) {
    fap[tr.faps[j]] = tr.data[r0 + j] * (1 - w) + tr.data[r1 + j] * w;
  }
}

function duration() {
  return state.result ? state.result.duration_s : 0;
}

function buildSyllables(display) {
  const box = $("syllables");
  box.textContent = "";
  state.syllables = display.syllables;
  for (const s of display.syllables) {
    const el = document.createElement("div");
    el.className = "syl";
    el.dataset.index = s.index;
    el.title = `${s.pinyin}  ${s.start_s.toFixed(2)}-${s.end_s.toFixed(2)} s  ${s.visemes.join(" ")}`;
    el.innerHTML = `<div class="hz"></div><div class="py"></div><div class="vis"></div>`;
    el.querySelector(".hz").textContent = s.text;
    el.querySelector(".py").textContent = s.pinyin;
    el.querySelector(".vis").textContent = s.visemes.join(" ");
    el.addEventListener("click", () => play(s.start_s));
    box.appendChild(el);
  }
  state.currentSyllable = -1;
}

function highlight(t) {
  let cur = -1;
  for (const s of state.syllables) {
    if (t >= s.start_s && t < s.end_s) { cur = s.index; break; }
  }
  if (cur === state.currentSyllable) return;
  state.currentSyllable = cur;
  for (const el of $("syllables").children) {
    const i = Number(el.dataset.index);
    el.classList.toggle("current", i === cur);
    const s = state.syllables.find((q) => q.index === i);
    el.classList.toggle("done", s && t >= s.end_s);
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
  for (const p of state.result.display.phones) {
    const x0 = (p.start_s / T) * W, x1 = (p.end_s / T) * W;
    ctx.fillStyle = KIND_COLOUR[p.kind] || "#eee";
    ctx.fillRect(x0, 0, x1 - x0, H * 0.55);
    ctx.strokeStyle = "#fff";
    ctx.strokeRect(x0, 0, x1 - x0, H * 0.55);
    if (x1 - x0 > 14) { ctx.fillStyle = "#333"; ctx.fillText(p.label, x0 + 2, H * 0.28); }
  }
  ctx.fillStyle = "#555";
  for (const k of state.result.display.keyframes) {
    const x = (k.t_s / T) * W;
    ctx.fillRect(x - 0.5, H * 0.55, 1, H * 0.45);
  }
  state.barBase = cv;
}

function drawPlotBase() {
  const cv = document.createElement("canvas");
  const plot = $("plot");
  cv.width = plot.width; cv.height = plot.height;
  const ctx = cv.getContext("2d"), W = cv.width, H = cv.height, tr = state.track;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  const shown = PLOT_FAPS.filter(([n]) => tr.colOf[n] >= 0);
  let lo = 0, hi = 0;
  for (const [n] of shown) {
    const j = tr.colOf[n];
    for (let r = 0; r < tr.n; r++) { const v = tr.data[r * tr.k + j]; lo = Math.min(lo, v); hi = Math.max(hi, v); }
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
    const j = tr.colOf[n];
    ctx.strokeStyle = colour; ctx.lineWidth = 1.5; ctx.beginPath();
    for (let r = 0; r < tr.n; r++) {
      const px = tr.n > 1 ? (r / (tr.n - 1)) * W : 0, py = y(tr.data[r * tr.k + j]);
      r ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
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
/* Clock and playback                                                                          */

const audio = $("audio");

function speed() { return Number($("speed").value) || 1; }

/* Seconds into the utterance. The audio element is the clock while it plays and advances;
 * otherwise (no audio, autoplay refused, no audio device) a timer at the chosen speed. */
function now() {
  const c = state.clock, tNow = performance.now();
  if (c.mode === "audio" && !audio.paused && !audio.ended) {
    const at = audio.currentTime;
    if (at !== c.lastAudioT) { c.lastAudioT = at; c.lastAudioChange = tNow; }
    if (tNow - c.lastAudioChange < 400) {
      c.t0 = tNow - (at * 1000) / speed();  // keep the timer in step for a fall-back
      return at;
    }
    c.mode = "timer";  // audio stalled: go on with the timer
    $("clock-note").textContent = "audio clock stalled: timed by the page";
  }
  return ((tNow - c.t0) / 1000) * speed();
}

function tick() {
  if (!state.playing) return;
  let t = now();
  const T = duration();
  if (t >= T) { t = T; state.playing = false; }
  sampleTrack(t);
  deform();
  draw();
  highlight(t);
  drawCursors(t);
  state.t = t;
  if (state.playing) requestAnimationFrame(tick);
  else { $("replay").disabled = false; audio.pause(); }
}

async function play(from = 0) {
  if (!state.result) return;
  state.playing = true;
  const c = state.clock;
  c.t0 = performance.now() - (from * 1000) / speed();
  c.lastAudioT = -1; c.lastAudioChange = performance.now();
  c.mode = "timer";
  $("clock-note").textContent = "";
  if (state.result.audio_url) {
    audio.muted = $("mute").checked;
    audio.playbackRate = speed();
    audio.preservesPitch = true;
    try {
      audio.currentTime = from;
      await audio.play();
      c.mode = "audio";
      c.lastAudioChange = performance.now();
    } catch (err) {
      $("clock-note").textContent = "audio could not play here: timed by the page (" + err.name + ")";
    }
  } else {
    $("clock-note").textContent = "engine without audio: timed by the page";
  }
  requestAnimationFrame(tick);
}

/* Show the frame at t (s), paused (tests, and clicking the plot). */
function seek(t) {
  state.playing = false;
  audio.pause();
  sampleTrack(t);
  deform();
  draw();
  highlight(t);
  drawCursors(t);
  state.t = t;
}
state.seek = seek;

/* The time of the widest mouth opening (largest FAP 3 open_jaw), for a still. */
state.widestOpen = () => {
  const tr = state.track;
  if (!tr || tr.colOf[3] < 0) return 0;
  let best = 0, bestV = -Infinity;
  for (let r = 0; r < tr.n; r++) {
    const v = tr.data[r * tr.k + tr.colOf[3]];
    if (v > bestV) { bestV = v; best = r; }
  }
  return best / tr.fps;
};

/* ---------------------------------------------------------------------------------------- */
/* Speak                                                                                       */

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
  };
  if ($("is-pinyin").checked) body.pinyin = src; else body.text = src;
  return body;
}

function setDownloads(r) {
  const links = { "dl-mp4": r.video_url, "dl-wav": r.audio_url, "dl-fap": r.fap_url,
                  "dl-json": r.json_url, "dl-textgrid": r.textgrid_url };
  for (const [id, url] of Object.entries(links)) {
    const a = $(id);
    if (url) { a.href = url + "?download=true"; a.classList.remove("disabled"); }
    else { a.removeAttribute("href"); a.classList.add("disabled"); }
  }
}

async function speak() {
  const btn = $("speak");
  btn.disabled = true;
  state.playing = false;
  audio.pause();
  setStatus("synthesizing…");
  state.error = null;
  const t0 = performance.now();
  try {
    const r = await api("/speak", {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify(requestBody()),
    });
    state.result = r;
    state.track = decodeTrack(r.track);
    buildSyllables(r.display);
    drawBarBase();
    drawPlotBase();
    setDownloads(r);
    if (r.audio_url) {
      audio.src = r.audio_url;
      await new Promise((resolve) => {
        const done = () => { audio.removeEventListener("canplaythrough", done); resolve(); };
        audio.addEventListener("canplaythrough", done);
        audio.addEventListener("error", done, { once: true });
        setTimeout(done, 3000);
        audio.load();
      });
    } else {
      audio.removeAttribute("src");
    }
    const ms = Math.round(performance.now() - t0);
    setStatus(`${r.display.syllables.length} syllables, ${r.duration_s.toFixed(2)} s, ` +
              `${r.track.n_frames} frames at ${r.track.fps} fps (${ms} ms)`);
    $("replay").disabled = false;
    play(0);
  } catch (err) {
    setStatus(err.message, true);
  } finally {
    btn.disabled = false;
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
  $("replay").addEventListener("click", () => play(0));
  $("speed").addEventListener("change", () => {
    const t = state.t || 0;
    audio.playbackRate = speed();
    state.clock.t0 = performance.now() - (t * 1000) / speed();
  });
  $("mute").addEventListener("change", () => { audio.muted = $("mute").checked; });
  $("plot").addEventListener("click", (e) => {
    const r = e.target.getBoundingClientRect();
    if (state.result) seek(((e.clientX - r.left) / r.width) * duration());
  });
  $("text").addEventListener("keydown", (e) => {
    if (e.key === "Enter" && (e.ctrlKey || e.metaKey)) speak();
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
    $("text").maxLength = info.limits.max_text_chars;
    await loadFace(null);
    setStatus("ready");
  } catch (err) {
    setStatus("cannot start: " + err.message, true);
  }
  state.ready = true;
}

init();
