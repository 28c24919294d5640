// The mug seen from above, its handle at orientation β (experiment/sim/scene_config.py).
//
// The person sits at the bottom of the picture facing the robot (top). β = π/2 points the handle
// straight at the person (down); smaller β turns it to the person's right (the picture's right),
// larger β to their left. In picture coordinates (x right, y down) the handle direction is
// (cos β, sin β): person frame u_p = (−sin β, −cos β) with x_p up the picture and y_p to the left.

const NS = "http://www.w3.org/2000/svg";

function el(tag, attrs) {
  const node = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  return node;
}

export function mugSvg(beta, { size = 120, title = "" } = {}) {
  const svg = el("svg", { viewBox: "0 0 120 120", width: size, height: size, role: "img" });
  if (title) {
    const t = el("title", {});
    t.textContent = title;
    svg.append(t);
  }
  svg.append(el("rect", { x: 1, y: 1, width: 118, height: 118, rx: 10, fill: "#f8fafc", stroke: "#cbd5e1" }));
  // The robot side (top) and the person (bottom), so the picture reads the same way every time.
  const robot = el("text", { x: 60, y: 13, "text-anchor": "middle", "font-size": 10, fill: "#64748b" });
  robot.textContent = "robot";
  const you = el("text", { x: 60, y: 115, "text-anchor": "middle", "font-size": 10, fill: "#334155" });
  you.textContent = "you";
  svg.append(robot, you);
  const cx = 60, cy = 60, r = 26;
  const ux = Math.cos(beta), uy = Math.sin(beta);
  const deg = (beta * 180) / Math.PI;
  // Handle: a rounded loop outside the rim, drawn along +x and rotated to β.
  const handle = el("g", { transform: `rotate(${deg} ${cx} ${cy})` });
  handle.append(el("rect", { x: cx + r - 5, y: cy - 10, width: 24, height: 20, rx: 9,
    fill: "none", stroke: "#1d4ed8", "stroke-width": 6 }));
  svg.append(handle);
  svg.append(el("circle", { cx, cy, r, fill: "#dbeafe", stroke: "#1d4ed8", "stroke-width": 4 }));
  svg.append(el("circle", { cx, cy, r: r - 7, fill: "#bfdbfe" }));
  // A small arrow from the centre towards the handle makes the direction unmistakable.
  svg.append(el("line", { x1: cx, y1: cy, x2: cx + ux * (r - 8), y2: cy + uy * (r - 8),
    stroke: "#1e3a8a", "stroke-width": 2 }));
  return svg;
}
