"""coin-edge: the Murray-Teare coin-toss model, its Gymnasium environment and tools."""

import os as _os

# numba's OpenMP threads spin between parallel regions by default. The passive vector env
# runs one short parallel region per step, and on a small or shared machine the spinning
# workers take the cores the Python thread needs between steps (4096 sub-envs on 2 cores:
# 2.8e6 steps/s spinning, 3.2e6 passive; on an oversubscribed machine 1.4e5 against 4.5e5,
# docs/vector-env.md). Long batch runs are unaffected. An explicit setting is respected;
# it must come before numba first starts its threads, hence here.
_os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from .physics import Coin, Launch, Numerics, Outcome, run_batch, trajectory

__version__ = "0.1.0"
__all__ = ["Coin", "Launch", "Numerics", "Outcome", "run_batch", "trajectory", "__version__"]

# --- Gymnasium registration (string entry points: coin_env.envs loads only on gym.make) ---
import gymnasium as _gym  # noqa: E402

if "CoinToss-v0" not in _gym.registry:
    _gym.register(
        id="CoinToss-v0",
        entry_point="coin_env.envs.coin_toss:CoinTossEnv",
        vector_entry_point="coin_env.envs.coin_toss:CoinTossVectorEnv",
        # no kwargs: the constructor's defaults (a US nickel, beta 0.04, gamma 0.4, dropped
        # from 1e4 half-diagonals) apply, and a scene's fields are not overridden by them
    )

if "CoinToss3D-v0" not in _gym.registry:
    # the 3D disc (coin_env/envs/coin_toss_3d.py); default scene "nickel-3d"
    _gym.register(id="CoinToss3D-v0", entry_point="coin_env.envs.coin_toss_3d:CoinToss3DEnv",
                  vector_entry_point="coin_env.envs.vector_3d:CoinToss3DVectorEnv")
