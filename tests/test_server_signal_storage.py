"""Raw signals in the compact binary layout: bit-exact, smaller, and old rows still read."""

from __future__ import annotations

import hashlib
import math
import struct
import zlib
from typing import Any

import numpy as np
import pydantic_core
import pytest
import zstandard
from sqlalchemy import select

from experiment.signals import TrialSignals
from server.db import codec_v1, models
from server.db.codec import (
    compress_json,
    decode_signals,
    decode_signals_dict,
    encode_signals,
    is_binary,
    to_json_bytes,
)
from tests.test_server_external import hand_signals


def _smooth_signals(seed: int = 3, n: int = 600, m: int = 5000) -> TrialSignals:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 60.0
    rt = np.arange(m) / 500.0
    yaw = np.pi + 0.05 * np.sin(t)
    quat = np.column_stack([np.cos(yaw / 2), np.zeros(n), np.zeros(n), np.sin(yaw / 2)])
    phase = np.outer(rt, np.linspace(0.5, 1.5, 7))
    return TrialSignals(
        t=t,
        head_pos=np.column_stack([1.0 + 0.01 * np.sin(t), 0.1 * np.cos(t), 0.5 + 0 * t]),
        head_quat=quat,
        object_pos=np.column_stack([0.6 + 0.03 * t, 0.1 * np.sin(t), 0.3 + 0.01 * t]),
        joint_angles={
            "right_elbow": np.column_stack([1.2 + 0.3 * np.sin(t), 0.2 * np.cos(t)]),
            "right_wrist": 0.1 * np.sin(2 * t) + rng.normal(0.0, 1e-3, n),
        },
        robot_t=rt,
        robot_tau=5.0 * np.sin(phase),
        robot_qd=0.4 * np.cos(phase),
        t_robot_start=0.0,
        t_human_start=2.5,
        duration=5.0,
        extra={"t_grasp": 1.25, "note": "x", "nan": math.nan},
    )


def _same_bits(a: TrialSignals, b: TrialSignals) -> None:
    for name in ("t", "head_pos", "head_quat", "object_pos", "robot_t", "robot_tau", "robot_qd"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.tobytes() == y.tobytes(), name
    assert a.joint_angles.keys() == b.joint_angles.keys()
    for k in a.joint_angles:
        assert a.joint_angles[k].tobytes() == b.joint_angles[k].tobytes(), k
    assert (a.t_robot_start, a.t_human_start, a.duration) == (
        b.t_robot_start,
        b.t_human_start,
        b.duration,
    )


def test_binary_round_trip_is_bit_exact() -> None:
    sig = _smooth_signals()
    blob = encode_signals(sig)
    assert is_binary(blob)
    back = decode_signals(blob)
    _same_bits(sig, back)
    assert back.extra["t_grasp"] == 1.25 and back.extra["note"] == "x"
    assert math.isnan(back.extra["nan"])


def test_awkward_values_round_trip() -> None:
    """Signed zeros, subnormals, extremes and sign changes at every sample keep their bits."""
    base = TrialSignals.from_dict(hand_signals())
    odd = np.array([-0.0, 5e-324, -1.7976931348623157e308, 1e-300, 0.0, -5e-324])
    robot_t = np.arange(6, dtype=np.float64)
    sig = TrialSignals(
        t=base.t,
        head_pos=base.head_pos,
        head_quat=base.head_quat,
        object_pos=base.object_pos,
        joint_angles=base.joint_angles,
        robot_t=robot_t,
        robot_tau=np.column_stack([odd, odd[::-1]]),
        robot_qd=np.column_stack([odd[::-1], odd]),
        t_robot_start=0.0,
        t_human_start=2.0,
        duration=5.0,
    )
    _same_bits(sig, decode_signals(encode_signals(sig)))


def test_binary_is_much_smaller_than_compressed_json() -> None:
    sig = _smooth_signals()
    legacy = compress_json(to_json_bytes(sig.to_dict()))
    assert len(encode_signals(sig)) * 3 < len(legacy)


def test_legacy_json_rows_still_read() -> None:
    data = hand_signals()
    legacy = zlib.compress(to_json_bytes(data))
    assert not is_binary(legacy)
    assert decode_signals_dict(legacy) == data
    _same_bits(decode_signals(legacy), TrialSignals.from_dict(data))
    # the dict form of both formats agrees
    sig = TrialSignals.from_dict(data)
    assert decode_signals_dict(encode_signals(sig)) == sig.to_dict()


def test_rescoring_old_and_new_format_sessions_agree(client, new_session) -> None:
    a, b = new_session(), new_session()
    for s in (a, b):
        for n in (1, 2, 3):
            r = client.post(
                f"/api/sessions/{s['id']}/trials/{n}", json=hand_signals(1.0 + 0.25 * n)
            )
            assert r.status_code == 200, r.text
    # Session b's rows as an earlier version stored them: the posted JSON, zlib-compressed.
    database = client.app.state.ctx.database
    with database.write() as db:
        rows = db.execute(select(models.Trial).where(models.Trial.session_id == b["id"]))
        for trial in rows.scalars():
            assert trial.signals is not None and is_binary(trial.signals)
            trial.signals = compress_json(to_json_bytes(hand_signals(1.0 + 0.25 * trial.number)))
        db.commit()
    out = {}
    for s in (a, b):
        r = client.post(f"/api/sessions/{s['id']}/rescore", json={})
        assert r.status_code == 200, r.text
        out[s["id"]] = r.json()["trials"]
    assert [t["metrics"] for t in out[a["id"]]] == [t["metrics"] for t in out[b["id"]]]
    for t in out[a["id"]]:
        assert t["metrics"]["tau"] == t["stored"]["tau"]
    signals_a = client.get(f"/api/sessions/{a['id']}/trials/2/signals").json()
    signals_b = client.get(f"/api/sessions/{b['id']}/trials/2/signals").json()
    assert (
        TrialSignals.from_dict(signals_a).to_dict() == TrialSignals.from_dict(signals_b).to_dict()
    )


def test_layout_1_rows_still_read_bit_exactly() -> None:
    sig = _smooth_signals()
    blob = codec_v1.encode_v1(sig)
    assert blob[:5] == b"CHSB\x01"
    _same_bits(sig, decode_signals(blob))
    assert to_json_bytes(decode_signals_dict(blob)) == to_json_bytes(
        decode_signals_dict(encode_signals(sig))
    )


def test_layout_1_writer_is_pinned() -> None:
    """The kept layout-1 writer still makes the bytes earlier versions stored."""
    blob = codec_v1.encode_v1(_smooth_signals(n=60, m=200))
    digest = "9c65bf7481d3d88ed2b2f8cf0513a0dd5bcfefd30cc6c5f535f1ca62166b0882"
    assert hashlib.sha256(blob).hexdigest() == digest


def test_fixed_point_columns_cross_binades_and_keep_odd_samples() -> None:
    """A ramp at a fixed absolute resolution (a difference of larger numbers, as a
    simulator's torques are) through zero and many powers of two is stored in fixed point;
    the samples that are not exact there (a signed zero, a tiny value) come back whole."""
    base = _smooth_signals()
    m = base.robot_t.shape[0]
    ramp = np.linspace(0.3, 1.7, m) - 1.0
    ramp[10] = -0.0
    ramp[20] = 1e-300
    tau = base.robot_tau.copy()
    tau[:, 0] = ramp
    sig = TrialSignals(
        t=base.t,
        head_pos=base.head_pos,
        head_quat=base.head_quat,
        object_pos=base.object_pos,
        joint_angles=base.joint_angles,
        robot_t=base.robot_t,
        robot_tau=tau,
        robot_qd=base.robot_qd,
        t_robot_start=0.0,
        t_human_start=2.5,
        duration=5.0,
    )
    blob = encode_signals(sig)
    assert blob[:5] == b"CHSB\x02"
    back = decode_signals(blob)
    _same_bits(sig, back)
    assert math.copysign(1.0, back.robot_tau[10, 0]) == -1.0
    header = _header_of(blob)
    tau_entry = next(f for f in header["fields"] if f["name"] == "robot_tau")
    assert tau_entry["scales"][0] is not None and tau_entry["exceptions"][0] == 2


def _header_of(blob: bytes) -> dict[str, Any]:
    body = zstandard.ZstdDecompressor().decompress(blob[5:])
    (n,) = struct.unpack_from("<I", body, 0)
    return pydantic_core.from_json(body[4 : 4 + n], allow_inf_nan=True)


def test_unknown_layout_version_is_refused() -> None:
    blob = encode_signals(_smooth_signals())
    with pytest.raises(ValueError, match="unknown stored format version"):
        decode_signals(blob[:4] + b"\x09" + blob[5:])


def _columns_of_every_magnitude() -> np.ndarray:
    """(400, 8) samples: ordinary, huge, tiny (down to subnormals), mixed signs, zeros."""
    rng = np.random.default_rng(11)
    a = rng.standard_normal((400, 8))
    a[:, 1] *= 1e300
    a[:, 2] *= 1e-300
    a[:, 3] = 5e-324 * rng.integers(-3, 4, 400)
    a[:, 4] = 0.0
    a[::7, 5] = -0.0
    a[:, 6] = np.cumsum(rng.integers(-5, 6, 400)) * 2.0**-20  # fixed resolution
    a[3, 7], a[4, 7], a[5, 7] = math.nan, math.inf, -math.inf
    return a


@pytest.mark.parametrize("tiny_only", [False, True])
def test_fixed_point_scaling_matches_ldexp(tiny_only: bool) -> None:
    """Multiplying by exact powers of two gives the integers and exact-sample flags that
    `ldexp` gives (also for columns where it must fall back to `ldexp`)."""
    from server.db.codec import _fixed_point

    a = _columns_of_every_magnitude()
    # the tiny columns have scales above 1023 (the ldexp branch); the others do not
    a = a[:, [2, 3]].copy() if tiny_only else a[:, [0, 1, 4, 5, 6, 7]].copy()
    finite = np.isfinite(a)
    clean = np.where(finite, a, 0.0)
    peak = np.abs(clean).max(axis=0, initial=0.0)
    scale = np.where(peak > 0, 53 - np.frexp(peak)[1], 0).astype(np.int64)
    with np.errstate(invalid="ignore", over="ignore"):
        m = np.trunc(np.ldexp(clean, scale[None, :])).astype(np.int64)
        back = np.ldexp(m.astype(np.float64), -scale[None, :])
    exact = (back.view(np.uint64) == a.view(np.uint64)) & (peak > 0)[None, :]
    got_scale, got_m, got_exact = _fixed_point(a)
    assert (scale.max() > 1023) == tiny_only
    assert got_scale.tolist() == scale.tolist()
    assert got_m.tobytes() == m.view(np.uint64).tobytes()
    assert got_exact.tolist() == exact.tolist()


def test_difference_orders_are_chosen_by_significant_bits() -> None:
    """`orders_and_costs` equals the plain definition: per column, the order k ≤ 7 of wrapping
    differences whose zigzagged values have the fewest bits, Σ log2(z + 1), first k on ties."""
    from server.db.signal_transforms import bits, orders_and_costs, zigzag

    a = _columns_of_every_magnitude()
    t = np.arange(400) / 60.0
    a = np.column_stack([a, t, t**2, np.sin(t), np.zeros(400)])
    x = a.view(np.uint64)
    probe = 300
    p = x[:probe].copy()
    want_cost = bits(zigzag(p))
    want = np.zeros(x.shape[1], dtype=np.int64)
    for k in range(1, 8):
        p[k:] = p[k:] - p[k - 1 : -1]
        c = bits(zigzag(p))
        want[c < want_cost] = k
        want_cost = np.minimum(c, want_cost)
    got, got_cost = orders_and_costs(x, probe)
    assert got.tolist() == want.tolist()
    assert got_cost.tobytes() == want_cost.tobytes()
    assert {0, 1, 2, 3} <= set(got.tolist())  # the columns exercise several orders


def test_the_request_path_chooses_orders_on_a_quarter_of_each_fields_rows(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Per group of fields of one length: min(REQUEST_PROBE, max(MIN_PROBE, ⌈n / 4⌉)) rows
    choose the orders (600 rows -> 256, 1,100 -> 275, 10,000 -> 2,048); the default (the
    runner's) probes min(ORDER_PROBE, n) as before; both read back bit for bit."""
    from server.db import codec

    probed: list[tuple[int, int]] = []
    real = codec._encode_field

    def spy(a: Any, probe: int) -> Any:
        probed.append((a.shape[0], probe))
        return real(a, probe)

    monkeypatch.setattr(codec, "_encode_field", spy)
    for m, want in ((1100, 275), (10000, 2048)):
        sig = _smooth_signals(n=600, m=m)
        probed.clear()
        blob = codec.encode_request_signals(sig)
        assert sorted(probed) == sorted([(600, 256), (m, want)])
        _same_bits(sig, decode_signals(blob))
        probed.clear()
        runner = encode_signals(sig)
        assert sorted(probed) == sorted([(600, 600), (m, m)])  # every row, as before
        _same_bits(sig, decode_signals(runner))
    short = _smooth_signals(n=100, m=200)
    probed.clear()
    codec.encode_request_signals(short)
    assert sorted(probed) == [(100, 256), (200, 256)]  # all of a short field's rows
    for bad in (0.0, -0.5, 1.5, math.nan):
        with pytest.raises(ValueError, match="probe_share"):
            encode_signals(short, probe_share=bad)
