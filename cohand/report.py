"""The paper's figures as PNGs, and report.html for a synthetic study that holds them.

Figures: learned vs stated preference per person (paper Fig. 6), learned-action vs other trials for
each score (Figs. 4–5), reward per trial, arm selection counts. Degrees for β, cm for d, because a
person reads them.

`png_*` return PNG bytes (the server's results pages serve them); `fig_*` return the same PNG as
base64 text for a data: URL (report.html). Figures are built with matplotlib's object API (no
pyplot state), so several threads may draw at once.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.figure import Figure

from experiment.actions import PARAMETERS, ActionSpace

_LABEL = {"beta": "β (deg)", "distance": "d (cm)", "duration": "Δt (s)"}


def _display(parameter: str, value: float) -> float:
    if parameter == "beta":
        return math.degrees(value)
    if parameter == "distance":
        return value * 100.0
    return value


def _figure(width: float, height: float = 3.4) -> Figure:
    return Figure(figsize=(width, height))


def _png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    # Fixed metadata keeps the bytes reproducible for a given figure.
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    return buf.getvalue()


def _b64(png: bytes) -> str:
    return base64.b64encode(png).decode("ascii")


def png_learned_vs_stated(persons: Sequence[Mapping[str, Any]], space: ActionSpace) -> bytes:
    """Paper Fig. 6: learned value (red dot), weighted average (red cross), stated (blue circle).

    `persons`: one mapping per person with "learned" and "weighted_average" (parameter -> value,
    SI units) and optionally "stated" (the same; a person who has not answered yet has none or
    an incomplete one, and gets no blue circle there).
    """
    fig = _figure(12)
    axes = fig.subplots(1, 3)
    x = list(range(1, len(persons) + 1))
    for ax, p in zip(axes, PARAMETERS, strict=True):
        stated = [
            (i, _display(p, s["stated"][p]))
            for i, s in zip(x, persons, strict=True)
            if p in (s.get("stated") or {})
        ]
        ax.scatter(
            [i for i, _ in stated],
            [y for _, y in stated],
            s=120,
            facecolors="none",
            edgecolors="tab:blue",
            label="stated",
        )
        ax.scatter(
            x,
            [_display(p, s["learned"][p]) for s in persons],
            s=40,
            color="tab:red",
            label="learned (mode, last 25)",
        )
        ax.scatter(
            x,
            [_display(p, s["weighted_average"][p]) for s in persons],
            marker="x",
            color="tab:red",
            label="average, last 25",
        )
        ax.set_yticks([_display(p, g) for g in space.grid(p)])
        ax.set_xticks(x)
        ax.set_xlabel("person")
        ax.set_ylabel(_LABEL[p])
    axes[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    return _png_bytes(fig)


def fig_learned_vs_stated(persons: Sequence[Mapping[str, Any]], space: ActionSpace) -> str:
    return _b64(png_learned_vs_stated(persons, space))


def png_learned_vs_other(
    rows: Sequence[Mapping[str, Any]], persons: Sequence[Mapping[str, Any]]
) -> bytes:
    """Paper Figs. 4–5: scores of trials that ran the learned action vs all other trials.

    `rows`: trials with "person", "arm", "c_cognitive", "c_physical", "c_energy", "reward";
    `persons`: mappings with "person" and "learned_arm".
    """
    learned = {s["person"]: s["learned_arm"] for s in persons}
    scores = {
        "human ergonomics\n(C_cog + C_phys)": lambda r: r["c_cognitive"] + r["c_physical"],
        "C_energy": lambda r: r["c_energy"],
        "C_HR (reward)": lambda r: r["reward"],
    }
    fig = _figure(12)
    axes = fig.subplots(1, len(scores))
    for ax, (name, f) in zip(axes, scores.items(), strict=True):
        a = [f(r) for r in rows if r["arm"] == learned[r["person"]]]
        b = [f(r) for r in rows if r["arm"] != learned[r["person"]]]
        ax.boxplot([a or [math.nan], b or [math.nan]])
        ax.set_xticks([1, 2], ["learned action", "other trials"])
        ax.set_title(name, fontsize=9)
    fig.tight_layout()
    return _png_bytes(fig)


def fig_learned_vs_other(
    rows: Sequence[Mapping[str, Any]], persons: Sequence[Mapping[str, Any]]
) -> str:
    return _b64(png_learned_vs_other(rows, persons))


def png_reward_per_trial(rows: Sequence[Mapping[str, Any]]) -> bytes:
    """Reward C_HR (Eq. 10) per trial: each person in grey, the mean over persons in red."""
    fig = _figure(8)
    ax = fig.subplots()
    people = sorted({r["person"] for r in rows})
    by_trial: dict[int, list[float]] = {}
    for person in people:
        mine = [r for r in rows if r["person"] == person]
        ax.plot([r["trial"] for r in mine], [r["reward"] for r in mine], color="0.75", lw=0.8)
        for r in mine:
            by_trial.setdefault(int(r["trial"]), []).append(float(r["reward"]))
    trials = sorted(by_trial)
    ax.plot(
        trials,
        [sum(by_trial[t]) / len(by_trial[t]) for t in trials],
        color="tab:red",
        lw=2,
        label="mean over persons",
    )
    ax.set_xlabel("trial")
    ax.set_ylabel("reward C_HR")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png_bytes(fig)


def fig_reward_per_trial(rows: Sequence[Mapping[str, Any]]) -> str:
    return _b64(png_reward_per_trial(rows))


def png_arm_counts(rows: Sequence[Mapping[str, Any]], space: ActionSpace) -> bytes:
    """How often each arm of `space` was selected over `rows` (each with "arm")."""
    counts = [0] * space.n_arms
    for r in rows:
        counts[int(r["arm"])] += 1
    labels = [
        f"{a.index}\n{math.degrees(a.beta):.0f}°/{a.distance * 100:.0f}/{a.duration:g}"
        for a in space
    ]
    fig = _figure(max(6.0, 0.7 * space.n_arms))
    ax = fig.subplots()
    ax.bar(range(space.n_arms), counts, color="tab:blue")
    ax.set_xticks(range(space.n_arms), labels, fontsize=7)
    ax.set_ylabel("times selected")
    ax.set_xlabel("arm (β / d cm / Δt s)")
    fig.tight_layout()
    return _png_bytes(fig)


def fig_arm_counts(rows: Sequence[Mapping[str, Any]], space: ActionSpace) -> str:
    return _b64(png_arm_counts(rows, space))


def _table(header: Sequence[str], body: Sequence[Sequence[Any]]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(c))}</td>" for c in row) + "</tr>" for row in body
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return "–" if math.isnan(value) else f"{value:.3g}"
    return str(value)


def render_report(
    sections: Mapping[str, tuple[Mapping[str, Any], Sequence[Mapping[str, Any]]]],
    space: ActionSpace,
    comparison: Sequence[Mapping[str, Any]] | None = None,
) -> str:
    """The whole page. `sections` maps a policy name to (its summary, its trial rows)."""
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<title>cohand simulated study</title><style>body{font-family:sans-serif;margin:2em;}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
        "padding:2px 8px;text-align:right}img{max-width:100%}</style></head><body>",
        "<h1>cohand: simulated study</h1>",
    ]
    if comparison:
        keys = list(comparison[0].keys())
        parts.append("<h2>Policies side by side</h2>")
        parts.append(_table(keys, [[c[k] for k in keys] for c in comparison]))
    for policy, (summary, rows) in sections.items():
        persons = summary["persons"]
        study = summary["study"]
        parts.append(f"<h2>Policy: {html.escape(policy)}</h2>")
        parts.append(
            _table(
                [
                    "persons",
                    "β converged",
                    "d converged",
                    "Δt converged",
                    "mean trials to 2 converged",
                    "mean reward",
                ],
                [
                    [
                        study["n_persons"],
                        study["converged"]["beta"],
                        study["converged"]["distance"],
                        study["converged"]["duration"],
                        study["mean_trials_until_two_converged"],
                        study["mean_reward"],
                    ]
                ],
            )
        )
        parts.append("<h3>Learned vs stated preference (paper Fig. 6)</h3>")
        parts.append(
            f"<img alt='learned vs stated' src='data:image/png;base64,"
            f"{fig_learned_vs_stated(persons, space)}'>"
        )
        parts.append("<h3>Learned action vs other trials (paper Figs. 4–5)</h3>")
        parts.append(
            f"<img alt='learned vs other' src='data:image/png;base64,"
            f"{fig_learned_vs_other(rows, persons)}'>"
        )
        stats = study.get("statistics", {})
        if "error" not in stats:
            parts.append(_stats_table(stats))
        parts.append("<h3>Reward per trial</h3>")
        parts.append(
            f"<img alt='reward per trial' src='data:image/png;base64,{fig_reward_per_trial(rows)}'>"
        )
        parts.append("<h3>Arm selection counts</h3>")
        parts.append(
            f"<img alt='arm counts' src='data:image/png;base64,{fig_arm_counts(rows, space)}'>"
        )
    parts.append("</body></html>")
    return "\n".join(parts)


def _stats_table(stats: Mapping[str, Any]) -> str:
    body = []

    def walk(prefix: str, node: Any) -> None:
        if isinstance(node, Mapping) and "p_value" in node:
            body.append([prefix, node.get("n"), node.get("p_value"), node.get("median_change_pct")])
        elif isinstance(node, Mapping):
            for k, sub in node.items():
                walk(f"{prefix} / {k}" if prefix else str(k), sub)

    walk("", stats)
    return _table(["comparison", "persons", "Wilcoxon p", "median change %"], body)
