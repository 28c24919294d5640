"""cohand's science core: the coefficiency model, bandit policies, protocol and analysis.

Nothing in this package imports web, database or threading code; `server/` builds on it.
Units are SI and angles radians throughout; quaternions are (w, x, y, z).
"""

__all__: list[str] = []
