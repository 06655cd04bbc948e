// The page of `wyfiwyg watch`: one section a shot, redrawn from the server's events (no reload, no
// library, nothing from the internet). The plots are SVG drawn here from the plan's samples; the camera
// views are PNGs rendered by the server (/frame, /keyframe).
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
const sections = new Map(); // index -> {el, state, plan, frame: {...}}

function svg(tag, attrs, parent) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function html(tag, attrs, parent, text) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}

function viridis(f) {
  const x = Math.min(Math.max(f, 0), 1) * (VIRIDIS.length - 1);
  const i = Math.min(Math.floor(x), VIRIDIS.length - 2), u = x - i;
  const c = VIRIDIS[i].map((a, j) => Math.round(a + u * (VIRIDIS[i + 1][j] - a)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

function niceTicks(lo, hi, count) {
  const span = hi - lo || 1;
  const raw = span / count, mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) out.push(+v.toFixed(6));
  return out;
}

function extent(values, pad) {
  let lo = Math.min(...values), hi = Math.max(...values);
  if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
  const p = (hi - lo) * (pad || 0);
  return [lo - p, hi + p];
}

function path(xs, ys, sx, sy) {
  return xs.map((x, i) => `${i ? "L" : "M"}${sx(x).toFixed(1)},${sy(ys[i]).toFixed(1)}`).join("");
}

// A time chart: lines over the shot's time, keyframe times as faint verticals, limits dashed.
function timeChart(box, plan, lines, limits, yLabel) {
  const W = 460, H = 150, L = 42, R = 8, T = 8, B = 22;
  box.textContent = "";
  const root = svg("svg", { viewBox: `0 0 ${W} ${H}` }, box);
  const t = plan.series.t;
  const values = lines.flatMap((l) => l.y).concat(limits.map((l) => l.y));
  const [y0, y1] = extent(values, 0.06);
  const sx = (v) => L + (v - t[0]) / (t[t.length - 1] - t[0] || 1) * (W - L - R);
  const sy = (v) => H - B - (v - y0) / (y1 - y0) * (H - T - B);
  for (const v of niceTicks(y0, y1, 4)) {
    svg("line", { x1: L, x2: W - R, y1: sy(v), y2: sy(v), class: "grid" }, root);
    svg("text", { x: L - 4, y: sy(v) + 3, "text-anchor": "end" }, root).textContent = v;
  }
  for (const v of niceTicks(t[0], t[t.length - 1], 8)) {
    svg("text", { x: sx(v), y: H - 8, "text-anchor": "middle" }, root).textContent = v;
  }
  svg("text", { x: 4, y: 10 }, root).textContent = yLabel;
  for (const k of plan.keyframes) {
    svg("line", { x1: sx(k.time_s), x2: sx(k.time_s), y1: T, y2: H - B, class: "kfline" }, root);
  }
  for (const l of limits) {
    svg("line", { x1: L, x2: W - R, y1: sy(l.y), y2: sy(l.y), class: "limit" }, root);
    svg("text", { x: W - R - 2, y: sy(l.y) - 3, "text-anchor": "end", fill: "#b22222" }, root).textContent = l.label;
  }
  svg("line", { x1: L, x2: L, y1: T, y2: H - B, class: "axis" }, root);
  svg("line", { x1: L, x2: W - R, y1: H - B, y2: H - B, class: "axis" }, root);
  for (const l of lines) {
    svg("path", { d: path(t, l.y, sx, sy), fill: "none", stroke: l.colour, "stroke-width": 1.6,
                  "stroke-dasharray": l.dash || "" }, root);
    for (const k of l.marks || []) svg("circle", { cx: sx(k[0]), cy: sy(k[1]), r: 3, fill: l.colour, stroke: "#000",
                                                   "stroke-width": 0.6 }, root);
  }
  const cursor = svg("line", { y1: T, y2: H - B, class: "cursor" }, root);
  return (time) => { cursor.setAttribute("x1", sx(time)); cursor.setAttribute("x2", sx(time)); };
}

// The side view: height along the horizontal path over the ground under it (filled), the clearance
// band with a terrain model, the keep-out objects passed over, keyframes with their height above ground.
function sideChart(box, plan) {
  const W = 460, H = 170, L = 42, R = 8, T = 8, B = 22;
  box.textContent = "";
  const root = svg("svg", { viewBox: `0 0 ${W} ${H}` }, box);
  const p = plan.profile, d = p.distance;
  const band = p.clearance === null ? p.ground : p.ground.map((g) => g + p.clearance);
  const tops = p.passed.map((o) => o.top);
  const [y0, y1] = extent(p.height.concat(p.ground, band, tops), 0.1);
  const dEnd = d[d.length - 1] || 1;
  const sx = (v) => L + v / dEnd * (W - L - R);
  const sy = (v) => H - B - (v - y0) / (y1 - y0) * (H - T - B);
  for (const v of niceTicks(y0, y1, 4)) {
    svg("line", { x1: L, x2: W - R, y1: sy(v), y2: sy(v), class: "grid" }, root);
    svg("text", { x: L - 4, y: sy(v) + 3, "text-anchor": "end" }, root).textContent = v;
  }
  for (const v of niceTicks(0, dEnd, 8)) {
    svg("text", { x: sx(v), y: H - 8, "text-anchor": "middle" }, root).textContent = v;
  }
  svg("text", { x: 4, y: 10 }, root).textContent = p.amsl ? "m AMSL" : "up";
  const under = (ys) => `${path(d, ys, sx, sy)}L${sx(dEnd).toFixed(1)},${H - B}L${sx(0).toFixed(1)},${H - B}Z`;
  if (p.clearance !== null) svg("path", { d: under(band), class: "clearance" }, root);
  svg("path", { d: under(p.ground), class: "ground" }, root);
  for (const o of p.passed) {
    svg("rect", { x: sx(o.start), y: sy(o.top), width: Math.max(sx(o.end) - sx(o.start), 1),
                  height: Math.max(sy(o.bottom) - sy(o.top), 1), class: "passed" }, root);
  }
  svg("line", { x1: L, x2: L, y1: T, y2: H - B, class: "axis" }, root);
  svg("line", { x1: L, x2: W - R, y1: H - B, y2: H - B, class: "axis" }, root);
  svg("path", { d: path(d, p.height, sx, sy), fill: "none", stroke: "#1f77b4", "stroke-width": 1.6 }, root);
  p.keyframe_distance.forEach((kd, i) => {
    svg("circle", { cx: sx(kd), cy: sy(p.keyframe_height[i]), r: 3, fill: "#1f77b4", stroke: "#000",
                    "stroke-width": 0.6 }, root);
    const end = sx(kd) > W - R - 40;  // near the right edge the label ends at its mark
    svg("text", { x: sx(kd) + (end ? -4 : 4), y: sy(p.keyframe_height[i]) - 5, class: "agl",
                  "text-anchor": end ? "end" : "start" }, root).textContent = `${Math.round(p.keyframe_above_ground[i])} m`;
  });
  const t = plan.series.t;
  const cursor = svg("line", { y1: T, y2: H - B, class: "cursor" }, root);
  return (time) => {
    let i = t.findIndex((v) => v >= time);
    if (i < 0) i = t.length - 1;
    const x = sx(i > 0 ? d[i - 1] + (d[i] - d[i - 1]) * (time - t[i - 1]) / ((t[i] - t[i - 1]) || 1) : d[0]);
    cursor.setAttribute("x1", x); cursor.setAttribute("x2", x);
  };
}

// The map: east/north with equal scales, the path coloured by speed, the scene's boxes, keyframes asked
// (circles with heading ticks) and delivered (crosses), the limits, and where the camera is.
function mapChart(box, plan) {
  const W = 460, H = 400, M = 24;
  box.textContent = "";
  const root = svg("svg", { viewBox: `0 0 ${W} ${H}` }, box);
  const s = plan.series;
  const xs = s.east.concat(plan.keyframes.map((k) => k.asked[0]));
  const ys = s.north.concat(plan.keyframes.map((k) => k.asked[1]));
  for (const o of plan.scene) {
    for (const p of o.grown || o.footprint || []) { xs.push(p[0]); ys.push(p[1]); }
    if (o.kind === "point") { xs.push(o.center[0]); ys.push(o.center[1]); }
  }
  const [x0, x1] = extent(xs, 0.08), [y0, y1] = extent(ys, 0.08);
  const k = Math.min((W - 2 * M) / (x1 - x0), (H - 2 * M) / (y1 - y0));
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const sx = (v) => W / 2 + (v - cx) * k, sy = (v) => H / 2 - (v - cy) * k;
  for (const v of niceTicks(cx - W / 2 / k, cx + W / 2 / k, 6)) {
    svg("line", { x1: sx(v), x2: sx(v), y1: 0, y2: H, class: "grid" }, root);
    svg("text", { x: sx(v) + 2, y: H - 4 }, root).textContent = v;
  }
  for (const v of niceTicks(cy - H / 2 / k, cy + H / 2 / k, 6)) {
    svg("line", { x1: 0, x2: W, y1: sy(v), y2: sy(v), class: "grid" }, root);
    svg("text", { x: 3, y: sy(v) - 2 }, root).textContent = v;
  }
  svg("text", { x: W - 4, y: 12, "text-anchor": "end" }, root).textContent = "east → / north ↑, m";
  const lim = plan.limits;
  if (lim.fence) svg("polygon", { points: lim.fence.map((p) => `${sx(p[0])},${sy(p[1])}`).join(" "), class: "limit" }, root);
  if (lim.max_distance) svg("circle", { cx: sx(0), cy: sy(0), r: lim.max_distance * k, class: "limit" }, root);
  for (const o of plan.scene) {
    if (o.footprint) {
      // Solids as they stand (turned boxes, cylinders); a kept-out one's clearance dashed around it.
      const outline = (pts) => pts.map((p) => `${sx(p[0])},${sy(p[1])}`).join(" ");
      if (o.grown) svg("polygon", { points: outline(o.grown), fill: "none", stroke: "#7a5a3a",
                                    "stroke-dasharray": "4 3", class: "keepout" }, root);
      svg("polygon", { points: outline(o.footprint), fill: "#c8a078", "fill-opacity": 0.55, stroke: "#7a5a3a",
                       class: "solid" }, root);
      svg("text", { x: sx(o.center[0]), y: sy(o.center[1]), "text-anchor": "middle" }, root).textContent = o.name;
    } else if (o.kind === "point") {
      svg("text", { x: sx(o.center[0]), y: sy(o.center[1]) + 4, "text-anchor": "middle", fill: "#7a3a3a" }, root)
        .textContent = "× " + o.name;
    }
  }
  const vmax = Math.max(...s.speed) || 1;
  for (let i = 0; i + 1 < s.east.length; i++) {
    svg("line", { x1: sx(s.east[i]), y1: sy(s.north[i]), x2: sx(s.east[i + 1]), y2: sy(s.north[i + 1]),
                  stroke: viridis((s.speed[i] + s.speed[i + 1]) / 2 / vmax), "stroke-width": 2.4,
                  "stroke-linecap": "round" }, root);
  }
  const tick = 14;
  for (const kf of plan.keyframes) {
    const [e, n] = kf.asked, h = kf.asked_heading_deg * Math.PI / 180;
    svg("line", { x1: sx(e), y1: sy(n), x2: sx(e) + tick * Math.sin(h), y2: sy(n) - tick * Math.cos(h),
                  stroke: "#000", "stroke-width": 1.2 }, root);
    svg("circle", { cx: sx(e), cy: sy(n), r: 4, fill: "#1f77b4", stroke: "#000", "stroke-width": 0.7 }, root);
    const [de, dn] = kf.delivered;
    svg("path", { d: `M${sx(de) - 3},${sy(dn) - 3}l6,6m0,-6l-6,6`, stroke: "#d62728", "stroke-width": 1.3 }, root);
    svg("text", { x: sx(e) + 6, y: sy(n) - 5 }, root).textContent = `${kf.name} (${kf.time_s.toFixed(1)} s)`;
  }
  svg("text", { x: 4, y: 12 }, root).textContent = `speed 0 … ${vmax.toFixed(1)} m/s (dark → yellow)`;
  const here = svg("circle", { r: 5, fill: "none", stroke: "#e4572e", "stroke-width": 2 }, root);
  const look = svg("line", { stroke: "#e4572e", "stroke-width": 2 }, root);
  return (time) => {
    const e = at(s, "east", time), n = at(s, "north", time), h = at(s, "heading_deg", time) * Math.PI / 180;
    here.setAttribute("cx", sx(e)); here.setAttribute("cy", sy(n));
    look.setAttribute("x1", sx(e)); look.setAttribute("y1", sy(n));
    look.setAttribute("x2", sx(e) + 2 * tick * Math.sin(h)); look.setAttribute("y2", sy(n) - 2 * tick * Math.cos(h));
  };
}

// Series `key` at `time`, linearly between the samples.
function at(series, key, time) {
  const t = series.t, v = series[key];
  let lo = 0, hi = t.length - 1;
  if (time <= t[0]) return v[0];
  if (time >= t[hi]) return v[hi];
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] <= time) lo = mid; else hi = mid; }
  return v[lo] + (v[hi] - v[lo]) * (time - t[lo]) / (t[hi] - t[lo]);
}

function newSection(index) {
  const el = html("section", { class: "shot", id: `shot-${index}` }, document.getElementById("shots"));
  const head = html("h2", {}, el);
  const sec = { el, index, state: null, planVersion: 0, cursors: [], time: 0, playing: false };
  sec.title = html("span", { class: "name" }, head);
  sec.fileEl = html("span", { class: "file" }, head);
  sec.statusEl = html("span", { class: "status" }, head);
  sec.errorsEl = html("div", { class: "errors", hidden: "" }, el);
  sec.notesEl = html("div", { class: "notes" }, el);
  sec.summaryEl = html("pre", { class: "summary" }, el);
  sec.warningsEl = html("ul", { class: "warnings" }, el);
  const panels = html("div", { class: "panels" }, el);
  const left = html("div", {}, panels);
  html("h3", {}, left, "map");
  sec.mapEl = html("div", {}, left);
  const mid = html("div", {}, panels);
  html("h3", {}, mid, "altitude (m) over time (s)");
  sec.altEl = html("div", {}, mid);
  sec.sideTitle = html("h3", {}, mid, "side view: height along the path (m) over the ground");
  sec.sideEl = html("div", { class: "side" }, mid);
  html("h3", {}, mid, "progress: path length (solid), camera turn (dashed)");
  sec.progEl = html("div", {}, mid);
  const cam = html("div", { class: "camera" }, panels);
  html("h3", {}, cam, "camera view");
  sec.img = html("img", { alt: "camera view", class: "frame" }, cam);
  const controls = html("div", { class: "controls" }, cam);
  sec.play = html("button", { type: "button", class: "play" }, controls, "▶ play");
  sec.slider = html("input", { type: "range", min: 0, max: 1, step: 0.05, value: 0, class: "timeline" }, controls);
  sec.timeEl = html("span", { class: "time" }, controls, "");
  const kfs = html("div", { class: "keyframes" }, el);
  html("h3", {}, kfs, "keyframes: asked (left) and delivered (right)");
  sec.kfRow = html("div", { class: "row" }, kfs);
  sec.slider.addEventListener("input", () => { stop(sec); seek(sec, +sec.slider.value); });
  sec.play.addEventListener("click", () => (sec.playing ? stop(sec) : play(sec)));
  sec.img.addEventListener("load", () => frameDone(sec));
  sec.img.addEventListener("error", () => frameDone(sec));
  sections.set(index, sec);
  return sec;
}

// One frame asked at a time: while one loads, only the newest time wanted waits.
function seek(sec, time) {
  sec.time = time;
  sec.slider.value = time;
  sec.timeEl.textContent = `t = ${time.toFixed(2)} s`;
  for (const c of sec.cursors) c(time);
  if (sec.loading) { sec.wanted = time; return; }
  sec.loading = true;
  sec.img.src = `/frame?shot=${sec.index}&t=${time.toFixed(3)}&v=${sec.planVersion}`;
}

function frameDone(sec) {
  sec.loading = false;
  if (sec.wanted !== undefined) { const t = sec.wanted; sec.wanted = undefined; seek(sec, t); }
  if (sec.playing) requestAnimationFrame(() => tick(sec));
}

function play(sec) {
  if (!sec.plan) return;
  if (sec.time >= sec.plan.duration_s) sec.time = 0;
  sec.playing = true;
  sec.play.textContent = "❚❚ pause";
  sec.last = performance.now();
  tick(sec);
}

function tick(sec) {
  if (!sec.playing || sec.loading) return;
  const now = performance.now();
  const time = Math.min(sec.time + (now - sec.last) / 1000, sec.plan.duration_s);
  sec.last = now;
  seek(sec, time);
  if (time >= sec.plan.duration_s) stop(sec);
}

function stop(sec) {
  sec.playing = false;
  sec.play.textContent = "▶ play";
}

function drawPlan(sec, plan, version) {
  sec.plan = plan;
  sec.planVersion = version;
  sec.title.textContent = plan.name + " ";
  sec.summaryEl.textContent = plan.table;
  sec.warningsEl.textContent = "";
  for (const w of plan.warnings) html("li", {}, sec.warningsEl, w);
  const s = plan.series, kf = plan.keyframes, side = plan.profile;
  sec.sideTitle.textContent = side.amsl
    ? `side view: m AMSL along the path (m) over ${side.model}, band: clearance ${side.clearance} m`
    : "side view: height (m) along the path (m), flat ground (no terrain model)";
  sec.cursors = [
    mapChart(sec.mapEl, plan),
    timeChart(sec.altEl, plan, [{ y: s.up, colour: "#1f77b4", marks: kf.map((k) => [k.time_s, k.asked[2]]) }],
              // With a terrain model the altitude limits are off unless given (100 km stands for none).
              [{ y: plan.limits.min_altitude, label: "min" }, { y: plan.limits.max_altitude, label: "max" }]
                .filter((l) => Math.abs(l.y) < 1e5), "up"),
    sideChart(sec.sideEl, plan),
    timeChart(sec.progEl, plan, [{ y: s.path, colour: "#1f77b4" }, { y: s.turn, colour: "#2ca02c", dash: "5 3" }],
              [], "0-1"),
  ];
  sec.kfRow.textContent = "";
  kf.forEach((k, i) => {
    const fig = html("figure", {}, sec.kfRow);
    const pair = html("div", { class: "pair" }, fig);
    for (const view of ["asked", "delivered"]) {
      html("img", { alt: `${k.name} ${view}`, src: `/keyframe?shot=${sec.index}&k=${i}&view=${view}&v=${version}` }, pair);
    }
    html("figcaption", {}, fig, `${k.name} at ${k.time_s.toFixed(2)} s: heading ${k.asked_heading_deg}°, pitch ` +
         `${k.asked_pitch_deg}° asked; off by ${k.error_m.toFixed(2)} m, ${k.error_heading_deg.toFixed(1)}°, ` +
         `${k.error_pitch_deg.toFixed(1)}°`);
  });
  sec.slider.max = plan.duration_s;
  seek(sec, Math.min(sec.time, plan.duration_s));
}

function update(state) {
  const sec = sections.get(state.index) || newSection(state.index);
  sec.state = state;
  sec.el.dataset.version = state.version;
  sec.el.dataset.status = state.status;
  sec.fileEl.textContent = state.file;
  sec.statusEl.textContent = state.status;
  sec.statusEl.className = `status ${state.status}`;
  sec.errorsEl.hidden = !state.errors.length;
  sec.errorsEl.textContent = state.errors.join("\n");
  if (state.errors.length) {
    html("div", { class: "stale" }, sec.errorsEl, state.plan ? "The plan below is the last good one." : "No plan yet.");
  }
  sec.notesEl.textContent = state.notes.join("\n");
  if (state.plan && state.plan_version !== sec.planVersion) drawPlan(sec, state.plan, state.plan_version);
  if (!state.plan) { sec.title.textContent = ""; sec.summaryEl.textContent = ""; }
  sec.el.dataset.planVersion = sec.planVersion;
}

const link = document.getElementById("link");
const events = new EventSource("/events");
events.onopen = () => {
  // A new stream (the watcher restarted, maybe with other shots) sends every section afresh.
  sections.clear();
  document.getElementById("shots").textContent = "";
  link.textContent = "live: updates on every save";
  link.className = "link";
};
events.onerror = () => { link.textContent = "the watcher is not running (it reconnects when it is)"; link.className = "link down"; };
events.onmessage = (e) => update(JSON.parse(e.data));
