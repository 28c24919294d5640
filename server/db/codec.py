"""How raw trial signals are stored in `Trial.signals`: a compact, bit-exact binary layout.

Current layout ("CHSB" version 2), written by `encode_signals`::

    b"CHSB" | 0x02 | zstd( u32-LE header length | header (UTF-8 JSON) | planes | exceptions )

The header names every array field of `TrialSignals` in order (``t``, ``head_pos``,
``head_quat``, ``object_pos``, one ``joint_angles`` entry per joint, ``robot_t``,
``robot_tau``, ``robot_qd``) with its shape and, per column (a 1-D array is one column):
``orders`` (k, the rounds of differences taken), ``scales`` (s, or null) and ``exceptions``
(how many samples are stored whole); it also holds the three scalars (t_R0, t_H0, Δt in s)
and ``extra`` as JSON.

A column of T float64 samples becomes T unsigned 64-bit integers, either

- their IEEE-754 bit patterns (s null), or
- fixed point (s an integer): trunc(x · 2^s) as a two's-complement integer, with s chosen so
  that the column's largest magnitude has 53 significant bits. Samples that are not exactly
  trunc(x · 2^s) · 2^−s (values in lower binades, signed zeros, NaN, ±inf) are exceptions:
  their index and their bit pattern are stored as they are. Series computed at a fixed
  absolute resolution (differences of larger numbers, as a simulator's torques or a
  tracker's positions often are) are exact in fixed point, and unlike bit patterns it is
  linear in the value: a smooth series stays smooth where it crosses zero or a power of two,

whichever has fewer significant bits after differencing. The integers are differenced k times
(wrapping: x[i] − x[i−1] for i ≥ j at round j) and zigzag-mapped ((d << 1) ^ (d >> 63)).
``planes``: all columns' residuals in order, N in all, byte-shuffled as one array (the N
least significant bytes first, ..., the N most significant last; the shuffle filter of Blosc
and HDF5). ``exceptions``: every column's exception indices (u32-LE, each the gap from the
previous one of its column), then their bit patterns, byte-shuffled the same way. Each step is
an integer bijection, so decoding gives back the same bits. zstd (RFC 8878) packs the mostly
zero high planes tightly and decodes several times faster than zlib.

Earlier layouts, still read (told apart by their first bytes; rows are read as they are,
never rewritten, so nothing stored is at risk): "CHSB" version 1 (`server.db.codec_v1`,
zlib, per-column planes, bit patterns only), and zlib-compressed JSON of
`TrialSignals.to_dict()` (a zlib stream starts with 0x78, never with "CHSB").
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np
import pydantic_core
import zstandard
from numpy.typing import NDArray

from experiment.signals import TrialSignals
from server.db import codec_v1
from server.db.signal_transforms import (
    U64,
    assemble,
    fields,
    orders_and_costs,
    to_json_bytes,
    unzigzag,
    zigzag,
)

__all__ = [
    "BINARY_LEVEL",
    "REQUEST_LEVEL",
    "compress_json",
    "decode_signals",
    "decode_signals_dict",
    "encode_request_signals",
    "encode_signals",
    "is_binary",
    "stored_fields",
    "stored_json",
    "to_json_bytes",
]

ZLIB_LEVEL = 1  # the legacy JSON form (exports of recordings still use it)
BINARY_LEVEL = 9  # zstd's; the runner's trials
REQUEST_LEVEL = 3  # on a lab's request path: several times faster, a few % larger
MAGIC = b"CHSB"
VERSION = 2
ORDER_PROBE = 1 << 15  # samples that choose a column's order and form (32 s at 1 kHz)
REQUEST_PROBE = 2048  # on a lab's request path: 2x faster at 1 kHz, about 3 % larger
REQUEST_PROBE_SHARE = 0.25  # ... and at most a quarter of a field's rows (at least MIN_PROBE)
MIN_PROBE = 256
EXCEPTION_BITS = 96  # index and bit pattern, in the cost that chooses fixed point
_MAX_EXACT_POWER = 1023  # 2^s and 2^-s are both doubles for |s| <= 1023
_HEADER = struct.Struct("<I")


def compress_json(json_bytes: bytes) -> bytes:
    """Compress already-serialised JSON (the legacy stored form)."""
    return zlib.compress(json_bytes, ZLIB_LEVEL)


def _shuffle(z: U64) -> bytes:
    return z.astype("<u8", copy=False).view(np.uint8).reshape(-1, 8).T.tobytes()


def _unshuffle(data: memoryview | bytes, n: int) -> U64:
    planes = np.frombuffer(data, dtype=np.uint8, count=8 * n).reshape(8, n)
    out = np.empty(n, dtype="<u8")
    out.view(np.uint8).reshape(n, 8)[:] = planes.T
    return out


def _fixed_point(a: NDArray[np.float64]) -> tuple[NDArray[np.int64], U64, NDArray[np.bool_]]:
    """Per column of a (T, D): the scale s (53 − the binary exponent of its largest finite
    magnitude; 0 for a column with no finite non-zero sample, then never chosen),
    trunc(a · 2^s) as u64, and which samples that gives back exactly.

    Scaling multiplies by 2^s and 2^−s as doubles when both are exact (|s| ≤ 1023), which
    rounds exactly as `ldexp` does (one correctly rounded product; IEEE 754 §5.4.1) at a
    fraction of its cost; columns of tiny values (s > 1023) take `ldexp` itself."""
    finite = np.isfinite(a)
    clean = np.where(finite, a, 0.0)
    peak = np.abs(clean).max(axis=0, initial=0.0)
    scale = np.where(peak > 0, 53 - np.frexp(peak)[1], 0).astype(np.int64)
    with np.errstate(invalid="ignore", over="ignore"):
        if scale.max(initial=0) <= _MAX_EXACT_POWER:
            # |a · 2^s| < 2^53, so the cast truncates toward zero without overflow
            m = (clean * np.ldexp(1.0, scale)).astype(np.int64)
            back = m.astype(np.float64) * np.ldexp(1.0, -scale)
        else:
            m = np.trunc(np.ldexp(clean, scale[None, :])).astype(np.int64)
            back = np.ldexp(m.astype(np.float64), -scale[None, :])
    exact = (back.view(np.uint64) == a.view(np.uint64)) & (peak > 0)[None, :]
    return scale, m.view(np.uint64), exact


def _encode_field(
    a: NDArray[np.float64], probe: int
) -> tuple[list[int], list[int | None], U64, list[NDArray[np.int64]], list[U64]]:
    """A (T, D) array -> per column its order and scale (None: bit patterns), the residuals
    as one (D·T,) array (column after column), and per column its exception indices and bit
    patterns."""
    x = a.view(np.uint64)
    n, width = x.shape
    if n == 0:
        none, no_bits = np.empty(0, dtype=np.int64), np.empty(0, dtype=np.uint64)
        return [0] * width, [None] * width, x.T.reshape(-1), [none] * width, [no_bits] * width
    scale, m, exact = _fixed_point(a)
    # both forms' columns in one pass (each column's orders and costs are its own)
    both, costs = orders_and_costs(np.hstack([x[:probe], m[:probe]]), probe)
    orders, cost, orders_f, cost_f = both[:width], costs[:width], both[width:], costs[width:]
    misses = (~exact[:probe]).sum(axis=0)
    use = exact.any(axis=0) & (cost_f + EXCEPTION_BITS * misses < cost)
    y = np.where(use[None, :], m, x).T.copy()  # (D, T): a row per column
    order = np.where(use, orders_f, orders)
    for k in range(1, int(order.max(initial=0)) + 1):
        rows = np.flatnonzero(order >= k)  # the right side is a copy: rows as if done alone
        y[rows, k:] = y[rows, k:] - y[rows, k - 1 : -1]
    none = np.empty(0, dtype=np.int64)
    idx = [np.flatnonzero(~exact[:, c]) if use[c] else none for c in range(width)]
    return (
        [int(k) for k in order],
        [int(scale[c]) if use[c] else None for c in range(width)],
        zigzag(y.reshape(-1)),
        idx,
        [x[i, c] for c, i in enumerate(idx)],
    )


def encode_signals(
    signals: TrialSignals,
    level: int = BINARY_LEVEL,
    probe: int = ORDER_PROBE,
    probe_share: float = 1.0,
) -> bytes:
    """TrialSignals -> the stored bytes (layout "CHSB" 2, see the module doc). `level` is
    zstd's (1 fastest, 19 smallest); the first min(`probe`, max(`MIN_PROBE`, ⌈`probe_share`
    · rows⌉)) samples of each column choose its order and form. Any choice reads back the
    same."""
    if not 0.0 < probe_share <= 1.0:
        raise ValueError(f"probe_share: expected a share in (0, 1], got {probe_share}")
    named = [(name, np.ascontiguousarray(arr, dtype="<f8")) for name, arr in fields(signals)]
    # Fields of one length are encoded together as one matrix (fewer, larger numpy calls).
    by_length: dict[int, list[int]] = {}
    for i, (_, a) in enumerate(named):
        by_length.setdefault(a.shape[0], []).append(i)
    per_column: dict[int, list[tuple[int, int | None, U64, NDArray[np.int64], U64]]] = {}
    for n, members in by_length.items():
        mats = [named[i][1].reshape(n, -1) for i in members]
        rows_probed = min(probe, max(MIN_PROBE, math.ceil(probe_share * n)))
        orders, scales, z, idx, pat = _encode_field(
            np.ascontiguousarray(np.hstack(mats)), rows_probed
        )
        rows = z.reshape(len(orders), n)
        c = 0
        for i, mat in zip(members, mats, strict=True):
            per_column[i] = [
                (orders[c + j], scales[c + j], rows[c + j], idx[c + j], pat[c + j])
                for j in range(mat.shape[1])
            ]
            c += mat.shape[1]
    entries: list[dict[str, Any]] = []
    residuals: list[U64] = []
    gaps: list[NDArray[np.int64]] = []
    patterns: list[U64] = []
    for i, (name, a) in enumerate(named):
        cols = per_column[i]
        residuals.extend(col[2] for col in cols)
        gaps.extend(np.diff(col[3], prepend=0) for col in cols if col[3].size)
        patterns.extend(col[4] for col in cols)
        entries.append(
            {
                "name": name,
                "shape": list(a.shape),
                "orders": [col[0] for col in cols],
                "scales": [col[1] for col in cols],
                "exceptions": [int(col[3].size) for col in cols],
            }
        )
    header = to_json_bytes(
        {
            "fields": entries,
            "t_robot_start": signals.t_robot_start,
            "t_human_start": signals.t_human_start,
            "duration": signals.duration,
            "extra": dict(signals.extra),
        }
    )
    empty = np.empty(0, dtype=np.uint64)
    body = b"".join(
        [
            _HEADER.pack(len(header)),
            header,
            _shuffle(np.concatenate(residuals) if residuals else empty),
            np.concatenate(gaps).astype("<u4").tobytes() if gaps else b"",
            _shuffle(np.concatenate(patterns) if patterns else empty),
        ]
    )
    return MAGIC + bytes([VERSION]) + zstandard.ZstdCompressor(level=level).compress(body)


def encode_request_signals(signals: TrialSignals) -> bytes:
    """The stored bytes of a trial posted by a lab, made on its request path: zstd level
    `REQUEST_LEVEL`, orders chosen on at most `REQUEST_PROBE` samples and a quarter of each
    field's rows (at 60 Hz a third less time than all 600 rows of a 10 s trial, for a
    stored size within 1 % of theirs on simulated trials)."""
    return encode_signals(signals, REQUEST_LEVEL, REQUEST_PROBE, REQUEST_PROBE_SHARE)


def is_binary(blob: bytes) -> bool:
    """Whether a stored blob is in a binary layout (else legacy compressed JSON)."""
    return blob[:4] == MAGIC


def _decode_field(block: U64, orders: list[int], scales: list[int | None]) -> NDArray[np.float64]:
    """One field's residuals, (D, T) with a row per column (decoded in place) -> (T, D)."""
    block[:] = unzigzag(block)
    for k in range(max(orders, default=0), 0, -1):
        rows = [c for c, order in enumerate(orders) if order >= k]
        if len(rows) == len(orders):
            np.cumsum(block[:, k - 1 :], axis=1, dtype=np.uint64, out=block[:, k - 1 :])
        else:
            for c in rows:
                np.cumsum(block[c, k - 1 :], dtype=np.uint64, out=block[c, k - 1 :])
    out = block.view(np.float64)
    for c, scale in enumerate(scales):
        if scale is not None:
            out[c] = np.ldexp(block[c].view(np.int64), -scale)
    return out.T


def _decode_v2(blob: bytes) -> dict[str, Any]:
    # a (de)compressor object is not safe to share between threads: one per call
    body = memoryview(zstandard.ZstdDecompressor().decompress(blob[5:]))
    (n_header,) = _HEADER.unpack_from(body, 0)
    header = pydantic_core.from_json(bytes(body[4 : 4 + n_header]), allow_inf_nan=True)
    pos = 4 + n_header
    entries = header["fields"]
    widths = [len(e["orders"]) for e in entries]
    rows = [int(e["shape"][0]) for e in entries]
    total = sum(n * d for n, d in zip(rows, widths, strict=True))
    n_exc = sum(int(c) for e in entries for c in e["exceptions"])
    z_all = _unshuffle(body[pos : pos + 8 * total], total)
    pos += 8 * total
    gaps = np.frombuffer(body[pos : pos + 4 * n_exc], dtype="<u4").astype(np.int64)
    pos += 4 * n_exc
    patterns = _unshuffle(body[pos : pos + 8 * n_exc], n_exc)
    arrays: list[tuple[str, NDArray[np.float64]]] = []
    at = ex = 0
    for entry, n, width in zip(entries, rows, widths, strict=True):
        block = z_all[at : at + n * width].reshape(width, n)
        at += n * width
        orders = [int(k) for k in entry["orders"]]
        scales = [None if s is None else int(s) for s in entry["scales"]]
        field = _decode_field(block, orders, scales)
        for c, count in enumerate(int(k) for k in entry["exceptions"]):
            if count:
                idx = np.cumsum(gaps[ex : ex + count])
                field[:, c].view(np.uint64)[idx] = patterns[ex : ex + count]
                ex += count
        shape = tuple(int(s) for s in entry["shape"])
        arr = field[:, 0].copy() if len(shape) == 1 else np.ascontiguousarray(field)
        arrays.append((entry["name"], arr.reshape(shape)))
    return assemble(arrays, header)


def _decode_binary(blob: bytes) -> dict[str, Any]:
    """A binary layout -> {field: numpy array, scalars..., "extra": ...}."""
    version = blob[4] if len(blob) > 4 else None
    if version == VERSION:
        return _decode_v2(blob)
    if version == codec_v1.VERSION:
        return codec_v1.decode_v1(blob)
    raise ValueError("signals: unknown stored format version")


def stored_fields(blob: bytes) -> list[tuple[str, tuple[int, ...]]] | None:
    """The array fields of a binary blob as (name, shape), in stored order (``t``,
    ``head_pos``, ..., ``joint_angles.<joint>``, ..., ``robot_qd``), read from its header
    alone: only the first bytes are decompressed and no sample is decoded. None for the
    legacy JSON layout, which has no header (decode it to see its fields).

    Raises:
        ValueError: a binary blob of an unknown version, or one whose header is cut short.
    """
    if not is_binary(blob):
        return None
    version = blob[4] if len(blob) > 4 else None
    if version == VERSION:
        reader = zstandard.ZstdDecompressor().stream_reader(blob[5:])
        head = _read_header(reader.read)
    elif version == codec_v1.VERSION:
        inflate = zlib.decompressobj()
        data = blob[5:]

        def read(n: int) -> bytes:
            nonlocal data
            out = inflate.decompress(data, n)
            data = inflate.unconsumed_tail
            return out

        head = _read_header(read)
    else:
        raise ValueError("signals: unknown stored format version")
    return [(str(e["name"]), tuple(int(k) for k in e["shape"])) for e in head["fields"]]


def _read_header(read: Callable[[int], bytes]) -> dict[str, Any]:
    """The JSON header at the start of a binary layout's decompressed body; `read(n)` returns
    up to n more decompressed bytes (fewer only at the end)."""

    def exactly(n: int) -> bytes:
        parts: list[bytes] = []
        while n > 0:
            chunk = read(n)
            if not chunk:
                raise ValueError("signals: stored header is cut short")
            parts.append(chunk)
            n -= len(chunk)
        return b"".join(parts)

    (n_header,) = _HEADER.unpack(exactly(_HEADER.size))
    header = pydantic_core.from_json(exactly(n_header), allow_inf_nan=True)
    if not isinstance(header, dict) or not isinstance(header.get("fields"), list):
        raise ValueError("signals: stored header has no field list")
    return header


def decode_signals(blob: bytes) -> TrialSignals:
    """Stored bytes (any layout) -> TrialSignals (validated again by its constructor)."""
    if is_binary(blob):
        return TrialSignals.from_dict(_decode_binary(blob))
    return TrialSignals.from_dict(_decode_json(blob))


def _decode_json(blob: bytes) -> dict[str, Any]:
    data = pydantic_core.from_json(zlib.decompress(blob))
    if not isinstance(data, dict):
        raise ValueError("signals: stored value is not an object")
    return data


def decode_signals_dict(blob: bytes) -> dict[str, Any]:
    """Stored bytes (any layout) -> the `TrialSignals.to_dict()` form (plain JSON data)."""
    if not is_binary(blob):
        return _decode_json(blob)
    data = _decode_binary(blob)
    return {
        key: (
            {k: q.tolist() for k, q in value.items()}
            if key == "joint_angles"
            else value.tolist()
            if isinstance(value, np.ndarray)
            else value
        )
        for key, value in data.items()
    }


def stored_json(blob: bytes) -> bytes:
    """A stored blob as JSON text (the `TrialSignals.to_dict()` form)."""
    if not is_binary(blob):
        return zlib.decompress(blob)
    return to_json_bytes(decode_signals_dict(blob))
