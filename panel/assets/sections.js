"use strict";
// The five sections of the main panel: model, design, reference, plots, commands.
const state = { model: null, design: null, runs: {}, joints: 1, controller: false };

function guard(f) {
  return async (...a) => {
    try { status("working…"); await f(...a); status("ready"); }
    catch (e) { status(e.message, true); }
  };
}

// ---- model -----------------------------------------------------------------------------------
async function loadConfigs() {
  const c = await api("GET", "/api/configs");
  $("rig-select").innerHTML = c.rigs.map(r => `<option>${r}</option>`).join("");
  $("design-select").innerHTML = c.designs.map(r => `<option>${r}</option>`).join("");
  if (c.daemon_rig) $("daemon-name").value = c.daemon_rig;
}

function sizeOf(id) { const v = $(id).value; return v === "" ? null : parseInt(v, 10); }

async function selectRig(overrides) {
  const m = await api("POST", "/api/rig", { rig: $("rig-select").value, modes: sizeOf("modes-input"), elements: sizeOf("elements-input"), overrides: overrides || [] });
  showModel(m);
  // The shipped pairs: rigNdof-horizontal → design-Ndof.toml, rigNdof-vertical → design-Ndof-vertical.toml.
  const guess = m.name.replace(/^rig/, "design-").replace("-horizontal", "") + ".toml";
  if ([...$("design-select").options].some(o => o.value === guess)) $("design-select").value = guess;
  const sh = await api("GET", "/api/shapes");
  drawShapes(sh);
}

function showModel(m) {
  state.model = m;
  state.joints = (m.components.filter(c => c.at.endsWith(".motor"))).length || 1;
  $("model-info").textContent = `${m.name}: ${m.rig}`;
  const rows = m.components.map(c => {
    const cells = Object.entries(c.fields).map(([k, v]) =>
      `<td class="${c.overridden.includes(k) ? "changed" : ""}" title="${k}">${k}<br><input data-at="${c.at}" data-field="${k}" data-orig="${v}" value="${v}"></td>`).join("");
    return `<tr><th>${c.at}<br>${c.name}</th>${cells}</tr>`;
  }).join("");
  $("components").innerHTML = `<table class="components">${rows}</table>`;
  const modes = m.modes;
  const lines = [];
  for (const [k, v] of Object.entries(modes)) {
    if (Array.isArray(v) && v.length && typeof v[0] === "number") lines.push(`${k}: ${v.map(x => x.toFixed(3)).join(", ")}`);
    else if (typeof v === "number") lines.push(`${k}: ${v}`);
  }
  $("modes-list").innerHTML = `<pre id="modes-json">${lines.join("\n") || JSON.stringify(modes).slice(0, 600)}</pre>`;
}

function overrides() {
  return [...document.querySelectorAll("#components input")]
    .filter(i => i.value !== i.dataset.orig || i.parentElement.classList.contains("changed"))
    .map(i => ({ at: i.dataset.at, field: i.dataset.field, value: parseFloat(i.value) }));
}

function drawShapes(sh) {
  const series = [];
  sh.coupled.forEach((m, i) => m.w.forEach((w, j) => {
    const off = sh.x.slice(0, j).reduce((a, x) => a + x[x.length - 1], 0);
    series.push({ x: sh.x[j].map(v => v + off), y: w, color: PALETTE[i % 8], label: j === 0 ? `mode ${i + 1}: ${m.hz.toFixed(2)} Hz` : "" });
  }));
  plot($("shapes-svg"), { series, xlabel: "x along the links [m]", ylabel: "W / max|W|" });
}

// ---- design ----------------------------------------------------------------------------------
function valueText(v) { return Array.isArray(v) ? v.join(", ") : String(v); }
function parseValue(text, like) {
  if (typeof like === "boolean") return text;
  if (typeof like === "string") return text;
  const nums = text.split(",").map(s => s.trim()).filter(s => s !== "").map(Number);
  if (nums.some(n => !isFinite(n))) throw new Error(`not a number: ${text}`);
  return Array.isArray(like) ? nums : nums[0];
}
function field(id, label, v) {
  if (typeof v === "boolean") return `<label>${label} <input type="checkbox" id="${id}" ${v ? "checked" : ""}></label>`;
  return `<label>${label} <input id="${id}" value="${valueText(v)}" size="${Math.max(6, valueText(v).length + 2)}"></label>`;
}

async function loadDesign() {
  const d = await api("GET", "/api/design?file=" + encodeURIComponent($("design-select").value));
  state.design = d.design;
  const t = d.design;
  let html = "";
  for (const [k, v] of Object.entries(t)) if (typeof v !== "object" || Array.isArray(v)) html += field(`d-top-${k}`, k, v);
  for (const sec of ["weights", "noise", "limits", "goals"]) {
    if (!t[sec]) continue;
    html += `<fieldset><legend>${sec}</legend>` + Object.entries(t[sec]).map(([k, v]) => field(`d-${sec}-${k}`, k, v)).join("") + "</fieldset>";
  }
  ((t.schedule || {}).axes || []).forEach((a, i) => {
    html += `<fieldset><legend>schedule axis ${i + 1}</legend>` + Object.entries(a).map(([k, v]) => field(`d-axis${i}-${k}`, k, v)).join("") + "</fieldset>";
  });
  $("design-form").innerHTML = html;
}

function editedDesign() {
  const t = JSON.parse(JSON.stringify(state.design));
  const read = (id, like) => { const e = $(id); return e.type === "checkbox" ? e.checked : parseValue(e.value, like); };
  for (const k of Object.keys(t)) if (typeof t[k] !== "object" || Array.isArray(t[k])) t[k] = read(`d-top-${k}`, t[k]);
  for (const sec of ["weights", "noise", "limits", "goals"]) if (t[sec]) for (const k of Object.keys(t[sec])) t[sec][k] = read(`d-${sec}-${k}`, t[sec][k]);
  ((t.schedule || {}).axes || []).forEach((a, i) => { for (const k of Object.keys(a)) a[k] = read(`d-axis${i}-${k}`, a[k]); });
  return t;
}

async function synth() {
  if (!state.design) await loadDesign();
  const s = await api("POST", "/api/synth", { design: editedDesign() });
  const p = s.slowest_pole;
  $("synth-result").textContent =
    `certificate: ${s.checked} closed loops checked (grid points and midpoints)\n` +
    `worst rho ${s.worst_rho} at ${s.worst_is_midpoint ? "midpoint" : "grid point"} ${s.worst_at}\n` +
    `slowest pole |z| = ${p.abs.toFixed(6)} (tau = ${p.tau_s.toFixed(3)} s), residual ${s.max_residual.toExponential(2)}\n` +
    `grid ${s.grid_size} points; wrote ${s.output}` + (s.notes.length ? "\n" + s.notes.join("\n") : "");
  $("synth-result").dataset.worstRho = s.worst_rho;
  state.controller = true;
  $("rtd-hint").textContent = `rtd --controller ${s.output} --sim ${state.model.rig} --wait-for-start`;
}

// ---- reference -------------------------------------------------------------------------------
function buildSpec() {
  const [shape, a, b, at] = [$("ref-shape").value, $("ref-amp").value, $("ref-arg").value, $("ref-at").value];
  const one = { r2r: `r2r:${a},${b}@${at}`, move: `move:${a}@${at}`, step: `step:${a}@${at}`, ramp: `ramp:${a}@${at}`, sine: `sine:${a},${b}`, square: `square:${a},${b}` }[shape];
  $("ref-spec").value = Array(state.joints).fill(one).join("|");
}

// ---- plots -----------------------------------------------------------------------------------
function cols(run, group) { return run.columns.filter(c => c.group === group); }
function drawRuns() {
  const tips = [], inputs = [];
  Object.entries(state.runs).forEach(([name, run], k) => {
    const c = PALETTE[k];
    for (const col of cols(run, "reference")) tips.push({ x: run.t, y: col.v, color: c, dash: "2,3", label: `${name} ${col.name}` });
    const truth = cols(run, "true_tip");
    for (const col of (truth.length ? truth : cols(run, "tip"))) tips.push({ x: run.t, y: col.v, color: c, label: `${name} ${col.name}` });
    for (const col of cols(run, "input")) inputs.push({ x: run.t, y: col.v, color: c, label: `${name} ${col.name}` });
  });
  plot($("plot-time"), { series: tips, xlabel: "t [s]", ylabel: "tip angle [rad]", empty: "simulate, or load an experiment run" });
  plot($("plot-input"), { series: inputs, xlabel: "t [s]", ylabel: "input [V]", empty: "" });
}

async function drawAnalysis() {
  const q = `input=${encodeURIComponent($("bode-input").value)}&output=${encodeURIComponent($("bode-output").value)}`;
  const b = await api("GET", "/api/bode?" + q);
  plot($("plot-bode"), { xlog: true, series: [{ x: b.omega, y: b.mag_db, label: `|G| ${b.input} → ${b.output} [dB]` }], xlabel: "ω [rad/s]", ylabel: "dB" });
  const pz = await api("GET", "/api/pzmap");
  const all = pz.poles.concat(pz.zeros, pz.closed_loop || []).map(p => p.wn).filter(w => w > 0);
  const w0 = Math.pow(10, Math.floor(Math.log10(Math.min(...all))) - 0.0001);
  const map = (ps, marker, color, label) => {
    const x = [], y = [];
    for (const p of ps) { const r = p.wn > 0 ? Math.log10(p.wn / w0) : 0; x.push(p.wn > 0 ? r * p.re / p.wn : 0); y.push(p.wn > 0 ? r * p.im / p.wn : 0); }
    return { x, y, kind: "points", marker, color, label };
  };
  plot($("plot-pz"), { series: [map(pz.poles, "x", PALETTE[0], "plant poles"), map(pz.zeros, "o", PALETTE[1], "zeros"), map(pz.closed_loop || [], "x", PALETTE[2], "closed loop")], xlabel: `log-polar: radius log10(ωₙ/${fmt(w0)})·(re, im)/ωₙ`, ylabel: "" });
}

async function uploadExp(ev) {
  const f = ev.target.files[0];
  if (!f) return;
  state.runs.exp = await api("POST", "/api/runs/exp", await f.text(), true);
  drawRuns();
}

// ---- commands --------------------------------------------------------------------------------
async function simulate() {
  const pp = $("plant-payload").value;
  const s = await api("POST", "/api/simulate", { reference: $("ref-spec").value, duration: parseFloat($("duration").value), seed: parseInt($("seed").value, 10), plant_payload: pp === "" ? null : parseFloat(pp) });
  $("sim-result").textContent = s.text + (s.faults ? `\nfaulted: fault word ${s.faults}` : "");
  state.runs.sim = s.run;
  const last = Object.entries(s.run.last);
  $("sim-last").innerHTML = `<tr><th colspan="2">last row: t = ${s.run.t_last} s, ${s.run.rows} rows</th></tr>` +
    last.map(([k, v]) => `<tr><th>${k}</th><td id="last-${k}">${String(v)}</td></tr>`).join("");
  $("sim-last").dataset.rows = s.run.rows;
  drawRuns();
}

async function evaluate() {
  const e = await api("POST", "/api/evaluate", { run: "sim" });
  const rows = (e.goals || []).map(g => `<tr><td>${g.goal}</td><td>${g.channel}</td><td>${g.value === null ? g.note : g.value.toPrecision(4)}</td><td>${g.bound}</td><td class="${g.pass ? "pass" : "fail"}">${g.pass ? "pass" : "FAIL"}</td></tr>`).join("");
  $("eval-result").innerHTML = `<p id="eval-verdict">${e.pass ? "every goal met" : "a goal failed"}</p><table><tr><th>goal</th><th>channel</th><th>value</th><th>bound</th><th></th></tr>${rows}</table>`;
}

function daemonQuery() { const n = $("daemon-name").value.trim(); return n ? "?rig=" + encodeURIComponent(n) : ""; }
async function ctl(what, body) {
  const a = await api("POST", `/api/ctl/${what}${daemonQuery()}`, body || {});
  $("ctl-answer").textContent = `${a.command}: ${a.accepted ? "accepted" : "refused"}${a.reason ? " (" + a.reason + ")" : ""}; state ${a.state}`;
}

window.addEventListener("DOMContentLoaded", guard(async () => {
  $("load-rig").onclick = guard(() => selectRig());
  $("apply-overrides").onclick = guard(() => selectRig(overrides()));
  $("load-design").onclick = guard(loadDesign);
  $("synth").onclick = guard(synth);
  for (const id of ["ref-shape", "ref-amp", "ref-arg", "ref-at"]) $(id).onchange = buildSpec;
  $("simulate").onclick = guard(simulate);
  $("evaluate").onclick = guard(evaluate);
  $("draw-analysis").onclick = guard(drawAnalysis);
  $("upload-exp").onchange = guard(uploadExp);
  $("ctl-start").onclick = guard(() => ctl("start"));
  $("ctl-stop").onclick = guard(() => ctl("stop"));
  $("ctl-reference").onclick = guard(() => ctl("reference", { theta: $("ctl-ref").value.split("|").map(Number) }));
  $("ctl-payload").onclick = guard(() => ctl("payload", { kg: parseFloat($("ctl-kg").value) }));
  $("ctl-release").onclick = guard(() => ctl("payload", { release: true }));
  drawRuns();
  await loadConfigs();
  await selectRig();
  await loadDesign();
}));
