"""A synthetic session on a grid the built-in Panda cannot play is refused at set-up."""

from __future__ import annotations

from typing import Any


def _study_and_participant(client: Any, grid: dict[str, list[float]]) -> tuple[int, int]:
    r = client.post("/api/studies", json={"name": "reach", "action_space": grid})
    assert r.status_code == 201, r.text
    study = r.json()["id"]
    r = client.post("/api/participants", json={"code": "R01"})
    assert r.status_code == 201, r.text
    return study, r.json()["id"]


def test_unreachable_handover_pose_is_refused_naming_the_arm(client: Any) -> None:
    # d = 0.15 m puts C 0.88 m ahead of the base, beyond the Panda's reach.
    grid = {"betas": [1.5707963267948966], "distances": [0.45, 0.15], "durations": [5.0]}
    study, participant = _study_and_participant(client, grid)
    r = client.post(
        "/api/sessions",
        json={
            "study_id": study,
            "participant_id": participant,
            "human_source": {"kind": "synthetic", "profile": "typical", "seed": 1},
        },
    )
    assert r.status_code == 422, r.text
    (err,) = r.json()["detail"]
    assert err["loc"][:2] == ["body", "action_space"]
    assert "arm 1 (β = 90.0°, d = 0.150 m" in err["msg"] and "out of reach" in err["msg"]
    assert client.get("/api/sessions").json() == []  # nothing was stored


def test_the_same_grid_is_fine_for_an_external_lab_robot(client: Any) -> None:
    grid = {"betas": [1.5707963267948966], "distances": [0.45, 0.15], "durations": [5.0]}
    study, participant = _study_and_participant(client, grid)
    r = client.post(
        "/api/sessions",
        json={
            "study_id": study,
            "participant_id": participant,
            "human_source": {"kind": "external", "e_max": 5.0},
        },
    )
    assert r.status_code == 201, r.text
