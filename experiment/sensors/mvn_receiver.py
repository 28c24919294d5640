"""An asyncio UDP receiver for the Xsens MVN network stream (default port 9763).

`MvnReceiver` binds a datagram endpoint and hands every datagram, stamped with the host clock
(time.monotonic by default, injectable), to an `MvnDecoder`. Decoding never raises, and the
protocol guards the call once more, so a bad datagram never stops the receiver. Socket errors
(e.g. ICMP port unreachable on some systems) are counted in `socket_errors` and logged.

Use from a running event loop::

    receiver = MvnReceiver(MvnDecoder(mapping), host="0.0.0.0", port=9763)
    await receiver.start()
    ...  # receiver.decoder.buffers fill up; receiver.drops counts what was dropped
    await receiver.stop()
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable

from experiment.sensors.buffers import MotionBuffers
from experiment.sensors.mvn_decoder import MvnDecoder
from experiment.sensors.mvn_protocol import DEFAULT_PORT, DropCounts
from experiment.sensors.ratelimit import RateLimitedLog

LOG = logging.getLogger("cohand.sensors.mvn")


class _MvnProtocol(asyncio.DatagramProtocol):
    def __init__(self, receiver: MvnReceiver) -> None:
        self._receiver = receiver

    def datagram_received(self, data: bytes, addr: tuple[str | int, ...]) -> None:
        r = self._receiver
        try:
            r.decoder.feed(data, r.clock())
            r.datagrams += 1
        except Exception as err:  # the decoder never raises; a faulty clock might
            r.socket_errors += 1
            r._log.warn("receive", f"datagram from {addr!r} not handled: {err!r}", time.monotonic())

    def error_received(self, exc: Exception) -> None:
        r = self._receiver
        r.socket_errors += 1
        r._log.warn("socket", f"socket error: {exc!r}", time.monotonic())


class MvnReceiver:
    """Receives MVN datagrams on host:port into a decoder.

    Args:
        decoder: the decoder fed; a default `MvnDecoder()` when None.
        host: address to bind ("0.0.0.0": every interface; tests use "127.0.0.1").
        port: UDP port (0 lets the system choose; `address` then tells which).
        clock: host clock stamped on each datagram, s.
    """

    def __init__(
        self,
        decoder: MvnDecoder | None = None,
        *,
        host: str = "0.0.0.0",
        port: int = DEFAULT_PORT,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not isinstance(host, str) or not host:
            raise ValueError("host: expected an address")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"port: must be an integer in [0, 65535], got {port!r}")
        if not callable(clock):
            raise ValueError("clock: expected a callable returning seconds")
        self.decoder = MvnDecoder() if decoder is None else decoder
        self.host = host
        self.port = port
        self.clock = clock
        self.datagrams = 0
        self.socket_errors = 0
        self._transport: asyncio.DatagramTransport | None = None
        self._log = RateLimitedLog(LOG)

    @property
    def running(self) -> bool:
        """True between `start` and `stop`."""
        return self._transport is not None

    @property
    def address(self) -> tuple[str, int] | None:
        """The bound (host, port), or None when not running."""
        if self._transport is None:
            return None
        name = self._transport.get_extra_info("sockname")
        return str(name[0]), int(name[1])

    @property
    def buffers(self) -> MotionBuffers:
        """The decoder's pose and joint buffers."""
        return self.decoder.buffers

    @property
    def drops(self) -> DropCounts:
        """The decoder's drop counts."""
        return self.decoder.drops

    async def start(self) -> tuple[str, int]:
        """Bind and start receiving; returns the bound address. Raises OSError if it cannot bind."""
        if self._transport is not None:
            raise RuntimeError("receiver: already started")
        loop = asyncio.get_running_loop()
        transport, _ = await loop.create_datagram_endpoint(
            lambda: _MvnProtocol(self), local_addr=(self.host, self.port)
        )
        self._transport = transport
        name = transport.get_extra_info("sockname")
        address = (str(name[0]), int(name[1]))
        LOG.info("MVN receiver listening on %s:%d", *address)
        return address

    async def stop(self) -> None:
        """Stop receiving and release the port (no-op when not running)."""
        if self._transport is None:
            return
        self._transport.close()
        self._transport = None
        await asyncio.sleep(0)

    async def __aenter__(self) -> MvnReceiver:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()
