"""Passwords (argon2id via argon2-cffi) and random tokens stored only as their SHA-256.

Tokens are `secrets.token_urlsafe(32)`: 32 random bytes, 256 bits, above the 128 bits the
questionnaire links need. A database leak gives hashes of tokens, which cannot log anyone in.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError, VerifyMismatchError

TOKEN_BYTES = 32
MIN_PASSWORD_LENGTH = 10
MAX_PASSWORD_LENGTH = 1024


def new_token() -> str:
    """A fresh random token (URL-safe text, 256 bits of entropy)."""
    return secrets.token_urlsafe(TOKEN_BYTES)


def hash_token(token: str) -> str:
    """SHA-256 hex of a token: what the database stores and looks up."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def same_digest(a: str, b: str) -> bool:
    """Constant-time comparison of two hex digests."""
    return hmac.compare_digest(a.encode("ascii"), b.encode("ascii"))


def check_password_policy(password: str) -> str:
    """A new password: 10 to 1024 characters, not blank. Raises ValueError("password: ...")."""
    if not isinstance(password, str):
        raise ValueError("password: expected text")
    if len(password) < MIN_PASSWORD_LENGTH:
        raise ValueError(f"password: must have at least {MIN_PASSWORD_LENGTH} characters")
    if len(password) > MAX_PASSWORD_LENGTH:
        raise ValueError(f"password: must have at most {MAX_PASSWORD_LENGTH} characters")
    if not password.strip():
        raise ValueError("password: must not be blank")
    return password


class Passwords:
    """argon2id hashing with configurable cost; verifies in about the same time for unknown users.

    Args:
        time_cost, memory_kib, parallelism: argon2 parameters (argon2-cffi's defaults are
            RFC 9106's low-memory profile: 3, 65536 KiB, 4).
    """

    def __init__(self, time_cost: int = 3, memory_kib: int = 65536, parallelism: int = 4) -> None:
        self._hasher = PasswordHasher(
            time_cost=time_cost, memory_cost=memory_kib, parallelism=parallelism
        )
        # Verified against when the username is unknown, so that timing does not tell.
        self._dummy = self._hasher.hash(secrets.token_urlsafe(16))

    def hash(self, password: str) -> str:
        return self._hasher.hash(check_password_policy(password))

    def verify(self, password_hash: str | None, password: str) -> bool:
        """True if `password` matches; `password_hash=None` burns the same time and fails."""
        if len(password) > MAX_PASSWORD_LENGTH:
            return False
        try:
            if password_hash is None:
                self._hasher.verify(self._dummy, password)
                return False
            return self._hasher.verify(password_hash, password)
        except (VerifyMismatchError, VerificationError, InvalidHashError):
            return False

    def needs_rehash(self, password_hash: str) -> bool:
        return self._hasher.check_needs_rehash(password_hash)
