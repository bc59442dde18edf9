"""Frames from data: the coin's cross-section over the floor, drawn with PIL.

Pure drawing code: these functions take a state (height, angle, tip-over angle,
labels) and return pixels; they never simulate. Units are the paper's (g = 1,
half-diagonal = 1): corner (j1, j2) sits at horizontal offset y = j1 cos(theta + j2 beta)
from the centre and height Z + j1 sin(theta + j2 beta) (eqs. 6, 12).

``HumanViewer`` shows frames in a non-blocking matplotlib window when the
backend is interactive, and only draws into an off-screen figure otherwise, so
it never fails (or warns) headless, e.g. with ``MPLBACKEND=Agg``.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

# corner order around the rectangle: (j1, j2) = (+,+), (+,-), (-,+), (-,-)
_CORNERS = ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))

_SKY = (236, 242, 250)
_FLOOR = (120, 96, 72)
_COIN = (190, 190, 200)
_OUTLINE = (60, 60, 70)
_HEADS = (200, 150, 20)      # the face that is up at theta = 0
_TAILS = (40, 90, 170)       # the face that is up at theta = pi
_TEXT = (20, 20, 20)


def corner_points(z: float, theta: float, beta: float) -> np.ndarray:
    """Corners of the cross-section as (4, 2) array of (horizontal offset, height), eq. (6)."""
    return np.array([(j1 * math.cos(theta + j2 * beta), z + j1 * math.sin(theta + j2 * beta))
                     for j1, j2 in _CORNERS])


def draw_frame(z: float, theta: float, beta: float, *, t: float | None = None,
               energy: float | None = None, event: str | None = None,
               outcome: str | None = None, width: int = 480, height: int = 360,
               half_width: float = 2.4) -> np.ndarray:
    """Draw the coin at height ``z`` and angle ``theta`` over the floor.

    Parameters
    ----------
    z, theta, beta
        Centre height, orientation (0 heads-up, pi/2 on edge) and tip-over angle.
    t, energy, event, outcome
        Shown as text when given.
    width, height
        Frame size in pixels.
    half_width
        Half the horizontal extent of the view, in half-diagonals.

    Returns
    -------
    np.ndarray
        uint8 array of shape (height, width, 3).

    Notes
    -----
    The camera keeps the floor in view while the coin is low and follows the
    coin (centred on it) once it is higher than the view allows; the text then
    gives the height.
    """
    scale = width / (2.0 * half_width)             # pixels per half-diagonal
    span = height / scale                          # vertical extent in world units
    floor_margin = 0.15 * span
    y_lo = max(-floor_margin, z - 0.5 * span)      # follow the coin when it is high
    img = Image.new("RGB", (width, height), _SKY)
    d = ImageDraw.Draw(img)

    def px(x, h):
        return (width / 2.0 + x * scale, height - (h - y_lo) * scale)

    floor_row = px(0.0, 0.0)[1]
    if floor_row < height:
        d.rectangle([0, floor_row, width, height], fill=_FLOOR)
    pts = [px(x, h) for x, h in corner_points(z, theta, beta)]
    d.polygon(pts, fill=_COIN, outline=_OUTLINE)
    d.line([pts[0], pts[3]], fill=_HEADS, width=3)   # corners (+,+)-(-,-): heads face
    d.line([pts[1], pts[2]], fill=_TAILS, width=3)   # corners (+,-)-(-,+): tails face

    lines = [f"Z = {z:.4g}   theta = {theta:.4f}"]
    if t is not None:
        lines.append(f"t = {t:.4f}")
    if energy is not None:
        lines.append(f"E = {energy:.6g}")
    if event is not None:
        lines.append(f"event: {event}")
    if outcome is not None:
        lines.append(f"outcome: {outcome}")
    if floor_row >= height:
        lines.append("(floor below view)")
    d.multiline_text((8, 6), "\n".join(lines), fill=_TEXT)
    return np.asarray(img, dtype=np.uint8)


def _interactive_backend() -> bool:
    import matplotlib
    from matplotlib.backends import BackendFilter, backend_registry

    backend = matplotlib.get_backend().lower()
    return backend not in backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE) \
        and not backend.startswith("module://matplotlib_inline")


class HumanViewer:
    """Show frames in a non-blocking matplotlib window (off-screen when headless)."""

    def __init__(self, fps: float = 30.0, title: str = "CoinToss-v0"):
        self.fps = float(fps)
        self.title = title
        self._fig = None
        self._image = None
        self._interactive = None

    def show(self, frame: np.ndarray) -> None:
        """Display one (H, W, 3) uint8 frame."""
        if self._fig is None:
            self._interactive = _interactive_backend()
            if self._interactive:
                import matplotlib.pyplot as plt
                plt.ion()
                self._fig = plt.figure(self.title)
            else:
                from matplotlib.backends.backend_agg import FigureCanvasAgg
                from matplotlib.figure import Figure
                self._fig = Figure()
                FigureCanvasAgg(self._fig)
            ax = self._fig.add_axes((0, 0, 1, 1))
            ax.set_axis_off()
            self._image = ax.imshow(frame)
        else:
            self._image.set_data(frame)
        if self._interactive:
            import matplotlib.pyplot as plt
            plt.pause(1.0 / self.fps)
        else:
            self._fig.canvas.draw()

    def close(self) -> None:
        if self._fig is not None and self._interactive:
            import matplotlib.pyplot as plt
            plt.close(self._fig)
        self._fig = None
        self._image = None
