"""The 3D disc in scenes: the ``[disc]`` section, its launch distributions, and its runs.

A scene with a ``[disc]`` section tosses the 3D disc (``physics/disc_kernel.py``) instead
of the 2D rectangle; everything else (body, floor, launch, rules) keeps its meaning:
beta and gamma as in 2D, ``launch.theta`` the tilt of the axis in the x-z plane,
``launch.v_drop`` the vertical speed, ``launch.omega_drop`` the rate about y (the 2D
omega). The section adds:

``orientation``
    "plane" (the paper's vertical plane: n = (sin theta_d, 0, cos theta_d)), "tilt" (that
    plane with a Gaussian out-of-plane tilt of standard deviation ``tilt`` rad), or
    "sphere" (n uniform on the sphere; theta_d is not used).
``omega`` / ``omega_sd`` / ``spin``
    angular velocity (space frame, 3-vector) added to omega_drop y-hat; an isotropic
    Gaussian spread with standard deviation ``omega_sd`` per component; an axial spin
    ``spin`` along n.
``i1`` / ``i3``
    the moments of inertia per unit mass (default: a uniform solid cylinder).

``floor.mu`` > 0 adds Coulomb friction at the impacts of the bouncing phase
(``physics/disc_friction.py``; docs/disc3d.md).

Units: g = 1, m = 1, half-diagonal 1; rates in sqrt(g / half-diagonal).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

ORIENTATIONS = ("plane", "tilt", "sphere")


def _num(name, x, lo=None, optional=False):
    if x is None and optional:
        return None
    if isinstance(x, bool):
        raise ValueError(f"disc.{name} must be a number, got {x!r}")
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"disc.{name} must be a number, got {x!r}") from None
    if not math.isfinite(v) or (lo is not None and not v >= lo):
        where = f" >= {lo:g}" if lo is not None else ""
        raise ValueError(f"disc.{name} must be a finite number{where}, got {x!r}")
    return v


@dataclass(frozen=True)
class DiscSpec:
    """The ``[disc]`` scene section (see the module docstring)."""

    orientation: str = "plane"
    tilt: float = 0.0
    omega: tuple = (0.0, 0.0, 0.0)
    omega_sd: float = 0.0
    spin: float = 0.0
    i1: float | None = None
    i3: float | None = None

    def __post_init__(self):
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"disc.orientation must be one of {', '.join(map(repr, ORIENTATIONS))}, "
                             f"got {self.orientation!r}")
        object.__setattr__(self, "tilt", _num("tilt", self.tilt, 0.0))
        om = self.omega
        if not isinstance(om, (list, tuple)) or len(om) != 3:
            raise ValueError(f"disc.omega must be a list of 3 numbers, got {om!r}")
        object.__setattr__(self, "omega", tuple(_num(f"omega[{i}]", x) for i, x in enumerate(om)))
        object.__setattr__(self, "omega_sd", _num("omega_sd", self.omega_sd, 0.0))
        object.__setattr__(self, "spin", _num("spin", self.spin))
        for k in ("i1", "i3"):
            v = _num(k, getattr(self, k), optional=True)
            if v is not None and not v > 0.0:
                raise ValueError(f"disc.{k} must be > 0, got {v!r}")
            object.__setattr__(self, k, v)

    @property
    def planar(self) -> bool:
        """True if every launch lies in the vertical plane (the 2D model's launches)."""
        return (self.orientation == "plane" and self.omega_sd == 0.0 and self.spin == 0.0
                and self.omega[0] == 0.0 and self.omega[2] == 0.0)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["omega"] = list(self.omega)
        return {k: v for k, v in d.items() if v is not None}

    @classmethod
    def from_dict(cls, d) -> "DiscSpec":
        if not isinstance(d, dict):
            raise ValueError(f"disc must be a table (dict), got {d!r}")
        allowed = ("orientation", "tilt", "omega", "omega_sd", "spin", "i1", "i3")
        extra = sorted(set(d) - set(allowed))
        if extra:
            raise ValueError(f"disc: unknown field(s) {', '.join(extra)} (allowed: {', '.join(allowed)})")
        return cls(**d)


def check_scene(scene) -> None:
    """Raise ``ValueError`` for scene fields the 3D disc does not model (yet)."""
    if scene.disc is None:
        return
    if scene.rules.stop not in ("energy", "first-impact"):
        raise ValueError("rules.stop: the 3D disc has the energy and first-impact stop rules "
                         "('rest' is 2D only: a frictionless spinning disc need never come to rest)")
    if scene.rules.cusp != "paper":
        raise ValueError("rules.cusp: the 3D disc has its own degenerate-contact rule, the paper's "
                         "generalised (docs/disc3d.md); 'simultaneous' and 'plastic' are 2D only")
    z = scene.launch_dists()["z_drop"]          # a value or a law (checked above for the plane)
    if scene.disc.orientation != "plane" and not z.support()[0] > 1.0:
        got = repr(z.value) if z.is_fixed else f"{z.describe()}, lowest value {z.support()[0]:g}"
        raise ValueError(f"launch.z_drop must be > 1 for every launch of a random 3D orientation, got {got}")


def disc_of(scene):
    """The physics ``Disc`` of a 3D scene."""
    from .physics.disc_params import Disc
    from .scenes import PowerLaw
    g = scene.floor.gamma
    if isinstance(g, PowerLaw):
        return Disc(scene.body.tip_angle, g.gamma0, scene.disc.i1, scene.disc.i3, g.v_ref, g.exponent)
    return Disc(scene.body.tip_angle, scene.floor.gamma0, scene.disc.i1, scene.disc.i3)


def stop_of(scene) -> int:
    """The 3D kernel's stop flag of a scene: 0 the energy rule, 1 Keller's first impact."""
    return 1 if scene.rules.stop == "first-impact" else 0


def draw_launches(scene, m: int, rng: np.random.Generator, dists: dict | None = None):
    """(z, v, n, omega) arrays of m launches of a 3D scene, drawn with ``rng``; ``dists`` is
    ``scene.launch_dists()`` if the caller keeps it (the envs: one parse per env, not per launch).

    The drawing order (each block of m values from ``rng``; a fixed quantity draws nothing):

    1. the axis: theta_d (``Scene.draw_theta``, exactly as in 2D), or for orientation
       "sphere" n_z ~ U[-1, 1) then the azimuth ~ U[0, 2 pi);
    2. Z_d, V_d, omega_d where the scene gives them a law (``launches.Dist``), in that
       order -- with 1. this is the 2D ``Scene.draw_launch`` stream, so a planar 3D scene
       draws exactly the launches of its 2D scene;
    3. the out-of-plane tilt (orientation "tilt"), then the angular-velocity spread.

    A scene with fixed Z_d, V_d and omega_d draws exactly what it drew before launch laws
    were allowed in 3D (tests/test_scene3d_launches.py). The draws belong to the batch's own
    generator, so, as in 2D, the launches do not depend on the executor.
    """
    dists = scene.launch_dists() if dists is None else dists
    return _assemble(scene.disc, m, *launch_variates(scene, rng, dists, m))


def launch_variates(scene, rng: np.random.Generator, dists: dict, m: int = 1):
    """The random numbers of m launches (``draw_launches``'s order), before ``assemble_launches``:
    (axis, (Z_d, V_d, omega_d), tilt or None, spread or None); a fixed value stays a scalar."""
    spec = scene.disc
    if spec.orientation == "sphere":
        axis = (rng.uniform(-1.0, 1.0, m), rng.uniform(0.0, 2.0 * math.pi, m))
    else:
        axis = (scene.draw_theta(m, rng),)
    laws = tuple(dists[k].draw(m, rng) for k in ("z_drop", "v_drop", "omega_drop"))
    psi = rng.normal(0.0, spec.tilt, m) if spec.orientation == "tilt" and spec.tilt > 0.0 else None
    spread = rng.normal(0.0, spec.omega_sd, (m, 3)) if spec.omega_sd > 0.0 else None
    return axis, laws, psi, spread


def assemble_launches(scene, parts: list):
    """(z, v, n, omega) of the launches whose ``launch_variates`` (one launch each) are ``parts``,
    in one vectorised pass: the same element-wise float operations as ``draw_launches`` on
    each launch alone (so the values are those of len(parts) calls of draw_launches(scene, 1,
    rng); the vector env draws its sub-envs' launches ahead this way)."""
    def cat(xs):
        return None if xs[0] is None else np.concatenate(xs)
    axis = tuple(cat([p[0][j] for p in parts]) for j in range(len(parts[0][0])))
    laws = tuple(parts[0][1][j] if np.ndim(parts[0][1][j]) == 0 else cat([p[1][j] for p in parts])
                 for j in range(3))
    return _assemble(scene.disc, len(parts), axis, laws, cat([p[2] for p in parts]),
                     cat([p[3] for p in parts]))


def _assemble(spec, m, axis, laws, psi, spread):
    """(z, v, n, omega) arrays from the variates of m launches (``launch_variates``)."""
    z_drop, v_drop, omega_drop = laws
    if spec.orientation == "sphere":
        nz, phi = axis
        sa = np.sqrt(1.0 - nz * nz)
        n = np.stack([sa * np.cos(phi), sa * np.sin(phi), nz], axis=1)
    else:
        theta, = axis
        if psi is None:
            psi = np.zeros(m)
        n = np.stack([np.sin(theta) * np.cos(psi), np.sin(psi), np.cos(theta) * np.cos(psi)], axis=1)
    omega = np.tile(np.asarray(spec.omega, dtype=np.float64), (m, 1))
    omega[:, 1] += omega_drop
    if spread is not None:
        omega += spread
    if spec.spin != 0.0:
        omega += spec.spin * n
    v = np.zeros((m, 3))
    v[:, 2] = v_drop
    z = np.full(m, z_drop) if np.ndim(z_drop) == 0 else np.asarray(z_drop, dtype=np.float64)
    return z, v, np.ascontiguousarray(n), np.ascontiguousarray(omega)


def run_launches(scene, z, v, n, omega):
    """``run_batch_3d`` of a 3D scene on given launch arrays."""
    from .physics.disc_simulate import run_batch_3d
    return run_batch_3d(disc_of(scene), z, v, n, omega, scene.numerics(), check=False, mu=scene.floor.mu,
                        stop=stop_of(scene))


def simulate(scene, m: int, rng: np.random.Generator):
    """m tosses of a 3D scene (``BatchResult3D``)."""
    return run_launches(scene, *draw_launches(scene, m, rng))


def planar_edges(scene, theta):
    """Tosses of a planar 3D scene dropped at the angles theta (the importance sampler's indicator)."""
    from .physics.disc_simulate import planar_launches
    z, v, n, om = planar_launches(theta, scene.z_drop, scene.launch.v_drop, scene.launch.omega_drop)
    om[:, 1] += scene.disc.omega[1]
    return run_launches(scene, z, v, n, om)


def trajectory(scene, theta_drop: float | None = None):
    """One toss of a 3D scene with its trace; for orientation "plane", theta_d defaults to the
    scene's fixed angle (and Z_d, V_d, omega_d must be fixed, as for a 2D trace); other
    orientations draw one launch from seed 0 (``draw_launches``, launch laws included)."""
    from .physics.disc_params import Launch3D
    from .physics.disc_simulate import trajectory_3d
    if theta_drop is not None or scene.disc.orientation == "plane":
        for name, d in scene.launch_dists().items():
            if name != "theta" and not d.is_fixed:
                raise ValueError(f"launch.{name} is a distribution; one traced toss needs a fixed value")
        if theta_drop is None:
            if not scene.launch.theta.is_fixed:
                raise ValueError("theta_drop is required unless launch.theta is fixed")
            theta_drop = scene.launch.theta.value
        launch = Launch3D.planar(scene.z_drop, theta_drop, scene.launch.v_drop, scene.launch.omega_drop)
        launch = Launch3D(launch.z, launch.n, launch.v,
                          tuple(np.asarray(launch.omega) + np.asarray(scene.disc.omega)
                                + scene.disc.spin * np.asarray(launch.n)))
    else:
        z, v, n, om = draw_launches(scene, 1, np.random.default_rng(0))
        launch = Launch3D(float(z[0]), tuple(n[0]), tuple(v[0]), tuple(om[0]))
    return trajectory_3d(disc_of(scene), launch, scene.numerics(), mu=scene.floor.mu, stop=stop_of(scene))


_MT = "Murray & Teare, Phys. Rev. E 48, 2547 (1993)"
_NICKEL_BODY = {"s1_mm": 1.96, "s2_mm": 21.21, "aspect": 0.092, "tip_over": 0.04}

PRESETS_3D = {
    "paper-fig3-3d": {
        "name": "paper-fig3-3d", "citation": f"{_MT}, Fig. 3 as a 3D disc in its vertical plane, with "
                                             "I1 = k^2 = 0.25 (the 2D trace, event for event)",
        "body": {"beta": 0.4, "k": 0.5}, "floor": {"gamma": 0.8}, "launch": {"z_drop": 4.0, "theta": 1.489},
        "disc": {"orientation": "plane", "i1": 0.25}},
    "nickel-3d": {
        "name": "nickel-3d", "citation": f"{_MT}, Sec. IV nickel (beta = 0.04, gamma = 0.4, Z_d = 1e4) as a "
                                         "uniform 3D disc: the paper's launch plane with a 0.05 rad "
                                         "out-of-plane tilt and a 0.05 angular-velocity spread",
        "body": _NICKEL_BODY, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "tilt", "tilt": 0.05, "omega_sd": 0.05}},
    "nickel-3d-plane": {
        "name": "nickel-3d-plane", "citation": f"{_MT}, Sec. IV nickel as a 3D disc launched in the paper's "
                                               "plane (the 2D model with k^2 = I1)",
        "body": _NICKEL_BODY, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "plane"}},
    "nickel-3d-sphere": {
        "name": "nickel-3d-sphere", "citation": f"{_MT}, Sec. IV nickel as a 3D disc with its axis uniform "
                                                "on the sphere and a 0.05 angular-velocity spread",
        "body": _NICKEL_BODY, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "sphere", "omega_sd": 0.05}},
    "pound-3d": {
        "name": "pound-3d", "citation": f"{_MT}, Sec. IV pound (beta = 0.14, gamma = 0.4, Z_d = 1e4) as a 3D "
                                        "disc, tilt 0.05 rad, angular-velocity spread 0.05",
        "body": {"beta": 0.14}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "tilt", "tilt": 0.05, "omega_sd": 0.05}},
    "nut-GH-15cm-3d": {
        "name": "nut-GH-15cm-3d", "citation": f"{_MT}, Tables I-II nut G,H (beta = 0.23) dropped 15 cm "
                                              "(Z_d = 22), as a 3D disc with its axis uniform on the sphere: "
                                              "the MuJoCo comparison of issue 13",
        "body": {"beta": 0.23}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 22.0},
        "disc": {"orientation": "sphere"}},
    "keller-3d": {
        "name": "keller-3d", "citation": "J. B. Keller, Am. Math. Mon. 93, 191 (1986) (ref. 3) in 3D: classify "
                                         "at the first impact; axis uniform on the sphere, no spin, so the "
                                         "disc lands at its launch tilt and P_e = sin(beta) exactly",
        "body": {"beta": 0.1}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 10.0},
        "disc": {"orientation": "sphere"}, "rules": {"stop": "first-impact"}},
    # Coulomb friction at impacts (disc_friction.py), mu = 0.3 of the 2D friction presets
    # (vulovic-prange, the docs/scenes.md friction table); the slides stay frictionless
    "nickel-3d-mu": {
        "name": "nickel-3d-mu", "citation": f"{_MT}, Sec. IV nickel as nickel-3d (tilt 0.05 rad, angular-"
                                            "velocity spread 0.05) with Coulomb friction mu = 0.3 at impacts",
        "body": _NICKEL_BODY, "floor": {"gamma": 0.4, "mu": 0.3}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "tilt", "tilt": 0.05, "omega_sd": 0.05}},
    "nickel-3d-sphere-mu": {
        "name": "nickel-3d-sphere-mu", "citation": f"{_MT}, Sec. IV nickel as nickel-3d-sphere (axis uniform "
                                                   "on the sphere, spread 0.05) with friction mu = 0.3 at impacts",
        "body": _NICKEL_BODY, "floor": {"gamma": 0.4, "mu": 0.3}, "launch": {"z_drop": 1e4},
        "disc": {"orientation": "sphere", "omega_sd": 0.05}},
    "nut-GH-15cm-3d-mu": {
        "name": "nut-GH-15cm-3d-mu", "citation": f"{_MT}, Tables I-II nut G,H dropped 15 cm as nut-GH-15cm-3d "
                                                 "(axis uniform on the sphere) with friction mu = 0.3 at impacts",
        "body": {"beta": 0.23}, "floor": {"gamma": 0.4, "mu": 0.3}, "launch": {"z_drop": 22.0},
        "disc": {"orientation": "sphere"}},
}


# --- command-line helpers (called by coin_env/cli.py for 3D scenes) -------------------------

def cli_simulate(scene, theta, trace_path=None):
    """(summary dict, text) of one 3D toss; writes its event trace as CSV to ``trace_path``."""
    import csv
    tr = trajectory(scene, theta)
    if trace_path:
        rows = list(tr.rows())
        with open(trace_path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            for row in rows:
                w.writerow({k: (repr(float(v)) if isinstance(v, float) else v) for k, v in row.items()})
    s = tr.summary()
    n = s["n_final"]
    text = (f"outcome {s['outcome']}  impacts {s['impacts']}  slides {s['slides']}  lift-offs "
            f"{s['liftoffs']}  turns {s['turns']}  truncated {s['truncated']}\n"
            f"n_final ({n[0]:.9g}, {n[1]:.9g}, {n[2]:.9g})  energy_final {s['energy_final']:.12g}  "
            f"time {s['time']:.12g}")
    return s, text


def bench_runners(scene, tosses, seed=0):
    """(scene_run, raw_run, extra) for ``coin-toss bench`` on a 3D scene: ``scene_run(n)`` tosses
    the first n of ``tosses`` launches, ``raw_run(n)`` the 2D paper kernel (k^2 = I1) at
    theta_d = arccos(n_z) of the same launches."""
    from .physics import Coin, run_batch
    launches = draw_launches(scene, tosses, np.random.default_rng(seed))
    theta = np.arccos(np.clip(launches[2][:, 2], -1.0, 1.0))
    z_drop = launches[0]
    disc = disc_of(scene)
    coin = Coin(disc.beta, disc.gamma, math.sqrt(disc.i1))
    num = scene.numerics()

    def scene_run(n=tosses):
        return run_launches(scene, *(a[:n] for a in launches))

    def raw_run(n=tosses):
        return run_batch(coin, theta[:n], z_drop[:n], numerics=num, check=False)

    return scene_run, raw_run, {"raw_kernel": "2D paper kernel, k^2 = I1, theta_d = arccos(n_z)"}
