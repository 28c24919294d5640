"""The live 3D view in a real browser: it connects to `cohand serve`'s viser server and draws
the selected session's scene (screenshot kept as test-artifacts/viewer.png).

A fast synthetic session (3 arms × 3 trials) runs to the end through the API; the test then
replays its first trial in the view and opens the viewer page in Chromium. "Connects" is
shown by the GUI panel, which the server sends over the websocket (it names the session and
the trial); "draws" by the WebGL canvas, whose pixels must mostly differ from the empty
background where the scene stands.
"""

from __future__ import annotations

import io
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from PIL import Image

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"
USERNAME = "experimenter"  # the account the live_server fixture creates
PASSWORD = "a long test password"
GRID = {
    "betas": [0.5235987755982988, 1.5707963267948966, 2.6179938779914944],
    "distances": [0.45],
    "durations": [5.0],
}


def _completed_session(api: httpx.Client) -> int:
    r = api.post("/api/auth/login", json={"username": USERNAME, "password": PASSWORD})
    assert r.status_code == 200, r.text
    r = api.post(
        "/api/studies",
        json={"name": "viewer-study", "action_space": GRID, "protocol": {"n_trials": 3}},
    )
    assert r.status_code == 201, r.text
    study = r.json()["id"]
    r = api.post("/api/participants", json={"code": "VIEW01"})
    assert r.status_code == 201, r.text
    pid = r.json()["id"]
    r = api.post(
        f"/api/participants/{pid}/consent", json={"date": "2026-01-15", "form_version": "v1"}
    )
    assert r.status_code == 200, r.text
    r = api.post(
        "/api/sessions",
        json={
            "study_id": study,
            "participant_id": pid,
            "human_source": {"kind": "synthetic", "profile": "typical", "seed": 5},
            "seed": 3,
        },
    )
    assert r.status_code == 201, r.text
    sid = int(r.json()["id"])
    assert api.post(f"/api/sessions/{sid}/start").status_code == 200
    deadline = time.monotonic() + 120.0
    while api.get(f"/api/sessions/{sid}").json()["status"] != "completed":
        assert time.monotonic() < deadline, "the synthetic session never completed"
        time.sleep(0.1)
    return sid


def test_the_3d_view_connects_and_draws(live_server: Any, page: Any) -> None:
    with httpx.Client(base_url=live_server.base_url, timeout=30.0) as api:
        sid = _completed_session(api)
        r = api.post("/api/viewer/select", json={"session_id": sid})
        assert r.status_code == 200, r.text
        assert r.json()["url"].rstrip("/") == live_server.viewer_url

        page.goto(live_server.viewer_url)
        # The GUI panel arrives over the websocket: the page is connected to this server.
        page.get_by_text(f"Session {sid}").first.wait_for(timeout=30_000)
        canvas = page.locator("canvas").first
        canvas.wait_for(timeout=30_000)

        # Replay trial 1 while the page watches: the view switches to its timeline.
        r = api.post("/api/viewer/replay", json={"session_id": sid, "trial": 1})
        assert r.status_code == 200, r.text
        view = api.get("/api/viewer").json()
    assert (view["session_id"], view["mode"], view["trial"]) == (sid, "replay", 1)
    page.get_by_text("Trial 1").first.wait_for(timeout=30_000)
    page.get_by_text("Replay").first.wait_for(timeout=30_000)
    page.wait_for_timeout(3500)  # the robot carries the mug towards C (Δt = 5 s)

    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / "viewer.png"
    png = page.screenshot(path=str(path))
    box = canvas.bounding_box()
    assert box is not None and box["width"] > 200 and box["height"] > 200
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
    x0, y0 = int(box["x"]), int(box["y"])
    region = img[y0 : y0 + int(box["height"]), x0 : x0 + int(box["width"])]
    # The middle of the canvas is where the table, robot and person stand.
    h, w = region.shape[:2]
    middle = region[h // 4 : 3 * h // 4, w // 4 : 3 * w // 4].reshape(-1, 3)
    background = region[2, 2]  # a corner: the empty background
    drawn = np.abs(middle - background).sum(axis=1) > 30
    assert drawn.mean() > 0.3, f"only {drawn.mean():.0%} of the canvas middle is drawn"
    colours = np.unique(middle // 8, axis=0)
    assert len(colours) > 50, f"the canvas shows only {len(colours)} colours"
