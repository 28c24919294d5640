"""Raw trial signals straight from the posted JSON bytes into float64 arrays: the fast path
of `POST /api/sessions/{id}/trials/{n}` for a body that is plainly well formed.

`fast_signals(raw)` gives the checked `TrialSignals`, or None when it is not sure; then the
route takes its checked path (`server.routes.external`), which parses the body again and
names what is wrong. It accepts exactly the bodies that path accepts, with the same numbers.
It reads a body one of two ways.

A body without ``extra`` (a rig's usual trial) is parsed by simdjson (`simd_signals`), whose
parser checks the whole text and reads every number to the nearest double, as msgspec and
the checked path do; each series is then copied out as one buffer of doubles, without a
Python float per number: a 10 s, 60 Hz body (330 KB) is read and checked in about 1.5 ms,
against about 3 ms by the typed decoding below (which a body with ``extra`` then takes, after
the 0.45 ms simdjson spent finding it there). It is accepted only if:

- the body is an object (with no byte-order mark before it, which simdjson would skip and
  the checked path refuses) with exactly the eleven fields of `SignalsBody`, each once, the
  three times numbers (a boolean is no number here) and ``joint_angles`` an object of
  plain names (see below), each once;
- each series is an array of numbers (T,) or of equally long arrays of numbers (T, D);
  simdjson copies nested arrays out flattened, so the body's ``[`` characters are counted:
  once every key is a known or plain name and no value is a string, each ``[`` in the text
  opens an array, and there must be exactly one per series and one per row, so that no
  series hides an array inside a row (``[[1, []], [[2], 3]]`` has rows of two and four
  numbers, but seven ``[``);
- the arrays then pass `TrialSignals` and the physical bounds (`checked_signals`).

Any other body (one with ``extra``, a big integer, anything simdjson refuses), and every body
where pysimdjson is not installed (it is a dependency only where it has a wheel), is decoded
as follows, and only then, if need be, by the checked path:

- msgspec decodes the body against the fields of `SignalsBody` (no others), strictly: every
  number in a series must be a JSON number (a string, boolean or null is a decode error, as
  is a number beyond the float range), and integers become the nearest double, as numpy
  rounds them on the checked path; ``extra`` is kept as its JSON text and parsed by
  pydantic-core, as the checked path parses it;
- a body with the text ``true``, ``false`` or ``\\u0000`` anywhere goes to the checked path,
  which looks at such bodies with the strict schema first. Once the typed decoding has
  succeeded that text can only lie in ``extra`` (scanned) or in a joint's name: a name of
  plain characters (letters, digits, ``_ . -``) without ``true`` or ``false`` in it cannot
  be spelt with them in JSON (an escape in it would decode to another character), so only
  other names send the body to the checked path, and the whole body is never scanned;
- each series becomes one float64 array: a list of numbers (T,), or of equally long lists
  of numbers (T, D) (anything else, e.g. ragged rows, goes to the checked path);
- the arrays are then checked by `TrialSignals` itself (shapes, finite values, increasing
  times) and against the physical bounds (`server.schemas.bounds`), exactly as on the
  checked path; a refusal there goes to the checked path for its message.

Typed decoding checks each value while it is read, so a 60 Hz body (about 18,000 numbers)
is parsed, checked and converted in about half the time of a generic parse followed by
numpy's conversion of nested lists, and with fewer short-lived objects for the collector.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from itertools import chain
from typing import Annotated, Any, cast

import msgspec
import numpy as np
import pydantic_core
from numpy.typing import NDArray

try:
    import simdjson
except ImportError:  # pragma: no cover - installed wherever it has a wheel (pyproject.toml)
    simdjson = None

from experiment.signals import TrialSignals
from server.schemas.bounds import MAX_QUAT, check_trial_signals
from server.schemas.common import SERIES_1D, SERIES_2D, SIGNAL_FIELDS, SIGNAL_TIMES

# The checked path validates a body carrying these with the strict schema first.
_TO_CHECKED_PATH = (b"true", b"false", b"\\u0000")
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_.\-]*")
_NO_EXTRA: Any = object()  # the body has no ``extra``


def _plain(name: str) -> bool:
    """A joint name whose JSON text cannot hold ``true``, ``false`` or ``\\u0000``."""
    return _PLAIN_NAME.fullmatch(name) is not None and "true" not in name and "false" not in name


class SignalsStruct(msgspec.Struct, forbid_unknown_fields=True):
    """The fields of `server.schemas.external.SignalsBody`, typed for msgspec (one definition
    for the JSON decoder here and the MessagePack one of `server.schemas.signals_msgpack`)."""

    t: Annotated[list[float], msgspec.Meta(min_length=2)]  # as SignalsBody.t
    head_pos: list[list[float]]
    head_quat: list[list[float]]
    object_pos: list[list[float]]
    joint_angles: Annotated[dict[str, list[float | list[float]]], msgspec.Meta(min_length=1)]
    robot_t: Annotated[list[float], msgspec.Meta(min_length=2)]  # as SignalsBody.robot_t
    robot_tau: list[list[float]]
    robot_qd: list[list[float]]
    t_robot_start: int | float
    t_human_start: int | float
    duration: int | float
    extra: msgspec.Raw | msgspec.UnsetType = msgspec.UNSET


_DECODER = msgspec.json.Decoder(SignalsStruct)


def _rows(values: list[list[float]]) -> NDArray[np.float64] | None:
    """Equally long, non-empty lists of floats -> (T, D); else None."""
    widths = set(map(len, values))
    if len(widths) != 1:
        return None
    (width,) = widths
    if width == 0:
        return None
    flat = np.fromiter(chain.from_iterable(values), np.float64, len(values) * width)
    return flat.reshape(len(values), width)


def _series(values: list[Any]) -> NDArray[np.float64] | None:
    """A list of floats -> (T,); of equally long lists of floats -> (T, D); else None."""
    if not values:
        return None
    kinds = set(map(type, values))
    if kinds == {float}:
        return np.fromiter(values, np.float64, len(values))
    return _rows(values) if kinds == {list} else None


# What simdjson raises for text it refuses or a value of another type than asked for.
_SIMD_ERRORS = (ValueError, TypeError, RuntimeError, KeyError, IndexError)
_OPEN_BRACKET = ord("[")
_BOM = b"\xef\xbb\xbf"


def _simd_array(value: Any) -> tuple[NDArray[np.float64], int] | None:
    """A simdjson array of numbers -> ((T,), 1) or of equally long arrays of numbers ->
    ((T, D), T + 1), the second item being the arrays it is made of; else None. The numbers
    come out flattened however deep they lie, so the caller counts the arrays (module doc)."""
    assert simdjson is not None  # called by simd_signals only
    if not isinstance(value, simdjson.Array):
        return None
    n = len(value)
    if n == 0:
        return None
    flat = np.frombuffer(value.as_buffer(of_type="d"), np.float64)
    if not isinstance(value[0], simdjson.Array):
        return (flat, 1) if flat.size == n else None
    # the stubs type an Array as no Iterable; len() of a number raises TypeError
    widths = set(map(len, cast("Iterable[Any]", value)))
    if len(widths) != 1:
        return None
    (width,) = widths
    if width == 0 or flat.size != n * width:
        return None
    return flat.reshape(n, width), n + 1


def simd_signals(raw: bytes) -> TrialSignals | None:
    """The checked signals of a plainly well-formed body without ``extra``, read by simdjson;
    else None (see the module doc), and None without simdjson."""
    # a byte-order mark: simdjson skips it, the checked path refuses it (RFC 8259 §8.1)
    if simdjson is None or raw.startswith(_BOM):
        return None
    try:
        doc = simdjson.Parser().parse(raw)  # a parser per call: thread-safe, as cheap
        if not isinstance(doc, simdjson.Object) or len(doc) != len(SIGNAL_FIELDS):
            return None
        if set(doc.keys()) != SIGNAL_FIELDS:  # with the length: each field once, no other
            return None
        data: dict[str, Any] = {}
        for name in SIGNAL_TIMES:
            value = doc[name]
            if type(value) is not float and type(value) is not int:
                return None
            data[name] = value
        arrays = 0  # the arrays the body's series are made of
        for name in SERIES_1D | SERIES_2D:
            read = _simd_array(doc[name])
            if read is None or read[0].ndim != (1 if name in SERIES_1D else 2):
                return None
            if name in SERIES_1D and read[0].size < 2:
                return None
            data[name], arrays = read[0], arrays + read[1]
        joint_values = doc["joint_angles"]
        if not isinstance(joint_values, simdjson.Object) or len(joint_values) == 0:
            return None
        names = list(joint_values.keys())
        if len(set(names)) != len(names) or not all(map(_plain, names)):
            return None
        joints: dict[str, NDArray[np.float64]] = {}
        for joint in names:
            read = _simd_array(joint_values[joint])
            if read is None:
                return None
            joints[joint], arrays = read[0], arrays + read[1]
    except _SIMD_ERRORS:
        return None
    # an array inside a row (module doc); numpy counts 4-6x faster than bytes.count
    if np.count_nonzero(np.frombuffer(raw, np.uint8) == _OPEN_BRACKET) != arrays:
        return None
    data["joint_angles"] = joints
    return checked_signals(data)


def fast_signals(raw: bytes) -> TrialSignals | None:
    """The checked signals of a plainly well-formed body, else None (see the module doc)."""
    signals = simd_signals(raw)
    if signals is not None:
        return signals
    try:
        body = _DECODER.decode(raw)
    except msgspec.MsgspecError:
        return None
    extra = None if isinstance(body.extra, msgspec.UnsetType) else bytes(body.extra)
    if extra is not None and any(marker in extra for marker in _TO_CHECKED_PATH):
        return None
    if not all(map(_plain, body.joint_angles)):
        return None
    if extra is None:
        return struct_signals(body)
    try:
        value = pydantic_core.from_json(extra, allow_inf_nan=False)
    except ValueError:
        return None
    return struct_signals(body, value)


def struct_signals(body: SignalsStruct, extra: Any = _NO_EXTRA) -> TrialSignals | None:
    """The checked `TrialSignals` of a decoded body (its ``extra`` given as its value), else
    None: each series becomes one float64 array, then `TrialSignals` and the physical
    bounds check them, as on the checked path."""
    data: dict[str, Any] = {
        "t_robot_start": body.t_robot_start,
        "t_human_start": body.t_human_start,
        "duration": body.duration,
    }
    # list[float] fields hold floats only (the decoder saw to it): no per-element look
    for name in SERIES_1D:
        values = getattr(body, name)
        if not values:
            return None
        data[name] = np.fromiter(values, np.float64, len(values))
    for name in SERIES_2D:
        rows = _rows(getattr(body, name))
        if rows is None:
            return None
        data[name] = rows
    joints: dict[str, NDArray[np.float64]] = {}
    for joint, values in body.joint_angles.items():
        series = _series(values)
        if series is None:
            return None
        joints[joint] = series
    data["joint_angles"] = joints
    if extra is not _NO_EXTRA:
        data["extra"] = extra
    return checked_signals(data)


def checked_signals(data: dict[str, Any]) -> TrialSignals | None:
    """`TrialSignals` of the `from_dict` form with float64 arrays, checked as on the checked
    path (shapes, finite values, increasing times, the physical bounds), else None."""
    # TrialSignals normalises quaternions, so their bound is checked on the posted values
    if np.abs(data["head_quat"]).max() > MAX_QUAT:
        return None
    try:
        signals = TrialSignals.from_dict(data)
        check_trial_signals(signals)
    except (ValueError, TypeError):
        return None
    return signals
