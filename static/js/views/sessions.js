// All sessions, newest first, with links to each session page and its results.

import { get } from "../api.js";
import { h, statusBadge } from "../dom.js";

export async function sessionsView(root) {
  document.title = "Sessions · cohand";
  const [sessions, studies] = await Promise.all([get("/api/sessions"), get("/api/studies")]);
  const names = Object.fromEntries(studies.map((s) => [s.id, s.name]));
  root.append(h("h1", {}, "Sessions"));
  if (!sessions.length) {
    root.append(h("p", {}, "No sessions yet. ", h("a", { href: "#/sessions/new" }, "Create one.")));
    return;
  }
  const body = h("tbody", {}, sessions.slice().reverse().map((s) => h("tr", {},
    h("td", {}, h("a", { href: `#/sessions/${s.id}` }, `Session ${s.id}`)),
    h("td", {}, s.participant_code),
    h("td", {}, names[s.study_id] || s.study_id),
    h("td", {}, statusBadge(s.status)),
    h("td", { class: "num" }, `${s.completed_trials} / ${s.protocol.n_trials}`),
    h("td", {}, s.policy.name),
    h("td", {}, s.human_source.kind === "synthetic" ? `synthetic (${s.human_source.profile})` : "external"),
    h("td", {}, h("a", { href: `#/results/sessions/${s.id}` }, "Results")))));
  root.append(h("div", { class: "card" }, h("table", {}, h("thead", {}, h("tr", {},
    ["Session", "Participant", "Study", "Status", "Trials", "Policy", "Human", ""].map((t) => h("th", {}, t)))), body)));
}
