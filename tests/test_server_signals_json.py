"""The fast decoder of posted raw signals (`server.schemas.signals_json`) against the checked
path (`server.routes.external.parse_checked`): the same bodies accepted with the same bits,
and every other body answered exactly as the checked path answers it. The MessagePack twin
of every body (`server.schemas.signals_msgpack`) is answered as its JSON original."""

from __future__ import annotations

import copy
import hashlib
import json
import math
import threading
from typing import Any

import msgspec
import numpy as np
import pydantic_core
import pytest
from fastapi import HTTPException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiment.signals import TrialSignals
from server.media import MSGPACK
from server.routes.external import ParsedTrial, parse_checked, parse_trial_body
from server.schemas import signals_json
from server.schemas.signals_json import fast_signals, simd_signals
from server.schemas.signals_msgpack import fast_signals_msgpack
from tests.test_server_external import hand_signals

# pysimdjson is a dependency only where it has a wheel (pyproject.toml); without it every body
# takes the typed decoding, which the unmarked tests of this file cover by themselves
needs_simdjson = pytest.mark.skipif(
    signals_json.simdjson is None, reason="pysimdjson is not installed on this Python"
)

ARRAYS = ("t", "head_pos", "head_quat", "object_pos", "robot_t", "robot_tau", "robot_qd")


def _bits(s: TrialSignals) -> tuple[Any, ...]:
    joints = tuple((k, q.shape, q.tobytes()) for k, q in s.joint_angles.items())
    arrays = tuple((getattr(s, n).shape, getattr(s, n).tobytes()) for n in ARRAYS)
    scalars = (s.t_robot_start, s.t_human_start, s.duration)
    return arrays, joints, tuple(math.copysign(1.0, x) for x in scalars), scalars, s.extra


def _outcome(parse: Any, raw: bytes) -> tuple[Any, ...]:
    try:
        parsed: ParsedTrial = parse(raw)
    except HTTPException as exc:
        return ("refused", exc.status_code, json.dumps(exc.detail, sort_keys=True))
    if parsed.signals is None:
        return ("other", parsed.kind)
    return ("signals", _bits(parsed.signals), parsed.sha256)


def _parse_msgpack(raw: bytes) -> ParsedTrial:
    return parse_trial_body(raw, MSGPACK)


def _msgpack_twin(raw: bytes) -> bytes | None:
    """The MessagePack encoding of a JSON body's value; None when it has none (not JSON, or
    an integer beyond 64 bits)."""
    try:
        return msgspec.msgpack.encode(pydantic_core.from_json(raw, allow_inf_nan=False))
    except (ValueError, OverflowError):
        return None


def _assert_same(raw: bytes) -> None:
    assert _outcome(parse_trial_body, raw) == _outcome(parse_checked, raw)
    fast = fast_signals(raw)
    if fast is not None:  # only what the checked path accepts, with the same bits
        checked = parse_checked(raw).signals
        assert checked is not None and _bits(fast) == _bits(checked)
    twin = _msgpack_twin(raw)
    if twin is not None:
        _assert_same_as_json(twin, raw)


def _assert_same_as_json(packed: bytes, raw: bytes) -> None:
    """MessagePack `packed` gets the answer JSON `raw` gets (its own SHA-256 aside)."""
    expected = _outcome(parse_checked, raw)
    got = _outcome(_parse_msgpack, packed)
    if expected[0] == "signals":
        assert got == (*expected[:2], hashlib.sha256(packed).hexdigest())
    else:  # a body that is no map says so in its own terms
        named = json.dumps(got).replace("a MessagePack map:", "a JSON object:")
        assert json.loads(named) == list(expected)
    fast = fast_signals_msgpack(packed)
    if fast is not None:
        checked = parse_checked(raw).signals
        assert checked is not None and _bits(fast) == _bits(checked)


def _dump(value: Any, spell: int = 0) -> str:
    """JSON text with numbers spelled one of several legal ways (shortest repr, 17
    significant digits with an exponent, integers as such)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if spell == 1 and math.isfinite(value):
            return f"{value:.16e}"
        if spell == 2 and math.isfinite(value) and value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ",".join(_dump(v, spell) for v in value) + "]"
    return "{" + ",".join(f"{json.dumps(k)}: {_dump(v, spell)}" for k, v in value.items()) + "}"


def _body(n: int, rng: np.random.Generator) -> dict[str, Any]:
    """A valid body of n samples with values of many magnitudes."""
    t = np.cumsum(rng.uniform(0.001, 0.1, n)).tolist()
    scale = 10.0 ** rng.integers(-12, 1, 3)
    head = (rng.standard_normal((n, 3)) * scale).tolist()
    quat = (rng.standard_normal((n, 4)) + 2.0).tolist()
    return {
        "t": t,
        "head_pos": head,
        "head_quat": quat,
        "object_pos": rng.uniform(-1.0, 1.0, (n, 3)).tolist(),
        "joint_angles": {
            "right_elbow": rng.uniform(-1.0, 1.0, (n, 2)).tolist(),
            "wrist": rng.uniform(-1.0, 1.0, n).tolist(),
        },
        "robot_t": t,
        "robot_tau": (rng.standard_normal((n, 7)) * 50.0).tolist(),
        "robot_qd": rng.standard_normal((n, 7)).tolist(),
        "t_robot_start": 0.0,
        "t_human_start": float(rng.uniform(0.0, 3.0)),
        "duration": 5.0,
    }


ODD_VALUES = [
    "0.5",
    True,
    False,
    None,
    [],
    [1.0],
    {},
    10**30,
    -(2**63),
    2**53 + 1,
    0,
    -0.0,
    5e-324,
    2.2250738585072014e-308,
    1e9,
    1e9 + 1.0,
    600.0,
    1e-300,
    "\u0000",
]


def _leaves(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _leaves(v, (*path, k))] + [path]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _leaves(v, (*path, i))] + [path]
    return [path]


def _set(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    if not path:
        return new
    out = copy.deepcopy(value)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = new
    return out


def _delete(value: Any, path: tuple[Any, ...]) -> Any:
    if not path:
        return value
    out = copy.deepcopy(value)
    node = out
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]
    return out


@st.composite
def bodies(draw: st.DrawFn) -> bytes:
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    body: Any = _body(draw(st.integers(1, 6)), rng) if draw(st.booleans()) else hand_signals()
    for _ in range(draw(st.integers(0, 3))):
        paths = _leaves(body)
        path = paths[draw(st.integers(0, len(paths) - 1))]
        action = draw(st.sampled_from(["set", "delete", "extra", "key", "int"]))
        if action == "set":
            body = _set(body, path, draw(st.sampled_from(ODD_VALUES)))
        elif action == "delete":
            body = _delete(body, path)
        elif action == "int" and isinstance(body, dict):
            body = json.loads(json.dumps(body), parse_float=lambda s: int(float(s)))
        elif action == "extra" and isinstance(body, dict):
            body = {**body, "extra": draw(st.sampled_from(
                [{}, {"note": "true story"}, {"n": 10**30}, {"x": [1.5, None]}, [], 0.5, None,
                 {"nul": "a\u0000b"}, {"nested": {"deep": [[1], {"k": "v"}]}}]
            ))}  # fmt: skip
        elif action == "key" and isinstance(body, dict):
            body = {**body, draw(st.sampled_from(["c_cognitive", "t_end", "bogus", "t"])): 1.0}
    text = _dump(body, draw(st.integers(0, 2)))
    if draw(st.booleans()) and text.startswith("{") and len(text) > 2:
        text = '{"t": [5.0], ' + text[1:]  # a duplicate key (the last one counts)
    return text.encode()


@given(raw=bodies())
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_fast_path_answers_every_body_as_the_checked_path(raw: bytes) -> None:
    _assert_same(raw)


def test_a_60_hz_body_takes_the_fast_path_with_the_same_bits() -> None:
    rng = np.random.default_rng(7)
    body = _body(600, rng)
    for spell in (0, 1, 2):
        raw = _dump(body, spell).encode()
        fast = fast_signals(raw)
        assert fast is not None
        _assert_same(raw)


def test_series_shorter_than_the_schema_allows_take_the_checked_path() -> None:
    # Found by the property test: the fast path accepted one sample of t (the schema asks for
    # two) and a quaternion the schema bounds.
    for raw in (
        _dump(_body(1, np.random.default_rng(3))).encode(),
        json.dumps({**hand_signals(), "robot_t": [0.0]}).encode(),
        json.dumps({**hand_signals(), "joint_angles": {}}).encode(),
        # A quaternion component beyond the schema's bound (TrialSignals would normalise it).
        json.dumps({**hand_signals(), "head_quat": [[1e24, 0.0, 0.0, 0.0]] * 3}).encode(),
    ):
        assert fast_signals(raw) is None
        _assert_same(raw)


@pytest.mark.parametrize(
    "raw",
    [
        b"",
        b"[]",
        b"{",
        b'{"t": [NaN]}',
        b'{"t": [1e400]}',
        json.dumps({**hand_signals(), "extra": {"ok": True}}).encode(),
        json.dumps({**hand_signals(), "t": [0.0, 1.0, "2.0"]}).encode(),
        json.dumps({**hand_signals(), "t": [0.0, 1.0, True]}).encode(),
        json.dumps({**hand_signals(), "head_pos": [[1.0, 0.0, 0.5]] * 2 + [[1.0, 0.0]]}).encode(),
        json.dumps({**hand_signals(), "robot_qd": [[1e4]] * 3}).encode(),
        json.dumps({**hand_signals(), "t": [0.0, 2.0, 1.0]}).encode(),
        json.dumps({**hand_signals(), "duration": 0}).encode(),
        json.dumps({**hand_signals(), "joint_angles": {"a\u0000": [0.1, 0.2, 0.3]}}).encode(),
        json.dumps({**hand_signals(), "unknown": 1}).encode(),
        json.dumps({"c_cognitive": 0.5, "c_physical": 0.5, "c_energy": 0.5}).encode(),
    ],
)
def test_refused_and_other_bodies_get_the_checked_paths_answer(raw: bytes) -> None:
    _assert_same(raw)
    assert fast_signals(raw) is None


def test_a_body_with_a_boolean_anywhere_goes_to_the_checked_path() -> None:
    raw = json.dumps({**hand_signals(), "extra": {"calibrated": True}}).encode()
    assert fast_signals(raw) is None
    assert parse_trial_body(raw).signals is not None  # accepted there


def test_the_json_value_of_a_fast_parsed_body_is_read_on_demand() -> None:
    raw = json.dumps(hand_signals()).encode()
    parsed = parse_trial_body(raw)
    assert parsed.value is None  # the fast path built no JSON value
    assert parsed.data == hand_signals()


def _with_joint_text(name_json: str, extra_json: str | None = None) -> bytes:
    """hand_signals() with one joint whose name is written as the JSON text `name_json`."""
    body = hand_signals()
    body["joint_angles"] = {"NAME": [0.1, 0.2, 0.3]}
    text = json.dumps(body).replace('"NAME"', name_json)
    if extra_json is not None:
        text = text[:-1] + f', "extra": {extra_json}}}'
    return text.encode()


@pytest.mark.parametrize(
    ("raw", "fast"),
    [
        (_with_joint_text('"\\true"'), False),  # a tab, then "rue": the text holds true
        (_with_joint_text('"\\u00false"'), False),  # "ú", then "lse": the text holds false
        (_with_joint_text('"tr\\u0075e"'), False),  # decodes to "true"
        (_with_joint_text('"untrue"'), False),
        (_with_joint_text('"a b"'), False),
        (_with_joint_text('"' + "j" * 64 + '"'), True),
        (_with_joint_text('"' + "j" * 65 + '"'), False),  # too long: refused on both paths
        (_with_joint_text('"\\u0065lbow"'), True),  # "elbow", spelt with an escape
        (_with_joint_text('"elbow"', '{"path": "C:\\\\u0000"}'), False),
        (_with_joint_text('"elbow"', '{"flag": false}'), False),
        (_with_joint_text('"elbow"', '{"t": [1, 2.5, -0.0, 1e-320]}'), True),
        (json.dumps(hand_signals()).replace('"t":', '"\\u0074":', 1).encode(), True),
    ],
)
def test_spellings_of_names_and_extra(raw: bytes, fast: bool) -> None:
    """Names and `extra` whose JSON text holds true, false or \\u0000 (however spelt) go to
    the checked path; plain ones, however spelt, need not."""
    _assert_same(raw)
    assert (fast_signals(raw) is not None) == fast


def _as_msgpack(parse: Any) -> Any:
    return lambda raw: _parse_msgpack(_msgpack_twin(raw) or b"")


@pytest.mark.parametrize("extra", [None, '{"flag": false}'])
def test_joint_name_longer_than_64_characters_is_refused_on_both_paths(extra: str | None) -> None:
    """One rule for joint names (1 to 64 characters, as `SignalsBody` documents), whichever
    path reads the body: a plain body and one the checked path reads strictly (it holds
    `false`) are both refused with the name's path, and 64 characters are accepted."""
    long_name = "j" * 65
    for parse in (parse_trial_body, parse_checked, _as_msgpack(parse_trial_body)):
        with pytest.raises(HTTPException) as info:
            parse(_with_joint_text(f'"{long_name}"', extra))
        assert info.value.status_code == 422
        (error,) = info.value.detail
        assert error["type"] == "string_too_long"
        assert error["loc"] == ["body", "joint_angles", long_name, "[key]"]
        assert parse(_with_joint_text('"' + "j" * 64 + '"', extra)).signals is not None


@needs_simdjson
def test_a_body_without_extra_is_read_by_simdjson_and_one_with_extra_is_not() -> None:
    body = _body(600, np.random.default_rng(11))
    raw = _dump(body).encode()
    simd = simd_signals(raw)
    assert simd is not None
    checked = parse_checked(raw).signals
    assert checked is not None and _bits(simd) == _bits(checked)
    with_extra = _dump({**body, "extra": {"rig": "left"}}).encode()
    assert simd_signals(with_extra) is None
    assert fast_signals(with_extra) is not None  # the typed decoding reads it
    _assert_same(with_extra)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        # rows of two numbers each by len(), and four numbers in all, but seven arrays
        ("robot_tau", [[1.0, []], [[2.0], 3.0], [4.0, 5.0]]),
        ("robot_tau", [[1.0], [[2.0]], [3.0]]),  # an array standing in for a number
        ("head_pos", [[1.0, 0.0, 0.5], [1.0, 0.0, 0.5], [1.0, 0.0]]),  # ragged
        ("head_pos", [[1.0, 0.0, 0.5], [1.0, 0.0, 0.5], [1.0, 0.0, 0.5, 0.0]]),
        ("head_pos", [[1.0, 0.0, 0.5], [1.0, 0.0, 0.5], [[1.0, 0.0, 0.5]]]),
        ("head_pos", [[1.0, 0.0, 0.5], [1.0, 0.0, 0.5], 1.0]),  # a number among rows
        ("head_pos", [[], [], []]),
        ("t", [0.0, [1.0], 2.0]),
        ("t", [[0.0], [1.0], [2.0]]),  # t is (T,)
        ("robot_tau", [1.0, 1.0, 1.0]),  # robot_tau is (T, D)
        ("joint_angles", {"right_elbow": [0.1, [0.2], 0.3]}),
        ("joint_angles", {"right_elbow": [[0.1], [0.2, []], [0.3]]}),
        ("joint_angles", {"right_elbow": []}),
        ("joint_angles", {"right_elbow": [0.1, "0.2", 0.3]}),
        ("joint_angles", {"right_elbow": [0.1, None, 0.3]}),
        ("joint_angles", [0.1, 0.2, 0.3]),
        ("duration", True),
        ("duration", "5"),
        ("duration", [5.0]),
        ("t_robot_start", 10**30),
        ("robot_qd", [[2**64]] * 3),
        ("robot_qd", [[-(2**63) - 1]] * 3),
    ],
)
@needs_simdjson
def test_simdjson_refuses_what_its_structure_checks_name(field: str, value: Any) -> None:
    raw = json.dumps({**hand_signals(), field: value}).encode()
    assert simd_signals(raw) is None
    _assert_same(raw)


@pytest.mark.parametrize(
    "raw",
    [
        b'{"t": [0.0, 1.0, 2.0], ' + json.dumps(hand_signals()).encode()[1:],  # t twice
        json.dumps(hand_signals()).replace('"right_wrist"', '"right_elbow"').encode(),
        json.dumps(hand_signals()).encode() + b" x",
        b"\xef\xbb\xbf" + json.dumps(hand_signals()).encode(),  # a byte-order mark
        json.dumps(hand_signals()).encode() + b"\x00",
        json.dumps(hand_signals()).encode()[:-1],
        json.dumps(hand_signals()).encode().replace(b"0.5", b"0.5\xff", 1),
        json.dumps({**hand_signals(), "joint_angles": {"elbow[0]": [0.1, 0.2, 0.3]}}).encode(),
    ],
)
@needs_simdjson
def test_simdjson_refuses_duplicates_and_broken_text(raw: bytes) -> None:
    assert simd_signals(raw) is None
    _assert_same(raw)


def _simd_doubles(numbers: list[str]) -> bytes:
    """simdjson's doubles of JSON numbers (texts), as `simd_signals` copies a series out."""
    simdjson = signals_json.simdjson
    assert simdjson is not None
    return bytes(simdjson.Parser().parse(f"[{','.join(numbers)}]".encode()).as_buffer(of_type="d"))


@needs_simdjson
def test_simdjson_reads_integers_to_the_nearest_double_as_python_does() -> None:
    """Integers of up to 64 bits (beyond them simdjson refuses the body, see above) become
    the nearest double, ties to even, as Python's float() (and so numpy) rounds them."""
    ints = [2**53 + 1, 2**53 + 3, 2**62 + 2**9 + 1, 2**63 - 1, 2**63 + 1025, 2**64 - 1]
    ints += [-(2**63), -(2**53) - 1, 0, -0, 7]
    assert _simd_doubles([str(x) for x in ints]) == np.array([float(x) for x in ints]).tobytes()
    # and in a body, the integers the physical bounds allow, as on the checked path
    body = {**hand_signals(), "head_quat": [[1, 0, 0, 0]] * 3, "robot_t": [0, 1, 2]}
    text = json.dumps(body)
    minus_zero = text.replace('"robot_qd": [[2.0], [2.0]', '"robot_qd": [[-0], [-0.0]', 1)
    assert minus_zero != text
    for raw in (text.encode(), minus_zero.encode()):  # -0 is the integer 0 on both paths
        simd, checked = simd_signals(raw), parse_checked(raw).signals
        assert simd is not None and checked is not None and _bits(simd) == _bits(checked)
    assert simd.robot_qd[:2, 0].tobytes() == np.array([0.0, -0.0]).tobytes()


@needs_simdjson
def test_simdjson_reads_random_doubles_to_the_same_bits_as_python() -> None:
    """Random bit patterns (every exponent, subnormals too), spelt shortest, with 17 and with
    13 significant digits: simdjson's doubles equal Python's reading of the text, bit for bit."""
    values = np.random.default_rng(5).integers(0, 2**64, 4000, dtype=np.uint64).view(np.float64)
    values = values[np.isfinite(values)]
    for spell in (repr, lambda x: f"{x:.16e}", lambda x: f"{x:.12e}"):
        texts = [spell(float(x)) for x in values]
        assert _simd_doubles(texts) == np.array([float(x) for x in texts]).tobytes()
    edges = ["5e-324", "2.4703282292062328e-324", "2.2250738585072011e-308", "1e-310", "1e-400"]
    edges += ["-1e-400", "1.7976931348623157e308", "9007199254740993.0", "0.1e1", "1E+2"]
    assert _simd_doubles(edges) == np.array([float(x) for x in edges]).tobytes()


@needs_simdjson
def test_simdjson_path_is_safe_from_many_threads() -> None:
    raws = [_dump(_body(200, np.random.default_rng(k))).encode() for k in range(4)]
    expected = [_bits(s) for s in map(simd_signals, raws) if s is not None]
    assert len(expected) == 4
    got: list[list[Any]] = [[] for _ in raws]

    def run(k: int) -> None:
        for _ in range(20):
            signals = simd_signals(raws[k])
            got[k].append(None if signals is None else _bits(signals))

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert got == [[e] * 20 for e in expected]


def test_without_simdjson_every_body_takes_the_typed_decoding(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    raw = _dump(_body(600, np.random.default_rng(12))).encode()
    with_simd = fast_signals(raw)
    monkeypatch.setattr(signals_json, "simdjson", None)
    assert simd_signals(raw) is None
    typed = fast_signals(raw)
    assert typed is not None
    checked = parse_checked(raw).signals
    assert checked is not None and _bits(typed) == _bits(checked)
    if with_simd is not None:
        assert _bits(with_simd) == _bits(typed)
