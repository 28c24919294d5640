"""The participant's questionnaire: a link with a ≥ 128-bit token bound to one session, the
instrument definition for the page, answers stored once, scores, and the token's reach."""

from __future__ import annotations

import math

import pytest
from sqlalchemy import select

from experiment.questionnaires import CUSTOM_LIKERT, PAIRWISE, TRUST_SCALE
from server.db import models
from server.security import hash_token

LIKERT = {"Q1": 4, "Q2": 2, "Q3": 5, "Q4a": 3, "Q4b": 4, "Q4c": 5}
# Trust items asked (the gripper items are dropped, as in the paper); 1..5 agreement.
TRUST = {it.id: 4 for it in TRUST_SCALE.scored_items()}


def answers(beta: float) -> dict:
    return {
        "likert": dict(LIKERT),
        "preferences": {"beta": beta, "distance": 0.45, "duration": 5.0},
        # cognitive beats physical, cognitive beats energy, energy beats physical.
        "pairwise": {
            "cognitive|physical": "cognitive",
            "cognitive|energy": "cognitive",
            "physical|energy": "energy",
        },
        "trust": dict(TRUST),
    }


def _link(client, sid: int) -> str:
    r = client.post(f"/api/sessions/{sid}/questionnaire-link")
    assert r.status_code == 201, r.text
    assert r.json()["path"].endswith(r.json()["token"])
    return r.json()["token"]


def test_token_has_at_least_128_bits_and_is_stored_hashed(client, new_session) -> None:
    s = new_session()
    token = _link(client, s["id"])
    # token_urlsafe(32): 32 random bytes -> 43 base64url characters, 6 bits each = 258 ≥ 128.
    assert len(token) >= 43
    with client.app.state.ctx.database.read() as db:
        row = db.execute(select(models.QuestionnaireToken)).scalar_one()
        assert row.token_hash == hash_token(token) and token not in row.token_hash


def test_participant_fetches_the_definition_and_submits_once(client, new_session) -> None:
    s = new_session()
    token = _link(client, s["id"])
    client.cookies.clear()  # the participant has no login
    r = client.get(f"/api/questionnaire/{token}")
    assert r.status_code == 200
    d = r.json()
    assert [it["id"] for it in d["likert"]["items"]] == [it.id for it in CUSTOM_LIKERT.items]
    assert [q["key"] for q in d["pairwise"]] == [q.key for q in PAIRWISE]
    assert {it["id"] for it in d["trust"]["items"]} == set(TRUST)
    beta = next(q for q in d["preferences"] if q["parameter"] == "beta")
    # This session's grid (conftest's 3-arm grid): 30°, 90°, 150°.
    assert [round(math.degrees(c["value"])) for c in beta["choices"]] == [30, 90, 150]
    r = client.post(f"/api/questionnaire/{token}", json=answers(beta["choices"][1]["value"]))
    assert r.status_code == 200, r.text
    scores = r.json()["scores"]
    # Pairwise: cognitive chosen 2 times of 3 pairs -> 2/3; energy 1/3; physical 0.
    assert scores["pairwise_weights"] == pytest.approx(
        {"cognitive": 2 / 3, "physical": 0.0, "energy": 1 / 3}
    )
    # Trust: every asked item answered 4; a reverse item scores 6 − 4 = 2. Each component is
    # the mean of its items after reverse scoring; the total is their sum.
    expected = {}
    for comp in TRUST_SCALE.components:
        items = [it for it in TRUST_SCALE.scored_items() if it.component == comp.id]
        expected[comp.id] = sum(2 if it.reverse else 4 for it in items) / len(items)
    expected["total"] = sum(expected.values())
    assert scores["trust"] == pytest.approx(expected)
    assert scores["likert"] == LIKERT
    # Spent: neither the page nor a second submission works any more.
    assert client.get(f"/api/questionnaire/{token}").status_code == 410
    assert client.post(f"/api/questionnaire/{token}", json=answers(0.5)).status_code == 410
    with client.app.state.ctx.database.read() as db:
        rows = db.execute(select(models.QuestionnaireResponse)).scalars().all()
        assert {(r.instrument, r.item) for r in rows} >= {
            ("likert", "Q1"),
            ("pairwise", "cognitive|energy"),
        }
        actors = (
            db.execute(
                select(models.Event.actor).where(models.Event.kind == "questionnaire.submitted")
            )
            .scalars()
            .all()
        )
        assert actors == ["participant"]


def test_bad_answers_report_every_path_and_store_nothing(client, new_session) -> None:
    s = new_session()
    token = _link(client, s["id"])
    bad = answers(1.0)  # 1.0 rad is not a grid value
    bad["likert"]["Q2"] = 7
    bad["pairwise"]["physical|energy"] = "cognitive"
    del bad["trust"][next(iter(TRUST))]
    r = client.post(f"/api/questionnaire/{token}", json=bad)
    assert r.status_code == 422
    locs = [d["loc"] for d in r.json()["detail"]]
    assert ["body", "likert", "Q2"] in locs
    assert ["body", "preferences", "beta"] in locs
    assert ["body", "pairwise", "physical|energy"] in locs
    assert ["body", "trust", next(iter(TRUST))] in locs
    with client.app.state.ctx.database.read() as db:
        assert db.execute(select(models.QuestionnaireResponse)).first() is None
    # The token is not spent by a failed submission.
    assert client.get(f"/api/questionnaire/{token}").status_code == 200


def test_the_token_reaches_only_its_own_questionnaire(client, new_session) -> None:
    s = new_session()
    token = _link(client, s["id"])
    client.cookies.clear()
    auth = {"Authorization": f"Bearer {token}"}
    for path in (f"/api/sessions/{s['id']}", "/api/studies", f"/api/export/sessions/{s['id']}.csv"):
        assert client.get(path, headers=auth).status_code == 401
    assert (
        client.post(f"/api/sessions/{s['id']}/questionnaire-link", headers=auth).status_code == 401
    )
    assert client.get("/api/questionnaire/" + "A" * 43).status_code == 404
    assert client.get("/api/questionnaire/short").status_code == 422


def test_reissuing_replaces_an_unused_link_and_is_refused_once_answered(
    client, new_session
) -> None:
    s = new_session()
    old = _link(client, s["id"])
    new = _link(client, s["id"])
    assert old != new
    assert client.get(f"/api/questionnaire/{old}").status_code == 404
    assert client.post(f"/api/questionnaire/{new}", json=answers(math.pi / 2)).status_code == 200
    r = client.post(f"/api/sessions/{s['id']}/questionnaire-link")
    assert r.status_code == 409
    assert client.post("/api/sessions/999/questionnaire-link").status_code == 404
