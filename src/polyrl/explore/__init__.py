"""Exploration strategies behind one protocol (see ``polyrl.explore.base``)."""

# Importing the strategy modules registers them.
from polyrl.explore import gsde, noise, pink, polyrl_2021, polyrl_chain, vime, warmup  # noqa: F401
from polyrl.explore.base import (
    Explorer,
    build_explorer,
    end_episodes,
    explorer_names,
    make_explorer,
    make_params,
    register,
)

__all__ = [
    "Explorer",
    "build_explorer",
    "end_episodes",
    "explorer_names",
    "make_explorer",
    "make_params",
    "register",
]
