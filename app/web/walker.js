// walker serve: the page. It draws what its session sends (links and contact points, not a
// hard-coded robot) and sends what the user does; the simulation runs in the server.
"use strict";

const $ = (id) => document.getElementById(id);
const scene = $("scene");
const ctx = scene.getContext("2d");
const HISTORY_S = 10;
const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd"];
let hello = null;
let frame = null;
let history = [];
let dragging = false;
let frames = 0, received = 0, fps = 0, rate = 0, lastCount = performance.now();
let view = { scale: 200, x0: 0, y0: 0 };

// An exported run (`export HTML`) carries its frames and plays them offline; otherwise the
// page talks to its session. `?follow=N` watches session N (the teacher's) instead of running
// one of our own.
const REC = window.WALKER_RECORDING || null;
const followed = new URLSearchParams(location.search).get("follow");
let ws = null;
const send = (msg) => { if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg)); };
const status = (text) => { $("status").textContent = text || ""; };

if (!REC) {
  ws = new WebSocket(`ws://${location.host}/ws${followed ? `?follow=${encodeURIComponent(followed)}` : ""}`);
  ws.onmessage = (event) => {
    const msg = JSON.parse(event.data);
    if (msg.type === "hello") {
      hello = msg; fillSelectors(msg);
      if (msg.session !== undefined) {
        $("share").textContent = `session ${msg.session}: the class follows it at ${location.origin}/?follow=${msg.session}`;
      }
    }
    else if (msg.type === "following") {
      $("share").textContent = `following session ${msg.session} (watch only)`;
      for (const el of document.querySelectorAll("#panel button, #panel select, #panel input")) el.disabled = true;
      scene.style.cursor = "default";
    }
    else if (msg.type === "ended") { status(msg.message); }
    else if (msg.type === "frame") { onFrame(msg); }
    else if (msg.type === "recording") { download("walker-run.toml", msg.toml, "application/toml"); }
    else if (msg.type === "export") { download("walker-run.html", msg.html, "text/html"); }
    else if (msg.type === "error") { status(msg.message); }
    else if (msg.type === "full") { status(msg.message); }
  };
  ws.onclose = () => {
    if (!$("status").textContent) status("the session has ended: reload the page for a new one");
    for (const el of document.querySelectorAll("#panel button, #panel select, #panel input")) el.disabled = true;
  };
} else {
  hello = REC.hello;
  window.addEventListener("DOMContentLoaded", () => {
    fillSelectors(hello);
    for (const el of document.querySelectorAll("#panel select, #panel input:not(#timeline), #push, #reset, #save, #export")) el.disabled = true;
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
  fill($("gait"), ["", ...h.gaits], (g) => g || "(the scenario's)", "");
  fill($("robot"), h.robots, (r) => r, h.robots[0]);
  $("robot").disabled = h.robots.length < 2;
}

function onFrame(f) {
  received += 1;
  frame = f;
  if (f.sample && f.live) {
    if (history.length && f.sample.t < history[history.length - 1].t) history = [];
    history.push(f.sample);
    while (history.length && history[0].t < f.sample.t - HISTORY_S) history.shift();
  }
  const [lo, hi] = f.timeline;
  const tl = $("timeline");
  if (document.activeElement !== tl) tl.value = hi > lo ? (f.t - lo) / (hi - lo) : 1;
  $("pause").textContent = f.paused ? "run" : "pause";
  if ($("controller").value !== f.controller && document.activeElement !== $("controller")) $("controller").value = f.controller;
  // The sliders show the session's values (a scenario's, a branch's, the teacher's).
  for (const [id, value, label] of [["mass", f.mass, (v) => `×${v.toFixed(2)}`], ["noise", f.noise, (v) => `${v.toFixed(0)} %`]]) {
    if (value === undefined || document.activeElement === $(id)) continue;
    $(id).value = value; $(`${id}-value`).textContent = label(value);
  }
}

function resize() {
  const r = scene.getBoundingClientRect();
  scene.width = r.width * devicePixelRatio; scene.height = r.height * devicePixelRatio;
  for (const c of document.querySelectorAll("#plots canvas")) {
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
  if (frame) {
    view.scale = scene.height / 2.0;
    const hip = frame.joints[1];
    view.x0 = hip[0] - scene.width / view.scale / 2; view.y0 = -0.15;
    // Ground, with ticks every 0.5 m so that walking shows.
    ctx.strokeStyle = "#8c7f6a"; ctx.lineWidth = 2;
    const [gx0, gy] = toScreen(view.x0, 0), [gx1] = toScreen(view.x0 + scene.width / view.scale, 0);
    ctx.beginPath(); ctx.moveTo(gx0, gy); ctx.lineTo(gx1, gy); ctx.stroke();
    ctx.fillStyle = "#8c7f6a";
    for (let x = Math.floor(view.x0 * 2) / 2; x < view.x0 + scene.width / view.scale; x += 0.5) {
      const [px, py] = toScreen(x, 0); ctx.fillRect(px - 1, py, 2, 8);
    }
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
    arrow(frame.grab, frame.push.torso); arrow(frame.joints[1], frame.push.hip);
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
  }
  plots();
  const followers = frame && frame.followers ? `, ${frame.followers} following` : "";
  const behind = frame && frame.realtime !== undefined && frame.realtime < 0.95
    ? `; behind real time (${frame.realtime.toFixed(2)}×): this server has more sessions than it can run` : "";
  $("hud").textContent = REC ? `page ${fps.toFixed(0)} frames/s, offline`
    : `page ${fps.toFixed(0)} frames/s, ${rate.toFixed(0)} from the server${followers}${behind}`;
  requestAnimationFrame(draw);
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

// Live plots over the last HISTORY_S seconds: angles, torques against their limits, the
// friction ratio against μ, the step index.
function plots() {
  const series = [
    ["plot-angles", "joint angles (rad)", (s) => s.q, null],
    ["plot-torques", "torques (N·m)", (s) => s.u, hello ? hello.limits : null],
    ["plot-friction", "|F_T / F_N|", (s) => [s.ratio], [0.6]],
    ["plot-steps", "step", (s) => [s.step], null],
  ];
  for (const [id, title, pick, limits] of series) {
    const c = $(id), g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    g.fillStyle = "#333"; g.font = `${12 * devicePixelRatio}px system-ui`; g.fillText(title, 8, 16 * devicePixelRatio);
    if (history.length < 2) continue;
    const values = history.map(pick);
    let lo = Infinity, hi = -Infinity;
    for (const v of values) for (const x of v) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
    if (limits) for (const l of limits) { hi = Math.max(hi, l); lo = Math.min(lo, id === "plot-friction" ? 0 : -l); }
    if (hi - lo < 1e-9) { hi += 1; lo -= 1; }
    const t1 = history[history.length - 1].t, t0 = t1 - HISTORY_S, top = 24 * devicePixelRatio;
    const px = (t) => (t - t0) / HISTORY_S * c.width, py = (v) => top + (hi - v) / (hi - lo) * (c.height - top - 6);
    if (limits) {
      g.strokeStyle = "#bbb"; g.setLineDash([4, 4]);
      for (const l of limits) for (const v of id === "plot-friction" ? [l] : [l, -l]) { g.beginPath(); g.moveTo(0, py(v)); g.lineTo(c.width, py(v)); g.stroke(); }
      g.setLineDash([]);
    }
    for (let k = 0; k < values[0].length; k++) {
      g.strokeStyle = COLORS[k % COLORS.length]; g.lineWidth = 1.5 * devicePixelRatio; g.beginPath();
      history.forEach((s, i) => { const x = px(s.t), y = py(values[i][k]); i ? g.lineTo(x, y) : g.moveTo(x, y); });
      g.stroke();
    }
  }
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
$("gait").onchange = (e) => { if (e.target.value) send({ type: "gait", name: e.target.value }); };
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
