"""Login and the current experimenter."""

from __future__ import annotations

from datetime import datetime

from pydantic import BaseModel, Field

from server.schemas.common import StrictModel


class LoginIn(StrictModel):
    username: str = Field(min_length=1, max_length=64)
    password: str = Field(min_length=1, max_length=1024)


class LoginOut(BaseModel):
    """The token is also set as an HttpOnly, SameSite=Strict cookie; send it back either way
    (cookie, or ``Authorization: Bearer <token>``)."""

    token: str
    username: str
    expires_at: datetime


class MeOut(BaseModel):
    id: int
    username: str
