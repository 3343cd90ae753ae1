"""Test doubles for the CAN tests."""

from __future__ import annotations

import can


class ListBus:
    """A bus that records what is sent and never receives."""

    def __init__(self) -> None:
        self.sent: list[can.Message] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.sent.append(msg)

    def recv(self, timeout: float | None = None) -> None:
        return None
