"""Option types, output-path checks, help formatting and progress of the ``coin-toss`` CLI.

Every check here runs before any work: a bad value exits with status 2 and one stderr
line naming the option (argparse's ``argument --tosses: must be ...``) or the file.
The bounds come from ``coin_env.limits``; the ranges of scene fields from
``coin_env.scene_args`` (``check_field``), so the CLI and a TOML file agree.

Output files (``--out``, ``--trace``) follow one policy, documented in docs/cli.md:
the path must not be a directory, its folder must exist and be writable; a figure's
format comes from its suffix (none: ``.png`` is appended, and the path actually
written is reported); an existing file of that format is overwritten, a file of any
other format never is (its suffix is refused). Output folders (``reproduce``,
``accuracy``) may exist (the files named in their docs are overwritten) but must not
be files.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path


class UsageError(Exception):
    """Bad command-line input: reported on one stderr line, exit status 2."""


# --- option types (argparse ``type=``; the message is prefixed with the option) ----------

def bound(x) -> str:
    """A bound as a short number: 100000000000 -> 1e11, 0.5 -> 0.5."""
    if isinstance(x, int) and abs(x) >= 10**6:
        return f"{x:.0e}".replace("e+0", "e").replace("e+", "e") if x == float(f"{x:.0e}") else str(x)
    return f"{x:g}"


def _as_int(text: str):
    """``text`` as an int ('1000', '1e6', '2.0'), or None if it is not an integer."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        x = float(text)
    except ValueError:
        return None
    return int(x) if math.isfinite(x) and x.is_integer() else None


def integer(lo: int = 1, hi: int | None = None):
    """argparse type: an integer in [lo, hi] ('1e6' is accepted as 1000000)."""
    rng = f">= {bound(lo)}" if hi is None else f"in [{bound(lo)}, {bound(hi)}]"

    def parse(text):
        value = _as_int(text)
        if value is None or value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"must be an integer {rng}, got {text!r}")
        return value
    return parse


def real(lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False):
    """argparse type: a finite float in the interval (brackets as ``lo_open``/``hi_open``)."""
    left, right = "(" if lo_open or lo is None else "[", ")" if hi_open or hi is None else "]"
    rng = f" in {left}{'-inf' if lo is None else bound(lo)}, {'inf' if hi is None else bound(hi)}{right}"

    def parse(text):
        try:
            x = float(text)
        except ValueError:
            x = math.nan
        bad = (not math.isfinite(x) or (lo is not None and (x < lo or (lo_open and x == lo)))
               or (hi is not None and (x > hi or (hi_open and x == hi))))
        if bad:
            raise argparse.ArgumentTypeError(f"must be a finite number{rng}, got {text!r}")
        return x
    return parse


def scene_value(section: str, name: str, kind=float):
    """argparse type: a value of the scene field ``section.name``, checked by the scene's own
    validation (``scene_args.check_field``), so a flag and a TOML field have one range."""
    def parse(text):
        from .scene_args import check_field
        value = _as_int(text) if kind is int else None
        if kind is not int:
            try:
                value = float(text)
            except ValueError:
                value = None
        if value is None:
            raise argparse.ArgumentTypeError(f"must be {'an integer' if kind is int else 'a number'}, "
                                             f"got {text!r}")
        try:
            check_field(section, name, value)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return value
    return parse


def launch_value(name: str, angle: bool = False):
    """argparse type: a launch quantity ``launch.name`` as a value or a distribution spec
    (``launches.parse_spec``: ``22``, ``uniform:20,24``, ``normal:mean,sd``,
    ``truncnormal:mean,sd,lo,hi``; for angles also ``uniform`` and ``vonmises:mu,kappa``),
    checked by the scene's own validation. A fixed value is returned as a float."""
    def parse(text):
        from .launches import parse_spec
        from .scene_args import check_field
        try:
            dist = parse_spec(f"launch.{name}", text, angle=angle)
            check_field("launch", name, dist)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return dist.value if dist.is_fixed else dist
    return parse


# --- output paths ------------------------------------------------------------------------

def _writable_folder(flag: str, folder: Path, text: str) -> None:
    if not folder.exists():
        raise UsageError(f"{flag} {text!r}: folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise UsageError(f"{flag} {text!r}: {str(folder)!r} is not a folder")
    try:        # a real write: os.access says yes to root on a read-only file system
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise UsageError(f"{flag} {text!r}: folder {str(folder)!r} is not writable ({exc.strerror})") from None


def image_suffixes() -> tuple[str, ...]:
    """The figure formats matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase
    return tuple("." + ext for ext in FigureCanvasBase.get_supported_filetypes())


def output_file(flag: str, text: str, suffixes: tuple[str, ...], default_suffix: str) -> Path:
    """The file an option writes: ``default_suffix`` appended when there is no suffix; a
    directory, a missing or read-only folder, or a suffix not in ``suffixes`` is refused."""
    if not text:
        raise UsageError(f"{flag} must name a file, got ''")
    path = Path(text)
    if path.is_dir() or text.endswith(("/", os.sep)):
        raise UsageError(f"{flag} {text!r} is a directory; give a file name, e.g. "
                         f"{str(path / ('out' + default_suffix))!r}")
    if not path.suffix:
        path = path.with_name(path.name + default_suffix)
        if path.is_dir():
            raise UsageError(f"{flag} {text!r}: {str(path)!r} is a directory")
    elif path.suffix.lower() not in suffixes:
        raise UsageError(f"{flag} {text!r}: the suffix {path.suffix!r} is not one of "
                         f"{', '.join(suffixes)} (an existing file of another kind is never overwritten)")
    if path.exists() and not path.is_file():
        raise UsageError(f"{flag} {text!r} exists and is not a regular file")
    _writable_folder(flag, path.parent, text)
    return path


def output_image(flag: str, text: str) -> Path:
    """``output_file`` for a matplotlib figure (default ``.png``)."""
    return output_file(flag, text, image_suffixes(), ".png")


def output_folder(flag: str, text: str) -> Path:
    """A folder an option writes into: it may exist (as a folder) or be created; a file at
    that path, or a missing-and-uncreatable or read-only folder, is refused."""
    if not text:
        raise UsageError(f"{flag} must name a folder, got ''")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{flag} {text!r} is an existing file, not a folder")
    existing = path
    while not existing.exists():        # mkdir -p creates the rest
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{flag} {text!r}: {str(existing)!r} is a file, not a folder")
    _writable_folder(flag, existing, text)
    return path


class writing:
    """``with writing("--out", path): ...``: an OSError while writing becomes one line."""

    def __init__(self, flag: str, path):
        self.flag, self.path = flag, path

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if isinstance(exc, OSError):
            raise UsageError(f"{self.flag} {str(self.path)!r}: cannot write ({exc.strerror or exc})") from None
        return False


# --- help -------------------------------------------------------------------------------

class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's line breaks and appends ``(default: X)`` to every option's
    help that has a default and does not state it already (None and flags have none)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "default" in text or not action.option_strings or default is False or default == argparse.SUPPRESS:
            return text
        if default is None:
            return text if "required" in text else f"{text} (default: not given)"
        if isinstance(default, (list, tuple)):
            default = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in default)
        return f"{text} (default: {str(default).replace('%', '%%')})"


# --- text output ------------------------------------------------------------------------

def describe_executor(desc: dict) -> str:
    """``{'kind': 'processes', 'workers': 2, ...}`` as ``processes, 2 workers``."""
    kind = desc.get("kind", "?")
    if kind == "inprocess":
        return "in process"
    parts = [kind]
    if desc.get("workers"):
        parts.append(f"{desc['workers']} workers")
    if desc.get("address"):
        parts.append(str(desc["address"]))
    return ", ".join(parts)


# --- progress ---------------------------------------------------------------------------

def show_progress(args) -> bool:
    """Progress bars go to stderr, unless ``--quiet`` or stderr is not a terminal."""
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


def toss_bar(args, total, desc):
    """A bar of tosses toward ``total`` (plain sampling); returns (bar, progress) with
    progress in the ``stats`` convention (tosses, edges, p_hat, ci), or (None, None)."""
    if not show_progress(args):
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=total, desc=desc, unit="toss", unit_scale=True, file=sys.stderr)

    def progress(tosses, edges, p_hat, ci):
        bar.update(tosses - bar.n)
        bar.set_postfix_str(f"P_e {p_hat:.3g} [{ci[0]:.3g}, {ci[1]:.3g}] edges {edges}")
    return bar, progress


def precision_bar(args, desc, rel_precision, edges_needed=None):
    """A bar of the work toward a precision target (the sequential methods stop there, not
    at ``--max-tosses``). With ``edges_needed`` (inverse sampling) it is edges / needed;
    otherwise (target / current relative half-width)^2, which grows about linearly in the
    tosses since the half-width shrinks like 1/sqrt(tosses). Returns (bar, progress)."""
    if not show_progress(args):
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=100, desc=desc, file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}% of the precision target |{bar}| "
                          "[{elapsed}<{remaining}{postfix}]")

    def progress(tosses, edges, p_hat, ci):
        rel = (ci[1] - ci[0]) / (2 * p_hat) if p_hat > 0 else math.inf
        if edges_needed:
            done = min(1.0, edges / edges_needed)
            where = f"{edges}/{edges_needed} edges"
        else:
            done = min(1.0, (rel_precision / rel) ** 2)
            where = f"{edges} edges, rel. half-width {rel:.3g} -> {rel_precision:g}"
        bar.update(round(100 * done, 1) - bar.n)      # update(), so tqdm's rate and ETA follow
        bar.set_postfix_str(f"{where}, P_e {p_hat:.3g}, {tosses:,} tosses")
    return bar, progress


__all__ = ["UsageError", "bound", "integer", "real", "scene_value", "output_file", "output_image", "output_folder",
           "writing", "HelpFormatter", "describe_executor", "show_progress", "toss_bar", "precision_bar"]
