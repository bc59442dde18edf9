"""coin-edge: the Murray-Teare coin-toss model, its Gymnasium environment and tools."""

from .physics import Coin, Launch, Numerics, Outcome, run_batch, trajectory

__version__ = "0.1.0"
__all__ = ["Coin", "Launch", "Numerics", "Outcome", "run_batch", "trajectory", "__version__"]
