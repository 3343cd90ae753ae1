"""Actuator bench physics: servo + actuator spring/damper + flap inertia, loaded by the
commanded hinge moment.

Flap hinge equation (the coupled model's actuator/flap part, paper eqs. 4-5 with the hinge
moment of the rotor as load):  I_f dd(delta_f) + c_a (d(delta_f) - d(delta_a)) + k_a (delta_f - delta_a) = H.

The load is the linearised hinge moment of the command (impedance feed-forward):
H(t) = H0 - K_h delta_f(t) - C_h d(delta_f)(t), with the offset H0, the local hinge stiffness K_h
and damping C_h held over a loop period.  K_h and C_h enter the state matrix of each blade, so
the bench applies them continuously (exactly, inside the zero-order-hold discretisation), not as a
sampled load: a hinge stiffness closed through the sampled loop would act like a delayed
stiffness, i.e. negative damping of about K_h times the loop delay (docs/HIL.md).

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
from scipy.linalg import expm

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
        # nominal (K_h = C_h = 0) discretisation; per-blade matrices are derived from a, b
        self.ad = np.asarray(self.sys_d.A)
        self.bd = np.asarray(self.sys_d.B)
        self.nx = self.ad.shape[0]
        self.a_c = a
        self.b_c = b
        self.iflap = 0 if self.ideal else 2  # index of delta_f in the state
        self.reset()

    def discretise(
        self, stiffness: np.ndarray, damping: np.ndarray, h: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold discretisation over h of every blade's hinge equation with the
        load stiffness K_h and damping C_h in the state matrix: (nb, nx, nx) and (nb, nx, nu)
        from the matrix exponential of [[A_i, B], [0, 0]] (Van Loan)."""
        nb = len(stiffness)
        nx, nu = self.nx, self.b_c.shape[1]
        inertia = self.cfg.flap_inertia
        m = np.zeros((nb, nx + nu, nx + nu))
        m[:, :nx, :nx] = self.a_c
        m[:, :nx, nx:] = self.b_c
        j = self.iflap
        m[:, j + 1, j] -= np.asarray(stiffness, dtype=float) / inertia
        m[:, j + 1, j + 1] -= np.asarray(damping, dtype=float) / inertia
        e = expm(m * h)
        return e[:, :nx, :nx], e[:, :nx, nx:]

    def _matrices(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Per-blade (Ad, Bd) over n sub-steps for the current K_h, C_h (cached)."""
        key = (n, self.k_load.tobytes(), self.c_load.tobytes())
        cache = self.__dict__.setdefault("_disc_cache", {})
        if key not in cache:
            if not self.k_load.any() and not self.c_load.any():
                ad_n, bd_n = self._lifted(n)
                cache[key] = (
                    np.broadcast_to(ad_n, (self.nb, *ad_n.shape)),
                    np.broadcast_to(bd_n, (self.nb, *bd_n.shape)),
                )
            else:
                cache[key] = self.discretise(self.k_load, self.c_load, n * self.dt)
            if len(cache) > 8:  # K_h, C_h change every period with a rotor model: keep it small
                cache.pop(next(iter(cache)))
        return cache[key]

    def reset(self) -> None:
        self.t = 0.0
        self.x = np.zeros((self.nb, self.nx))
        self.u = np.zeros(self.nb)  # servo input after delay and saturation
        self.u_prev = np.zeros(self.nb)
        self.hinge = np.zeros(self.nb)  # load offset H0 (the load at delta_f = 0, rate 0)
        self.k_load = np.zeros(self.nb)  # K_h
        self.c_load = np.zeros(self.nb)  # C_h
        self.da_ideal = np.zeros(self.nb)
        self.dda_ideal = np.zeros(self.nb)
        self.dda_until = np.zeros(self.nb)  # the command slope acts for one loop period
        self.pending: deque[tuple[float, int, float, float, float, float]] = deque()
        self.saturated = np.zeros(self.nb, dtype=bool)
        self.rate_limited = np.zeros(self.nb, dtype=bool)
        self.loop_dt = 0.0

    # -- inputs --------------------------------------------------------------------------
    def command(
        self,
        blade: int,
        delta_a: float,
        hinge: float,
        stiffness: float = 0.0,
        damping: float = 0.0,
    ) -> None:
        """Command for blade index 0..nb-1; takes effect after the transport delay.  The load is
        H = hinge - stiffness delta_f - damping d(delta_f)/dt until the next command."""
        self.pending.append((self.t + self.cfg.delay_s, blade, delta_a, hinge, stiffness, damping))

    def neutral(self) -> None:
        """SAFE: drop pending commands, servo to neutral, no load."""
        self.pending.clear()
        for i in range(self.nb):
            self._apply(i, 0.0, 0.0)

    def _apply(
        self, i: int, delta_a: float, hinge: float, stiffness: float = 0.0, damping: float = 0.0
    ) -> None:
        sat = self.cfg.saturation
        self.saturated[i] = sat > 0 and abs(delta_a) > sat
        if sat > 0:
            delta_a = float(np.clip(delta_a, -sat, sat))
        self.u_prev[i] = self.u[i]
        self.u[i] = delta_a
        self.hinge[i] = hinge
        self.k_load[i] = stiffness
        self.c_load[i] = damping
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
            ad_n, bd_n = self._matrices(n)
            if self.ideal:
                dda = np.where(self.dda_until > self.t, self.dda_ideal, 0.0)
                inputs = np.stack([self.u, dda, self.hinge], axis=1)
                self.da_ideal = self.u.copy()
            else:
                inputs = np.stack([self.u, self.hinge], axis=1)
            self.x = np.einsum("bij,bj->bi", ad_n, self.x) + np.einsum("bij,bj->bi", bd_n, inputs)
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
            _, i, da, h, kh, ch = self.pending.popleft()
            self._apply(i, da, h, kh, ch)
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
            self._step(inputs)
            self.da_ideal = da_new
        else:
            inputs = np.stack([self.u, self.hinge], axis=1)
            self._step(inputs)
            if rl > 0:
                self.rate_limited = np.abs(self.x[:, 1]) > rl
                self.x[:, 1] = np.clip(self.x[:, 1], -rl, rl)
            sat = self.cfg.saturation
            if sat > 0:
                self.x[:, 0] = np.clip(self.x[:, 0], -sat, sat)
        self.t += self.dt

    def _step(self, inputs: np.ndarray) -> None:
        ad, bd = self._matrices(1)
        self.x = np.einsum("bij,bj->bi", ad, self.x) + np.einsum("bij,bj->bi", bd, inputs)

    # -- outputs -------------------------------------------------------------------------
    @property
    def flap_angle(self) -> np.ndarray:
        return self.x[:, 0].copy() if self.ideal else self.x[:, 2].copy()

    @property
    def flap_rate(self) -> np.ndarray:
        return self.x[:, self.iflap + 1].copy()

    def load(self) -> np.ndarray:
        """Hinge moment the bench applies now: H0 - K_h delta_f - C_h d(delta_f)."""
        return self.hinge - self.k_load * self.flap_angle - self.c_load * self.flap_rate

    @property
    def actuator_angle(self) -> np.ndarray:
        return self.da_ideal.copy() if self.ideal else self.x[:, 0].copy()
