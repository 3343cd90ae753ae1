"""E2E profile 2 counter supervision (AUTOSAR SWS E2ELibrary, profile 2 check states)."""

from __future__ import annotations

from harness.can.e2e import CounterCheck


def test_counter_sequence_states() -> None:
    cc = CounterCheck(max_delta=3)
    assert cc.check(5) == "initial"
    assert cc.check(6) == "ok"
    assert cc.check(6) == "repeated"
    assert cc.check(9) == "ok" and cc.lost == 2  # two frames lost, accepted
    assert cc.check(8) == "stale"  # older than the last accepted
    assert cc.check(10) == "ok"
    assert cc.check(15) == "stale"  # jump of 5 > max delta
    assert cc.check(0) == "resync"
    assert cc.last == 0  # two consecutive frames of the new sequence: re-synchronised
    assert cc.check(1) == "ok"


def test_counter_wraps() -> None:
    cc = CounterCheck()
    states = [cc.check(c % 16) for c in range(40)]
    assert states[0] == "initial" and all(s == "ok" for s in states[1:])


def test_table_crc_equals_cantools_profile2() -> None:
    """The table-driven CRC equals cantools.autosar.compute_profile2_crc (the reference)."""
    import random

    from harness.can.e2e import profile2_crc, reference_crc

    rng = random.Random(0)
    for _ in range(500):
        n = rng.randrange(2, 9)
        payload = bytes(rng.randrange(256) for _ in range(n))
        data_id = rng.randrange(256)
        assert profile2_crc(payload, data_id) == reference_crc(payload, data_id)
