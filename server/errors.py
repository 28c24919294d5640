"""Error responses: 404/409/422 helpers, and handlers that never leak a stack trace.

Validation errors (422) always carry pydantic's shape, a list of ``{"type", "loc", "msg"}``
where `loc` is the field's path (``["body", "action_space", "betas", 0]``). The science code
raises ValueError whose message starts with the argument's name ("betas[0]: must lie in ..."),
and `invalid_from` turns that name into the path. The submitted value is not echoed back (it may
be a password or megabytes of samples).

Anything unexpected becomes ``500 {"detail": "internal error", "id": <uuid>}`` and the trace
goes to the log under the same id.
"""

from __future__ import annotations

import logging
import re
import uuid
from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

log = logging.getLogger("cohand.server")

_NAME = re.compile(r"^([A-Za-z_][\w]*(?:\[[^\]]*\]|\.[A-Za-z_][\w|]*)*): ")
_PART = re.compile(r"\[([^\]]*)\]|\.?([A-Za-z_][\w|]*)")


def path_of(name: str) -> list[str | int]:
    """An argument name as a path: "betas[0]" -> ["betas", 0];
    "joint_angles['right_elbow']" -> ["joint_angles", "right_elbow"]; "state.counts[3]" ->
    ["state", "counts", 3]."""
    out: list[str | int] = []
    for m in _PART.finditer(name):
        key, word = m.group(1), m.group(2)
        if word is not None:
            out.append(word)
        else:
            key = key.strip("'\"")
            out.append(int(key) if key.lstrip("-").isdigit() else key)
    return out


def validation_detail(loc: Sequence[str | int], msg: str) -> dict[str, Any]:
    return {"type": "value_error", "loc": list(loc), "msg": msg}


def invalid(loc: Sequence[str | int], msg: str) -> HTTPException:
    """A 422 for one field."""
    return HTTPException(status_code=422, detail=[validation_detail(loc, msg)])


def invalid_many(details: list[dict[str, Any]]) -> HTTPException:
    return HTTPException(status_code=422, detail=details)


def invalid_from(exc: ValueError, prefix: Sequence[str | int]) -> HTTPException:
    """A 422 from a ValueError whose message starts with "name: "; the name joins the path."""
    text = str(exc)
    m = _NAME.match(text)
    if m is None:
        return invalid(prefix, text)
    return invalid([*prefix, *path_of(m.group(1))], text[m.end() :] or text)


def not_found(what: str, ident: object) -> HTTPException:
    return HTTPException(status_code=404, detail=f"{what} {ident} not found")


def conflict(message: str) -> HTTPException:
    return HTTPException(status_code=409, detail=message)


def _clean(errors: Sequence[Any]) -> list[dict[str, Any]]:
    out = []
    for e in errors:
        out.append(
            {
                "type": str(e.get("type", "value_error")),
                "loc": list(e.get("loc", ())),
                "msg": e.get("msg", ""),
            }
        )
    return out


async def _validation_handler(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    return JSONResponse(status_code=422, content={"detail": _clean(exc.errors())})


async def _internal_handler(request: Request, exc: Exception) -> JSONResponse:
    ident = uuid.uuid4().hex
    log.error("internal error %s on %s %s", ident, request.method, request.url.path, exc_info=exc)
    return JSONResponse(status_code=500, content={"detail": "internal error", "id": ident})


def install_handlers(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(Exception, _internal_handler)
