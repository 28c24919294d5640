"""How raw trial signals are stored: zlib-compressed JSON of the `TrialSignals.to_dict()` form.

JSON keeps every float exactly (the shortest text that reads back to the same double), so
decoding gives back bit-identical values. Encoding uses pydantic-core's JSON writer and zlib
level 1: a trial is stored on the request path of external labs, and on this kind of machine
that is several times faster than `json` + a higher level for about the same size.

For an external lab's trial the stored JSON is the body it posted, byte for byte (the raw
signals as measured; their SHA-256 recognises a re-post).
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
import pydantic_core

from experiment.signals import TrialSignals

ZLIB_LEVEL = 1


def _fallback(value: Any) -> Any:
    """numpy scalars and arrays in `TrialSignals.extra` become plain JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"extra: {type(value).__name__} is not JSON-serialisable")


def to_json_bytes(data: Any) -> bytes:
    """Compact JSON. Non-finite floats (possible only in `extra`) are written as the NaN and
    Infinity constants, which `decode_signals_dict` reads back, rather than dropped."""
    return pydantic_core.to_json(data, fallback=_fallback, inf_nan_mode="constants")


def compress_json(json_bytes: bytes) -> bytes:
    """Compress already-serialised JSON for `Trial.signals`."""
    return zlib.compress(json_bytes, ZLIB_LEVEL)


def encode_signals(signals: TrialSignals) -> bytes:
    """TrialSignals -> compressed bytes for `Trial.signals`."""
    return compress_json(to_json_bytes(signals.to_dict()))


def decode_signals_dict(blob: bytes) -> dict[str, Any]:
    """Compressed bytes -> the `TrialSignals.to_dict()` form (plain JSON data)."""
    data = pydantic_core.from_json(zlib.decompress(blob))
    if not isinstance(data, dict):
        raise ValueError("signals: stored value is not an object")
    return data


def decode_signals(blob: bytes) -> TrialSignals:
    """Compressed bytes -> TrialSignals (validated again by its constructor)."""
    return TrialSignals.from_dict(decode_signals_dict(blob))
