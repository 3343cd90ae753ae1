"""CAN database, AUTOSAR E2E profile 2 and the bus-load budget."""

from __future__ import annotations

import can
import pytest
from crccheck.crc import Crc8Autosar

from harness.can.busload import bus_load, check_bus_load, classic_frame_bits
from harness.can.dbc import Codec, load_database


def test_database_has_every_required_message() -> None:
    db = load_database()
    names = {m.name for m in db.messages}
    for i in range(1, 6):
        assert f"ACT_CMD_B{i}" in names and f"ACT_FB_B{i}" in names
        cmd = db.get_message_by_name(f"ACT_CMD_B{i}")
        assert {"ActuatorCmd", "HingeMomentCmd", "HingeStiffness", "HingeDamping"} <= {
            s.name for s in cmd.signals
        }
        fb = db.get_message_by_name(f"ACT_FB_B{i}")
        assert {"FlapAngle", "ActuatorAngle", "Status"} <= {s.name for s in fb.signals}
    assert {"HEARTBEAT_HARNESS", "BENCH_STATUS", "BENCH_CTRL"} <= names
    for m in db.messages:  # every message (cyclic and event) carries counter + CRC
        sig = {s.name: s for s in m.signals}
        assert sig["CRC"].start == 0 and sig["CRC"].length == 8
        assert sig["Counter"].start == 8 and sig["Counter"].length == 4
        assert m.length <= 8  # classic CAN frames (also valid CAN FD frames)


def test_crc8h2f_check_value() -> None:
    """CRC-8/AUTOSAR (poly 0x2F, init/xorout 0xFF) check value of "123456789" is 0xDF
    (Greg Cook's CRC catalogue, also AUTOSAR SWS_CRCLibrary)."""
    assert Crc8Autosar.calc(b"123456789") == 0xDF


def test_e2e_round_trip_and_every_single_bit_error_detected() -> None:
    tx, rx = Codec("HARNESS"), Codec("BENCH")
    msg = tx.encode("ACT_CMD_B3", ActuatorCmd=0.0349, HingeMomentCmd=-2.5)
    res = rx.check(msg)
    assert res.accepted and abs(res.signals["ActuatorCmd"] - 0.0349) < 2e-5
    assert abs(res.signals["HingeMomentCmd"] + 2.5) < 1e-3
    nxt = tx.encode("ACT_CMD_B3", ActuatorCmd=0.01, HingeMomentCmd=0.0)
    for bit in range(8 * len(nxt.data)):
        d = bytearray(nxt.data)
        d[bit // 8] ^= 1 << (bit % 8)
        r = Codec("BENCH").check(
            can.Message(arbitration_id=nxt.arbitration_id, data=bytes(d), is_extended_id=False)
        )
        assert r.kind == "crc", bit


def test_frame_of_another_message_fails_crc() -> None:
    """The data ID is part of the CRC: blade 1's payload under blade 2's identifier is rejected."""
    tx, rx = Codec("HARNESS"), Codec("BENCH")
    m = tx.encode("ACT_CMD_B1", ActuatorCmd=0.02, HingeMomentCmd=0.0)
    other = tx.by_name["ACT_CMD_B2"].frame_id
    assert (
        rx.check(can.Message(arbitration_id=other, data=m.data, is_extended_id=False)).kind == "crc"
    )


def test_classic_worst_case_frame_lengths() -> None:
    """Davis et al. (Real-Time Systems 2007): an 8-byte standard frame is at most 135 bits,
    a 0-byte one 55 bits, including the 3-bit interframe space."""
    assert classic_frame_bits(8) == 135
    assert classic_frame_bits(0) == 55


def test_bus_load_below_limit_for_classic_and_fd() -> None:
    classic = bus_load(loop_hz=500, bitrate=1e6)
    fd = bus_load(loop_hz=500, bitrate=500e3, fd=True, data_bitrate=2e6)
    assert 0.5 < classic.load < 0.70
    assert fd.load < classic.load < 0.70
    # hand count: 5 x 8-byte (135 bit) + 5 x 7-byte (125 bit) frames per 2 ms period
    assert classic.load == pytest.approx(
        (5 * 135 + 5 * 125) * 500 / 1e6 + 3 * 1350e-6 + 950e-6 + 95e-6, rel=1e-9
    )
    with pytest.raises(ValueError, match="bus load"):
        check_bus_load(1000, 1e6, False, 2e6)
