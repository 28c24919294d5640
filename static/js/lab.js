// The live lab page: stream status and drop counts (GET /api/live/status, once a second), and
// button B by hand: the big button or the space bar posts press/release events
// (POST /api/live/buttons, source "keyboard"; the server stamps them with its host clock).

const $ = (id) => document.getElementById(id);
let pressed = false;

function banner(text, kind = "error") {
  const el = $("banner");
  el.className = `banner ${kind}`;
  el.textContent = text;
}

async function call(path, options = {}) {
  const response = await fetch(path, {
    credentials: "same-origin",
    headers: { "content-type": "application/json" },
    ...options,
  });
  if (response.status === 401) {
    if (path === "/api/auth/login") throw new Error("Wrong user name or password.");
    $("login-card").hidden = false;
    throw new Error("Log in to use the live lab.");
  }
  const body = response.headers.get("content-type")?.includes("json") ? await response.json() : null;
  if (!response.ok) {
    const detail = Array.isArray(body?.detail)
      ? body.detail.map((d) => `${d.loc.join(".")}: ${d.msg}`).join("; ")
      : body?.detail ?? response.statusText;
    throw new Error(`${response.status}: ${detail}`);
  }
  return body;
}

function cell(text, className = "") {
  const td = document.createElement("td");
  td.textContent = text;
  if (className) td.className = className;
  return td;
}

function dropReasons(drops) {
  return Object.entries(drops || {})
    .filter(([, n]) => n > 0)
    .map(([reason, n]) => `${reason} ${n}`)
    .join(", ") || "none";
}

function renderStreams(sessions) {
  const body = $("streams");
  body.replaceChildren();
  if (sessions.length === 0) {
    const tr = document.createElement("tr");
    tr.append(cell("No live session is running. Start one from the dashboard.", "muted"));
    tr.firstChild.colSpan = 9;
    body.append(tr);
    return;
  }
  for (const s of sessions) {
    const tr = document.createElement("tr");
    const mvn = s.mvn;
    const receiving = !s.error && (s.pose_rate_hz ?? 0) > 0;
    tr.append(
      cell(`#${s.session_id}`),
      cell(s.motion.toUpperCase()),
      cell(mvn?.address ? `${mvn.address[0]}:${mvn.address[1]} (UDP)` : s.motion === "lsl" ? "LSL" : "—"),
      cell((s.pose_rate_hz ?? 0).toFixed(0), "num"),
      cell((s.joint_rate_hz ?? 0).toFixed(0), "num"),
      cell(mvn ? String(mvn.datagrams) : String(s.lsl_motion?.pulled ?? 0), "num"),
      cell(mvn ? String(mvn.dropped_datagrams + mvn.dropped_samples) : String(s.lsl_motion?.dropped ?? 0), "num"),
      cell(mvn ? dropReasons(mvn.drops) : "—"),
      cell(s.error ? `error: ${s.error}` : receiving ? "receiving" : "waiting for data",
        s.error ? "state-bad" : receiving ? "state-ok" : ""),
    );
    body.append(tr);
  }
}

function renderButtons(buttons) {
  const sources = Object.entries(buttons.by_source).map(([k, n]) => `${k} ${n}`).join(", ");
  $("button-counts").textContent =
    `${buttons.accepted} accepted (${sources || "none yet"}), ${buttons.rejected} rejected.`;
  const body = $("buttons");
  body.replaceChildren();
  for (const e of [...buttons.recent].reverse()) {
    const tr = document.createElement("tr");
    tr.append(cell(e.button), cell(e.kind), cell(e.source), cell(e.age.toFixed(1), "num"));
    body.append(tr);
  }
}

async function refresh() {
  try {
    const status = await call("/api/live/status");
    $("login-card").hidden = true;
    $("clock").textContent = `host clock ${status.t_host.toFixed(1)} s`;
    renderStreams(status.sessions);
    renderButtons(status.buttons);
    if ($("banner").classList.contains("error")) banner("", "info");
  } catch (err) {
    banner(err.message);
  }
}

async function send(kind) {
  if ((kind === "press") === pressed) return; // no repeated presses from key repeat
  pressed = kind === "press";
  $("big-b").setAttribute("aria-pressed", String(pressed));
  try {
    const ack = await call("/api/live/buttons", {
      method: "POST",
      body: JSON.stringify({
        button: "B", kind, source: "keyboard", t_device: performance.now() / 1000,
      }),
    });
    $("last-event").textContent = `Sent B ${ack.kind} at host ${ack.t_host.toFixed(3)} s.`;
  } catch (err) {
    banner(`Button not sent: ${err.message}`);
  }
}

function wire() {
  const b = $("big-b");
  b.addEventListener("pointerdown", (ev) => { ev.preventDefault(); send("press"); });
  b.addEventListener("pointerup", () => send("release"));
  b.addEventListener("pointercancel", () => send("release"));
  b.addEventListener("pointerleave", () => { if (pressed) send("release"); });
  document.addEventListener("keydown", (ev) => {
    if (ev.code === "Space" && !ev.target.closest("input, textarea")) {
      ev.preventDefault();
      if (!ev.repeat) send("press");
    }
  });
  document.addEventListener("keyup", (ev) => {
    if (ev.code === "Space" && !ev.target.closest("input, textarea")) {
      ev.preventDefault();
      send("release");
    }
  });
  $("login-form").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    try {
      await call("/api/auth/login", {
        method: "POST",
        body: JSON.stringify({ username: $("username").value, password: $("password").value }),
      });
      $("password").value = "";
      $("login-card").hidden = true;
      banner("Logged in.", "ok");
      refresh();
    } catch (err) {
      banner(err.message.startsWith("429") ? "Too many attempts: wait a few minutes." : err.message);
    }
  });
}

wire();
refresh();
setInterval(refresh, 1000);
