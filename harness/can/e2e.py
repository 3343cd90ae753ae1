"""AUTOSAR E2E profile 2 on classic-CAN payloads, through cantools' autosar support.

Layout (profile 2): byte 0 = CRC-8H2F (polynomial 0x2F), low nibble of byte 1 = counter 0..15.
The CRC covers bytes 1..n-1 followed by one data-ID byte picked from a 16-entry DataIDList by
the counter; the list of a message is ``E2E_DataIDBase + counter`` (DBC attribute), so no two
messages of the database share a data ID and a frame replayed under another identifier fails.
The receiver's counter check follows the profile: delta 1 is fresh, 2..MaxDeltaCounter is fresh
with frames lost, 0 is a repeated frame, anything else is out of sequence (stale) and the
receiver re-synchronises only after two consecutive frames in the new sequence.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cantools.autosar import compute_profile2_crc


def _crc8h2f_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_TABLE = _crc8h2f_table()


def profile2_crc(payload: bytes | bytearray, data_id: int) -> int:
    """CRC-8H2F (poly 0x2F, init 0xFF, xor-out 0xFF) over payload[1:] + data_id: the same value
    as ``cantools.autosar.compute_profile2_crc`` (tested), table-driven because the loop runs it
    20 times per period."""
    crc = 0xFF
    for b in payload[1:]:
        crc = _TABLE[crc ^ b]
    crc = _TABLE[crc ^ (data_id & 0xFF)]
    return crc ^ 0xFF


def data_id_list(base: int) -> tuple[int, ...]:
    return tuple((base + c) & 0xFF for c in range(16))


def protect(payload: bytes | bytearray, counter: int, data_ids: tuple[int, ...]) -> bytearray:
    out = bytearray(payload)
    out[1] = (out[1] & 0xF0) | (counter & 0x0F)
    if len(out) < 2:
        raise ValueError("E2E profile 2 needs at least 2 payload bytes")
    out[0] = profile2_crc(out, data_ids[counter & 0x0F])
    return out


def crc_ok(payload: bytes | bytearray, data_ids: tuple[int, ...]) -> bool:
    if len(payload) < 2:
        return False
    return profile2_crc(payload, data_ids[payload[1] & 0x0F]) == payload[0]


def reference_crc(payload: bytes | bytearray, data_id: int) -> int | None:
    """cantools' implementation, the reference for ``profile2_crc``."""
    return compute_profile2_crc(bytes(payload), data_id)


def counter_of(payload: bytes | bytearray) -> int:
    return payload[1] & 0x0F


@dataclass
class CounterCheck:
    """Receiver state of one message's sequence counter."""

    max_delta: int = 3
    sync_frames: int = 2
    last: int | None = None
    candidate: int | None = None
    candidate_run: int = 0
    lost: int = field(default=0)

    def check(self, counter: int) -> str:
        """Return 'ok', 'initial', 'repeated', 'stale' or 'resync' (only ok/initial accept)."""
        if self.last is None:
            self.last = counter
            return "initial"
        delta = (counter - self.last) & 0x0F
        if delta == 0:
            return "repeated"
        if delta <= self.max_delta:
            self.lost += delta - 1
            self.last = counter
            self.candidate = None
            self.candidate_run = 0
            return "ok"
        # out of the window: start or continue a re-synchronisation
        if self.candidate is not None and ((counter - self.candidate) & 0x0F) == 1:
            self.candidate = counter
            self.candidate_run += 1
            if self.candidate_run >= self.sync_frames:
                self.last = counter
                self.candidate = None
                self.candidate_run = 0
            return "resync"
        first = self.candidate is None
        self.candidate = counter
        self.candidate_run = 1
        return "stale" if first else "resync"

    def reset(self) -> None:
        self.last = None
        self.candidate = None
        self.candidate_run = 0
