"""Shapes shared by several resources."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from experiment.actions import Action

MAX_ID = 2**31 - 1
"""Ids are 1 ≤ id ≤ 2³¹ − 1: a 32-bit signed INTEGER on PostgreSQL (SQLite's holds more)."""

Id = Annotated[int, Field(ge=1, le=MAX_ID, strict=True)]


NUL = "\x00"

# The fields of a raw-signals trial body (`server.schemas.external.SignalsBody`), for the
# decoders that read it without the model (`signals_json`, `msgpack_series`).
SERIES_1D = frozenset({"t", "robot_t"})  # (T,), at least 2 samples
SERIES_2D = frozenset({"head_pos", "head_quat", "object_pos", "robot_tau", "robot_qd"})  # (T, D)
SIGNAL_TIMES = frozenset({"t_robot_start", "t_human_start", "duration"})  # s
SIGNAL_FIELDS = SERIES_1D | SERIES_2D | SIGNAL_TIMES | {"joint_angles"}


def find_nul(value: Any, path: tuple[str | int, ...] = ()) -> tuple[str | int, ...] | None:
    """The path of the first text (a string, or an object's key) in a JSON value holding a
    NUL character, else None. PostgreSQL cannot store NUL in text, so none is accepted."""
    if isinstance(value, str):
        return path if NUL in value else None
    if isinstance(value, dict):
        for k, v in value.items():
            if isinstance(k, str) and NUL in k:
                return (*path, k)
            found = find_nul(v, (*path, k))
            if found is not None:
                return found
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            found = find_nul(v, (*path, i))
            if found is not None:
                return found
    return None


class StrictModel(BaseModel):
    """Request bodies: unknown fields and NaN/inf are refused, numbers must be JSON numbers
    (no strings, no booleans) and integers whole, and no text may hold a NUL character (422
    with the field's path)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)

    @model_validator(mode="before")
    @classmethod
    def _no_nul(cls, data: Any) -> Any:
        found = find_nul(data)
        if found is not None:
            raise PydanticCustomError(
                "string_nul",
                "text must not contain NUL (\\u0000) characters",
                {"path": list(found)},
            )
        return data


class ActionOut(BaseModel):
    """One arm: β (rad; `beta_deg` for people), d (m), Δt (s)."""

    index: int
    beta: float
    beta_deg: float
    distance: float
    duration: float

    @classmethod
    def of(cls, action: Action) -> ActionOut:
        return cls(
            index=action.index,
            beta=action.beta,
            beta_deg=math.degrees(action.beta),
            distance=action.distance,
            duration=action.duration,
        )


def inline_schema(model: type[BaseModel]) -> dict[str, Any]:
    """A model's JSON schema with its (non-recursive) `$defs` written in place, for an
    OpenAPI `requestBody` given by hand."""
    schema = model.model_json_schema()
    defs = schema.pop("$defs", {})

    def resolve(node: Any) -> Any:
        if isinstance(node, dict):
            ref = node.get("$ref")
            if isinstance(ref, str) and ref.startswith("#/$defs/"):
                return resolve(defs[ref[len("#/$defs/") :]])
            return {k: resolve(v) for k, v in node.items()}
        if isinstance(node, list):
            return [resolve(v) for v in node]
        return node

    out = resolve(schema)
    assert isinstance(out, dict)
    return out
