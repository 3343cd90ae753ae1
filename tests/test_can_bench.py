"""Virtual actuator bench: physics against closed forms, frame rejection, watchdog, re-arm."""

from __future__ import annotations

import math

import can
import numpy as np
import pytest
from can_fakes import ListBus

from harness.can.bench import ARMED, SAFE, Bench
from harness.can.config import BenchConfig, HilConfig
from harness.can.dbc import Codec
from harness.can.physics import BenchPhysics


def test_step_response_matches_closed_form() -> None:
    """Undamped flap (c_a = 0), ideal servo, step delta_a = A: delta_f = A (1 - cos(w t)),
    w = sqrt(k_a / I_f) (single-degree-of-freedom oscillator, closed form)."""
    cfg = BenchConfig(damping=0.0, stiffness=110.53, flap_inertia=2e-3, physics_hz=4000)
    ph = BenchPhysics(cfg, 1)
    ph.loop_dt = 1e-3
    amp = 0.03
    ph.command(0, amp, 0.0)
    w = math.sqrt(110.53 / 2e-3)
    for _ in range(200):
        ph.advance(1e-3)
        assert ph.flap_angle[0] == pytest.approx(amp * (1 - math.cos(w * ph.t)), abs=1e-9)


def test_static_hinge_load() -> None:
    """Static equilibrium k_a (delta_f - delta_a) = H with the 2nd-order servo settled."""
    cfg = BenchConfig(servo_bandwidth_hz=50.0, damping=0.5)
    ph = BenchPhysics(cfg, 2)
    ph.command(0, 0.02, 3.0)
    ph.command(1, -0.01, -1.0)
    ph.advance(2.0)
    np.testing.assert_allclose(
        ph.flap_angle, [0.02 + 3.0 / cfg.stiffness, -0.01 - 1.0 / cfg.stiffness], atol=1e-9
    )


def test_rate_limit_and_saturation() -> None:
    cfg = BenchConfig(rate_limit=1.0, saturation=0.05)
    ph = BenchPhysics(cfg, 1)
    ph.command(0, 0.2, 0.0)
    ph.advance(0.01)
    assert ph.actuator_angle[0] == pytest.approx(0.01, abs=1e-9)  # 1 rad/s for 10 ms
    ph.advance(1.0)
    assert ph.actuator_angle[0] == pytest.approx(0.05)


def _armed_bench(clock: str = "wall") -> tuple[Bench, Codec, ListBus]:
    cfg = HilConfig.model_validate({"bench": {"clock": clock}})
    bus = ListBus()
    t = [0.0]
    bench = Bench(cfg, bus, clock=lambda: t[0])  # type: ignore[arg-type]
    h = Codec("HARNESS")
    bench.handle(h.encode("BENCH_CTRL", Request=1, Key=0xA5), 0.0)
    assert bench.state == ARMED
    return bench, h, bus


def _cmd(h: Codec, i: int, da: float, hm: float = 0.0) -> can.Message:
    return h.encode(f"ACT_CMD_B{i}", ActuatorCmd=da, HingeMomentCmd=hm)


def _bad_frames(h: Codec) -> dict[str, can.Message]:
    good = _cmd(h, 1, 0.1, 5.0)
    bad_crc = bytearray(good.data)
    bad_crc[2] ^= 0x10
    fid = good.arbitration_id
    stale = _cmd(h, 1, 0.1, 5.0)  # consumes a counter value; sent after a newer frame below
    fresh = _cmd(h, 1, 0.0, 0.0)
    out = {
        "crc": can.Message(arbitration_id=fid, data=bytes(bad_crc), is_extended_id=False),
        "length": can.Message(
            arbitration_id=fid, data=bytes(good.data) + b"\x00", is_extended_id=False
        ),
        "unknown_id": can.Message(
            arbitration_id=0x123, data=bytes(good.data), is_extended_id=False
        ),
        "fresh": fresh,
        "repeated": fresh,
        "stale": stale,
    }
    # out of range (counter 3 = next in sequence after "fresh"): a correctly protected frame whose raw command is beyond the DBC limit (0.2618 rad)
    msg = h.by_name["ACT_CMD_B1"]
    zero = {s.name: 0 for s in msg.signals}
    raw = bytearray(
        msg.encode({**zero, "ActuatorCmd": int(0.4 / 2e-5)}, scaling=False, strict=False)
    )
    from harness.can import e2e

    out["range"] = can.Message(
        arbitration_id=fid, data=bytes(e2e.protect(raw, 3, h.data_ids[fid])), is_extended_id=False
    )
    return out


def test_rejected_frames_never_move_the_flap() -> None:
    bench, h, _ = _armed_bench()
    bad = _bad_frames(h)
    # the valid 'fresh' frame (delta_a = 0) establishes the sequence; everything else is bad
    bench.handle(bad["fresh"], 0.0)
    for kind in ("crc", "length", "unknown_id", "repeated", "stale", "range"):
        bench.handle(bad[kind], 0.0)
        assert bench.counts[kind] == 1, kind
    for _ in range(50):
        bench.phys.advance(bench.T)
    assert np.all(bench.phys.flap_angle == 0.0)
    assert np.all(bench.phys.actuator_angle == 0.0)
    assert bench.counts["rx_ok"] == 1


def test_commands_in_safe_do_not_move_the_flap() -> None:
    cfg = HilConfig()
    bench = Bench(cfg, ListBus(), clock=lambda: 0.0)  # type: ignore[arg-type]
    h = Codec("HARNESS")
    assert bench.state == SAFE  # start-up state
    bench.handle(_cmd(h, 2, 0.1, 3.0), 0.0)
    bench.phys.advance(0.1)
    assert np.all(bench.phys.flap_angle == 0.0)
    bench.handle(h.encode("BENCH_CTRL", Request=1, Key=0x00), 0.0)  # wrong key: stays SAFE
    assert bench.state == SAFE and bench.counts["bad_key"] == 1


def test_watchdog_latches_safe_within_three_periods_and_needs_rearm() -> None:
    bench, h, bus = _armed_bench()
    T = bench.T
    t = 0.0
    for k in range(20):  # a healthy stream, ticks at T/4
        t = k * T
        for i in range(1, 6):
            bench.handle(_cmd(h, i, 0.05, 1.0), t)
        for q in range(4):
            bench.tick(t + q * T / 4)
    assert bench.state == ARMED and bench.phys.flap_angle[0] != 0.0
    last = t
    tq = last
    while bench.state == ARMED:
        tq += T / 4
        bench.tick(tq)
    first_missing = last + T
    assert tq - last > 3 * T  # not before the stream has been gone three periods
    assert tq - first_missing <= 3 * T  # SAFE within three periods of losing the stream
    assert bench.events[-1]["reason"] == "watchdog"
    status = [m for m in bus.sent if m.arbitration_id == h.by_name["BENCH_STATUS"].frame_id]
    assert Codec("HARNESS").by_name["BENCH_STATUS"].decode(status[-1].data)["State"] in (0, "SAFE")
    assert np.all(bench.phys.actuator_angle == 0.0) and np.all(bench.phys.hinge == 0.0)
    for _ in range(3000):  # the lightly damped flap rings down to neutral
        bench.tick(tq)
    assert abs(bench.phys.flap_angle[0]) < 1e-4
    # commands alone do not leave SAFE ...
    for i in range(1, 6):
        bench.handle(_cmd(h, i, 0.05, 1.0), tq)
    assert bench.state == SAFE
    # ... an explicit re-arm does
    bench.handle(h.encode("BENCH_CTRL", Request=1, Key=0xA5), tq)
    assert bench.state == ARMED
