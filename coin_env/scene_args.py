"""The CLI's scene flags: ``--scene NAME|FILE.toml`` with explicit flags overriding its fields.

Used by ``coin_env/cli.py`` and ``cliargs.py``; each flag is validated by the scene field it
sets (``check_field``), so a flag and a TOML field have one range.
"""

from .presets import PRESETS
from .scene_parts import _SECTIONS
from .scenes import Scene, scene_dict

#: (attribute of the parsed args, flag, section, field) of the flags that override a
#: scene's fields, in the order the CLI lists them (errors name the first bad one)
SCENE_FLAGS = (("beta", "--beta", "body", "beta"), ("gamma", "--gamma", "floor", "gamma"),
               ("k", "--k", "body", "k"), ("z_drop", "--z-drop", "launch", "z_drop"),
               ("drop_height_mm", "--drop-height-mm", "launch", "drop_height_mm"),
               ("theta", "--theta", "launch", "theta"), ("v_drop", "--v-drop", "launch", "v_drop"),
               ("omega_drop", "--omega-drop", "launch", "omega_drop"),
               ("max_events", "--max-events", "rules", "max_events"))
#: flags required when no --scene is given
REQUIRED_FLAGS = ("beta", "gamma", "z_drop")


def check_field(section: str, name: str, value):
    """Validate one field of a section on its own (``ValueError`` naming ``section.name``)
    and return it as the section stores it. Cross-field checks (z_drop against the
    corner's depth, mu against the Painleve bound) need the whole scene."""
    base = {"body": {"beta": 0.1}, "launch": {"z_drop": 1e4}}.get(section, {})
    if name == "drop_height_mm":
        base = {}               # launch takes exactly one of z_drop and drop_height_mm
    return getattr(_SECTIONS[section](**{**base, name: value}), name)


def add_scene_argument(parser, help: str = "explicit flags override its fields") -> None:
    """Add ``--scene NAME|FILE.toml`` to an argparse parser (or argument group)."""
    parser.add_argument("--scene", metavar="NAME|FILE.toml", default=None,
                        help=f"a scene preset ({', '.join(PRESETS)}) or a TOML file; {help}")


def scene_from_args(args) -> Scene:
    """The scene named by ``args.scene`` with explicit flags overriding its fields.

    Reads ``args.beta, gamma, k, z_drop, drop_height_mm, theta, v_drop, omega_drop,
    max_events`` (None or absent when not given; launch values may be ``launches.Dist``).
    Without ``--scene``, ``--beta``, ``--gamma`` and ``--z-drop`` (or ``--drop-height-mm``)
    are required and theta_d is uniform on [0, pi). Each flag is checked on its own first,
    in the order of ``SCENE_FLAGS``, so the error names the first bad or missing flag;
    then the overrides are applied to the scene file's raw fields and the whole scene is
    validated (a scene file without ``[launch]`` is fine when ``--z-drop`` is given).

    Raises
    ------
    ValueError
        One line naming the flag (``--k: body.k must be in (0, 1], got 2.0``), the scene
        file, or the field.
    """
    def get(name):
        return getattr(args, name, None)

    name = get("scene")
    if get("z_drop") is not None and get("drop_height_mm") is not None:
        raise ValueError("give at most one of --z-drop and --drop-height-mm")
    for attr, flag, sec, key in SCENE_FLAGS:
        value = get(attr)
        if value is None:
            if name is None and attr in REQUIRED_FLAGS and not (
                    attr == "z_drop" and get("drop_height_mm") is not None):
                raise ValueError(f"{flag} is required without --scene")
            continue
        try:
            check_field(sec, key, value)
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None
    where = None
    if name is not None:
        d, where = scene_dict(name)
        for sec in _SECTIONS:
            if sec in d and not isinstance(d[sec], dict):
                raise ValueError(f"{where or name}: {sec} must be a table (dict), got {d[sec]!r}")
    else:
        d = {}
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in d.items()}

    def section(sec):          # created only when a flag writes to it
        return d.setdefault(sec, {})

    if get("beta") is not None:
        d["body"] = {k: v for k, v in section("body").items() if k in ("s1_mm", "s2_mm", "k")}
        d["body"]["beta"] = get("beta")
    if get("k") is not None:
        section("body")["k"] = get("k")
    if get("gamma") is not None:
        section("floor")["gamma"] = get("gamma")
    for key, other in (("z_drop", "drop_height_mm"), ("drop_height_mm", "z_drop")):
        if get(key) is not None:
            section("launch").pop(other, None)
            d["launch"][key] = get(key)
    for key in ("theta", "v_drop", "omega_drop"):
        if get(key) is not None:
            section("launch")[key] = get(key)
    if get("max_events") is not None:
        section("rules")["max_events"] = get("max_events")
    try:
        return Scene.from_dict(d)
    except ValueError as exc:
        msg = str(exc)
        for attr, flag, sec, key in SCENE_FLAGS:
            if get(attr) is not None and msg.startswith(f"{sec}.{key} "):
                raise ValueError(f"{flag}: {msg}") from None
        raise ValueError(f"{where}: {msg}" if where else msg) from None
