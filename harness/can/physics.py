"""Actuator bench physics: servo + actuator spring/damper + flap inertia, loaded by the
commanded hinge moment.

Flap hinge equation (the coupled model's actuator/flap part, paper eqs. 4-5 with the hinge
moment of the rotor as load):  I_f dd(delta_f) + c_a (d(delta_f) - d(delta_a)) + k_a (delta_f - delta_a) = H.

Servo: ideal (delta_a = command) or second order with bandwidth w_s and damping z_s,
dd(delta_a) = w_s^2 (u - delta_a) - 2 z_s w_s d(delta_a).  The linear part is a python-control
state-space model discretised exactly (zero-order hold on the inputs) at the bench physics
rate; saturation and rate limit act on the servo states between sub-steps, the transport delay
is a queue of time-stamped commands.
"""

from __future__ import annotations

from collections import deque

import control
import numpy as np

from .config import BenchConfig


class BenchPhysics:
    def __init__(self, cfg: BenchConfig, n_blades: int = 5) -> None:
        self.cfg = cfg
        self.nb = n_blades
        self.dt = 1.0 / cfg.physics_hz
        k, c, inertia = cfg.stiffness, cfg.damping, cfg.flap_inertia
        if k <= 0 or inertia <= 0 or c < 0:
            raise ValueError("bench: stiffness and flap_inertia must be > 0, damping >= 0")
        self.ideal = cfg.servo_bandwidth_hz <= 0
        if self.ideal:
            # states [df, ddf]; inputs [da, dda, H]
            a = np.array([[0.0, 1.0], [-k / inertia, -c / inertia]])
            b = np.array([[0.0, 0.0, 0.0], [k / inertia, c / inertia, 1.0 / inertia]])
            cmat = np.eye(2)
            d = np.zeros((2, 3))
        else:
            ws = 2.0 * np.pi * cfg.servo_bandwidth_hz
            zs = cfg.servo_damping
            # states [da, dda, df, ddf]; inputs [u, H]
            a = np.array(
                [
                    [0.0, 1.0, 0.0, 0.0],
                    [-ws * ws, -2.0 * zs * ws, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0],
                    [k / inertia, c / inertia, -k / inertia, -c / inertia],
                ]
            )
            b = np.array([[0.0, 0.0], [ws * ws, 0.0], [0.0, 0.0], [0.0, 1.0 / inertia]])
            cmat = np.eye(4)
            d = np.zeros((4, 2))
        self.sys_c = control.ss(a, b, cmat, d)
        self.sys_d = control.c2d(self.sys_c, self.dt, method="zoh")
        self.ad = np.asarray(self.sys_d.A)
        self.bd = np.asarray(self.sys_d.B)
        self.nx = self.ad.shape[0]
        self.reset()

    def reset(self) -> None:
        self.t = 0.0
        self.x = np.zeros((self.nb, self.nx))
        self.u = np.zeros(self.nb)  # servo input after delay and saturation
        self.u_prev = np.zeros(self.nb)
        self.hinge = np.zeros(self.nb)
        self.da_ideal = np.zeros(self.nb)
        self.dda_ideal = np.zeros(self.nb)
        self.dda_until = np.zeros(self.nb)  # the command slope acts for one loop period
        self.pending: deque[tuple[float, int, float, float]] = deque()
        self.saturated = np.zeros(self.nb, dtype=bool)
        self.rate_limited = np.zeros(self.nb, dtype=bool)
        self.loop_dt = 0.0

    # -- inputs --------------------------------------------------------------------------
    def command(self, blade: int, delta_a: float, hinge: float) -> None:
        """Command for blade index 0..nb-1; takes effect after the transport delay."""
        self.pending.append((self.t + self.cfg.delay_s, blade, delta_a, hinge))

    def neutral(self) -> None:
        """SAFE: drop pending commands, servo to neutral, no load."""
        self.pending.clear()
        for i in range(self.nb):
            self._apply(i, 0.0, 0.0)

    def _apply(self, i: int, delta_a: float, hinge: float) -> None:
        sat = self.cfg.saturation
        self.saturated[i] = sat > 0 and abs(delta_a) > sat
        if sat > 0:
            delta_a = float(np.clip(delta_a, -sat, sat))
        self.u_prev[i] = self.u[i]
        self.u[i] = delta_a
        self.hinge[i] = hinge
        if self.ideal:
            period = self.loop_dt if self.loop_dt > 0 else self.dt
            self.dda_ideal[i] = (self.u[i] - self.u_prev[i]) / period
            self.dda_until[i] = self.t + period - 0.25 * self.dt

    # -- time ----------------------------------------------------------------------------
    def advance(self, duration: float) -> None:
        n = max(1, round(duration / self.dt))
        self.substep()  # applies due commands
        n -= 1
        if n <= 0:
            return
        horizon = self.t + (n - 0.5) * self.dt
        linear = self.cfg.rate_limit <= 0 and self.cfg.saturation <= 0
        slope_const = bool(np.all((self.dda_until > horizon) | (self.dda_until <= self.t)))
        if linear and slope_const and not (self.pending and self.pending[0][0] <= horizon):
            # inputs are constant over the remaining sub-steps: one lifted step, same result
            ad_n, bd_n = self._lifted(n)
            if self.ideal:
                dda = np.where(self.dda_until > self.t, self.dda_ideal, 0.0)
                inputs = np.stack([self.u, dda, self.hinge], axis=1)
                self.da_ideal = self.u.copy()
            else:
                inputs = np.stack([self.u, self.hinge], axis=1)
            self.x = self.x @ ad_n.T + inputs @ bd_n.T
            self.t += n * self.dt
            return
        for _ in range(n):
            self.substep()

    def _lifted(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        cache = self.__dict__.setdefault("_lift_cache", {})
        if n not in cache:
            ad_n = np.linalg.matrix_power(self.ad, n)
            acc = np.zeros_like(self.ad)
            p = np.eye(self.nx)
            for _ in range(n):
                acc += p
                p = p @ self.ad
            cache[n] = (ad_n, acc @ self.bd)
        return cache[n]

    def substep(self) -> None:
        while self.pending and self.pending[0][0] <= self.t + 1e-12:
            _, i, da, h = self.pending.popleft()
            self._apply(i, da, h)
        rl = self.cfg.rate_limit
        if self.ideal:
            target = self.u
            if rl > 0:
                step = np.clip(target - self.da_ideal, -rl * self.dt, rl * self.dt)
                self.rate_limited = np.abs(target - self.da_ideal) > rl * self.dt
                dda = step / self.dt
                da_new = self.da_ideal + step
            else:
                self.rate_limited[:] = False
                dda = np.where(self.dda_until > self.t, self.dda_ideal, 0.0)
                da_new = target
            inputs = np.stack([da_new, dda, self.hinge], axis=1)
            self.x = self.x @ self.ad.T + inputs @ self.bd.T
            self.da_ideal = da_new
        else:
            inputs = np.stack([self.u, self.hinge], axis=1)
            self.x = self.x @ self.ad.T + inputs @ self.bd.T
            if rl > 0:
                self.rate_limited = np.abs(self.x[:, 1]) > rl
                self.x[:, 1] = np.clip(self.x[:, 1], -rl, rl)
            sat = self.cfg.saturation
            if sat > 0:
                self.x[:, 0] = np.clip(self.x[:, 0], -sat, sat)
        self.t += self.dt

    # -- outputs -------------------------------------------------------------------------
    @property
    def flap_angle(self) -> np.ndarray:
        return self.x[:, 0].copy() if self.ideal else self.x[:, 2].copy()

    @property
    def actuator_angle(self) -> np.ndarray:
        return self.da_ideal.copy() if self.ideal else self.x[:, 0].copy()
