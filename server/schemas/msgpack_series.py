"""Float64 series read straight out of MessagePack bytes, for the common trial body.

MessagePack encoders (msgspec, the `msgpack` package) write a Python float in the float 64
format: the tag byte 0xcb, then the IEEE-754 double in big-endian byte order, 9 bytes in all.
So an array of T floats is an array header and 9·T bytes, and an array of T rows of D ≤ 15
floats an array header and T·(1 + 9·D) bytes, each row the fixarray byte 0x90 + D followed by
its numbers (https://github.com/msgpack/msgpack/blob/master/spec.md). `read_body(raw)` reads
a raw-signals body made only of such series and of scalar numbers through numpy views of
those bytes, every tag and row byte checked, with no Python object per number; the doubles
are the ones the bytes hold, bit for bit.

Any other spelling (an integer or float 32 in a series, rows longer than 15, ``extra``, a
missing, unknown or repeated key, a joint name holding NUL, trailing bytes) gives None, and
the typed decoder of `server.schemas.signals_msgpack` reads the body instead.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np
from numpy.typing import NDArray

from server.schemas.common import NUL, SERIES_1D, SERIES_2D, SIGNAL_FIELDS, SIGNAL_TIMES

_FLOAT64 = 0xCB


class _NotPlainError(Exception):
    """The body is not spelt the plain way `read_body` reads."""


class _Reader:
    """A cursor over MessagePack bytes (big-endian lengths, as the format has them)."""

    def __init__(self, raw: bytes) -> None:
        self.raw = raw
        self.octets = np.frombuffer(raw, dtype=np.uint8)
        self.pos = 0

    def _take(self, n: int) -> int:
        start = self.pos
        if start + n > len(self.raw):
            raise _NotPlainError
        self.pos = start + n
        return start

    def _byte(self) -> int:
        return self.raw[self._take(1)]

    def _uint(self, n: int) -> int:
        start = self._take(n)
        return int.from_bytes(self.raw[start : start + n], "big")

    def map_len(self) -> int:
        b = self._byte()
        if 0x80 <= b <= 0x8F:
            return b - 0x80
        if b in (0xDE, 0xDF):  # map 16, map 32
            return self._uint(2 if b == 0xDE else 4)
        raise _NotPlainError

    def _array_len(self) -> int:
        b = self._byte()
        if 0x90 <= b <= 0x9F:
            return b - 0x90
        if b in (0xDC, 0xDD):  # array 16, array 32
            return self._uint(2 if b == 0xDC else 4)
        raise _NotPlainError

    def text(self) -> str:
        b = self._byte()
        if 0xA0 <= b <= 0xBF:
            n = b - 0xA0
        elif b in (0xD9, 0xDA, 0xDB):  # str 8, 16, 32
            n = self._uint(1 << (b - 0xD9))
        else:
            raise _NotPlainError
        start = self._take(n)
        try:
            return self.raw[start : start + n].decode("utf-8")
        except UnicodeDecodeError:
            raise _NotPlainError from None

    def number(self) -> int | float:
        b = self._byte()
        if b <= 0x7F:  # positive fixint
            return b
        if b >= 0xE0:  # negative fixint
            return b - 0x100
        if b == _FLOAT64:
            return struct.unpack_from(">d", self.raw, self._take(8))[0]
        if 0xCC <= b <= 0xCF:  # uint 8, 16, 32, 64
            return self._uint(1 << (b - 0xCC))
        if 0xD0 <= b <= 0xD3:  # int 8, 16, 32, 64
            n = 1 << (b - 0xD0)
            start = self._take(n)
            return int.from_bytes(self.raw[start : start + n], "big", signed=True)
        raise _NotPlainError

    def series(self) -> NDArray[np.float64]:
        """An array of float 64s, (T,), or of T equally long rows of them, (T, D)."""
        n = self._array_len()
        if n == 0 or self.pos >= len(self.raw):
            raise _NotPlainError
        first = self.raw[self.pos]
        if first == _FLOAT64:
            start = self._take(9 * n)
            cells = self.octets[start : start + 9 * n].reshape(n, 9)
            if not (cells[:, 0] == _FLOAT64).all():
                raise _NotPlainError
            return cells[:, 1:].copy().view(">f8").reshape(n).astype(np.float64)
        if not 0x91 <= first <= 0x9F:
            raise _NotPlainError
        width = first - 0x90
        stride = 1 + 9 * width
        start = self._take(stride * n)
        rows = self.octets[start : start + stride * n].reshape(n, stride)
        cells = rows[:, 1:].reshape(n, width, 9)
        if not ((rows[:, 0] == first).all() and (cells[:, :, 0] == _FLOAT64).all()):
            raise _NotPlainError
        return cells[:, :, 1:].copy().view(">f8").reshape(n, width).astype(np.float64)


def _joints(reader: _Reader) -> dict[str, NDArray[np.float64]]:
    joints: dict[str, NDArray[np.float64]] = {}
    for _ in range(reader.map_len()):
        name = reader.text()
        if name in joints or NUL in name:
            raise _NotPlainError
        joints[name] = reader.series()
    if not joints:
        raise _NotPlainError
    return joints


def read_body(raw: bytes) -> dict[str, Any] | None:
    """The `TrialSignals.from_dict` form of a plainly spelt raw-signals body (float64 arrays,
    scalars as their numbers), else None (see the module doc). Nothing is checked beyond
    the spelling: the caller checks the signals."""
    reader = _Reader(raw)
    data: dict[str, Any] = {}
    try:
        for _ in range(reader.map_len()):
            key = reader.text()
            if key in data:
                raise _NotPlainError
            if key in SERIES_1D:
                value: Any = reader.series()
                if value.ndim != 1 or value.shape[0] < 2:
                    raise _NotPlainError
            elif key in SERIES_2D:
                value = reader.series()
                if value.ndim != 2:
                    raise _NotPlainError
            elif key in SIGNAL_TIMES:
                value = reader.number()
            elif key == "joint_angles":
                value = _joints(reader)
            else:
                raise _NotPlainError
            data[key] = value
    except _NotPlainError:
        return None
    if reader.pos != len(raw) or data.keys() != SIGNAL_FIELDS:
        return None
    return data
