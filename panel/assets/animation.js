"use strict";
// The arm's animation: frames from /api/animate (design::animate, the same geometry as
// `design animate`), drawn as polylines in metres; play, pause, scrub, speed, two runs side by side.
const anim = { a: null, b: null, frame: 0, playing: false, last: 0, clock: 0 };

function drawArm(svg, a, k) {
  while (svg.firstChild) svg.removeChild(svg.firstChild);
  if (!a) return;
  const f = a.frames[Math.min(k, a.frames.length - 1)];
  const R = 1.1 * a.reach_m;
  svg.setAttribute("viewBox", `${-R} ${-R} ${2 * R} ${2 * R}`);
  const g = el("g", { transform: "scale(1,-1)" }, svg);
  el("line", { x1: -R, x2: R, y1: 0, y2: 0, stroke: "#ddd", "stroke-width": R / 300 }, g);
  el("circle", { cx: 0, cy: 0, r: R / 60, fill: "#222" }, g);
  f.links.forEach((line, j) => el("polyline", {
    class: "link", id: `${svg.id}-link${j}`, points: line.map(p => p[0] + "," + p[1]).join(" "),
    fill: "none", stroke: PALETTE[j], "stroke-width": R / 70, "stroke-linecap": "round",
  }, g));
  el("circle", { class: "payload", cx: f.payload[0], cy: f.payload[1], r: R / 80 + R / 20 * Math.sqrt(a.payload_kg), fill: "#111" }, g);
  const label = el("text", { x: -R * 0.97, y: -R * 0.9, "font-size": R / 14 }, svg);
  label.textContent = `${a.rig} t = ${f.t.toFixed(3)} s (${a.source}, ×${a.exaggerate})`;
  svg.dataset.frame = Math.min(k, a.frames.length - 1);
  svg.dataset.t = f.t;
  svg.dataset.tip = JSON.stringify(f.tip);
}

function showFrame(k) {
  const n = Math.max(anim.a ? anim.a.frames.length : 0, anim.b ? anim.b.frames.length : 0);
  anim.frame = Math.max(0, Math.min(k, n - 1));
  drawArm($("anim-a"), anim.a, anim.frame);
  drawArm($("anim-b"), anim.b, anim.frame);
  $("anim-scrub").value = anim.frame;
  const a = anim.a || anim.b;
  $("anim-frame").textContent = a ? `frame ${anim.frame + 1} / ${n}` : "no frames";
}

async function loadAnimation() {
  const q = r => `/api/animate?run=${r}&source=${$("anim-source").value}&exaggerate=${encodeURIComponent($("anim-exaggerate").value)}&fps=25`;
  anim.a = await api("GET", q($("anim-run-a").value));
  anim.b = $("anim-run-b").value ? await api("GET", q($("anim-run-b").value)) : null;
  const n = Math.max(anim.a.frames.length, anim.b ? anim.b.frames.length : 0);
  $("anim-scrub").max = n - 1;
  anim.clock = 0;
  showFrame(0);
}

function tick(now) {
  if (!anim.playing) return;
  const a = anim.a || anim.b;
  const dt = anim.last ? (now - anim.last) / 1000 : 0;
  anim.last = now;
  anim.clock += dt * parseFloat($("anim-speed").value);
  const k = Math.floor(anim.clock * a.fps / a.speed);
  if (k >= parseInt($("anim-scrub").max, 10)) { showFrame(k); anim.playing = false; return; }
  if (k !== anim.frame) showFrame(k);
  requestAnimationFrame(tick);
}

window.addEventListener("DOMContentLoaded", () => {
  $("anim-load").onclick = guard(loadAnimation);
  $("anim-play").onclick = guard(async () => {
    if (!anim.a) await loadAnimation();
    if (anim.frame >= parseInt($("anim-scrub").max, 10)) anim.frame = 0;
    const a = anim.a;
    anim.clock = anim.frame * a.speed / a.fps;
    anim.playing = true;
    anim.last = 0;
    requestAnimationFrame(tick);
  });
  $("anim-pause").onclick = () => { anim.playing = false; };
  $("anim-scrub").oninput = () => { anim.playing = false; showFrame(parseInt($("anim-scrub").value, 10)); };
});
