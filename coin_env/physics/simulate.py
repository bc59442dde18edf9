"""Python entry points over the compiled kernel: many tosses (``run_batch``) or one
toss with its full event trace (``trajectory``). Both call ``kernel.toss``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel
from .codes import Event, Outcome
from .jitcache import first_call
from .jitcache import literal_entry as _fx_entry  # noqa: F401  (imported from here elsewhere)
from .params import (N_COUNTERS, N_STATE, N_STATE_FRICTION, S_VX, Coin, Launch, Numerics,
                     check_launch_range, pack)


def _as_float_array(name: str, x, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 and n is not None:
        a = np.full(n, float(a))
    a = np.ascontiguousarray(a.reshape(-1))
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


@dataclass(frozen=True)
class BatchResult:
    """Outcome codes (int8, (n,)), per-toss counters (int32, (n,) each) and final
    states (float64, (n, 5): t, Z, V, unwrapped theta, omega)."""

    outcomes: np.ndarray
    impacts: np.ndarray
    slides: np.ndarray
    liftoffs: np.ndarray
    cusps: np.ndarray
    events: np.ndarray
    final: np.ndarray

    @property
    def truncated(self) -> np.ndarray:
        return self.outcomes == Outcome.TRUNCATED

    @property
    def edge(self) -> np.ndarray:
        return self.outcomes == Outcome.EDGE

    def counts(self) -> dict:
        """Number of tosses per outcome label."""
        return {o.label: int(np.count_nonzero(self.outcomes == o))
                for o in (Outcome.HEADS, Outcome.TAILS, Outcome.EDGE, Outcome.TRUNCATED)}


def _launch_arrays(coin: Coin, theta_drop, z_drop, v_drop, omega_drop, check: bool):
    """Contiguous float64 launch arrays (z, v, theta, omega) of one length; with ``check``,
    every corner must start above the floor and every launch be within the exact range
    (``params.check_launch_range``)."""
    theta = _as_float_array("theta", theta_drop)
    n = theta.shape[0]
    z = _as_float_array("z_drop", z_drop, n)
    v = _as_float_array("v_drop", v_drop, n)
    om = _as_float_array("omega_drop", omega_drop, n)
    if not (z.shape == v.shape == om.shape == theta.shape):
        raise ValueError("launch arrays must have the same length")
    if check and n:
        check_launch_range(coin.k, z, v, om, theta)
        depth = np.maximum(np.abs(np.sin(theta + coin.beta)), np.abs(np.sin(theta - coin.beta)))
        bad = np.flatnonzero(~(z > depth))
        if bad.size:
            i = bad[0]
            Launch(z[i], theta[i], v[i], om[i]).check(coin)
    return z, v, theta, om


def _batch_result(outcomes, counts, final) -> BatchResult:
    return BatchResult(outcomes, counts[:, 0], counts[:, 1], counts[:, 2], counts[:, 3], counts[:, 4],
                       final)


def run_batch(coin: Coin, theta_drop, z_drop, v_drop=0.0, omega_drop=0.0,
              numerics: Numerics = Numerics(), check: bool = True) -> BatchResult:
    """Toss once per drop angle in ``theta_drop`` (shape (n,)); the other launch values
    are scalars or (n,) arrays. ``check`` verifies every corner starts above the floor."""
    z, v, theta, om = _launch_arrays(coin, theta_drop, z_drop, v_drop, omega_drop, check)
    return _batch_result(*first_call("toss_batch", kernel.toss_batch, z, v, theta, om,
                                     pack(coin, numerics, with_time=False), numerics.max_events))


def run_batch_fx(coin: Coin, theta_drop, z_drop, v_drop=0.0, omega_drop=0.0,
                 numerics: Numerics = Numerics(), check: bool = True, *, stop: int = 0,
                 law: int = 0, friction: int = 0, cusp: int = 0, mu: float = 0.0,
                 v_ref: float = 1.0, exponent: float = 0.0, rest_tol: float = 1e-9) -> BatchResult:
    """``run_batch`` through the kernel specialised on the effect flags (``params.py``).

    With every flag 0 the compiled code is the paper kernel's (``toss_batch`` is
    ``toss_batch_fx`` with flags 0), so outcomes equal ``run_batch``'s bit for bit.
    Values are trusted; ``coin_env.scenes`` validates them.
    """
    z, v, theta, om = _launch_arrays(coin, theta_drop, z_drop, v_drop, omega_drop, check)
    params = pack(coin, numerics, with_time=False, mu=mu, v_ref=v_ref, exponent=exponent,
                  rest_tol=rest_tol)
    return _batch_result(*kernel.toss_batch_fx(z, v, theta, om, params, numerics.max_events,
                                               stop, law, friction, cusp))


@dataclass(frozen=True)
class Trajectory:
    """One toss: its outcome, counters and event trace (one row per event, row 0 the launch).

    ``theta`` is unwrapped (the kernel's reduced angle plus the counted turns).
    """

    coin: Coin
    launch: Launch
    outcome: Outcome
    time: np.ndarray
    z: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    event: np.ndarray
    corner: np.ndarray
    energy: np.ndarray
    impacts: int
    slides: int
    liftoffs: int
    cusps: int
    iterations: int

    @property
    def truncated(self) -> bool:
        return self.outcome == Outcome.TRUNCATED

    def summary(self) -> dict:
        """The JSON summary of ``coin-toss simulate``."""
        return {
            "outcome": self.outcome.label,
            "impacts": self.impacts,
            "slides": self.slides,
            "liftoffs": self.liftoffs,
            "cusps": self.cusps,
            "truncated": self.truncated,
            "theta_final": float(self.theta[-1]),
            "energy_final": float(self.energy[-1]),
            "time": float(self.time[-1]),
        }

    def rows(self):
        """Trace rows as dicts (time, z, v, theta, omega, event, corner, energy)."""
        for i in range(self.time.shape[0]):
            yield {"time": self.time[i], "z": self.z[i], "v": self.v[i], "theta": self.theta[i],
                   "omega": self.omega[i], "event": Event(int(self.event[i])).label,
                   "corner": int(self.corner[i]), "energy": self.energy[i]}


def new_state(launch: Launch, friction: int = 0):
    """Fresh kernel state and counters for a launch (used by the trace and the env); with
    friction the state carries the horizontal velocity Vx (starting at 0)."""
    state = np.zeros(N_STATE_FRICTION if friction else N_STATE)
    counters = np.zeros(N_COUNTERS, np.int64)
    kernel.init_state(state, counters, launch.z_drop, launch.v_drop, launch.theta_drop,
                      launch.omega_drop)
    return state, counters


def _trajectory(coin: Coin, launch: Launch, code, rows, log, counters) -> Trajectory:
    from .params import C_CUSPS, C_IMPACTS, C_ITERATIONS, C_LIFTOFFS, C_SLIDES
    log = log[:rows]
    return Trajectory(
        coin=coin, launch=launch, outcome=Outcome(int(code)),
        time=log[:, kernel.L_T].copy(), z=log[:, kernel.L_Z].copy(), v=log[:, kernel.L_V].copy(),
        theta=log[:, kernel.L_THETA].copy(), omega=log[:, kernel.L_OMEGA].copy(),
        event=log[:, kernel.L_EVENT].astype(np.int8), corner=log[:, kernel.L_CORNER].astype(np.int8),
        energy=log[:, kernel.L_ENERGY].copy(),
        impacts=int(counters[C_IMPACTS]), slides=int(counters[C_SLIDES]),
        liftoffs=int(counters[C_LIFTOFFS]), cusps=int(counters[C_CUSPS]),
        iterations=int(counters[C_ITERATIONS]))


def trajectory(coin: Coin, launch: Launch, numerics: Numerics = Numerics()) -> Trajectory:
    """Run one toss through ``kernel.toss`` with a full trace."""
    launch.check(coin)
    state, counters = new_state(launch)
    log = np.empty((numerics.max_events + 2, kernel.N_LOG))
    code, rows = first_call("toss", kernel.toss, state, counters, pack(coin, numerics),
                            numerics.max_events, log)
    return _trajectory(coin, launch, code, rows, log, counters)


def trajectory_fx(coin: Coin, launch: Launch, numerics: Numerics = Numerics(), *, stop: int = 0,
                  law: int = 0, friction: int = 0, cusp: int = 0, mu: float = 0.0,
                  v_ref: float = 1.0, exponent: float = 0.0, rest_tol: float = 1e-9):
    """``trajectory`` through ``kernel.toss_fx`` specialised on the effect flags.

    Returns ``(Trajectory, vx)``: ``vx`` is the final horizontal velocity (0.0
    without friction). With friction the trace's energy column is E + Vx^2/2.
    """
    launch.check(coin)
    state, counters = new_state(launch, friction)
    log = np.empty((numerics.max_events + 2, kernel.N_LOG))
    params = pack(coin, numerics, mu=mu, v_ref=v_ref, exponent=exponent, rest_tol=rest_tol)
    args = (state, counters, params, numerics.max_events, log)
    fn = _fx_entry(kernel.toss_fx, args, (stop, law, friction, cusp))
    code, rows = fn(*args, stop, law, friction, cusp)
    return _trajectory(coin, launch, code, rows, log, counters), (float(state[S_VX]) if friction else 0.0)
