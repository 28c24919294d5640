// Live charts drawn as SVG: lines over trials, and bars per arm. No library.

const NS = "http://www.w3.org/2000/svg";
export const COLORS = ["#1d4ed8", "#b91c1c", "#047857", "#b45309", "#7c3aed"];

function el(tag, attrs = {}, text) {
  const node = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== undefined) node.textContent = text;
  return node;
}

function frame(width, height, label) {
  const svg = el("svg", { viewBox: `0 0 ${width} ${height}`, class: "chart", role: "img", "aria-label": label });
  return svg;
}

/**
 * Lines over trial numbers. series: [{name, points: [[x, y], ...]}]; y in [yMin, yMax].
 */
export function lineChart(series, { label, yMin = 0, yMax = 1, xMax = 1, width = 520, height = 200 } = {}) {
  const svg = frame(width, height, label);
  const m = { l: 38, r: 10, t: 10, b: 26 };
  const W = width - m.l - m.r, H = height - m.t - m.b;
  const xs = (x) => m.l + (xMax <= 1 ? 0 : ((x - 1) / (xMax - 1)) * W);
  const ys = (y) => m.t + H - ((y - yMin) / (yMax - yMin || 1)) * H;
  for (let i = 0; i <= 4; i++) {
    const y = yMin + ((yMax - yMin) * i) / 4;
    svg.append(el("line", { x1: m.l, x2: m.l + W, y1: ys(y), y2: ys(y), stroke: "#e5e7eb" }));
    svg.append(el("text", { x: m.l - 4, y: ys(y) + 4, "text-anchor": "end" }, y.toFixed(2)));
  }
  // Trial ticks at a round step (1, 2, 5, 10, ...) so that at most about 10 labels show.
  const step = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000].find((s) => xMax / s <= 10) || Math.ceil(xMax / 10);
  for (let x = step > 1 ? step : 1; x <= xMax; x += step) {
    svg.append(el("text", { x: xs(x), y: height - 8, "text-anchor": "middle" }, x));
  }
  svg.append(el("text", { x: m.l + W, y: height - 8 + 0, "text-anchor": "end", "font-size": 10, dy: -12 }, "trial"));
  series.forEach((s, i) => {
    const color = s.color || COLORS[i % COLORS.length];
    if (s.points.length > 1) {
      const d = s.points.map(([x, y], k) => `${k ? "L" : "M"}${xs(x).toFixed(1)},${ys(y).toFixed(1)}`).join("");
      svg.append(el("path", { d, fill: "none", stroke: color, "stroke-width": 2 }));
    }
    for (const [x, y] of s.points) svg.append(el("circle", { cx: xs(x), cy: ys(y), r: 2.5, fill: color }));
  });
  return svg;
}

/**
 * Bars per arm. values: numbers (null draws an "∞" marker: an arm not played yet).
 */
export function barChart(values, { label, labels = [], highlight = -1, width = 520, height = 200, digits = 0 } = {}) {
  const svg = frame(width, height, label);
  const m = { l: 30, r: 6, t: 16, b: 26 };
  const W = width - m.l - m.r, H = height - m.t - m.b;
  const finite = values.filter((v) => v !== null && Number.isFinite(v));
  const top = Math.max(1e-9, ...finite.map((v) => Math.abs(v)));
  const bw = W / Math.max(values.length, 1);
  svg.append(el("line", { x1: m.l, x2: m.l + W, y1: m.t + H, y2: m.t + H, stroke: "#9ca3af" }));
  values.forEach((v, i) => {
    const x = m.l + i * bw;
    const color = i === highlight ? "#b91c1c" : "#1d4ed8";
    if (v === null || !Number.isFinite(v)) {
      svg.append(el("text", { x: x + bw / 2, y: m.t + H - 4, "text-anchor": "middle", "font-size": 14 }, "∞"));
    } else {
      const bh = (Math.abs(v) / top) * H;
      svg.append(el("rect", { x: x + bw * 0.15, y: m.t + H - bh, width: bw * 0.7, height: bh, fill: color }));
      svg.append(el("text", { x: x + bw / 2, y: m.t + H - bh - 3, "text-anchor": "middle" }, v.toFixed(digits)));
    }
    svg.append(el("text", { x: x + bw / 2, y: height - 8, "text-anchor": "middle" }, labels[i] ?? i));
  });
  return svg;
}
