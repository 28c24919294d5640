"""Shared steps of the browser tests: log in through the page, answer the questionnaire."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx

# The account and artefact folder of conftest.py's `live_server` and `browser` fixtures.
USERNAME = "experimenter"
PASSWORD = "a long test password"
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"

# The journey's answers. Pairwise: "a" of every pair, so cognitive wins 2 of its 2 pairs,
# physical 1 of 2, energy 0 of 2 -> weights 2/3, 1/3, 0 (tally / 3 pairs).
LIKERT = {"Q1": 4, "Q2": 2, "Q3": 5, "Q4a": 4, "Q4b": 3, "Q4c": 5}
TRUST = {"T1": 2, "T3": 5, "T4": 4, "T5": 4, "T6": 5, "T10": 3}
# Trust by hand: motion = T1 reversed = 6 - 2 = 4; safety = (5 + 4 + 4 + 5) / 4 = 4.5;
# reliability = T10 = 3 (its gripper items T7-T9 are not asked); total = 4 + 4.5 + 3 = 11.5.
TRUST_SCORES = {"motion": 4.0, "safety": 4.5, "reliability": 3.0, "total": 11.5}
PAIRWISE = {
    "cognitive|physical": "cognitive",
    "cognitive|energy": "cognitive",
    "physical|energy": "physical",
}
# Preference choices by position in the grid: β 90° (2nd), d 45 cm (2nd), Δt 5 s (1st).
PREFERENCES = {"beta": 1, "distance": 1, "duration": 0}


def shot(page: Any, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


def log_in(page: Any, base_url: str, password: str = PASSWORD) -> None:
    page.goto(base_url + "/")
    page.get_by_label("Username").fill(USERNAME)
    page.get_by_label("Password").fill(password)
    page.get_by_role("button", name="Log in").click()


def answer(page: Any, *, skip: tuple[str, ...] = ()) -> None:
    """Click through every question (by its label, as a person would), except `skip` paths."""

    def pick(path: str, value: str) -> None:
        if path not in skip:
            page.locator(f'fieldset[data-path="{path}"] input[value="{value}"]').locator(
                ".."
            ).click()

    for parameter, position in PREFERENCES.items():
        path = f"preferences.{parameter}"
        if path not in skip:
            page.locator(f'fieldset[data-path="{path}"] label').nth(position).click()
    for item, value in LIKERT.items():
        pick(f"likert.{item}", str(value))
    for key, chosen in PAIRWISE.items():
        pick(f"pairwise.{key}", chosen)
    for item, value in TRUST.items():
        pick(f"trust.{item}", str(value))


def api_client(base_url: str) -> httpx.Client:
    c = httpx.Client(base_url=base_url, timeout=30.0)
    r = c.post("/api/auth/login", json={"username": USERNAME, "password": PASSWORD})
    assert r.status_code == 200, r.text
    return c
