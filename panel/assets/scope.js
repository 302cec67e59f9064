"use strict";
// The live scope: polls /api/scope?cursor=N (rtd::scope's decimated frames: min/max per bucket,
// never a wait on the daemon), draws tip/joint/strain/input envelopes, the latency histogram and
// the events.
const scope = { cursor: 0, buckets: [], signals: [], timer: null, window_s: 10 };

function drawScope() {
  for (const group of ["tip", "joint", "strain", "input"]) {
    const series = [];
    scope.signals.forEach((s, i) => {
      if (s.group !== group && !(group === "tip" && s.group === "reference")) return;
      const x = scope.buckets.map(b => b.t);
      series.push({ kind: s.group === "reference" ? "line" : "band", dash: s.group === "reference" ? "2,3" : "",
        x, y: scope.buckets.map(b => b.max[i]), ylo: scope.buckets.map(b => b.min[i]), label: `${s.name} [${s.unit}]` });
    });
    plot($("scope-" + group), { series, xlabel: "t [s]", ylabel: group, empty: "no samples yet" });
  }
}

function drawLatency(bins) {
  const x = [], y = [];
  // Up to the last bin with a count: the tail of empty bins would squeeze the distribution.
  let n = bins.length;
  while (n > 0 && bins[n - 1].count === 0) n--;
  for (const b of bins.slice(0, n)) { x.push(b.lo, b.hi); y.push(b.count, b.count); }
  plot($("scope-latency"), { series: [{ x, y, label: "wake-up latency [µs] (count)" }], xlabel: "latency [µs]", ylabel: "count", empty: "no latency yet" });
}

async function poll() {
  const n = $("daemon-name").value.trim();
  const f = await api("GET", `/api/scope?cursor=${scope.cursor}` + (n ? "&rig=" + encodeURIComponent(n) : ""));
  scope.cursor = f.cursor;
  scope.signals = f.signals;
  scope.buckets = scope.buckets.concat(f.buckets);
  const tEnd = scope.buckets.length ? scope.buckets[scope.buckets.length - 1].t : 0;
  scope.buckets = scope.buckets.filter(b => b.t >= tEnd - scope.window_s);
  $("scope-state").textContent = f.state;
  $("scope-seen").textContent = f.samples_seen;
  $("scope-lost").textContent = f.samples_lost;
  const ul = $("scope-events");
  for (const e of f.events) {
    const li = document.createElement("li");
    li.textContent = `${e.t.toFixed(3)} s ${e.kind}: ${e.text}`;
    ul.appendChild(li);
  }
  drawScope();
  drawLatency(f.latency_us);
}

function connectScope() {
  if (scope.timer) return;
  scope.cursor = 0;
  scope.buckets = [];
  const step = async () => {
    try { await poll(); } catch (e) { status("scope: " + e.message, true); }
    if (scope.timer) scope.timer = setTimeout(step, 200);
  };
  scope.timer = setTimeout(step, 0);
}

window.addEventListener("DOMContentLoaded", () => {
  $("scope-connect").onclick = connectScope;
  $("scope-disconnect").onclick = () => { clearTimeout(scope.timer); scope.timer = null; };
});
