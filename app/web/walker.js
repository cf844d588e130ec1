// walker serve: the page. It draws what its session sends (links and contact points, not a
// hard-coded robot; for a walker with feet its bones, soles and markers) and sends what the
// user does; the simulation runs in the server.
"use strict";

const $ = (id) => document.getElementById(id);
const scene = $("scene");
const ctx = scene.getContext("2d");
const HISTORY_S = 10;
// (A walker with feet has seven coordinates: two more, the window's.)
const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#6eb450", "#be78c8"];
let hello = null;
let frame = null;
let views = null;
let historyReceived = false;
let history = [];
let dragging = false;
// A follower's tab, or one whose session ended: its controls stay disabled.
let watchOnly = false;
let frames = 0, received = 0, fps = 0, rate = 0, lastCount = performance.now();
let view = { scale: 200, x0: 0, y0: 0 };

// An exported run (`export HTML`) carries its frames and plays them offline; otherwise the
// page talks to its session. `?follow=N` watches session N (the teacher's) instead of running
// one of our own; `?at=T` starts the session paused at simulated time T; `?teach=1` opens
// the teaching views.
const REC = window.WALKER_RECORDING || null;
const params = new URLSearchParams(location.search);
const followed = params.get("follow");
const startAt = params.get("at");
let ws = null;
const send = (msg) => { if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg)); };
const status = (text) => { $("status").textContent = text || ""; };

if (!REC) {
  const query = followed ? `?follow=${encodeURIComponent(followed)}`
    : startAt !== null ? `?at=${encodeURIComponent(startAt)}` : "";
  ws = new WebSocket(`ws://${location.host}/ws${query}`);
  ws.onmessage = (event) => {
    const msg = JSON.parse(event.data);
    if (msg.type === "hello") {
      hello = msg; history = []; views = null; fillSelectors(msg);
      if (msg.session !== undefined) {
        $("share").textContent = `session ${msg.session}: the class follows it at\n${location.origin}/?follow=${msg.session}`;
      }
    }
    else if (msg.type === "following") {
      $("share").textContent = `following session ${msg.session} (watch only)`;
      watchOnly = true; disableAll();
      scene.style.cursor = "default";
    }
    else if (msg.type === "ended") { status(msg.message); }
    else if (msg.type === "frame") { onFrame(msg); }
    else if (msg.type === "views") { views = msg; }
    else if (msg.type === "history") { history = msg.samples; historyReceived = true; }
    else if (msg.type === "recording") { download("walker-run.toml", msg.toml, "application/toml"); }
    else if (msg.type === "export") { download("walker-run.html", msg.html, "text/html"); }
    else if (msg.type === "error") { status(msg.message); }
    else if (msg.type === "full") { status(msg.message); }
  };
  ws.onclose = () => {
    if (!$("status").textContent) status("the session has ended: reload the page for a new one");
    watchOnly = true; disableAll();
  };
} else {
  hello = REC.hello;
  views = REC.views || null;
  window.addEventListener("DOMContentLoaded", () => {
    fillSelectors(hello);
    for (const el of document.querySelectorAll("#panel select, #panel input:not(#timeline):not(#teach-on), #push, #reset, #save, #export")) el.disabled = true;
    $("share").textContent = `a recorded run, ${REC.frames.length} frames: ${REC.description || ""}`;
  });
}

// Playback of an exported run: real time, the timeline scrubs, pause/run.
const play = { i: 0, paused: false, clock: 0, last: null };
function playback(now) {
  const frames = REC.frames;
  if (!frames.length) return;
  if (play.last !== null && !play.paused) play.clock += (now - play.last) / 1000;
  play.last = now;
  const t0 = frames[0].t, t1 = frames[frames.length - 1].t;
  play.clock = Math.min(Math.max(play.clock, 0), t1 - t0);
  let i = 0, j = frames.length - 1;
  while (i < j) { const m = (i + j + 1) >> 1; if (frames[m].t <= t0 + play.clock) i = m; else j = m - 1; }
  play.i = i;
  if (play.i === frames.length - 1) play.paused = true;
  frame = Object.assign({}, frames[play.i], { live: true, paused: play.paused, timeline: [t0, t1] });
  let k = play.i;
  while (k > 0 && frames[k - 1].t > frame.t - HISTORY_S) k--;
  history = frames.slice(k, play.i + 1).map((f) => f.sample);
  const tl = $("timeline");
  if (document.activeElement !== tl) tl.value = t1 > t0 ? (frame.t - t0) / (t1 - t0) : 1;
  $("pause").textContent = play.paused ? "run" : "pause";
}

function disableAll() {
  for (const el of document.querySelectorAll("#panel button, #panel select, #panel input:not(#teach-on)")) el.disabled = true;
}

// RABBIT's controls a walker with feet cannot use yet: greyed out, with the server's reason.
const RABBIT_ONLY = ["controller", "speed", "stride", "mass", "noise", "timeline", "save", "export"];
// RABBIT's teaching views a walker with feet does not have yet: greyed, saying so.
const RABBIT_VIEWS = ["teach-constraints", "teach-energy"];

function fillSelectors(h) {
  const fill = (select, values, label, chosen) => {
    select.innerHTML = "";
    for (const v of values) {
      const o = document.createElement("option");
      o.value = v; o.textContent = label(v); o.selected = v === chosen;
      select.appendChild(o);
    }
  };
  fill($("controller"), h.controllers.map((c) => c.name), (n) => n, h.controller);
  fill($("speed"), ["", ...h.speeds.map(String)], (v) => v ? `${Number(v).toFixed(1)} m/s` : "(the gait's own)", "");
  fill($("stride"), h.strides, (s) => s, "off");
  const feet = Boolean(h.feet);
  fill($("gait"), ["", ...h.gaits], (g) => g || (feet ? "(the robot's own)" : "(the scenario's)"), h.gait && feet ? h.gait : "");
  fill($("robot"), h.robots, (r) => r, h.robot);
  $("robot").disabled = h.robots.length < 2;
  for (const id of RABBIT_ONLY) {
    $(id).disabled = feet;
    for (const el of [$(id), document.querySelector(`label[for=${id}]`), $(id).closest("label")]) if (el) el.classList.toggle("off", feet);
  }
  $("gait").previousElementSibling.textContent = feet ? "gait (restarts the run)" : "gait (at the next impact)";
  $("intro").textContent = feet ? `${h.robot}: walking with feet (book ch. 10)` : "Drag the torso to push it on a spring.";
  $("note").textContent = feet ? h.feet.not_yet : "";
  $("feet-panel").hidden = !feet;
  $("teach").hidden = !$("teach-on").checked;
  for (const id of RABBIT_VIEWS) $(id).classList.toggle("off", feet);
  if (feet) feetKey(h.feet.palette);
  if (watchOnly) disableAll();
  resize();
}

function onFrame(f) {
  received += 1;
  frame = f;
  if (f.sample && f.live) {
    const last = history.length ? history[history.length - 1].t : -Infinity;
    if (f.sample.t < last) history = [];
    // Paused, the same tick comes again: keep it once.
    if (f.sample.t !== last) history.push(f.sample);
    while (history.length && history[0].t < f.sample.t - HISTORY_S) history.shift();
  }
  const [lo, hi] = f.timeline;
  const tl = $("timeline");
  if (document.activeElement !== tl) tl.value = hi > lo ? (f.t - lo) / (hi - lo) : 1;
  $("pause").textContent = f.paused ? "run" : "pause";
  if ($("controller").value !== f.controller && document.activeElement !== $("controller")) $("controller").value = f.controller;
  if (f.robot && $("robot").value !== f.robot && document.activeElement !== $("robot")) $("robot").value = f.robot;
  if (f.rate !== undefined && document.activeElement !== $("rate")) {
    $("rate").value = Math.log10(f.rate); $("rate-value").textContent = f.rate.toFixed(2);
  }
  if (f.feet) feetPanel(f);
  // The sliders show the session's values (a scenario's, a branch's, the teacher's).
  for (const [id, value, label] of [["mass", f.mass, (v) => `×${v.toFixed(2)}`], ["noise", f.noise, (v) => `${v.toFixed(0)} %`]]) {
    if (value === undefined || document.activeElement === $(id)) continue;
    $(id).value = value; $(`${id}-value`).textContent = label(value);
  }
}

$("teach-on").checked = params.get("teach") === "1";
$("teach-on").onchange = () => { $("teach").hidden = !$("teach-on").checked; resize(); };
$("teach").hidden = !$("teach-on").checked;

// Everything a still needs has arrived: a paused frame, the gait's curves, and (at `?at=T`)
// the plots' history. The page's goldens wait for it.
function ready() {
  // (A follower follows: `at` is the followed session's business.)
  return Boolean(frame && frame.paused && views && (startAt === null || followed || historyReceived));
}

function resize() {
  const r = scene.getBoundingClientRect();
  scene.width = r.width * devicePixelRatio; scene.height = r.height * devicePixelRatio;
  for (const c of document.querySelectorAll(".strip canvas")) {
    const b = c.getBoundingClientRect();
    c.width = b.width * devicePixelRatio; c.height = b.height * devicePixelRatio;
  }
}
window.addEventListener("resize", resize);

const toScreen = (x, y) => [(x - view.x0) * view.scale, scene.height - (y - view.y0) * view.scale];
const toWorld = (px, py) => [px / view.scale + view.x0, (scene.height - py) / view.scale + view.y0];

function draw() {
  frames += 1;
  if (REC) playback(performance.now());
  const now = performance.now();
  if (now - lastCount > 1000) {
    fps = frames * 1000 / (now - lastCount); rate = received * 1000 / (now - lastCount);
    frames = 0; received = 0; lastCount = now;
  }
  ctx.clearRect(0, 0, scene.width, scene.height);
  if (frame && (frame.joints.length || frame.bones)) {
    view.scale = scene.height / 2.0;
    const hip = frame.hip || frame.joints[1];
    view.x0 = hip[0] - scene.width / view.scale / 2; view.y0 = -0.15;
    // Ground, with ticks every 0.5 m so that walking shows.
    ctx.strokeStyle = "#8c7f6a"; ctx.lineWidth = 2;
    const [gx0, gy] = toScreen(view.x0, 0), [gx1] = toScreen(view.x0 + scene.width / view.scale, 0);
    ctx.beginPath(); ctx.moveTo(gx0, gy); ctx.lineTo(gx1, gy); ctx.stroke();
    ctx.fillStyle = "#8c7f6a";
    for (let x = Math.floor(view.x0 * 2) / 2; x < view.x0 + scene.width / view.scale; x += 0.5) {
      const [px, py] = toScreen(x, 0); ctx.fillRect(px - 1, py, 2, 8);
    }
    if (frame.feet) drawFeet(frame, hello.feet);
    // Links, joints and the points that touch the ground.
    ctx.lineCap = "round"; ctx.strokeStyle = "#2b3a55"; ctx.lineWidth = 0.05 * view.scale;
    for (const [x1, y1, x2, y2] of frame.links) {
      const [a, b] = toScreen(x1, y1), [c, d] = toScreen(x2, y2);
      ctx.beginPath(); ctx.moveTo(a, b); ctx.lineTo(c, d); ctx.stroke();
    }
    ctx.fillStyle = "#e8a33d";
    for (const [x, y] of frame.joints) { const [a, b] = toScreen(x, y); ctx.beginPath(); ctx.arc(a, b, 0.03 * view.scale, 0, 7); ctx.fill(); }
    ctx.fillStyle = "#6b8e23";
    for (const [x, y] of frame.contacts) { const [a, b] = toScreen(x, y); ctx.beginPath(); ctx.arc(a, b, 0.025 * view.scale, 0, 7); ctx.fill(); }
    // The mouse spring, and the pushes as arrows at the points they act at.
    const grab = toScreen(...frame.grab);
    if (frame.push.anchor) {
      const a = toScreen(...frame.push.anchor);
      ctx.strokeStyle = "#c0392b"; ctx.lineWidth = 3; ctx.setLineDash([6, 4]);
      ctx.beginPath(); ctx.moveTo(...grab); ctx.lineTo(...a); ctx.stroke(); ctx.setLineDash([]);
    }
    if (!frame.feet) { arrow(frame.grab, frame.push.torso); arrow(hip, frame.push.hip); }
    // The clock and the fall banner.
    ctx.fillStyle = "#333"; ctx.font = `${14 * devicePixelRatio}px system-ui`;
    ctx.fillText(`t = ${frame.t.toFixed(2)} s${frame.live ? "" : " (timeline)"}${frame.paused ? ", paused" : ""}`, 12, 22 * devicePixelRatio);
    if (frame.fell) {
      const text = `fell in step ${frame.fell.step} at t = ${frame.fell.t.toFixed(3)} s (${frame.fell.reason})`;
      ctx.fillStyle = "rgba(180, 30, 30, 0.9)";
      ctx.fillRect(0, 36 * devicePixelRatio, scene.width, 44 * devicePixelRatio);
      ctx.fillStyle = "#fff"; ctx.font = `bold ${20 * devicePixelRatio}px system-ui`; ctx.textAlign = "center";
      ctx.fillText(text, scene.width / 2, 65 * devicePixelRatio); ctx.textAlign = "left";
      $("scene").dataset.fell = frame.fell.reason;
    } else {
      delete $("scene").dataset.fell;
    }
    // For tests and screenshots: the tick drawn, and whether it is paused.
    scene.dataset.t = frame.t.toFixed(3);
    scene.dataset.paused = frame.paused ? "1" : "0";
  }
  plots();
  const followers = frame && frame.followers ? `, ${frame.followers} following` : "";
  const behind = frame && frame.realtime !== undefined && frame.realtime < 0.95
    ? `; behind real time (${frame.realtime.toFixed(2)}×): this server has more sessions than it can run` : "";
  // Paused, there is no motion to measure (and a screenshot shows no changing number).
  $("hud").textContent = REC ? `page ${fps.toFixed(0)} frames/s, offline`
    : frame && frame.paused ? `paused${followers}`
    : `page ${fps.toFixed(0)} frames/s, ${rate.toFixed(0)} from the server${followers}${behind}`;
  requestAnimationFrame(draw);
}

// A walker with feet as the window draws it: the stance foot's support interval under the
// ground line in its phase's colour (flat / roll), every bone and sole in its leg's colour
// with its joints, the centre of pressure (a triangle, apex at the ground) with the ground's
// force there, the foot-rotation indicator (a ring), and the pushes where they act.
function drawFeet(f, style) {
  const P = style.palette, ft = f.feet, s = view.scale;
  const [x0, y0] = toScreen(ft.support[0], -0.005), [x1, y1] = toScreen(ft.support[1], -0.055);
  ctx.fillStyle = P[ft.phase]; ctx.fillRect(x0, y0, Math.max(x1 - x0, 2), y1 - y0);
  ctx.lineCap = "round";
  for (const [ax, ay, bx, by, r, part] of f.bones) {
    const [a, b] = toScreen(ax, ay), [c, d] = toScreen(bx, by);
    ctx.strokeStyle = P[part]; ctx.lineWidth = 2 * r * s;
    ctx.beginPath(); ctx.moveTo(a, b); ctx.lineTo(c, d); ctx.stroke();
  }
  for (const [x, y, r, part] of f.discs) {
    const [a, b] = toScreen(x, y);
    ctx.fillStyle = P[part]; ctx.beginPath(); ctx.arc(a, b, r * s, 0, 7); ctx.fill();
  }
  if (ft.cop !== null) {
    const [a, b] = toScreen(ft.cop, 0);
    ctx.fillStyle = P.cop; ctx.beginPath(); ctx.moveTo(a, b + 0.004 * s);
    ctx.lineTo(a - 0.0375 * s, b + 0.09 * s); ctx.lineTo(a + 0.0375 * s, b + 0.09 * s); ctx.fill();
    if (ft.force) scaledArrow([ft.cop, 0], ft.force, style.grf_scale, style.max_arrow, P.grf);
  }
  if (ft.fri !== null) {
    const [a, b] = toScreen(ft.fri, -0.06);
    ctx.strokeStyle = P.fri; ctx.lineWidth = 2 * devicePixelRatio;
    ctx.beginPath(); ctx.arc(a, b, 0.05 * s, 0, 7); ctx.stroke();
  }
  scaledArrow(f.grab, f.push.torso, style.push_scale, style.max_arrow, P.push);
  scaledArrow(f.hip, f.push.hip, style.push_scale, style.max_arrow, P.push);
}

// An arrow from `from` along `force` (N) at `scale` m/N, at most `max` m long (the window's).
function scaledArrow(from, force, scale, max, color) {
  let [dx, dy] = [force[0] * scale, force[1] * scale];
  const n = Math.hypot(dx, dy);
  if (!(n >= 1e-3)) return;
  if (n > max) { dx *= max / n; dy *= max / n; }
  const [a, b] = toScreen(...from), [c, d] = toScreen(from[0] + dx, from[1] + dy);
  ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 4;
  ctx.beginPath(); ctx.moveTo(a, b); ctx.lineTo(c, d); ctx.stroke();
  const h = 10 * devicePixelRatio, ang = Math.atan2(d - b, c - a);
  ctx.beginPath(); ctx.moveTo(c, d);
  ctx.lineTo(c - h * Math.cos(ang - 0.4), d - h * Math.sin(ang - 0.4));
  ctx.lineTo(c - h * Math.cos(ang + 0.4), d - h * Math.sin(ang + 0.4)); ctx.fill();
}

// The panel of a walker with feet: the window's numbers.
function feetPanel(f) {
  const ft = f.feet, m = (v) => v === null || v === undefined ? "—" : `${v >= 0 ? "+" : ""}${v.toFixed(3)} m`;
  const push = Math.hypot(f.push.torso[0] + f.push.hip[0], f.push.torso[1] + f.push.hip[1]) > 0
    ? `${(f.push.torso[0] + f.push.hip[0]).toFixed(0)}, ${(f.push.torso[1] + f.push.hip[1]).toFixed(0)} N` : "none";
  const rows = [
    ["gait", f.gait],
    ["steps", `${ft.step} (${ft.stance} stands)`],
    ["phase", ft.phase === "roll" ? "toe roll (underactuated)" : "flat (fully actuated)", hello.feet.palette[ft.phase]],
    ["CoP from the toe", m(ft.cop_from_toe)],
    ["FRI from the toe", m(ft.fri_from_toe)],
    ["sole, heel to toe", `${(-hello.feet.sole).toFixed(3)} to 0 m`],
    ["ground force", ft.force ? `${ft.force[0].toFixed(0)}, ${ft.force[1].toFixed(0)} N` : "—"],
    ["push", push],
    ["speed (last step)", ft.speed === null ? "—" : `${ft.speed.toFixed(3)} m/s`],
  ];
  const table = $("feet-table");
  if (table.rows.length !== rows.length) {
    table.innerHTML = "";
    for (let i = 0; i < rows.length; i++) { const r = table.insertRow(); r.insertCell(); r.insertCell(); }
  }
  rows.forEach(([k, v, color], i) => {
    const [a, b] = table.rows[i].cells;
    a.textContent = k; b.textContent = v; b.style.color = color || ""; b.style.fontWeight = color ? "600" : "";
  });
}

// What the marks on the ground are, each beside a swatch of its colour (the window's key).
function feetKey(P) {
  const key = $("feet-key");
  key.innerHTML = "";
  for (const [c, text] of [[P.flat, "support, heel to toe: the foot flat"], [P.roll, "support: the foot rolling on its toe"],
    [P.cop, "centre of pressure (CoP), the triangle"], [P.fri, "foot-rotation indicator (FRI), the ring"],
    [P.grf, "ground reaction force, at the CoP"]]) {
    const d = document.createElement("div"), sw = document.createElement("span");
    sw.style.background = c; d.appendChild(sw); d.appendChild(document.createTextNode(text)); key.appendChild(d);
  }
}

function arrow(at, force) {
  const n = Math.hypot(force[0], force[1]);
  if (n < 0.5) return;
  const len = Math.min(0.5, n / 100), ux = force[0] / n, uy = force[1] / n;
  const tip = [at[0], at[1]], tail = [at[0] - ux * len, at[1] - uy * len];
  const [a, b] = toScreen(...tail), [c, d] = toScreen(...tip);
  ctx.strokeStyle = "#c0392b"; ctx.fillStyle = "#c0392b"; ctx.lineWidth = 4;
  ctx.beginPath(); ctx.moveTo(a, b); ctx.lineTo(c, d); ctx.stroke();
  const h = 10 * devicePixelRatio, ang = Math.atan2(d - b, c - a);
  ctx.beginPath(); ctx.moveTo(c, d);
  ctx.lineTo(c - h * Math.cos(ang - 0.4), d - h * Math.sin(ang - 0.4));
  ctx.lineTo(c - h * Math.cos(ang + 0.4), d - h * Math.sin(ang + 0.4)); ctx.fill();
}

// A plot on a canvas: its title and legend, a line of numbers under them, the ranges'
// numbers at the axes, and mappers from data to pixels.
function chart(id, title, legend, xr, yr, note) {
  const c = $(id), g = c.getContext("2d"), d = devicePixelRatio;
  g.clearRect(0, 0, c.width, c.height);
  g.font = `${12 * d}px system-ui`; g.fillStyle = "#333"; g.fillText(title, 8 * d, 15 * d);
  let x = 8 * d + g.measureText(title).width + 10 * d;
  for (const [name, color] of legend) {
    g.fillStyle = color; g.fillText(name, x, 15 * d); x += g.measureText(name).width + 8 * d;
  }
  const lines = note === undefined ? [] : [].concat(note);
  g.font = `${10.5 * d}px system-ui`; g.fillStyle = "#555";
  lines.forEach((line, i) => g.fillText(line, 8 * d, (29 + 12 * i) * d));
  const left = 40 * d, right = 8 * d, top = (24 + 12 * lines.length) * d, bottom = 16 * d;
  if (!xr || !yr) return null;
  if (!(xr[1] > xr[0])) xr = [xr[0] - 1, xr[0] + 1];
  if (!(yr[1] > yr[0])) yr = [yr[0] - 1, yr[0] + 1];
  const px = (v) => left + (v - xr[0]) / (xr[1] - xr[0]) * (c.width - left - right);
  const py = (v) => top + (yr[1] - v) / (yr[1] - yr[0]) * (c.height - top - bottom);
  const num = (v) => Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 10 ? v.toFixed(1) : v.toFixed(2);
  g.font = `${10 * d}px system-ui`; g.fillStyle = "#777"; g.strokeStyle = "#ddd"; g.lineWidth = 1;
  g.strokeRect(left, top, c.width - left - right, c.height - top - bottom);
  g.textAlign = "right"; g.fillText(num(yr[1]), left - 3 * d, top + 8 * d); g.fillText(num(yr[0]), left - 3 * d, c.height - bottom);
  g.textAlign = "left"; g.fillText(num(xr[0]), left, c.height - 3 * d);
  g.textAlign = "right"; g.fillText(num(xr[1]), c.width - right, c.height - 3 * d); g.textAlign = "left";
  const path = (points, color, dash, width) => {
    g.strokeStyle = color; g.lineWidth = (width || 1.5) * d; g.setLineDash((dash || []).map((v) => v * d)); g.beginPath();
    let open = false;
    for (const [u, v] of points) {
      if (!Number.isFinite(u) || !Number.isFinite(v)) { open = false; continue; }
      if (open) g.lineTo(px(u), py(v)); else { g.moveTo(px(u), py(v)); open = true; }
    }
    g.stroke(); g.setLineDash([]);
  };
  const dot = ([u, v], color, r) => {
    if (!Number.isFinite(u) || !Number.isFinite(v)) return;
    g.fillStyle = color; g.beginPath(); g.arc(px(u), py(v), (r || 3) * d, 0, 7); g.fill();
  };
  return { g, px, py, path, dot };
}

// The smallest and largest of numbers (non-finite ones skipped).
function extent(values, lo = Infinity, hi = -Infinity) {
  for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  return [lo, hi];
}

// Live plots over the last HISTORY_S seconds: angles, torques against their limits, the
// friction ratio against μ, the step index.
function plots() {
  // Looking back on the timeline, the plots end at the tick shown (the session sends the
  // history up to it).
  const shown = frame && !frame.live ? history.filter((h) => h.t <= frame.sample.t) : history;
  // The last HISTORY_S seconds, or what there is of them.
  const t1 = shown.length ? shown[shown.length - 1].t : 0;
  const tr = [Math.max(t1 - HISTORY_S, shown.length ? shown[0].t : 0), t1];
  const feet = hello && hello.feet;
  const series = [
    ["plot-angles", feet ? "angles (rad), the sole's last" : "joint angles (rad)", (s) => s.q, null],
    ["plot-torques", "torques (N·m)", (s) => s.u, hello ? hello.limits : null],
    ["plot-friction", "|F_T / F_N|", (s) => [s.ratio], [0.6]],
    // A walker with feet: where the centre of pressure and the FRI are on the sole.
    feet ? ["plot-steps", "CoP, FRI (m)", (s) => [s.cop, Math.max(-1, Math.min(1, s.fri))], null,
      [feet.palette.cop, feet.palette.fri]]
      : ["plot-steps", "step", (s) => [s.step], null],
  ];
  for (const [id, title, pick, limits, colors] of series) {
    if (shown.length < 2) { chart(id, title, []); continue; }
    const values = shown.map(pick);
    let [lo, hi] = extent(values.flat());
    if (limits) for (const l of limits) { hi = Math.max(hi, l); lo = Math.min(lo, id === "plot-friction" ? 0 : -l); }
    // The sole, heel to toe, in view.
    if (id === "plot-steps" && feet) { lo = Math.min(lo, -feet.sole); hi = Math.max(hi, 0); }
    const p = chart(id, title, colors ? [["CoP", colors[0]], ["FRI", colors[1]]] : [], tr, [lo, hi]);
    if (limits) for (const l of limits) for (const v of id === "plot-friction" ? [l] : [l, -l]) p.path([[tr[0], v], [tr[1], v]], "#bbb", [4, 4], 1);
    if (id === "plot-steps" && feet) for (const v of [0, -feet.sole]) p.path([[tr[0], v], [tr[1], v]], "#bbb", [4, 4], 1);
    for (let k = 0; k < values[0].length; k++) p.path(shown.map((s, i) => [s.t, values[i][k]]), (colors || COLORS)[k % COLORS.length]);
  }
  if (!$("teach").hidden) teaching(shown, tr);
}

// The teaching views (the window's `--overlay` views, as plots): the virtual constraints'
// outputs y = h(q) − h_d(θ) and the step phase s (thesis (3.3), (3.29)); the zero dynamics in
// (θ, ζ = σ²/2) with the HZD orbit, the impact's jump and the V_max bound (3.46)–(3.52); the
// stride map ζ-_{k+1} against ζ-_k with ρ(ζ) = δ² ζ − V_zero(θ-) (3.49); the energies and
// the last step's balance.
const ORBIT = "#8c8c9a", BOUND = "#d64541", ROBOT = "#e8902a";
// The window's colours of the outputs y1..y4.
const OUTPUTS = ["#d73c32", "#3269d7", "#f09628", "#3caac8"];
function teaching(shown, tr) {
  const s = shown.length ? shown[shown.length - 1] : null;
  if (hello && hello.feet) return teachingFeet(s, shown);
  // The virtual constraints.
  const yLegend = ["y1", "y2", "y3", "y4"].map((n, i) => [n, OUTPUTS[i]]);
  if (shown.length > 1 && s.y) {
    const [lo, hi] = extent(shown.flatMap((h) => h.y));
    const m = Math.max(Math.abs(lo), Math.abs(hi), 0.01);
    const p = chart("teach-constraints", "outputs y (rad)", yLegend, tr, [-m, m],
      `step phase s = ${s.s.toFixed(2)}, |y| max ${Math.max(...s.y.map(Math.abs)).toFixed(4)} rad`);
    p.path([[tr[0], 0], [tr[1], 0]], "#ccc", [2, 3], 1);
    for (let k = 0; k < 4; k++) p.path(shown.map((h) => [h.t, h.y[k]]), OUTPUTS[k]);
    // The step phase as a bar along the bottom.
    const w = p.px(tr[1]) - p.px(tr[0]), y = p.py(-m) - 5 * devicePixelRatio;
    p.g.fillStyle = "#e3ddd0"; p.g.fillRect(p.px(tr[0]), y, w, 4 * devicePixelRatio);
    p.g.fillStyle = ROBOT; p.g.fillRect(p.px(tr[0]), y, Math.min(Math.max(s.s, 0), 1) * w, 4 * devicePixelRatio);
  } else chart("teach-constraints", "outputs y (rad)", yLegend);
  const zdLegend = [["orbit", ORBIT], ["V_max", BOUND], ["robot", ROBOT]];
  const stLegend = [["ρ", ORBIT], ["identity", BOUND], ["steps", ROBOT]];
  if (views && s && s.zd) {
    // The zero dynamics: this step's path on the orbit's plane.
    const trail = shown.filter((h) => h.step === s.step).map((h) => h.zd);
    const [x0, x1] = extent([...views.orbit.map((p) => p[0]), ...trail.map((p) => p[0])]);
    const [, y1] = extent([...views.orbit.map((p) => p[1]), ...views.bound.map((p) => p[1]), ...trail.map((p) => p[1])], 0, 0);
    const p = chart("teach-zd", "zero dynamics", zdLegend, [x0, x1], [0, 1.08 * y1],
      `θ against ζ = σ²/2; δ² = ${views.delta_sq.toFixed(3)}, V_max = ${views.v_max.toFixed(0)}`);
    p.path(views.orbit, ORBIT, null, 2); p.path(views.jump, ORBIT, [5, 4]);
    p.path(views.bound, BOUND, [3, 3]); p.path(trail, ROBOT + "99"); p.dot(s.zd, ROBOT, 3.5);
    // The stride map: the robot's steps against the restricted Poincaré map.
    const zeta = frame && frame.steps ? frame.steps.zeta : [];
    const [lo0, hi0] = extent([...zeta, views.zeta_star]);
    const pad = 0.15 * Math.max(hi0 - lo0, 0.05 * Math.abs(views.zeta_star));
    const [lo, hi] = [lo0 - pad, hi0 + pad];
    const rho = (z) => views.delta_sq * z - views.v_minus;
    const q = chart("teach-stride", "stride map ζ-", stLegend, [lo, hi], [lo, hi],
      `fixed point ζ* = ${views.zeta_star.toFixed(1)}, slope δ² = ${views.delta_sq.toFixed(3)}`);
    q.path([[lo, rho(lo)], [hi, rho(hi)]], ORBIT, null, 2); q.path([[lo, lo], [hi, hi]], BOUND, [3, 3]);
    if (zeta.length) {
      const web = [[zeta[0], zeta[0]]];
      for (let k = 0, z = zeta[0]; k < 8; k++) { const n = rho(z); web.push([z, n], [n, n]); z = n; }
      q.path(web, ROBOT + "80", null, 1);
      for (let k = 0; k + 1 < zeta.length; k++) q.dot([zeta[k], zeta[k + 1]], ROBOT, 2.5);
    }
    q.dot([views.zeta_star, views.zeta_star], ORBIT, 3.5);
  } else { chart("teach-zd", "zero dynamics", zdLegend); chart("teach-stride", "stride map ζ-", stLegend); }
  // The energies, and the balance of the last step.
  const eLegend = [["kinetic", COLORS[3]], ["potential", COLORS[0]], ["total", "#555"]];
  if (shown.length > 1 && s.kv) {
    const e = shown.map((h) => [h.kv[0], h.kv[1], h.kv[0] + h.kv[1]]);
    const a = frame && frame.steps ? frame.steps.account : null;
    const f = (v) => v.toFixed(1);
    const balance = a ? [`step ${a.step}: ΔE ${f(a.change)} = motors ${f(a.motors)} − friction ${f(a.friction)}`,
      `+ pushes ${f(a.pushes)} (residual ${a.residual.toExponential(0)}); impact −${f(a.impact)}`]
      : ["the balance of a step appears at its impact", ""];
    const p = chart("teach-energy", "energy (J)", eLegend, tr, extent(e.flat()), balance);
    [COLORS[3], COLORS[0], "#555"].forEach((c, k) => p.path(shown.map((h, i) => [h.t, e[i][k]]), c));
  } else chart("teach-energy", "energy (J)", eLegend);
}

// The teaching views of a walker with feet (the window's, book ch. 10): the zero dynamics of
// both phases in (θ, ζ = σ²/2), the flat part in the flat colour and the roll part in the
// roll colour, the switch (10.49) and the impact (10.53) as dashed jumps, the robot's path
// this step and its point now; the stride map ζ_a- of a step against the one before, on the
// affine map of the orbit's slope and fixed point (10.85), (10.89), with the cobweb the
// session computes. RABBIT's other views are greyed, with the reason.
function teachingFeet(s, shown) {
  const P = hello.feet.palette, V = views && views.feet;
  for (const [id, title] of [["teach-constraints", "outputs y (rad)"], ["teach-energy", "energy (J)"]]) {
    chart(id, title, [], null, null, hello.feet.views_not_yet.split(/ (?=\()/));
  }
  const zdLegend = [["flat", P.flat], ["roll", P.roll], ["robot", ROBOT]];
  const stLegend = [["ρ", ORBIT], ["identity", BOUND], ["steps", ROBOT]];
  if (!V || !s || !s.zd) { chart("teach-zd", "zero dynamics", zdLegend); chart("teach-stride", "stride map ζ_a-", stLegend); return; }
  const trail = shown.filter((h) => h.step === s.step && h.zd).map((h) => h.zd);
  const all = [...V.flat, ...V.roll, ...trail];
  const [x0, x1] = extent(all.map((p) => p[0]));
  const [, y1] = extent(all.map((p) => p[1]), 0, 0);
  const p = chart("teach-zd", "zero dynamics", zdLegend, [x0, x1], [0, 1.08 * y1], [V.deltas, "θ against ζ = σ²/2, in (kg m²)²/s²"]);
  p.path(V.flat, P.flat, null, 2); p.path(V.roll, P.roll, null, 2);
  p.path(V.switch, ORBIT, [5, 4]); p.path(V.impact, ORBIT, [5, 4]);
  p.path(trail, ROBOT + "99"); p.dot(s.zd, ROBOT, 3.5);
  const st = frame && frame.steps ? frame.steps : { zeta: [], web: [], range: [V.zeta_star * 0.9, V.zeta_star * 1.1] };
  const [lo, hi] = st.range, rho = (z) => V.zeta_star + V.slope * (z - V.zeta_star);
  const q = chart("teach-stride", "stride map ζ_a-", stLegend, [lo, hi], [lo, hi],
    `fixed point ζ_a- = ${V.zeta_star.toFixed(1)}, slope ${V.slope.toFixed(3)}`);
  q.path([[lo, rho(lo)], [hi, rho(hi)]], ORBIT, null, 2); q.path([[lo, lo], [hi, hi]], BOUND, [3, 3]);
  q.path(st.web, ROBOT + "80", null, 1);
  for (let k = 0; k + 1 < st.zeta.length; k++) q.dot([st.zeta[k], st.zeta[k + 1]], ROBOT, 2.5);
  q.dot([V.zeta_star, V.zeta_star], ORBIT, 3.5);
}

// The mouse spring: press on the torso, drag, release.
function pointer(event) {
  const r = scene.getBoundingClientRect();
  return toWorld((event.clientX - r.left) * devicePixelRatio, (event.clientY - r.top) * devicePixelRatio);
}
scene.addEventListener("pointerdown", (e) => {
  if (!frame || followed || REC) return;
  const [x, y] = pointer(e);
  if (Math.hypot(x - frame.grab[0], y - frame.grab[1]) < 0.3) {
    dragging = true; scene.setPointerCapture(e.pointerId); send({ type: "drag", x, y });
  }
});
scene.addEventListener("pointermove", (e) => { if (dragging) { const [x, y] = pointer(e); send({ type: "drag", x, y }); } });
const release = () => { if (dragging) { dragging = false; send({ type: "release" }); } };
scene.addEventListener("pointerup", release);
scene.addEventListener("pointercancel", release);

$("pause").onclick = () => {
  if (!REC) return send({ type: "pause", paused: !(frame && frame.paused) });
  if (play.paused && frame && frame.t >= frame.timeline[1]) play.clock = 0;
  play.paused = !play.paused;
};
$("reset").onclick = () => { history = []; send({ type: "reset" }); status(""); };
$("push").onclick = () => send({ type: "push" });
$("save").onclick = () => send({ type: "save" });
$("export").onclick = () => send({ type: "export" });
$("controller").onchange = (e) => send({ type: "controller", name: e.target.value });
$("speed").onchange = (e) => { if (e.target.value) send({ type: "speed", speed: Number(e.target.value) }); };
$("stride").onchange = (e) => send({ type: "stride", mode: e.target.value });
$("robot").onchange = (e) => { history = []; send({ type: "robot", name: e.target.value }); };
$("gait").onchange = (e) => { if (e.target.value) send({ type: "gait", name: e.target.value }); };
$("rate").oninput = (e) => {
  const times = Math.min(4, Math.max(0.1, Math.round(10 ** Number(e.target.value) * 100) / 100));
  $("rate-value").textContent = times.toFixed(2); send({ type: "rate", scale: times });
};
$("mass").oninput = (e) => { $("mass-value").textContent = `×${Number(e.target.value).toFixed(2)}`; send({ type: "mass", scale: Number(e.target.value) }); };
$("noise").oninput = (e) => { $("noise-value").textContent = `${e.target.value} %`; send({ type: "noise", percent: Number(e.target.value) }); };
$("timeline").oninput = (e) => {
  if (!frame) return;
  if (REC) { play.paused = true; play.clock = Number(e.target.value) * (frame.timeline[1] - frame.timeline[0]); return; }
  const [lo, hi] = frame.timeline;
  send({ type: "seek", t: lo + Number(e.target.value) * (hi - lo) });
};

function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name; a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

resize();
requestAnimationFrame(draw);
