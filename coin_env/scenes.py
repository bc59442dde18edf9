"""Scenes: a coin, a floor, a launch and the rules of a toss, validated in one place.

A ``Scene`` (frozen dataclasses ``Body``, ``Floor``, ``Launch``, ``Rules``: the sections,
in ``scene_parts``) loads from
TOML (``Scene.from_toml``), a dict (``Scene.from_dict``), a preset name or a file
(``Scene.load``), round-trips (``Scene.from_dict(s.to_dict()) == s``,
``Scene.from_toml(s.to_toml()) == s``) and runs on the kernel specialised on its
effects (``simulate_scene``). Invalid fields raise ``ValueError`` naming the field,
e.g. ``floor.gamma must be in [0, 1], got 1.5``.

Units are the paper's (Sec. II): g = 1, m = 1, half-diagonal of the cross-section = 1;
lengths given in mm (``s1_mm``, ``s2_mm``, ``drop_height_mm``) are converted through the
half-diagonal sqrt(s1^2 + s2^2)/2. Speeds are in sqrt(g x half-diagonal).

Effects (each a compile-time specialisation of the one kernel, ``physics/kernel.py``):

``floor.gamma``
    a number (the paper's constant gamma) or ``{law = "power", gamma0, v_ref, exponent}``:
    gamma(v) = min(1, gamma0 (|U'|/v_ref)^-exponent), |U'| the striking corner's
    pre-impact normal speed. exponent = 0 reproduces constant gamma0 bit for bit.
    With exponent > 0, gamma -> 1 at low speed: slow contacts become elastic and only
    the bounce-accumulation threshold (Numerics.slide_tol) ends them.
``floor.mu``
    Coulomb friction (``physics/friction.py``), with the horizontal velocity Vx in the
    state. At impacts it is impulse-based: the normal impulse from the restitution
    law, then a tangential impulse that sticks if at most mu times the normal impulse
    is needed, else slips with |Pt| = mu Pn against the slip. While a corner stays on
    the floor it sticks (pivots) or slips, integrated in time with the stick/slip
    transitions located; two corners on the floor glide flat to rest, or tip over the
    leading corner when mu Z > |y| (on the edge: mu > tan beta). The stop rules use the
    total energy E + Vx^2/2. mu must stay below the Painleve bound painleve_mu(k)
    (1.118 for k = 0.5), above which rigid sliding with friction is ill-posed. Every
    toss starts with Vx = 0. mu = 0 uses the frictionless kernel.
``rules.stop``
    "energy" (paper: stop once E < 1), "first-impact" (Keller, ref. 3: classify by theta
    at the first contact) or "rest" (follow the coin until E <= E_rest + rest_tol, with
    E_rest = cos(beta) on edge and sin(beta) flat: for rendering).
``rules.cusp``
    What happens when a slide reaches a cusp of the collision line (two corners on
    the floor). "paper": the corner coming into contact strikes alone (Sec. II; at
    the flat cusp a run of zero-time impacts on alternating corners follows).
    "simultaneous": it strikes together with the corner resting on the floor,
    Newton's law at both contacts (``impact.two_point_impulse``); at the edge cusp,
    where the resting corner would lift anyway, this is the paper's rule.
    "plastic": a perfectly plastic two-point contact, the coin stops dead
    (V = omega = 0), so a slide that reaches the edge cusp ends on edge.
    The paper says Feldberg et al. (ref. 7, beta = pi/4) continue "differently" but
    not how, and ref. 7 is not available here: neither alternative is claimed to
    be Feldberg's rule.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from .launches import check_floor, draw_launch
from .physics import Coin, Numerics
from .physics.friction import painleve_mu
from .physics.params import LAW_CONSTANT, LAW_POWER, check_launch_range
from .physics.simulate import BatchResult, run_batch_fx, trajectory_fx
from .presets import HAND_DROP, HAND_DROP_TEXT, PRESETS, list_presets  # noqa: F401  (re-exported)
from .scene_parts import (CUSP_RULES, STOP_RULES, _PAPER_THETA, _SECTIONS,  # noqa: F401 (re-exported)
                          Body, Dist, Floor, Launch, PowerLaw, Rules, _check_keys, _set)

__all__ = ["Body", "Floor", "PowerLaw", "Launch", "Dist", "Rules", "Scene", "PRESETS",
           "list_presets", "simulate_scene", "scene_trajectory", "scene_dict"]

@dataclass(frozen=True)
class Scene:
    """A toss: ``body``, ``floor``, ``launch``, ``rules``, with a ``name`` and ``citation``."""

    body: Body
    floor: Floor = field(default_factory=Floor)
    launch: Launch = field(default_factory=lambda: Launch(z_drop=1e4))
    rules: Rules = field(default_factory=Rules)
    name: str = ""
    citation: str = ""
    disc: object = None       # a ``scene3d.DiscSpec`` (or its dict): toss the 3D disc

    def __post_init__(self):
        from .scene3d import DiscSpec, check_scene
        if isinstance(self.disc, dict):
            _set(self, "disc", DiscSpec.from_dict(self.disc))
        if not (self.disc is None or isinstance(self.disc, DiscSpec)):
            raise ValueError(f"disc must be a table (dict), got {self.disc!r}")
        for sec, cls in _SECTIONS.items():
            if not isinstance(getattr(self, sec), cls):
                raise ValueError(f"{sec} must be a {cls.__name__}, got {getattr(self, sec)!r}")
        for s in ("name", "citation"):
            if not isinstance(getattr(self, s), str):
                raise ValueError(f"{s} must be a string, got {getattr(self, s)!r}")
        if self.launch.drop_height_mm is not None and self.body.s1_mm is None:
            raise ValueError("launch.drop_height_mm needs body.s1_mm and body.s2_mm "
                             "(the half-diagonal converts mm to Z_d)")
        check_floor(self.body.tip_angle, self.launch.theta, self.launch_dists()["z_drop"])
        Coin(self.body.tip_angle, self.floor.gamma0, self.body.k)   # cross-checks
        dists = self.launch_dists()
        check_launch_range(self.body.k, *(dists[k].largest_drawn() for k in ("z_drop", "v_drop", "omega_drop")))
        mu_max = painleve_mu(self.body.k)
        if not self.floor.mu < mu_max:
            raise ValueError(f"floor.mu must be < {mu_max:.4g} for k = {self.body.k:g} (above it the "
                             f"Painleve paradox leaves sliding with friction ill-posed), got {self.floor.mu!r}")
        check_scene(self)

    # --- derived ---------------------------------------------------------------------
    @property
    def z_drop(self) -> float:
        """Z_d in half-diagonals (from ``drop_height_mm`` if given that way); a fixed value only."""
        z = self.launch_dists()["z_drop"]
        if not z.is_fixed:
            raise ValueError(f"launch.z_drop is a distribution ({z.describe()} half-diagonals); "
                             "this needs a fixed drop height (draw launches with Scene.draw_launch)")
        return z.value

    def launch_dists(self) -> dict:
        """{theta, z_drop, v_drop, omega_drop} as ``Dist``, Z_d in half-diagonals."""
        la = self.launch
        if la.z_drop is not None:
            z = Dist.parse("launch.z_drop", la.z_drop)
        else:
            z = Dist.parse("launch.drop_height_mm", la.drop_height_mm).scaled(self.body.half_diagonal_mm)
        return {"theta": la.theta, "z_drop": z, "v_drop": Dist.parse("launch.v_drop", la.v_drop),
                "omega_drop": Dist.parse("launch.omega_drop", la.omega_drop)}

    @property
    def fixed_launch(self) -> bool:
        """Whether Z_d, V_d and omega_d are fixed (theta_d may be drawn)."""
        return all(d.is_fixed for k, d in self.launch_dists().items() if k != "theta")

    def coin(self) -> Coin:
        """The physics ``Coin`` (for a power law, gamma is gamma0)."""
        return Coin(self.body.tip_angle, self.floor.gamma0, self.body.k)

    def numerics(self) -> Numerics:
        r = self.rules
        return Numerics(contact_tol=r.contact_tol, slide_tol=r.slide_tol, max_events=r.max_events,
                        max_iter=r.max_iter, friction_tol=r.friction_tol)

    def flags(self) -> dict:
        """Kernel flags and effect parameters for ``run_batch_fx`` / ``trajectory_fx``."""
        g = self.floor.gamma
        power = isinstance(g, PowerLaw)
        return dict(stop=STOP_RULES[self.rules.stop], law=LAW_POWER if power else LAW_CONSTANT,
                    friction=1 if self.floor.mu > 0.0 else 0, cusp=CUSP_RULES[self.rules.cusp],
                    mu=self.floor.mu, v_ref=g.v_ref if power else 1.0,
                    exponent=g.exponent if power else 0.0, rest_tol=self.rules.rest_tol)

    def draw_theta(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n drop angles theta_d, shape (n,), from ``rng`` (theta_d only; see ``draw_launch``)."""
        return np.broadcast_to(self.launch.theta.draw(int(n), rng), (int(n),)).astype(float)

    def draw_launch(self, n: int, rng: np.random.Generator) -> dict:
        """n launches from ``rng``: {theta: (n,), z_drop, v_drop, omega_drop: (n,) or a float}.

        theta_d is drawn first, then each random one of Z_d, V_d, omega_d (``launches``):
        with only theta_d random this is exactly ``draw_theta``'s stream.
        """
        out = draw_launch(self.launch_dists(), int(n), rng)
        out["theta"] = np.broadcast_to(out["theta"], (int(n),)).astype(float)
        return out

    def replace(self, **sections) -> "Scene":
        return replace(self, **sections)

    # --- (de)serialisation -------------------------------------------------------------
    def to_dict(self) -> dict:
        out = {}
        if self.name:
            out["name"] = self.name
        if self.citation:
            out["citation"] = self.citation
        for sec in _SECTIONS:
            obj = getattr(self, sec)
            d = {}
            for f in fields(obj):
                v = getattr(obj, f.name)
                if v is None:
                    continue
                if isinstance(v, PowerLaw):
                    v = v.to_dict()
                elif isinstance(v, Dist):
                    v = "uniform" if v == _PAPER_THETA else v.to_value()
                d[f.name] = v
            out[sec] = d
        if self.disc is not None:
            out["disc"] = self.disc.to_dict()
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Scene":
        """From a dict of sections (as TOML gives). ``body`` and ``launch`` are required: a
        scene says its drop height (``launch.z_drop`` or ``launch.drop_height_mm``); the
        default Z_d = 1e4 is for the Python constructor only. A ``disc`` section makes it a
        3D scene (``coin_env.scene3d``)."""
        _check_keys("scene", d, ("name", "citation", *_SECTIONS, "disc"))
        kw = {}
        for sec, scls in _SECTIONS.items():        # in order: the first bad section is named
            if sec not in d and sec in ("body", "launch"):
                what = ("body.beta (or body.s1_mm and body.s2_mm)" if sec == "body"
                        else "launch.z_drop (half-diagonals) or launch.drop_height_mm")
                raise ValueError(f"[{sec}] is required: give {what}")
            if sec in d:
                allowed = tuple(f.name for f in fields(scls))
                _check_keys(sec, d[sec], allowed)
                kw[sec] = scls(**d[sec])
        return cls(name=d.get("name", ""), citation=d.get("citation", ""), disc=d.get("disc"), **kw)

    def to_toml(self) -> str:
        """TOML text (written by hand; read back by ``from_toml``)."""
        d = self.to_dict()
        lines = []
        for key in ("name", "citation"):
            if key in d:
                lines.append(f"{key} = {_toml_value(d[key])}")
        for sec in (*_SECTIONS, "disc"):
            if sec not in d:
                continue
            lines.append("")
            lines.append(f"[{sec}]")
            for k, v in d[sec].items():
                lines.append(f"{k} = {_toml_value(v)}")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_toml(cls, text_or_path) -> "Scene":
        """From TOML text or a path to a .toml file (errors then name the file)."""
        if isinstance(text_or_path, Path) or (isinstance(text_or_path, str)
                                              and text_or_path.endswith(".toml")
                                              and "\n" not in text_or_path):
            return cls.load(Path(text_or_path))
        return cls.from_dict(_parse_toml(text_or_path, "scene TOML"))

    @classmethod
    def load(cls, x) -> "Scene":
        """A ``Scene``, a dict, a preset name or a path to a .toml file.

        Raises
        ------
        ValueError
            Naming the file for a file that is missing, a directory, unreadable, not
            UTF-8 text, not TOML, or whose fields are invalid.
        """
        if isinstance(x, Scene):
            return x
        if isinstance(x, dict):
            return cls.from_dict(x)
        d, where = scene_dict(x)
        if where is None:
            return cls.from_dict(d)
        try:
            return cls.from_dict(d)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def scene_dict(x) -> tuple[dict, str | None]:
    """The raw dict of a preset name or a .toml path, unvalidated, and the file's
    description for error messages (``None`` for a preset)."""
    import copy
    s = str(x)
    if not isinstance(x, Path) and s in PRESETS:
        return copy.deepcopy(PRESETS[s]), None
    path = Path(s)
    if not (s.endswith(".toml") or path.exists()):
        raise ValueError(f"scene must be a preset ({', '.join(PRESETS)}) or a .toml file, got {s!r}")
    where = f"scene file {s!r}"
    if path.is_dir():
        raise ValueError(f"{where} is a directory, not a TOML file")
    if not path.exists():
        raise ValueError(f"{where} not found")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{where} cannot be read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where} is not UTF-8 text (byte {exc.start}): is it a binary file?") from None
    return _parse_toml(text, where), where


def _parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{where}: invalid TOML: {exc}") from None
    except RecursionError:
        raise ValueError(f"{where}: invalid TOML: nested too deeply") from None


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        r = repr(v)
        return r if ("." in r or "e" in r or "n" in r) else r + ".0"
    if isinstance(v, str):
        esc = v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{esc}"'
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"cannot write {v!r} as TOML")


# --- running -----------------------------------------------------------------------

def simulate_scene(scene, n: int, seed=None) -> BatchResult:
    """Toss a scene ``n`` times with launches drawn from ``np.random.default_rng(seed)``.

    Runs ``physics.simulate.run_batch_fx``, the kernel specialised on the scene's
    effects. For the paper's scene the launches and outcomes equal
    ``run_batch(scene.coin(), rng.uniform(0, pi, n), z_drop)`` bit for bit.
    """
    scene = Scene.load(scene)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    if scene.disc is not None:
        from . import scene3d
        return scene3d.simulate(scene, n, rng)
    la = scene.draw_launch(n, rng)
    return run_batch_fx(scene.coin(), la["theta"], la["z_drop"], la["v_drop"], la["omega_drop"],
                        scene.numerics(), check=False, **scene.flags())


def scene_trajectory(scene, theta_drop: float | None = None, with_vx: bool = False):
    """One toss of a scene with its event trace (``trajectory_fx``); theta_d defaults to the
    scene's fixed angle. Returns a ``Trajectory`` (and the final Vx if ``with_vx``)."""
    from .physics import Launch as PhysLaunch
    scene = Scene.load(scene)
    if scene.disc is not None:
        from . import scene3d
        tr = scene3d.trajectory(scene, theta_drop)
        return (tr, 0.0) if with_vx else tr
    if theta_drop is None:
        if not scene.launch.theta.is_fixed:
            raise ValueError("theta_drop is required unless launch.theta is fixed")
        theta_drop = scene.launch.theta.value
    la = scene.launch
    for name in ("v_drop", "omega_drop"):
        if isinstance(getattr(la, name), Dist):
            raise ValueError(f"launch.{name} is a distribution; one traced toss needs a fixed value")
    tr, vx = trajectory_fx(scene.coin(), PhysLaunch(scene.z_drop, theta_drop, la.v_drop, la.omega_drop),
                           scene.numerics(), **scene.flags())
    return (tr, vx) if with_vx else tr
