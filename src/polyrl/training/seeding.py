"""One seed per run, split into named, independent random streams.

Each stream is a child of ``numpy.random.SeedSequence(seed)`` picked by the stream's
position in ``STREAMS``, so adding a stream at the end leaves the others unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import numpy as np

STREAMS = (
    "env",  # the seeds of the training env's resets
    "eval_env",  # the seeds of the evaluation envs' resets
    "explorer",  # the exploration strategy (the chain of Algorithm 1)
    "networks",  # the learner's initial weights
    "replay",  # minibatch sampling inside the learner's jitted training
    "policy_noise",  # the Gaussian noise of Algorithm 1's policy phase
    "policy",  # the learner's own behaviour samples (SAC's actions)
    "random_actions",  # the uniform random actions of the loop's first random_steps
    "vime",  # VIME's BNN (its initial weights, its training, its IG) in the plain loop
)


@dataclass(frozen=True)
class Streams:
    """The random streams of one run, built from its seed."""

    seed: int

    def sequence(self, name: str) -> np.random.SeedSequence:
        return np.random.SeedSequence(self.seed, spawn_key=(STREAMS.index(name),))

    def generator(self, name: str) -> np.random.Generator:
        """A fresh numpy Generator on stream ``name``."""
        return np.random.default_rng(self.sequence(name))

    def jax_key(self, name: str) -> jax.Array:
        """A raw uint32 jax PRNG key (2,) on stream ``name``."""
        return jax.random.PRNGKey(int(self.sequence(name).generate_state(1, np.uint32)[0]))


def next_reset_seed(rng: np.random.Generator) -> int:
    """A seed for ``env.reset(seed=...)``: each reset reseeds the env from the stream, so
    the env's state after a reset depends on the stream alone (no simulator state to save)."""
    return int(rng.integers(2**31 - 1))
