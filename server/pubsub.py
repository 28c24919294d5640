"""In-process publish/subscribe of session events, from worker threads to WebSocket clients.

`publish` may be called from any thread (the session runner's workers, request handlers in
the thread pool) and never blocks: each subscriber owns an asyncio queue on its own event loop
and gets the event through `loop.call_soon_threadsafe`. A subscriber whose queue is full is
marked overflowed (its WebSocket closes) rather than slowing the publisher down.

Events are published only after the transaction that produced them has committed.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from dataclasses import dataclass, field
from typing import Any


@dataclass(eq=False)
class Subscription:
    """One subscriber to one session's events."""

    session_id: int
    loop: asyncio.AbstractEventLoop
    queue: asyncio.Queue[dict[str, Any]]
    overflowed: bool = field(default=False)

    def _deliver(self, event: dict[str, Any]) -> None:
        if self.overflowed:
            return
        try:
            self.queue.put_nowait(event)
        except asyncio.QueueFull:
            self.overflowed = True
            # Wake the reader so that it notices and closes.
            with contextlib.suppress(asyncio.QueueFull):
                self.queue.put_nowait({"type": "overflow"})

    async def get(self) -> dict[str, Any]:
        return await self.queue.get()


class EventHub:
    """Fan-out of events per session id.

    Args:
        queue_size: events buffered per subscriber.
    """

    def __init__(self, queue_size: int = 1000) -> None:
        self.queue_size = queue_size
        self._subs: dict[int, set[Subscription]] = {}
        self._lock = threading.Lock()

    def subscribe(self, session_id: int) -> Subscription:
        """Subscribe from inside a running event loop."""
        # One slot is kept for the overflow marker.
        sub = Subscription(
            session_id, asyncio.get_running_loop(), asyncio.Queue(maxsize=self.queue_size + 1)
        )
        with self._lock:
            self._subs.setdefault(session_id, set()).add(sub)
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        with self._lock:
            subs = self._subs.get(sub.session_id)
            if subs is not None:
                subs.discard(sub)
                if not subs:
                    del self._subs[sub.session_id]

    def subscriber_count(self, session_id: int) -> int:
        with self._lock:
            return len(self._subs.get(session_id, ()))

    def publish(self, session_id: int, event: dict[str, Any]) -> None:
        """Hand `event` to every subscriber of `session_id`; safe from any thread."""
        with self._lock:
            subs = list(self._subs.get(session_id, ()))
        for sub in subs:
            try:
                sub.loop.call_soon_threadsafe(sub._deliver, event)
            except RuntimeError:  # the subscriber's loop is closed
                self.unsubscribe(sub)
