"""Trial bodies posted as MessagePack (`Content-Type: application/msgpack`): stored and scored
exactly as their JSON twins, re-posts recognised across the two forms, malformed bodies
refused with a JSON 422, the size limit, and MessagePack refused on every other route.

Refusals shared with JSON bodies are tested on both forms where they are defined
(tests/test_server_external.py, tests/test_server_signals_json.py,
tests/test_server_browser_guard.py)."""

from __future__ import annotations

import datetime as dt
import json
import math

import msgspec
import pytest
from sqlalchemy import select

from server.db import models
from tests.test_server_external import hand_signals

MSGPACK = {"content-type": "application/msgpack"}
SCORES = {"c_cognitive": 0.5, "c_physical": 0.25, "c_energy": 1}


def stored_blobs(client, session_id: int) -> list[bytes]:
    """The stored raw-signal blobs of a session's trials, in trial order."""
    with client.app.state.ctx.database.read() as db:
        rows = db.execute(
            select(models.Trial.signals)
            .where(models.Trial.session_id == session_id)
            .order_by(models.Trial.number)
        )
        return [bytes(b) for (b,) in rows]


def _stored(client, session_id: int) -> int:
    return client.get(f"/api/sessions/{session_id}").json()["completed_trials"]


def test_a_msgpack_trial_is_stored_and_scored_as_its_json_twin(client, new_session) -> None:
    a, b = new_session(seed=3), new_session(seed=3)
    for n, start in enumerate((2.0, 1.0, 3.0), start=1):
        body = {**hand_signals(start), "extra": {"rig": "B", "gain": 2, "ok": True}}
        r_json = client.post(f"/api/sessions/{a['id']}/trials/{n}", json=body)
        packed = msgspec.msgpack.encode(body)
        r_pack = client.post(f"/api/sessions/{b['id']}/trials/{n}", content=packed, headers=MSGPACK)
        assert r_json.status_code == r_pack.status_code == 200, r_pack.text
        assert r_pack.headers["content-type"] == "application/json"
        answer_json, answer_pack = r_json.json(), r_pack.json()
        assert answer_pack.pop("session_id") == b["id"]
        assert answer_json.pop("session_id") == a["id"]
        for answer in (answer_json, answer_pack):
            assert answer["next"] is None or answer["next"].pop("session_id") in (a["id"], b["id"])
        assert answer_pack == answer_json
    assert stored_blobs(client, b["id"]) == stored_blobs(client, a["id"])
    assert len(stored_blobs(client, a["id"])) == 3
    stored = client.get(f"/api/sessions/{b['id']}/trials/1/signals").json()
    assert {k: stored[k] for k in hand_signals()} == hand_signals()


def test_three_scores_as_msgpack(client, new_session) -> None:
    s = new_session(scoring={"weights": [0.5, 0.25, 0.25]})
    r = client.post(
        f"/api/sessions/{s['id']}/trials/1",
        content=msgspec.msgpack.encode(SCORES),  # c_energy an integer, as JSON allows
        headers=MSGPACK,
    )
    assert r.status_code == 200, r.text
    # C_HR = 0.5·0.5 + 0.25·0.25 + 0.25·1 = 0.5625 (Eq. 10)
    assert r.json()["metrics"]["reward"] == pytest.approx(0.5625)


@pytest.mark.parametrize("stored_as", ["json", "msgpack"])
def test_a_repost_in_the_other_form_is_the_same_trial(client, new_session, stored_as) -> None:
    s = new_session()
    url = f"/api/sessions/{s['id']}/trials/1"
    scores_url = f"/api/sessions/{s['id']}/trials/2"
    scores = {**SCORES, "started_at": "2026-01-02T03:04:05+01:00", "meta": {"rig": [1, 2.5]}}

    def post(target: str, value: dict, form: str):
        if form == "json":
            return client.post(target, json=value)
        return client.post(target, content=msgspec.msgpack.encode(value), headers=MSGPACK)

    other = "msgpack" if stored_as == "json" else "json"
    first = post(url, hand_signals(), stored_as)
    first_scores = post(scores_url, scores, stored_as)
    assert first.status_code == first_scores.status_code == 200
    assert post(url, hand_signals(), other).json() == first.json()
    assert post(scores_url, scores, other).json() == first_scores.json()
    reordered = dict(reversed(list(hand_signals().items())))
    assert post(url, reordered, other).json() == first.json()
    changed = post(url, hand_signals(t_human_start=3.0), other)
    assert changed.status_code == 409 and changed.json()["code"] == "trial_conflict"
    changed = post(scores_url, {**scores, "c_energy": 0.5}, other)
    assert changed.status_code == 409 and changed.json()["code"] == "trial_conflict"
    assert _stored(client, s["id"]) == 2


_pack = msgspec.msgpack.encode
_GOOD = _pack(hand_signals())


@pytest.mark.parametrize(
    ("raw", "loc", "words"),
    [
        (b"", ["body"], "expected a MessagePack map"),
        (_GOOD[:-4], ["body"], "truncated"),
        (_GOOD[: len(_GOOD) // 2], ["body"], "truncated"),
        (_GOOD + b"\xc0", ["body"], "trailing"),
        (_GOOD + _GOOD, ["body"], "trailing"),
        (b"\xc1", ["body"], "malformed"),
        (b"\x91" * 5000 + b"\xc0", ["body"], "nested too deeply"),
        (json.dumps(hand_signals()).encode(), ["body"], "MessagePack decode error"),
        (_pack([1.0, 2.0]), ["body"], "expected a MessagePack map"),
        (_pack("scores"), ["body"], "expected a MessagePack map"),
        (_pack({**SCORES, "meta": {1: "a"}}), ["body", "meta"], "keys"),
        (_pack({**SCORES, "meta": {"k": b"\x00"}}), ["body", "meta", "k"], "binary"),
        (
            _pack({**SCORES, "meta": msgspec.msgpack.Ext(1, b"x")}),
            ["body", "meta"],
            "extension",
        ),
        (
            _pack({**SCORES, "started_at": dt.datetime(2026, 1, 1, tzinfo=dt.UTC)}),
            ["body", "started_at"],
            "extension",
        ),
        (_pack({**SCORES, "c_energy": math.nan}), ["body", "c_energy"], "finite"),
        (_pack({**hand_signals(), "t": [0.0, math.nan, 2.0]}), ["body", "t", 1], "finite"),
    ],
)  # fmt: skip
def test_malformed_msgpack_gets_a_json_422(client, new_session, raw, loc, words) -> None:
    s = new_session()
    r = client.post(f"/api/sessions/{s['id']}/trials/1", content=raw, headers=MSGPACK)
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/json"
    body = r.json()
    assert body["code"] == "validation_error"
    assert [d["loc"] for d in body["detail"]] == [loc]
    assert words in body["detail"][0]["msg"]
    assert _stored(client, s["id"]) == 0


@pytest.mark.parametrize("value", [math.inf, -math.inf, 1e400])
def test_an_infinity_is_refused_as_json_refuses_1e400(client, new_session, value) -> None:
    s = new_session()
    url = f"/api/sessions/{s['id']}/trials/1"
    packed = msgspec.msgpack.encode({**SCORES, "c_energy": math.copysign(math.inf, value)})
    spelt = "1e400" if value > 0 else "-1e400"
    text = json.dumps(SCORES).replace('"c_energy": 1', f'"c_energy": {spelt}').encode()
    as_json = client.post(url, content=text, headers={"content-type": "application/json"})
    as_msgpack = client.post(url, content=packed, headers=MSGPACK)
    assert as_json.status_code == as_msgpack.status_code == 422
    assert as_msgpack.json() == as_json.json()


def test_msgpack_bodies_meet_the_size_limit(make_client) -> None:
    from server.users import create_user

    c = make_client(max_body_bytes=2048)
    ctx = c.app.state.ctx
    create_user(ctx.database, ctx.passwords, "alice", "correct horse battery staple")
    login = {"username": "alice", "password": "correct horse battery staple"}
    assert c.post("/api/auth/login", json=login).status_code == 200
    big = msgspec.msgpack.encode({**SCORES, "meta": {"note": "x" * 4000}})
    r = c.post("/api/sessions/1/trials/1", content=big, headers=MSGPACK)
    assert r.status_code == 413 and r.json()["code"] == "body_too_large"

    def chunks():
        for k in range(0, len(big), 500):
            yield big[k : k + 500]

    r = c.post("/api/sessions/1/trials/1", content=chunks(), headers=MSGPACK)
    assert r.status_code == 413 and r.json()["code"] == "body_too_large"


def test_msgpack_is_refused_on_every_other_route(client, new_session) -> None:
    s = new_session()
    packed = msgspec.msgpack.encode({"name": "a study"})
    for url in (
        "/api/studies",
        f"/api/sessions/{s['id']}/rescore",
        f"/api/sessions/{s['id']}/trials/1/extra",
        f"/api/sessions/{s['id']}/pause",
        "/api/live/buttons",
    ):
        r = client.post(url, content=packed, headers=MSGPACK)
        assert r.status_code == 415, (url, r.text)
        assert r.json()["code"] == "unsupported_media_type"
    r = client.put(f"/api/sessions/{s['id']}/trials/1", content=packed, headers=MSGPACK)
    assert r.status_code == 415
    assert client.get("/api/studies").json() == [client.get(f"/api/studies/{s['study_id']}").json()]


def test_openapi_lists_both_media_types_with_one_schema(client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    content = paths["/api/sessions/{session_id}/trials/{number}"]["post"]["requestBody"]["content"]
    assert list(content) == ["application/json", "application/msgpack"]
    assert content["application/msgpack"] == content["application/json"]
    for path, item in paths.items():
        for method, operation in item.items():
            if path != "/api/sessions/{session_id}/trials/{number}" or method != "post":
                assert "application/msgpack" not in json.dumps(operation.get("requestBody", {}))
