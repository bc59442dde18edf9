"""Gymnasium environments over the coin kernel (loaded by ``gym.make``, not by ``import coin_env``)."""

from .coin_toss import CoinTossEnv, CoinTossVectorEnv

__all__ = ["CoinTossEnv", "CoinTossVectorEnv"]
