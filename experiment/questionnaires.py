"""The post-study questionnaires as data, their validation and their scoring (paper Sec. IV-C,
Table I).

Four parts, answered once per person after the last trial:

- `CUSTOM_LIKERT`: the custom questionnaire Q1–Q4c of Table I, 5-point agreement
  (1 strongly disagree .. 5 strongly agree), reported raw per item as in Table I;
- preferences: the person's stated preferred β, d and Δt, chosen among the grid's values
  (`PREFERENCES` holds the prompts, `preference_questions(action_space)` the choices);
- `PAIRWISE`: the NASA-TLX-style pairwise comparison of the three costs of Eq. 10
  (Hart & Staveland 1988), giving each cost a weight tally / 3;
- `TRUST_SCALE`: the trust scale of Charalambous, Fletcher & Webb 2016 (10 items, three
  components), gripper items removed as in the paper, each component the mean of its items
  after reverse scoring, so in [1, 5], and the total their sum (the paper: 3.79 + 4.31 + 4.25
  = 12.35).

The answers a page sends are one mapping
``{"likert": {item id: 1..5}, "preferences": {"beta"|"distance"|"duration": value in SI units},
"pairwise": {"a|b": "a" or "b"}, "trust": {item id: 1..5}}``; `validate_answers` checks it all
and reports every problem at once, each with its path (e.g. "likert.Q2").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from itertools import combinations
from typing import Any

import numpy as np

from experiment.actions import PARAMETERS, ActionSpace

AGREEMENT_ANCHORS: tuple[str, ...] = (
    "Strongly disagree",
    "Disagree",
    "Neither agree nor disagree",
    "Agree",
    "Strongly agree",
)

SECTIONS: tuple[str, ...] = ("likert", "preferences", "pairwise", "trust")


# ---------------------------------------------------------------------------------- data types
@dataclass(frozen=True)
class LikertItem:
    """One statement rated on an agreement scale.

    Attributes:
        id: stable identifier, used as the answer's key (e.g. "Q2", "T7").
        text: the statement as shown to the person.
        reverse: scored as scale_min + scale_max − x (6 − x on a 1–5 scale).
        component: the scale component the item belongs to (trust scale), or None.
        gripper: the item's wording is about the robot's gripper (dropped when scoring, as
            the paper did).
        stem: a shared lead-in shown above a group of items (Q4a–Q4c), or None.
    """

    id: str
    text: str
    reverse: bool = False
    component: str | None = None
    gripper: bool = False
    stem: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Component:
    """A named group of items that is scored together."""

    id: str
    title: str


@dataclass(frozen=True)
class Instrument:
    """A Likert-type questionnaire.

    Attributes:
        id: stable identifier ("custom", "trust").
        title: the heading a page shows.
        items: the statements, in the order they are presented.
        scale_min, scale_max: the answer range (integers).
        anchors: one label per scale point, from scale_min to scale_max.
        components: the components the items' `component` refers to, in report order.
        note: what an experimenter must know about the wording.
    """

    id: str
    title: str
    items: tuple[LikertItem, ...]
    scale_min: int = 1
    scale_max: int = 5
    anchors: tuple[str, ...] = AGREEMENT_ANCHORS
    components: tuple[Component, ...] = ()
    note: str = ""

    def __post_init__(self) -> None:
        if not self.items:
            raise ValueError("items: an instrument needs at least one item")
        ids = [it.id for it in self.items]
        if len(set(ids)) != len(ids):
            raise ValueError("items: item ids must be unique")
        if self.scale_max <= self.scale_min:
            raise ValueError("scale_max: must be greater than scale_min")
        if len(self.anchors) != self.scale_max - self.scale_min + 1:
            raise ValueError("anchors: need one label per scale point")
        known = {c.id for c in self.components}
        for it in self.items:
            if it.component is not None and it.component not in known:
                raise ValueError(f"items: {it.id} names unknown component {it.component!r}")

    def item(self, item_id: str) -> LikertItem:
        for it in self.items:
            if it.id == item_id:
                return it
        raise ValueError(f"item_id: {item_id!r} is not an item of {self.id}")

    def scored_items(self, *, include_gripper: bool = False) -> tuple[LikertItem, ...]:
        """The items that are asked and scored (gripper items only if `include_gripper`)."""
        return tuple(it for it in self.items if include_gripper or not it.gripper)

    def score(self, item: LikertItem, answer: int) -> int:
        """The item's score after reverse scoring."""
        return self.scale_min + self.scale_max - answer if item.reverse else answer

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "title": self.title,
            "items": [it.to_dict() for it in self.items],
            "scale_min": self.scale_min,
            "scale_max": self.scale_max,
            "anchors": list(self.anchors),
            "components": [asdict(c) for c in self.components],
            "note": self.note,
        }


# -------------------------------------------------------------------- custom questionnaire
_Q4_STEM = (
    "In planning how to configure the object and hand it over to you, "
    "the robot should take into account:"
)

CUSTOM_LIKERT = Instrument(
    id="custom",
    title="Custom questionnaire",
    items=(
        LikertItem(
            "Q1",
            "The way the robot moved at the end of the experiment met my preferences.",
        ),
        LikertItem("Q2", "The robot behaved in an awkward and unnatural way."),
        LikertItem(
            "Q3",
            "I felt comfortable while performing the task as I would be with another human.",
        ),
        LikertItem("Q4a", "your mental load and perceived safety.", stem=_Q4_STEM),
        LikertItem("Q4b", "your physical effort.", stem=_Q4_STEM),
        LikertItem("Q4c", "the appropriateness and fluency of robot motion.", stem=_Q4_STEM),
    ),
    note=(
        "Wording of the paper's Table I. Items are reported raw, as in Table I: Q2 is "
        "negatively worded, so a low score there is the good outcome; none is reverse-scored."
    ),
)
"""Table I, top half (paper means: Q1 3.58, Q2 2.25, Q3 4.17, Q4a 3.67, Q4b 3.33, Q4c 4.11)."""


# ----------------------------------------------------------------------------- preferences
@dataclass(frozen=True)
class PreferencePrompt:
    """The question asked about one interaction parameter.

    Attributes:
        parameter: "beta", "distance" or "duration".
        text: the question shown to the person.
        unit: the unit of the labels ("°", "cm", "s"); values stay in SI units (rad, m, s).
    """

    parameter: str
    text: str
    unit: str


PREFERENCES: tuple[PreferencePrompt, ...] = (
    PreferencePrompt(
        "beta",
        "Which orientation of the mug's handle was the most comfortable for you?",
        "°",
    ),
    PreferencePrompt(
        "distance",
        "At which distance from you was the mug most comfortable to take?",
        "cm",
    ),
    PreferencePrompt(
        "duration",
        "Which robot speed was the most comfortable for you "
        "(how long the robot took to bring the mug)?",
        "s",
    ),
)


@dataclass(frozen=True)
class Choice:
    """One answer option: its value in SI units and the label a person reads."""

    value: float
    label: str


@dataclass(frozen=True)
class PreferenceQuestion:
    """A preference question with its choices (the grid's values of one parameter)."""

    parameter: str
    text: str
    unit: str
    choices: tuple[Choice, ...]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _beta_label(beta: float) -> str:
    deg = math.degrees(beta)
    if math.isclose(beta, math.pi / 2, abs_tol=1e-9):
        side = "handle pointing at you"
    elif beta < math.pi / 2:
        side = "handle turned to your right"
    else:
        side = "handle turned to your left"
    return f"{deg:.0f}° ({side})"


def _label(parameter: str, value: float) -> str:
    if parameter == "beta":
        return _beta_label(value)
    if parameter == "distance":
        return f"{value * 100:g} cm"
    return f"{value:g} s"


def preference_questions(action_space: ActionSpace) -> tuple[PreferenceQuestion, ...]:
    """The three preference questions, with the grid values of `action_space` as choices.

    Choice values are in SI units (β rad, d m, Δt s); labels in degrees (β, with the side the
    handle points to: β = 90° at the person, smaller to their right), centimetres (d) and
    seconds (Δt).
    """
    if not isinstance(action_space, ActionSpace):
        raise ValueError("action_space: expected an ActionSpace")
    return tuple(
        PreferenceQuestion(
            parameter=p.parameter,
            text=p.text,
            unit=p.unit,
            choices=tuple(
                Choice(value, _label(p.parameter, value))
                for value in action_space.grid(p.parameter)
            ),
        )
        for p in PREFERENCES
    )


# ---------------------------------------------------------------------------------- pairwise
COSTS: tuple[str, ...] = ("cognitive", "physical", "energy")
"""The three costs of Eq. 10: C_cognitive (Eq. 11), C_physical (Eq. 12), C_energy (Eq. 13)."""

COST_LABELS: dict[str, str] = {
    "cognitive": "your mental load and perceived safety",
    "physical": "your physical effort",
    "energy": "the appropriateness and fluency of the robot's own motion "
    "(how smoothly and economically it moves)",
}


@dataclass(frozen=True)
class PairwiseQuestion:
    """One pair of costs; the person picks the one the robot should weigh more."""

    a: str
    b: str
    text: str

    @property
    def key(self) -> str:
        """The answer key, "a|b"."""
        return f"{self.a}|{self.b}"

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "a": self.a,
            "b": self.b,
            "text": self.text,
            "labels": {self.a: COST_LABELS[self.a], self.b: COST_LABELS[self.b]},
        }


_PAIR_TEXT = (
    "When the robot plans how to configure the mug and hand it over to you, "
    "which of these two should it take more into account?"
)

PAIRWISE: tuple[PairwiseQuestion, ...] = tuple(
    PairwiseQuestion(a, b, _PAIR_TEXT) for a, b in combinations(COSTS, 2)
)
"""The 3 pairs: cognitive|physical, cognitive|energy, physical|energy."""


# ----------------------------------------------------------------------------- trust scale
TRUST_SCALE = Instrument(
    id="trust",
    title="Trust in the robot (Charalambous, Fletcher & Webb 2016)",
    components=(
        Component("motion", "Robot's motion and pick-up speed"),
        Component("safety", "Safe co-operation"),
        Component("reliability", "Robot and gripper reliability"),
    ),
    items=(
        LikertItem(
            "T1", "The way the robot moved made me uncomfortable", reverse=True, component="motion"
        ),
        LikertItem(
            "T2",
            "The speed at which the gripper picked up and released the components made me uneasy",
            reverse=True,
            component="motion",
            gripper=True,
        ),
        LikertItem("T3", "I trusted that the robot was safe to cooperate with", component="safety"),
        LikertItem("T4", "I was comfortable the robot would not hurt me", component="safety"),
        LikertItem("T5", "The size of the robot did not intimidate me", component="safety"),
        LikertItem("T6", "I felt safe interacting with the robot", component="safety"),
        LikertItem(
            "T7",
            "I knew the gripper would not drop the components",
            component="reliability",
            gripper=True,
        ),
        LikertItem(
            "T8",
            "The robot gripper did not look reliable",
            reverse=True,
            component="reliability",
            gripper=True,
        ),
        LikertItem(
            "T9",
            "The gripper seemed like it could be trusted",
            component="reliability",
            gripper=True,
        ),
        LikertItem(
            "T10",
            "I felt I could rely on the robot to do what it was supposed to do",
            component="reliability",
        ),
    ),
    note=(
        "Only the wording of T1 and T2 was confirmed from a public source; the other items are "
        "recalled. Check every item against Charalambous et al. (2016) before a real study."
    ),
)
"""Charalambous et al. 2016, 10 items in three components, with the gripper items flagged.

Which items are dropped: the paper says it "removed the gripper items" without listing them.
Here an item is a gripper item when its wording is about the gripper: T7, T8 and T9 (the
reliability component, whose robot-only item T10 remains) and T2, the pick-up speed item, which
asks about "the gripper" picking up and releasing "the components" of the original study's
assembly task. Dropping T2 leaves the motion component with T1 alone, which still fits the
paper reporting that component on the 1–5 scale. The flag is data: pass include_gripper=True to
`trust_scores` to score all ten items instead.
"""


# ------------------------------------------------------------------------------ validation
class QuestionnaireError(ValueError):
    """Answers with problems; `errors` lists every one as (path, message).

    Paths are "section.key", e.g. "likert.Q2", "preferences.beta", "pairwise.cognitive|energy",
    "trust.T3", or just the section (or "answers") when the whole part is wrong.
    """

    def __init__(self, errors: Sequence[tuple[str, str]]) -> None:
        self.errors: list[tuple[str, str]] = list(errors)
        detail = "; ".join(f"{p}: {m}" for p, m in self.errors)
        super().__init__(f"answers: {len(self.errors)} problem(s): {detail}")


@dataclass(frozen=True)
class ValidatedAnswers:
    """One person's checked answers.

    Attributes:
        likert: custom item id -> answer (1..5).
        preferences: parameter -> the chosen grid value (β rad, d m, Δt s).
        pairwise: pair key "a|b" -> the chosen cost name.
        trust: trust item id -> answer (1..5), raw (before reverse scoring).
    """

    likert: dict[str, int]
    preferences: dict[str, float]
    pairwise: dict[str, str]
    trust: dict[str, int]

    def to_dict(self) -> dict[str, Any]:
        return {
            "likert": dict(self.likert),
            "preferences": dict(self.preferences),
            "pairwise": dict(self.pairwise),
            "trust": dict(self.trust),
        }


@dataclass
class _Errors:
    items: list[tuple[str, str]] = field(default_factory=list)

    def add(self, path: str, message: str) -> None:
        self.items.append((path, message))


def _section(answers: Mapping[str, Any], name: str, errors: _Errors) -> Mapping[str, Any] | None:
    if name not in answers:
        errors.add(name, "missing")
        return None
    part = answers[name]
    if not isinstance(part, Mapping):
        errors.add(name, "expected an object")
        return None
    return part


def _integer(value: Any) -> int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
        return int(value.strip())
    return None


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _check_likert(
    instrument: Instrument,
    part: Mapping[str, Any],
    section: str,
    errors: _Errors,
    *,
    optional: frozenset[str] = frozenset(),
) -> dict[str, int]:
    out: dict[str, int] = {}
    known = {it.id for it in instrument.items}
    lo, hi = instrument.scale_min, instrument.scale_max
    for it in instrument.items:
        path = f"{section}.{it.id}"
        if it.id not in part:
            if it.id not in optional:
                errors.add(path, "missing")
            continue
        x = _integer(part[it.id])
        if x is None:
            errors.add(path, f"expected an integer from {lo} to {hi}, got {part[it.id]!r}")
        elif not lo <= x <= hi:
            errors.add(path, f"must lie in {lo}..{hi}, got {x}")
        else:
            out[it.id] = x
    for key in part:
        if key not in known:
            errors.add(f"{section}.{key}", "unknown item")
    return out


def _check_preferences(
    part: Mapping[str, Any], action_space: ActionSpace, errors: _Errors
) -> dict[str, float]:
    out: dict[str, float] = {}
    for p in PARAMETERS:
        path = f"preferences.{p}"
        if p not in part:
            errors.add(path, "missing")
            continue
        x = _number(part[p])
        grid = action_space.grid(p)
        if x is None:
            errors.add(path, f"expected a number, got {part[p]!r}")
            continue
        match = [g for g in grid if math.isclose(x, g, rel_tol=1e-9, abs_tol=1e-9)]
        if not match:
            errors.add(path, f"{x} is not one of the choices {list(grid)}")
        else:
            out[p] = match[0]
    for key in part:
        if key not in PARAMETERS:
            errors.add(f"preferences.{key}", "unknown parameter")
    return out


def _check_pairwise(part: Mapping[str, Any], errors: _Errors) -> dict[str, str]:
    out: dict[str, str] = {}
    keys = [q.key for q in PAIRWISE]
    for q in PAIRWISE:
        path = f"pairwise.{q.key}"
        if q.key not in part:
            errors.add(path, "missing")
            continue
        chosen = part[q.key]
        if chosen not in (q.a, q.b):
            errors.add(path, f"must be {q.a!r} or {q.b!r}, got {chosen!r}")
        else:
            out[q.key] = chosen
    for key in part:
        if key not in keys:
            errors.add(f"pairwise.{key}", f"unknown pair; the pairs are {keys}")
    return out


def _gripper_ids(instrument: Instrument) -> frozenset[str]:
    return frozenset(it.id for it in instrument.items if it.gripper)


def validate_answers(answers: Mapping[str, Any], action_space: ActionSpace) -> ValidatedAnswers:
    """Check one person's answers to all four parts and return them typed.

    Every Likert item of `CUSTOM_LIKERT` and every non-gripper item of `TRUST_SCALE` must be
    answered with an integer 1..5 (digit strings from a form are accepted); gripper items are
    not asked (the paper removed them) but are kept when given. Preferences must be values of
    `action_space`'s grids (SI units, within 1e-9); each of the 3 pairs needs one of its two
    costs.

    Raises:
        QuestionnaireError: listing every missing, unknown or out-of-range answer with its path.
    """
    if not isinstance(action_space, ActionSpace):
        raise ValueError("action_space: expected an ActionSpace")
    errors = _Errors()
    if not isinstance(answers, Mapping):
        raise QuestionnaireError([("answers", "expected an object with " + ", ".join(SECTIONS))])
    for key in answers:
        if key not in SECTIONS:
            errors.add(str(key), "unknown section")
    likert: dict[str, int] = {}
    preferences: dict[str, float] = {}
    pairwise: dict[str, str] = {}
    trust: dict[str, int] = {}
    if (part := _section(answers, "likert", errors)) is not None:
        likert = _check_likert(CUSTOM_LIKERT, part, "likert", errors)
    if (part := _section(answers, "preferences", errors)) is not None:
        preferences = _check_preferences(part, action_space, errors)
    if (part := _section(answers, "pairwise", errors)) is not None:
        pairwise = _check_pairwise(part, errors)
    if (part := _section(answers, "trust", errors)) is not None:
        trust = _check_likert(
            TRUST_SCALE, part, "trust", errors, optional=_gripper_ids(TRUST_SCALE)
        )
    if errors.items:
        raise QuestionnaireError(errors.items)
    return ValidatedAnswers(likert, preferences, pairwise, trust)


# --------------------------------------------------------------------------------- scoring
def likert_means(
    responses: Sequence[Mapping[str, int]], instrument: Instrument = CUSTOM_LIKERT
) -> dict[str, dict[str, float]]:
    """Per item, the mean and sample standard deviation over people (Table I's columns).

    Args:
        responses: one mapping item id -> answer per person (e.g. `ValidatedAnswers.likert`).
        instrument: the items to summarise.

    Returns:
        item id -> {"mean", "std" (ddof = 1; 0.0 for a single person), "n"}, raw answers
        (no reverse scoring, as Table I reports them).
    """
    if isinstance(responses, str | bytes) or not isinstance(responses, Sequence) or not responses:
        raise ValueError("responses: expected a non-empty list of answer mappings")
    errors = _Errors()
    checked = []
    for i, r in enumerate(responses):
        if not isinstance(r, Mapping):
            errors.add(f"responses[{i}]", "expected an object")
            continue
        checked.append(_check_likert(instrument, r, f"responses[{i}]", errors))
    if errors.items:
        raise QuestionnaireError(errors.items)
    out: dict[str, dict[str, float]] = {}
    for it in instrument.items:
        x = np.asarray([c[it.id] for c in checked], dtype=np.float64)
        std = float(np.std(x, ddof=1)) if x.size > 1 else 0.0
        out[it.id] = {"mean": float(np.mean(x)), "std": std, "n": int(x.size)}
    return out


def pairwise_weights(
    choices: Mapping[tuple[str, str], str], factors: Sequence[str] = COSTS
) -> dict[str, float]:
    """NASA-TLX weights from pairwise choices (Hart & Staveland 1988).

    Args:
        choices: (a, b) -> the chosen one of a and b; every unordered pair of `factors` exactly
            once (in either order).
        factors: the things compared; the three costs of Eq. 10 by default.

    Returns:
        factor -> tally / number of pairs, summing to 1. With 3 costs there are 3 pairs and
        each cost is in 2 of them, so each weight is 0, 1/3 or 2/3 (a weight of 1 would need a
        factor that is in every pair, true only with 2 factors).
    """
    names = tuple(factors)
    if len(names) < 2 or len(set(names)) != len(names):
        raise ValueError("factors: need at least two distinct names")
    if not isinstance(choices, Mapping):
        raise ValueError("choices: expected a mapping (a, b) -> chosen")
    errors = _Errors()
    tally = dict.fromkeys(names, 0)
    seen: set[frozenset[str]] = set()
    for key, chosen in choices.items():
        path = f"pairwise.{'|'.join(map(str, key)) if isinstance(key, tuple) else key}"
        if not (isinstance(key, tuple) and len(key) == 2 and all(k in names for k in key)):
            errors.add(path, f"not a pair of {list(names)}")
            continue
        pair = frozenset(key)
        if len(pair) != 2:
            errors.add(path, "a pair needs two different factors")
            continue
        if pair in seen:
            errors.add(path, "pair answered twice")
            continue
        seen.add(pair)
        if chosen not in key:
            errors.add(path, f"must be {key[0]!r} or {key[1]!r}, got {chosen!r}")
            continue
        tally[chosen] += 1
    for a, b in combinations(names, 2):
        if frozenset((a, b)) not in seen:
            errors.add(f"pairwise.{a}|{b}", "missing")
    if errors.items:
        raise QuestionnaireError(errors.items)
    n_pairs = len(names) * (len(names) - 1) // 2
    return {name: tally[name] / n_pairs for name in names}


def trust_scores(answers: Mapping[str, int], *, include_gripper: bool = False) -> dict[str, float]:
    """Charalambous trust scores: per component and total (paper Table I, bottom half).

    Each component is the mean of its scored items after reverse scoring (6 − x), so it lies in
    [1, 5]; the total is the sum of the three components, in [3, 15] (the paper: 3.79 + 4.31 +
    4.25 = 12.35). Gripper items (T2, T7, T8, T9) are left out unless `include_gripper`.

    Args:
        answers: trust item id -> raw answer 1..5 (e.g. `ValidatedAnswers.trust`).

    Returns:
        {"motion", "safety", "reliability", "total"}.
    """
    if not isinstance(answers, Mapping):
        raise QuestionnaireError([("trust", "expected an object")])
    errors = _Errors()
    optional = frozenset() if include_gripper else _gripper_ids(TRUST_SCALE)
    checked = _check_likert(TRUST_SCALE, answers, "trust", errors, optional=optional)
    if errors.items:
        raise QuestionnaireError(errors.items)
    items = TRUST_SCALE.scored_items(include_gripper=include_gripper)
    out: dict[str, float] = {}
    for comp in TRUST_SCALE.components:
        scores = [TRUST_SCALE.score(it, checked[it.id]) for it in items if it.component == comp.id]
        out[comp.id] = float(np.mean(scores))
    out["total"] = float(sum(out[c.id] for c in TRUST_SCALE.components))
    return out


def score_questionnaire(validated: ValidatedAnswers) -> dict[str, Any]:
    """Everything one person's answers yield, JSON-ready.

    Returns:
        {"likert": item id -> raw answer, "preferences": parameter -> value (SI),
        "pairwise_weights": cost -> weight (tally / 3), "trust": component -> score and
        "total" (gripper items dropped)}.
    """
    if not isinstance(validated, ValidatedAnswers):
        raise ValueError("validated: expected ValidatedAnswers (from validate_answers)")
    choices: dict[tuple[str, str], str] = {}
    for key, chosen in validated.pairwise.items():
        a, b = key.split("|")
        choices[(a, b)] = chosen
    return {
        "likert": dict(validated.likert),
        "preferences": dict(validated.preferences),
        "pairwise_weights": pairwise_weights(choices),
        "trust": trust_scores(validated.trust),
    }
