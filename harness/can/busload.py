"""Worst-case bus load implied by the database and the loop rate.

Classic CAN (ISO 11898-1, standard 11-bit identifier): the worst-case frame with s data bytes
is ``8 s + g + 13 + floor((g + 8 s - 1) / 4)`` bits with g = 34 (54 for extended identifiers):
34/54 stuffable header+CRC bits, 13 bits never stuffed (CRC delimiter, ACK slot and delimiter,
7 EOF, 3 interframe space), one stuff bit per 4 bits in the worst case (Davis, Burns, Bril,
Lukkien, "Controller Area Network (CAN) schedulability analysis: refuted, revisited and
revised", Real-Time Systems 35, 2007, eq. 2).

CAN FD (ISO 11898-1:2015) with bit-rate switching, upper bound: arbitration phase SOF, 11-bit ID,
RRS, IDE, FDF, res, BRS (17 bits, 29 more for extended) with dynamic stuffing at the nominal
rate; data phase ESI, DLC, data with dynamic stuffing (one stuff bit per 4, plus one carried
over), then the stuff count (4) and CRC-17 (CRC-21 above 16 bytes) with a fixed stuff bit
before and after every 4 bits; CRC delimiter, ACK, EOF and IFS (13 bits) counted at the nominal
rate (conservative: the delimiter is really half at each rate).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from cantools.database.can import Database

from .dbc import _attr, load_database


def classic_frame_bits(n_bytes: int, extended: bool = False) -> int:
    g = 54 if extended else 34
    return 8 * n_bytes + g + 13 + (g + 8 * n_bytes - 1) // 4


def fd_frame_time(n_bytes: int, nominal: float, data: float, extended: bool = False) -> float:
    arb = 17 + (18 + 1 if extended else 0)  # SRR+IDE+18-bit ID extension  (approximate)
    arb_bits = arb + (arb - 1) // 4
    dyn = 5 + 8 * n_bytes  # ESI + DLC + data
    dyn_bits = dyn + dyn // 4 + 1
    crc = 17 if n_bytes <= 16 else 21
    fixed = 4 + crc
    fixed_bits = fixed + math.ceil(fixed / 4) + 1
    tail = 13
    return (arb_bits + tail) / nominal + (dyn_bits + fixed_bits) / data


@dataclass
class LoadRow:
    name: str
    frame_id: int
    length: int
    rate_hz: float
    frame_time_s: float

    @property
    def load_bps(self) -> float:
        return self.rate_hz * self.frame_time_s


@dataclass
class BusLoad:
    rows: list[LoadRow]
    loop_hz: float
    bitrate: float
    fd: bool
    data_bitrate: float

    @property
    def load(self) -> float:
        return sum(r.load_bps for r in self.rows)

    def table(self) -> str:
        kind = (
            f"CAN FD {self.bitrate / 1e3:g}k/{self.data_bitrate / 1e6:g}M"
            if self.fd
            else f"classic CAN {self.bitrate / 1e3:g} kbit/s"
        )
        out = [
            f"bus load, {kind}, loop {self.loop_hz:g} Hz (worst-case stuffing)",
            f"{'message':<20}{'id':>7}{'bytes':>6}{'rate/Hz':>9}{'t/us':>8}{'load %':>8}",
        ]
        for r in self.rows:
            out.append(
                f"{r.name:<20}{r.frame_id:>#7x}{r.length:>6}{r.rate_hz:>9.1f}{r.frame_time_s * 1e6:>8.1f}{100 * r.load_bps:>8.2f}"
            )
        out.append(f"{'total':<50}{100 * self.load:>8.2f}")
        return "\n".join(out)


def bus_load(
    db: Database | None = None,
    loop_hz: float = 500.0,
    bitrate: float = 1e6,
    fd: bool = False,
    data_bitrate: float = 2e6,
) -> BusLoad:
    db = db or load_database()
    rows = []
    for m in db.messages:
        if int(_attr(m, "RF_LoopFrame", 0)):
            rate = loop_hz
        elif m.cycle_time:
            rate = 1000.0 / m.cycle_time
        else:
            rate = 1.0  # event messages: budget one per second
        if fd:
            t = fd_frame_time(m.length, bitrate, data_bitrate, m.is_extended_frame)
        else:
            t = classic_frame_bits(m.length, m.is_extended_frame) / bitrate
        rows.append(LoadRow(m.name, m.frame_id, m.length, rate, t))
    return BusLoad(rows, loop_hz, bitrate, fd, data_bitrate)


def check_bus_load(
    loop_hz: float, bitrate: float, fd: bool, data_bitrate: float, limit: float = 0.70
) -> BusLoad:
    bl = bus_load(None, loop_hz, bitrate, fd, data_bitrate)
    if bl.load >= limit:
        raise ValueError(
            f"worst-case bus load {100 * bl.load:.1f} % >= {100 * limit:.0f} % at loop {loop_hz:g} Hz; "
            "lower loop.rate_hz or raise the bit rate\n" + bl.table()
        )
    return bl


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="rotorflap-busload", description="worst-case CAN bus load of rotorflap.dbc"
    )
    ap.add_argument("--loop-hz", type=float, default=500.0)
    ap.add_argument("--bitrate", type=float, default=1e6)
    ap.add_argument("--fd", action="store_true")
    ap.add_argument("--data-bitrate", type=float, default=2e6)
    a = ap.parse_args(argv)
    bl = bus_load(None, a.loop_hz, a.bitrate, a.fd, a.data_bitrate)
    print(bl.table())
    return 0 if bl.load < 0.70 else 1


if __name__ == "__main__":
    raise SystemExit(main())
