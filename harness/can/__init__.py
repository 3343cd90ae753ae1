"""CAN hardware-in-the-loop: database and E2E protection, bus-load budget, the HIL bridge,
the virtual actuator bench and the fault-injection bus wrapper (docs/HIL.md)."""

from __future__ import annotations

__all__ = ["NB_BLADES"]

NB_BLADES = 5
