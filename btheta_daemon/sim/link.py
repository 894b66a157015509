"""The robot's serial transmitter: a FIFO drained at the baud rate, one 15 ms tick at a time.

The OI leaves it to the host not to request more than the link can carry in a 15 ms slot
(spec p. 22: 172 bytes at 115200 baud); more "will eventually become corrupted". We model
why: the firmware queues every frame in a transmit buffer that the UART drains at baud/10
bytes per second; a frame longer than the slot makes the backlog grow every tick until the
buffer is full, and from then on the bytes that do not fit are lost, so frames arrive
truncated and the host's checksums fail.
"""

from __future__ import annotations

from collections.abc import Callable

# 8 data bits + start + stop bit per byte, 8N1 (spec p. 4, p. 22).
BITS_PER_BYTE = 10
# The firmware's transmit buffer size is not documented; 256 bytes is a typical UART ring
# buffer on this class of microcontroller, and exceeds the largest frame that fits in a slot.
TX_BUFFER_BYTES = 256
# Baud codes of the Baud command (129), spec p. 35.
BAUD_CODES = (300, 600, 1200, 2400, 4800, 9600, 14400, 19200, 28800, 38400, 57600, 115200)


def bytes_per_slot(baud: int, dt: float) -> float:
    """How many bytes the link carries in dt seconds (172.8 at 115200 baud in 15 ms)."""
    return baud / BITS_PER_BYTE * dt


class UartTx:
    """A transmit FIFO that puts at most baud/10 * dt bytes per tick on the wire."""

    def __init__(self, baud: int, dt: float, on_wire: Callable[[bytes], bytes] | None = None,
                 buffer_bytes: int = TX_BUFFER_BYTES) -> None:
        self._dt = dt
        self._buffer_bytes = buffer_bytes
        self._on_wire = on_wire
        self._fifo = bytearray()
        self._wire = bytearray()
        self.overflowed = 0  # bytes lost because the transmit buffer was full
        self.set_baud(baud)

    @property
    def baud(self) -> int:
        return self._baud

    @property
    def per_tick(self) -> float:
        """Bytes per tick at the current baud rate."""
        return self._per_tick

    @property
    def backlog(self) -> int:
        """Bytes queued but not yet on the wire."""
        return len(self._fifo)

    def set_baud(self, baud: int) -> None:
        self._baud = baud
        self._per_tick = bytes_per_slot(baud, self._dt)
        self._credit = self._per_tick

    def enqueue(self, data: bytes, lossless: bool = False) -> None:
        """Queue bytes to send; whatever does not fit in the buffer is lost.

        lossless: the firmware waits for the line instead (boot messages after Reset).
        """
        size = len(data)
        if not self._fifo and 0 < size <= min(int(self._credit), self._buffer_bytes):
            # The usual stream frame: nothing queued, and it all fits the line's credit:
            # straight onto the wire, as queueing and pumping it would put it.
            self._credit -= size
            chunk = bytes(data)
            self._wire += self._on_wire(chunk) if self._on_wire is not None else chunk
            return
        room = self._buffer_bytes - len(self._fifo)
        if len(data) > room and not lossless:
            self.overflowed += len(data) - max(room, 0)
            data = data[:max(room, 0)]
        self._fifo += data
        self._pump()

    def tick(self, dt: float | None = None) -> None:
        """One tick elapsed: the line may carry another slot's worth of bytes.

        Unused credit is not banked beyond a fraction of a byte: a line idle for a while
        cannot later send faster than its baud rate.
        """
        per_tick = self._per_tick if dt is None else bytes_per_slot(self._baud, dt)
        self._credit = min(self._credit, 1.0) + per_tick
        self._pump()

    def take(self) -> bytes:
        """Bytes that reached the wire since the last take()."""
        out = bytes(self._wire)
        self._wire.clear()
        return out

    def clear(self) -> None:
        """Forget queued and unread bytes (a reset of the robot)."""
        self._fifo.clear()
        self._wire.clear()

    def _pump(self) -> None:
        count = min(len(self._fifo), int(self._credit))
        if count <= 0:
            return
        chunk = bytes(self._fifo[:count])
        del self._fifo[:count]
        self._credit -= count
        self._wire += self._on_wire(chunk) if self._on_wire is not None else chunk
