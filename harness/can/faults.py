"""Fault injection as a python-can bus wrapper: ``FaultyBus(inner, faults)`` is a BusABC, so it
works on any interface (virtual, udp_multicast, socketcan, remote, ...).

Kinds (FaultSpec.kind), each acting on frames in its direction (tx = sent through the wrapper,
rx = received through it), on the listed identifiers (all if empty), inside its time window:

| kind      | effect                                                       | detected by the receiver as |
|-----------|--------------------------------------------------------------|-----------------------------|
| drop      | frame lost with probability p                                | counter gap (``lost``)      |
| delay     | frame held back delay_s + U(0, jitter_s), order may change    | round trip above budget (``late``), ``stale`` if overtaken |
| corrupt   | one random bit of the payload flipped                        | ``crc``                     |
| length    | one byte removed or appended (wrong DLC; 8-byte classic: removed) | ``length``             |
| duplicate | frame sent twice                                             | ``repeated``                |
| reorder   | frame held and sent after the next one                       | ``stale``                   |
| replay    | the frame of the same id 8 frames back instead of the current | ``stale``                   |
| mute      | nothing passes in the window (babbling idiot's opposite)     | watchdog SAFE / feedback timeout |
| babble    | a node sending random frames on babble_id at rate_hz          | ``unknown_id`` (or crc if the id is known) |
"""

from __future__ import annotations

import heapq
import itertools
import random
import threading
import time
from collections import Counter, deque
from typing import Any

import can

from .config import FaultSpec

_FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def _longer(data: bytes, fd: bool) -> bytes | None:
    """The payload made one valid frame length longer (zero padding), or None if it is already
    the longest: 8 bytes for classic CAN (a 9-byte classic frame cannot exist on a bus, and
    python-can's udp_multicast cannot even carry one), 64 for CAN FD."""
    lengths = _FD_LENGTHS if fd else _FD_LENGTHS[:9]
    for n in lengths:
        if n > len(data):
            return data + b"\x00" * (n - len(data))
    return None


def _copy(msg: can.Message, data: bytes | None = None) -> can.Message:
    d = bytes(msg.data) if data is None else data
    return can.Message(
        timestamp=msg.timestamp,
        arbitration_id=msg.arbitration_id,
        data=d,
        dlc=len(d),
        is_extended_id=msg.is_extended_id,
        is_fd=msg.is_fd,
        bitrate_switch=msg.bitrate_switch,
        is_rx=msg.is_rx,
        channel=msg.channel,
    )


class FaultyBus(can.BusABC):
    def __init__(
        self, inner: can.BusABC, faults: list[FaultSpec], t0: float | None = None, **kwargs: Any
    ) -> None:
        super().__init__(channel=getattr(inner, "channel_info", "faulty"), **kwargs)
        self.inner = inner
        self.faults = list(faults)
        self.t0 = time.perf_counter() if t0 is None else t0
        self.rng = {id(f): random.Random(f.seed + 7919 * k) for k, f in enumerate(self.faults)}
        self.injected: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._seq = itertools.count()
        self._tx_heap: list[tuple[float, int, can.Message]] = []
        self._rx_heap: list[tuple[float, int, can.Message]] = []
        self._held: dict[tuple[str, int], can.Message] = {}
        self._history: dict[tuple[str, int], deque[can.Message]] = {}
        self._stop = threading.Event()
        self._cv = threading.Condition(self._lock)
        self._tx_thread = threading.Thread(target=self._tx_worker, daemon=True, name="faulty-tx")
        self._tx_thread.start()
        self._babblers = [
            threading.Thread(target=self._babble, args=(f,), daemon=True, name="babble")
            for f in self.faults
            if f.kind == "babble"
        ]
        for th in self._babblers:
            th.start()

    def restart_clock(self, t0: float | None = None) -> None:
        self.t0 = time.perf_counter() if t0 is None else t0

    # -- selection -----------------------------------------------------------------------
    def _active(self, f: FaultSpec, direction: str, msg: can.Message | None, now: float) -> bool:
        if f.direction != direction and f.kind != "babble":
            return False
        t = now - self.t0
        if t < f.start_s or (f.duration_s > 0 and t > f.start_s + f.duration_s):
            return False
        return not (msg is not None and f.ids and msg.arbitration_id not in f.ids)

    def _hit(self, f: FaultSpec) -> bool:
        return self.rng[id(f)].random() < f.probability

    def _apply(self, msg: can.Message, direction: str) -> list[tuple[float, can.Message]]:
        """Return the frames to deliver as (due time, frame)."""
        now = time.perf_counter()
        out: list[tuple[float, can.Message]] = [(now, msg)]
        for f in self.faults:
            if f.kind == "babble" or not self._active(f, direction, msg, now):
                continue
            if f.kind == "mute":
                self.injected["mute"] += 1
                return []
            if not self._hit(f):
                continue
            rng = self.rng[id(f)]
            if f.kind == "drop":
                self.injected["drop"] += 1
                return []
            if f.kind == "corrupt":
                data = bytearray(out[0][1].data)
                if data:
                    bit = rng.randrange(8 * len(data))
                    data[bit // 8] ^= 1 << (bit % 8)
                    out = [(t, _copy(m, bytes(data))) for t, m in out]
                    self.injected["corrupt"] += 1
            elif f.kind == "length":
                data = bytes(out[0][1].data)
                fd = bool(out[0][1].is_fd)
                longer = _longer(data, fd)
                shorten = len(data) > 2 and (rng.random() < 0.5 or longer is None)
                data = data[:-1] if shorten or longer is None else longer
                out = [(t, _copy(m, data)) for t, m in out]
                self.injected["length"] += 1
            elif f.kind == "duplicate":
                out = out + [(t, _copy(m)) for t, m in out]
                self.injected["duplicate"] += 1
            elif f.kind == "delay":
                d = f.delay_s + rng.uniform(0.0, f.jitter_s)
                out = [(t + d, m) for t, m in out]
                self.injected["delay"] += 1
            elif f.kind == "replay":
                hist = self._hist(direction, msg.arbitration_id)
                if len(hist) == hist.maxlen:  # the frame of this id sent 8 frames ago
                    out = [(now, _copy(hist[0]))]
                    self.injected["replay"] += 1
            elif f.kind == "reorder":
                key = (direction, msg.arbitration_id)
                if key not in self._held:
                    self._held[key] = msg
                    self.injected["reorder"] += 1
                    self._hist(direction, msg.arbitration_id).append(_copy(msg))
                    return []
        self._hist(direction, msg.arbitration_id).append(_copy(msg))
        held = self._held.pop((direction, msg.arbitration_id), None)
        if held is not None:
            out = out + [(now, held)]
        return out

    def _hist(self, direction: str, arbitration_id: int) -> deque[can.Message]:
        return self._history.setdefault((direction, arbitration_id), deque(maxlen=8))

    # -- tx ------------------------------------------------------------------------------
    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        with self._lock:
            frames = self._apply(msg, "tx")
        now = time.perf_counter()
        for due, m in frames:
            if due <= now:
                self.inner.send(m, timeout)
            else:
                with self._cv:
                    heapq.heappush(self._tx_heap, (due, next(self._seq), m))
                    self._cv.notify()

    def _tx_worker(self) -> None:
        while not self._stop.is_set():
            with self._cv:
                if not self._tx_heap:
                    self._cv.wait(0.05)
                    continue
                due, _, m = self._tx_heap[0]
                wait = due - time.perf_counter()
                if wait > 0:
                    self._cv.wait(min(wait, 0.05))
                    continue
                heapq.heappop(self._tx_heap)
            try:
                self.inner.send(m)
            except can.CanError:
                pass

    def _babble(self, f: FaultSpec) -> None:
        rng = random.Random(f.seed)
        period = 1.0 / max(f.rate_hz, 1.0)
        nxt = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            if self._active(f, f.direction, None, now):
                n = rng.randrange(0, 9)
                m = can.Message(
                    arbitration_id=f.babble_id,
                    data=bytes(rng.randrange(256) for _ in range(n)),
                    is_extended_id=False,
                )
                try:
                    self.inner.send(m)
                    self.injected["babble"] += 1
                except can.CanError:
                    pass
            nxt += period
            delay = nxt - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                nxt = time.perf_counter()

    # -- rx ------------------------------------------------------------------------------
    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        deadline = None if timeout is None else time.perf_counter() + timeout
        while True:
            now = time.perf_counter()
            if self._rx_heap and self._rx_heap[0][0] <= now:
                return heapq.heappop(self._rx_heap)[2], False
            wait = None if deadline is None else max(0.0, deadline - now)
            if self._rx_heap:
                wait = min(wait if wait is not None else 1e9, max(0.0, self._rx_heap[0][0] - now))
            msg = self.inner.recv(wait)
            if msg is not None:
                with self._lock:
                    for due, m in self._apply(msg, "rx"):
                        heapq.heappush(self._rx_heap, (due, next(self._seq), m))
                continue
            if (
                deadline is not None
                and time.perf_counter() >= deadline
                and not (self._rx_heap and self._rx_heap[0][0] <= time.perf_counter())
            ):
                return None, False

    def shutdown(self) -> None:
        self._stop.set()
        with self._cv:
            self._cv.notify_all()
        self._tx_thread.join(1.0)
        for th in self._babblers:
            th.join(1.0)
        # deliver what is still queued so a delayed frame is not silently lost
        while self._tx_heap:
            _, _, m = heapq.heappop(self._tx_heap)
            try:
                self.inner.send(m)
            except can.CanError:
                pass
        super().shutdown()
