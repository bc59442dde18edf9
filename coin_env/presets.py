"""The scene presets: the paper's coins, nuts and figures, the references' models and the 3D disc's.

Each preset is the raw dict of a scene (``Scene.from_dict``), with its ``citation``.
``coin-toss scenes`` lists them; ``Scene.load(name)`` builds one.
"""

import math

_MT = "Murray & Teare, Phys. Rev. E 48, 2547 (1993)"


def _nut(label, s2, s1, aspect, tip_over, citation, **launch):
    body = {"s1_mm": s1, "s2_mm": s2, "aspect": aspect}
    if tip_over is not None:
        body["tip_over"] = tip_over
    return {"name": f"nut-{label}", "citation": citation, "body": body,
            "floor": {"gamma": 0.4}, "launch": launch or {"z_drop": 1e4}}


#: the launch of the nuts as performed (Sec. III: "a height of 15 cm", swept off a horizontal card
#: by a slowly moving stick); the spread is this project's assumption, justified in docs/launches.md
HAND_DROP = {"drop_height_mm": {"dist": "uniform", "lo": 140.0, "hi": 160.0}, "theta": "uniform",
             "omega_drop": {"dist": "uniform", "lo": -1.0, "hi": 1.0}}
HAND_DROP_TEXT = ("dropped from 15 cm by hand (Sec. III): the centre at U[140, 160] mm (Z_d = height / "
                  "half-diagonal, about 20-23), theta_d ~ U[0, pi), omega_d ~ U[-1, 1] (tipping off the "
                  "card; assumed spread, docs/launches.md)")

_NUT_CITE = (f"{_MT}, Tables I-II: brass nut {{}}, s2 = {{}} mm, s1 = {{}} mm; {{}}; "
             "gamma = 0.4 (the paper's fit, Fig. 5); Z_d = 1e4 (paper-style large drop)")
_NUTS = {
    "AB": (12.55, 5.76, 0.430, None, "beta = aspect angle 0.430 (slides before tipping)"),
    "DE": (12.52, 4.63, 0.354, None, "beta = aspect angle 0.354 (slides before tipping)"),
    "GH": (12.55, 3.51, 0.273, 0.23, "beta = tip-over angle 0.23 (aspect 0.273)"),
    "JKL": (12.52, 2.93, 0.230, 0.19, "beta = tip-over angle 0.19 (aspect 0.230)"),
}

PRESETS: dict = {
    "paper-fig3": {
        "name": "paper-fig3", "citation": f"{_MT}, Fig. 3 caption: k = 0.5, beta = 0.4, gamma = 0.8, "
                                          "Z_d = 4, V_d = 0, theta_d = 1.489, omega_d = 0",
        "body": {"beta": 0.4, "k": 0.5}, "floor": {"gamma": 0.8},
        "launch": {"z_drop": 4.0, "theta": 1.489}},
    "nickel": {
        "name": "nickel", "citation": f"{_MT}, Sec. IV: American nickel 21.21 mm x 1.96 mm (the text "
                                      "gives 21.25 mm), aspect 0.092, tip-over 0.037/0.051, beta = 0.04; "
                                      "gamma = 0.4; P_e ~ 1/6000; Z_d = 1e4",
        "body": {"s1_mm": 1.96, "s2_mm": 21.21, "aspect": 0.092, "tip_over": 0.04},
        "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4}},
    "pound": {
        "name": "pound", "citation": f"{_MT}, Sec. IV: British one-pound coin, beta = 0.14, gamma = 0.4; "
                                     "6 edges in 1000 tosses, model 5.5/1000; Z_d = 1e4",
        "body": {"beta": 0.14}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e4}},
}
for _label, (_s2, _s1, _asp, _tip, _how) in _NUTS.items():
    PRESETS[f"nut-{_label}"] = _nut(_label, _s2, _s1, _asp, _tip,
                                    _NUT_CITE.format(_label, _s2, _s1, _how))
    _p = _nut(_label, _s2, _s1, _asp, _tip,
              _NUT_CITE.format(_label, _s2, _s1, _how).replace(
                  "Z_d = 1e4 (paper-style large drop)", HAND_DROP_TEXT), **HAND_DROP)
    _p["name"] = f"nut-{_label}-15cm"
    PRESETS[_p["name"]] = _p
PRESETS.update({
    "die": {
        "name": "die", "citation": f"{_MT}, Sec. IV: beta = pi/4 gives P_e = 1/2 by symmetry; "
                                   "gamma = 0.5 as tuned by ear in Feldberg et al., Phys. Rev. A 42, "
                                   "4493 (1990) (ref. 7); Z_d = 100",
        "body": {"beta": math.pi / 4}, "floor": {"gamma": 0.5}, "launch": {"z_drop": 100.0}},
    "keller": {
        "name": "keller", "citation": "J. B. Keller, Am. Math. Mon. 93, 191 (1986) (ref. 3): classify "
                                      "at the first impact; with V_d = omega_d = 0, P_e = 2 beta/pi",
        "body": {"beta": 0.1}, "floor": {"gamma": 0.4},
        "launch": {"z_drop": 10.0, "v_drop": 0.0, "omega_drop": 0.0},
        "rules": {"stop": "first-impact"}},
    "vulovic-prange": {
        "name": "vulovic-prange", "citation": "V. Z. Vulovic & R. E. Prange, Phys. Rev. A 33, 576 (1986) "
                                              "(ref. 4): beta -> 0 with floor friction; here beta = 1e-3, "
                                              "gamma = 0.5, Coulomb mu = 0.3, Z_d = 1e3",
        "body": {"beta": 1e-3}, "floor": {"gamma": 0.5, "mu": 0.3}, "launch": {"z_drop": 1e3}},
})


from .scene3d import PRESETS_3D  # noqa: E402  (the 3D disc's presets)

PRESETS.update(PRESETS_3D)


def list_presets() -> list[tuple[str, str]]:
    """(name, citation) of every preset."""
    return [(name, d["citation"]) for name, d in PRESETS.items()]
