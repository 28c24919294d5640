"""The participant's questionnaire: link, definition and submission."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel


class QuestionnaireLinkOut(BaseModel):
    """Give `path` to the participant; the token is shown once and stored hashed only."""

    session_id: int
    token: str
    path: str


class QuestionnaireOut(BaseModel):
    """What the page shows: the four parts (experiment.questionnaires), for this session's
    grid. Preference choices carry SI values and human labels."""

    likert: dict[str, Any]
    preferences: list[dict[str, Any]]
    pairwise: list[dict[str, Any]]
    trust: dict[str, Any]


class QuestionnaireResult(BaseModel):
    submitted: bool
    scores: dict[str, Any]
