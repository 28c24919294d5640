// The participant's questionnaire (the token link): preferences (β drawn as the mug from above),
// the custom Likert items, the pairwise choices, the trust scale. One submission, then thanks.

import { ApiError, api, showFieldErrors } from "./api.js";
import { clear, h } from "./dom.js";
import { mugSvg } from "./mug.js";

const root = document.getElementById("q");
const token = decodeURIComponent(location.pathname.split("/").filter(Boolean).pop() || "");
const endpoint = `/api/questionnaire/${encodeURIComponent(token)}`;
let seq = 0;

function message(title, text) {
  clear(root).append(h("div", { class: "thanks" }, h("h1", { tabindex: "-1", id: "message-title" }, title), h("p", {}, text)));
  root.querySelector("h1").focus();
}

/** A radio group as a fieldset: legend = the question, one labelled radio per option. */
function group(path, legend, options, { className = "options", stem = null } = {}) {
  const name = `q${seq++}`;
  return h("fieldset", { class: "q-item", "data-path": path, "data-group": name },
    h("legend", {}, legend),
    stem ? h("div", { class: "stem" }, stem) : null,
    h("div", { class: className }, options.map(([value, content]) =>
      h("label", {}, h("input", { type: "radio", name, value }), content))));
}

function likertGroups(section, instrument) {
  const anchors = instrument.anchors;
  const values = anchors.map((_, i) => instrument.scale_min + i);
  const out = [];
  let lastStem = null;
  for (const item of instrument.items) {
    if (item.stem && item.stem !== lastStem) out.push(h("p", { class: "stem" }, item.stem));
    lastStem = item.stem;
    out.push(group(`${section}.${item.id}`, item.text, values.map((v, i) => [String(v), h("span", {}, anchors[i])]), { className: "scale" }));
  }
  return out;
}

function preferenceGroup(q) {
  if (q.parameter === "beta") {
    return group(`preferences.${q.parameter}`, q.text,
      q.choices.map((c) => [String(c.value), h("span", {}, mugSvg(c.value, { size: 110, title: c.label }), h("span", {}, c.label))]),
      { className: "options mugs" });
  }
  return group(`preferences.${q.parameter}`, q.text, q.choices.map((c) => [String(c.value), h("span", {}, c.label)]));
}

function pairwiseGroup(q) {
  return group(`pairwise.${q.key}`, q.text, [q.a, q.b].map((k) => [k, h("span", {}, q.labels[k])]));
}

function collect(form) {
  const answers = { likert: {}, preferences: {}, pairwise: {}, trust: {} };
  const missing = [];
  for (const fs of form.querySelectorAll("fieldset[data-path]")) {
    const [section, key] = [fs.dataset.path.slice(0, fs.dataset.path.indexOf(".")), fs.dataset.path.slice(fs.dataset.path.indexOf(".") + 1)];
    const checked = fs.querySelector("input:checked");
    if (!checked) {
      missing.push(fs.dataset.path);
      continue;
    }
    const raw = checked.value;
    answers[section][key] = section === "pairwise" ? raw : section === "preferences" ? Number(raw) : Number.isInteger(Number(raw)) ? Number(raw) : raw;
  }
  return { answers, missing };
}

async function main() {
  let def;
  try {
    def = await api("GET", endpoint);
  } catch (err) {
    if (err.status === 410) message("Thank you!", "This questionnaire has already been answered. You can give the tablet back.");
    else if (err.status === 404 || err.status === 422) message("This link does not work", "Please ask the experimenter for a new link.");
    else message("Something went wrong", err.message);
    return;
  }
  const summary = h("div", { class: "banner error", id: "q-errors", role: "alert", "aria-live": "assertive" });
  const submit = h("button", { type: "submit" }, "Send my answers");
  const progress = h("span", { class: "muted", id: "q-progress", "aria-live": "polite" });
  const form = h("form", { novalidate: true, "aria-labelledby": "q-title" },
    h("h1", { id: "q-title" }, "Your opinion of the handovers"),
    h("p", {}, "Please answer every question. There are no right or wrong answers. Use the mouse, your finger, or the keyboard (Tab moves between questions, the arrow keys choose an answer)."),
    summary,
    h("section", { class: "q-section", "aria-labelledby": "s1" }, h("h2", { id: "s1" }, "1. What you liked best"),
      h("p", { class: "muted" }, "The pictures show the mug from above: the robot is at the top, you are at the bottom."),
      def.preferences.map(preferenceGroup)),
    h("section", { class: "q-section", "aria-labelledby": "s2" }, h("h2", { id: "s2" }, `2. ${def.likert.title.replace(/^Custom questionnaire$/, "About the robot")}`),
      h("p", { class: "muted" }, "How much do you agree with each statement?"), likertGroups("likert", def.likert)),
    h("section", { class: "q-section", "aria-labelledby": "s3" }, h("h2", { id: "s3" }, "3. What matters more"),
      def.pairwise.map(pairwiseGroup)),
    h("section", { class: "q-section", "aria-labelledby": "s4" }, h("h2", { id: "s4" }, "4. Trust in the robot"),
      h("p", { class: "muted" }, "How much do you agree with each statement?"), likertGroups("trust", def.trust)),
    h("div", { class: "submit-row" }, submit, progress));

  const total = form.querySelectorAll("fieldset[data-path]").length;
  const update = () => {
    const { missing } = collect(form);
    progress.textContent = `${total - missing.length} of ${total} answered`;
  };
  form.addEventListener("change", (ev) => {
    const fs = ev.target.closest("fieldset");
    if (fs && fs.classList.contains("has-error")) {
      fs.classList.remove("has-error");
      const note = fs.nextElementSibling;
      if (note && note.classList.contains("field-error")) note.remove();
    }
    update();
  });
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    summary.textContent = "";
    const { answers, missing } = collect(form);
    if (missing.length) {
      showFieldErrors(form, new ApiError(422, missing.map((p) => ({ loc: ["body", ...p.split(/\.(.*)/s).filter(Boolean)], msg: "Please choose an answer." }))));
      summary.textContent = `${missing.length} question${missing.length > 1 ? "s" : ""} still need${missing.length > 1 ? "" : "s"} an answer (marked in red).`;
      form.querySelector(`fieldset[data-path="${CSS.escape(missing[0])}"] input`).focus();
      return;
    }
    submit.disabled = true;
    try {
      await api("POST", endpoint, answers);
      message("Thank you!", "Your answers have been saved. You can give the tablet back to the experimenter.");
    } catch (err) {
      submit.disabled = false;
      if (err.status === 422) {
        const rest = showFieldErrors(form, err);
        summary.textContent = `Some answers could not be accepted (marked in red).${rest.length ? " " + rest.join("; ") : ""}`;
        const first = form.querySelector(".has-error input");
        if (first) first.focus();
      } else if (err.status === 410) {
        message("Thank you!", "This questionnaire has already been answered.");
      } else {
        summary.textContent = `Your answers could not be sent: ${err.message}. Please try again.`;
      }
    }
  });
  clear(root).append(form);
  update();
}

main();
