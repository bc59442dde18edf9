"""Independent re-derivations used by the physics tests (plain numpy, not the kernel)."""

import math

import numpy as np

from coin_env.physics import Event


def corner(theta, beta, c):
    j1 = 1.0 if c >= 2 else -1.0
    j2 = 1.0 if c % 2 == 1 else -1.0
    return j1 * math.sin(theta + j2 * beta), j1 * math.cos(theta + j2 * beta)


def lowest_corner_height(z, theta, beta):
    return min(z + corner(theta, beta, c)[0] for c in range(4))


def impacts_with_pre_state(tr):
    """Yield (pre, post, corner) for impacts reached by free flight from the previous event.

    The pre-impact state is the previous event's state flown forward in closed form
    (eqs. 3-5), so these checks exercise flight and impact independently of the kernel.
    """
    for i in range(1, len(tr.time)):
        if tr.event[i] != Event.IMPACT or tr.event[i - 1] == Event.SLIDE_START:
            continue
        dt = tr.time[i] - tr.time[i - 1]
        v_pre = tr.v[i - 1] - dt
        om_pre = tr.omega[i - 1]
        theta = tr.theta[i - 1] + om_pre * dt
        pre = dict(v=v_pre, omega=om_pre, theta=theta, energy=tr.energy[i - 1])
        post = dict(v=tr.v[i], omega=tr.omega[i], theta=tr.theta[i], energy=tr.energy[i])
        yield pre, post, int(tr.corner[i])


def energy(z, v, omega, k):
    return z + 0.5 * v * v + 0.5 * k * k * omega * omega


def unit_interval_draws(seed, n):
    return np.random.default_rng(seed).uniform(0.0, math.pi, n)
