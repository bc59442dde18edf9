"""Python entry points over the 3D disc kernel: many tosses (``run_batch_3d``) or one toss
with its event trace (``trajectory_3d``). Both call ``disc_kernel.toss_3d``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import disc_kernel as dk
from .codes import Event, Outcome
from .disc_params import (C_CUSPS, C_IMPACTS, C_ITERATIONS, C_LIFTOFFS, C_SLIDES, C_TURNS,
                          N_DCOUNTERS, N_DSTATE, Disc, Launch3D, pack_3d)
from .jitcache import first_call
from .params import Numerics
from .simulate import BatchResult, _fx_entry


@dataclass(frozen=True)
class BatchResult3D(BatchResult):
    """``BatchResult`` of the 3D disc, with the slides' turning points; ``final`` is (n, 7):
    t, z, v_z, n_x, n_y, n_z and the trapped flag (``disc_params.D_TRAPPED``)."""

    turns: np.ndarray = None

    @property
    def undecided(self) -> np.ndarray:
        """TRUNCATED tosses that rock for ever across a basin boundary (not a spent budget)."""
        return self.final[:, 6] == 2.0


def _vectors(name, x, n):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        a = np.broadcast_to(a, (n, 3))
    a = np.ascontiguousarray(a.reshape(n, 3))
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def launch_arrays(disc: Disc, z, v, n, omega, check: bool = True):
    """Contiguous launch arrays: z (m,), v, n, omega (m, 3); n normalised; with ``check``
    every disc must start above the floor."""
    nn = np.asarray(n, dtype=np.float64)
    m = nn.shape[0] if nn.ndim == 2 else np.asarray(z, dtype=np.float64).reshape(-1).shape[0]
    nn = _vectors("n", nn, m)
    norm = np.linalg.norm(nn, axis=1)
    if not np.all(norm > 0.0):
        raise ValueError("n (the disc axis) must be nonzero")
    nn = np.ascontiguousarray(nn / norm[:, None])
    zz = np.asarray(z, dtype=np.float64).reshape(-1)
    zz = np.ascontiguousarray(np.full(m, float(zz[0])) if zz.shape[0] == 1 else zz)
    if zz.shape[0] != m or not np.all(np.isfinite(zz)):
        raise ValueError("z_drop must be finite, one per launch")
    vv, ww = _vectors("v_drop", v, m), _vectors("omega_drop", omega, m)
    if check and m:
        depth = disc.half_thickness * np.abs(nn[:, 2]) + disc.radius * np.hypot(nn[:, 0], nn[:, 1])
        bad = np.flatnonzero(~(zz > depth))
        if bad.size:
            i = bad[0]
            Launch3D(zz[i], nn[i], vv[i], ww[i]).check(disc)
    return zz, vv, nn, ww


def _friction_flag(mu, friction):
    mu = float(mu)
    if not (math.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu must be a finite number >= 0, got {mu!r}")
    flag = (1 if mu > 0.0 else 0) if friction is None else int(friction)
    if flag not in (0, 1):
        raise ValueError(f"friction must be 0 or 1, got {friction!r}")
    return mu, flag


def run_batch_3d(disc: Disc, z, v, n, omega, numerics: Numerics = Numerics(),
                 check: bool = True, mu: float = 0.0, friction: int | None = None,
                 stop: int = 0) -> BatchResult3D:
    """Toss once per row of ``n`` ((m, 3) axes); ``z`` scalar or (m,), ``v``/``omega`` (3,) or (m, 3).

    ``mu`` > 0: Coulomb friction at impacts (``disc_friction``), the kernel's friction flag 1;
    ``friction`` forces the flag (1 with mu = 0 runs the friction kernel on a frictionless floor).
    ``stop`` = 1 (``params.STOP_FIRST_IMPACT``): Keller's rule, the outcome at the first contact.
    """
    mu, flag = _friction_flag(mu, friction)
    zz, vv, nn, ww = launch_arrays(disc, z, v, n, omega, check)
    # friction couples the axis's azimuth to v_h, but it acts only before the first slide, and
    # only slides skip the azimuth (the symmetry about the vertical) when with_time is off
    params = pack_3d(disc, numerics, with_time=False, mu=mu, stop=stop)
    if flag:
        args = (zz, vv, nn, ww, params, numerics.max_events)
        out, counts, final = _fx_entry(dk.toss_batch_3d_fx, args, (1,))(*args, 1)
    else:
        out, counts, final = first_call("toss_batch_3d", dk.toss_batch_3d, zz, vv, nn, ww, params,
                                        numerics.max_events)
    return BatchResult3D(out, counts[:, 0], counts[:, 1], counts[:, 2], counts[:, 3], counts[:, 5],
                         final, counts[:, 4])


@dataclass(frozen=True)
class Trajectory3D:
    """One 3D toss: outcome, counters and the event trace (row 0 the launch).

    ``state`` is (rows, 13): t, x, y, z, v (3), n (3), L (3); ``event``, ``contact``, ``energy``.
    """

    disc: Disc
    launch: Launch3D
    outcome: Outcome
    state: np.ndarray
    event: np.ndarray
    contact: np.ndarray
    energy: np.ndarray
    impacts: int
    slides: int
    liftoffs: int
    cusps: int
    turns: int
    iterations: int

    @property
    def time(self):
        return self.state[:, dk.G_T]

    @property
    def z(self):
        return self.state[:, dk.G_Z]

    @property
    def n(self):
        return self.state[:, dk.G_NX:dk.G_NZ + 1]

    @property
    def truncated(self) -> bool:
        return self.outcome == Outcome.TRUNCATED

    def summary(self) -> dict:
        """The JSON summary of ``coin-toss simulate`` for a 3D scene."""
        return {"outcome": self.outcome.label, "impacts": self.impacts, "slides": self.slides,
                "liftoffs": self.liftoffs, "cusps": self.cusps, "turns": self.turns,
                "truncated": self.truncated, "n_final": [float(x) for x in self.n[-1]],
                "energy_final": float(self.energy[-1]), "time": float(self.time[-1])}

    def rows(self):
        names = ("time", "x", "y", "z", "vx", "vy", "vz", "nx", "ny", "nz", "Lx", "Ly", "Lz")
        for i in range(self.state.shape[0]):
            d = {k: float(self.state[i, j]) for j, k in enumerate(names)}
            d.update(event=Event(int(self.event[i])).label, contact=int(self.contact[i]),
                     energy=float(self.energy[i]))
            yield d


def new_state_3d(disc: Disc, launch: Launch3D):
    """Fresh 3D kernel state and counters for a launch (used by the trace and the env)."""
    state = np.zeros(N_DSTATE)
    counters = np.zeros(N_DCOUNTERS, np.int64)
    dk.init_state_3d(state, counters, launch.z, *launch.v, *launch.n, *launch.omega, disc.i1, disc.i3)
    return state, counters


def trajectory_3d(disc: Disc, launch: Launch3D, numerics: Numerics = Numerics(), mu: float = 0.0,
                  friction: int | None = None, stop: int = 0) -> Trajectory3D:
    """Run one toss through ``disc_kernel.toss_3d`` with a full trace (slide times and azimuths
    integrated). ``mu``, ``friction``, ``stop`` as in ``run_batch_3d``."""
    mu, flag = _friction_flag(mu, friction)
    launch.check(disc)
    state, counters = new_state_3d(disc, launch)
    log = np.empty((numerics.max_events + 2, dk.N_GLOG))
    params = pack_3d(disc, numerics, mu=mu, stop=stop)
    if flag:
        args = (state, counters, params, numerics.max_events, log)
        code, rows = _fx_entry(dk.toss_3d_fx, args, (1,))(*args, 1)
    else:
        code, rows = first_call("toss_3d", dk.toss_3d, state, counters, params, numerics.max_events, log)
    log = log[:rows]
    return Trajectory3D(disc, launch, Outcome(int(code)), log[:, :13].copy(),
                        log[:, dk.G_EVENT].astype(np.int8), log[:, dk.G_CONTACT].astype(np.int8),
                        log[:, dk.G_ENERGY].copy(), int(counters[C_IMPACTS]), int(counters[C_SLIDES]),
                        int(counters[C_LIFTOFFS]), int(counters[C_CUSPS]), int(counters[C_TURNS]),
                        int(counters[C_ITERATIONS]))


def planar_launches(theta, z_drop, v_drop=0.0, omega_drop=0.0):
    """The 2D launches (theta_d, Z_d, V_d, omega_d) embedded in 3D (``Launch3D.planar``):
    returns (z, v, n, omega) arrays for ``run_batch_3d``."""
    theta = np.asarray(theta, dtype=np.float64).reshape(-1)
    m = theta.shape[0]
    n = np.stack([np.sin(theta), np.zeros(m), np.cos(theta)], axis=1)
    v = np.zeros((m, 3))
    v[:, 2] = v_drop
    om = np.zeros((m, 3))
    om[:, 1] = omega_drop
    return np.broadcast_to(np.asarray(z_drop, dtype=np.float64), (m,)).copy(), v, n, om


def random_planar_drops(beta, n, z_max, v_max=0.0, omega_max=0.0, seed=0):
    """(theta, z, v, omega) of n random 2D drops for the planar-reduction comparisons:
    theta_d uniform in [0, pi), Z_d uniform in [1, z_max] (raised above the lowest corner),
    V_d and omega_d uniform in [-v_max, v_max] and [-omega_max, omega_max]."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, np.pi, n)
    z = rng.uniform(1.0, z_max, n)
    z = np.maximum(z, np.maximum(np.abs(np.sin(theta + beta)), np.abs(np.sin(theta - beta))) + 1e-9)
    return theta, z, rng.uniform(-v_max, v_max, n), rng.uniform(-omega_max, omega_max, n)
