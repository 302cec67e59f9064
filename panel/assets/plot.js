"use strict";
// Drawing helpers: SVG elements, the API, and one line/point/band plot used by every figure.
const SVGNS = "http://www.w3.org/2000/svg";
const PALETTE = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#783c14", "#5a5a5a"];
const TOKEN = new URLSearchParams(location.search).get("token");

function el(name, attrs, parent) {
  const e = document.createElementNS(SVGNS, name);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}
function $(id) { return document.getElementById(id); }
function status(text, error) {
  const s = $("status-line");
  s.textContent = text;
  s.className = error ? "error" : "";
}

// A JSON request; the error text of the server becomes the exception's message.
async function api(method, path, body, raw) {
  const headers = {};
  if (TOKEN) headers["X-Flexarm-Token"] = TOKEN;
  if (body !== undefined && !raw) headers["Content-Type"] = "application/json";
  const r = await fetch(path, { method, headers, body: raw ? body : (body === undefined ? undefined : JSON.stringify(body)) });
  const v = await r.json();
  if (!r.ok) throw new Error(v.error || r.statusText);
  return v;
}

function niceTicks(lo, hi, n) {
  const span = hi - lo || 1;
  const step0 = span / n, mag = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 5, 10].map(m => m * mag).find(s => s >= step0);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12 * span; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}
function fmt(v) { return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(1) : +v.toPrecision(4) + ""; }

// plot(svg, {series: [{x, y, color, dash, label, kind: "line"|"points"|"band", ylo}], xlog, xlabel, ylabel, equal})
function plot(svg, opts) {
  while (svg.firstChild) svg.removeChild(svg.firstChild);
  const vb = svg.viewBox.baseVal, W = vb.width, H = vb.height;
  const m = { l: 58, r: 10, t: 16, b: 30 };
  const tx = opts.xlog ? Math.log10 : (v => v);
  let xs = [], ys = [];
  for (const s of opts.series) {
    for (let i = 0; i < s.x.length; i++) {
      const x = tx(s.x[i]);
      if (isFinite(x)) xs.push(x);
      if (isFinite(s.y[i])) ys.push(s.y[i]);
      if (s.ylo && isFinite(s.ylo[i])) ys.push(s.ylo[i]);
    }
  }
  if (!xs.length) { el("text", { x: W / 2, y: H / 2, "text-anchor": "middle", fill: "#888" }, svg).textContent = opts.empty || "no data"; return; }
  let [x0, x1] = [Math.min(...xs), Math.max(...xs)], [y0, y1] = [Math.min(...ys), Math.max(...ys)];
  if (opts.xrange) [x0, x1] = opts.xrange;
  if (x1 === x0) { x0 -= 1; x1 += 1; }
  if (y1 === y0) { y0 -= 1; y1 += 1; }
  const pad = 0.05 * (y1 - y0); y0 -= pad; y1 += pad;
  const X = v => m.l + (tx(v) - x0) / (x1 - x0) * (W - m.l - m.r);
  const Y = v => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  const axes = el("g", { class: "axes", stroke: "#ccc", "font-size": 10 }, svg);
  for (const v of niceTicks(y0, y1, 5)) {
    el("line", { x1: m.l, x2: W - m.r, y1: Y(v), y2: Y(v) }, axes);
    el("text", { x: m.l - 4, y: Y(v) + 3, "text-anchor": "end", fill: "#444", stroke: "none" }, axes).textContent = fmt(v);
  }
  for (const v of niceTicks(x0, x1, 8)) {
    const xv = m.l + (v - x0) / (x1 - x0) * (W - m.l - m.r);
    el("line", { x1: xv, x2: xv, y1: m.t, y2: H - m.b }, axes);
    el("text", { x: xv, y: H - m.b + 12, "text-anchor": "middle", fill: "#444", stroke: "none" }, axes).textContent = opts.xlog ? fmt(Math.pow(10, v)) : fmt(v);
  }
  el("text", { x: W / 2, y: H - 4, "text-anchor": "middle", "font-size": 11 }, svg).textContent = opts.xlabel || "";
  el("text", { x: 12, y: H / 2, "text-anchor": "middle", "font-size": 11, transform: `rotate(-90 12 ${H / 2})` }, svg).textContent = opts.ylabel || "";
  let legend = 0;
  opts.series.forEach((s, k) => {
    const c = s.color || PALETTE[k % PALETTE.length];
    const pts = [];
    for (let i = 0; i < s.x.length; i++) if (isFinite(tx(s.x[i])) && isFinite(s.y[i])) pts.push([X(s.x[i]), Y(s.y[i])]);
    if (s.kind === "points") {
      const g = el("g", { class: "series", "data-label": s.label || "" }, svg);
      for (const [a, b] of pts) {
        if (s.marker === "o") el("circle", { cx: a, cy: b, r: 3.5, fill: "none", stroke: c }, g);
        else el("path", { d: `M${a - 3.5},${b - 3.5}L${a + 3.5},${b + 3.5}M${a - 3.5},${b + 3.5}L${a + 3.5},${b - 3.5}`, stroke: c }, g);
      }
    } else if (s.kind === "band") {
      const lo = [];
      for (let i = 0; i < s.x.length; i++) lo.push([X(s.x[i]), Y(s.ylo[i])]);
      const all = pts.concat(lo.reverse()).map(p => p.join(",")).join(" ");
      el("polygon", { class: "series", points: all, fill: c, "fill-opacity": 0.35, stroke: c, "stroke-width": 0.8 }, svg);
    } else {
      el("polyline", { class: "series", "data-label": s.label || "", points: pts.map(p => p[0].toFixed(2) + "," + p[1].toFixed(2)).join(" "), fill: "none", stroke: c, "stroke-width": s.width || 1.5, "stroke-dasharray": s.dash || "" }, svg);
    }
    if (s.label) {
      const y = m.t + 4 + 12 * legend++;
      el("line", { x1: W - m.r - 150, x2: W - m.r - 130, y1: y, y2: y, stroke: c, "stroke-width": 2, "stroke-dasharray": s.dash || "" }, svg);
      el("text", { x: W - m.r - 126, y: y + 3, "font-size": 10 }, svg).textContent = s.label;
    }
  });
}
