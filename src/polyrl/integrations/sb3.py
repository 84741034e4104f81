"""polyrl's exploration strategies as Stable-Baselines3 action noise (DDPG, TD3).

    noise = action_noise_for(vec_env, seed=0)              # its action dim and num_envs
    model = TD3("MlpPolicy", vec_env, action_noise=noise)
    noise = PolyRLActionNoise(6, n_envs=4, seed=0, explorer="ou", sigma=0.2)

SB3 adds the noise to the policy's action in its scaled action box [-1, 1]^d and clips:
``clip(policy + noise, -1, 1)``. ``PolyRLActionNoise`` hands out the position of a
PolyRL chain in [-scale, scale]^d as that noise, one chain per env, so the behaviour is
the policy's action displaced along a persistent walk. Any strategy that needs no
observation can stand in for the chain (``explorer="ou"``, ``"pink"``, ...), since SB3's
noise never sees the observation.

It subclasses ``VectorizedActionNoise`` (itself an ``ActionNoise``) on purpose: SB3 wraps
any other noise for a vector env in deep copies, and deep copies of one seeded Generator
would give every env the same chain. Here one batched strategy holds a chain per env, and
``reset(indices)``, which SB3 calls with the index of each env whose episode ended,
restarts only those chains.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.noise import ActionNoise, VectorizedActionNoise

from polyrl.checks import require_int_at_least, require_positive
from polyrl.explore import end_episodes, explorer_names, make_explorer

# These strategies judge or switch on the observation, which SB3's noise never sees; gSDE
# is SB3's own exploration of SAC's policy and VIME a bonus in the rewards, not noise
# added to an action.
NOT_NOISE = ("polyrl-2021", "warmup", "gsde", "vime")
# The drop-in chain's time scale in its own terms, from the tuning study that chose the
# suites' values (suite_files/settings/tuned-small.toml: b0 = 0.004 at Lp = 0.08 in a box
# of width 2): a persistence Lp / b0 of 20 steps and a step b0 of 0.2% of the box's width.
# The paper's values (b0 = 0.0004, 200 steps) walk 0.08 of the box in a 200-step episode:
# a near-constant offset, not noise, for a learner's own episodes.
DROP_IN_PERSISTENCE_STEPS = 20.0
DROP_IN_RELATIVE_STEP = 0.002


class PolyRLActionNoise(VectorizedActionNoise):
    """One exploration chain per env as SB3 action noise.

    Args:
        action_dim: action dimension d, >= 1.
        n_envs: number of envs B of the SB3 vector env, >= 1; it must equal the vector
            env's ``num_envs`` (``action_noise_for`` reads it), and ``reset`` refuses an
            env index outside it.
        seed: an int (>= 0), a numpy Generator the strategy draws from, or None for fresh
            OS entropy, as pink-noise-rl's ``rng``.
        explorer: name of the strategy; ``polyrl`` (the persistent chain) by default.
        scale: the noise lives in [-scale, scale]^d, in SB3's scaled action units
            (the action box is [-1, 1]^d), > 0.
        half_width: the env's action box half-widths (high - low) / 2, a number or (d,),
            > 0: the strategy then runs in the env's action units, its box
            [-scale * half_width, scale * half_width], and its output is divided by
            ``half_width`` into SB3's units. So a ``gaussian`` σ means what it means in
            polyrl's own loops. Default 1: the strategy runs in SB3's units.
        dtype: dtype of the noise handed to SB3.
        **params: the strategy's own parameters (for ``polyrl``: persistence_length,
            step_size, angle_std, boundary), in the units of [-scale, scale]. For
            ``polyrl`` the chain's time scale may be given in its own terms instead:
            ``persistence_steps`` (Lp / b0, in env steps, default
            ``DROP_IN_PERSISTENCE_STEPS`` = 20) and ``relative_step`` (b0 as a share of
            the box's width, the mean over dimensions, default ``DROP_IN_RELATIVE_STEP`` =
            0.002), the values the suites' tuning study chose; a ``step_size`` or
            ``persistence_length`` given replaces its counterpart.

    ``__call__`` returns (B, d), or (d,) when B = 1, as SB3 expects.
    """

    def __init__(
        self,
        action_dim: int,
        *old_positional: Any,
        n_envs: int = 1,
        seed: int | np.random.Generator | None = None,
        explorer: str = "polyrl",
        scale: float = 1.0,
        half_width: float | np.ndarray = 1.0,
        dtype: Any = np.float32,
        **params: Any,
    ) -> None:
        if old_positional or "rng" in params:
            raise TypeError(_old_call_message(action_dim, old_positional, params))
        # VectorizedActionNoise.__init__ would deep-copy a base noise per env; one
        # batched strategy replaces those copies.
        ActionNoise.__init__(self)
        self.n_envs = require_int_at_least("n_envs", n_envs, 1)
        self.dim = require_int_at_least("action_dim", action_dim, 1)
        self.scale = require_positive("scale", scale)
        if explorer in NOT_NOISE:
            options = [n for n in explorer_names() if n not in NOT_NOISE]
            raise ValueError(
                f"explorer {explorer!r} cannot be SB3 action noise (it needs the "
                f"observations, or is a policy's own exploration); use one of "
                f"{', '.join(options)}"
            )
        if not (seed is None or isinstance(seed, np.random.Generator)):
            seed = require_int_at_least("seed", seed, 0)
        self.explorer_name = explorer
        self.half_width = np.broadcast_to(np.asarray(half_width, dtype=np.float64), (self.dim,))
        if not (np.all(np.isfinite(self.half_width)) and np.all(self.half_width > 0)):
            raise ValueError(f"half_width must be finite and > 0, got {half_width!r}")
        if explorer == "polyrl":
            width = 2.0 * self.scale * float(np.mean(self.half_width))
            params = chain_time_scale_params(params, width)
        self.explorer = make_explorer(
            explorer,
            low=-self.scale * self.half_width,
            high=self.scale * self.half_width,
            dim=self.dim,
            batch_size=self.n_envs,
            seed=seed,
            **params,
        )
        self._dtype = dtype
        self._zero = np.zeros((self.n_envs, self.dim))
        self._no_obs = np.zeros((self.n_envs, 1))
        self.explorer.reset()

    def __call__(self) -> np.ndarray:
        noise = (self.explorer.act(self._zero, self._no_obs) / self.half_width).astype(self._dtype)
        return noise if self.n_envs > 1 else noise[0]

    def reset(self, indices: Iterable[int] | None = None) -> None:
        """Restart the chains of the envs ``indices`` (all when None): their episodes ended.

        An index outside 0..n_envs-1 is a ValueError: the noise was built for fewer envs
        than the vector env it serves.
        """
        mask = np.zeros(self.n_envs, dtype=bool)
        if indices is None:
            mask[:] = True
        for index in [] if indices is None else indices:
            if isinstance(index, bool) or not isinstance(index, int | np.integer):
                raise ValueError(f"reset indices must be env indices (ints), got {index!r}")
            if not 0 <= index < self.n_envs:
                raise ValueError(
                    f"reset index {index} is outside this noise's {self.n_envs} env(s) "
                    f"(0..{self.n_envs - 1}); build it for the vector env with "
                    "action_noise_for(model_or_env) or n_envs=env.num_envs"
                )
            mask[index] = True
        end_episodes(self.explorer, mask)

    def __repr__(self) -> str:
        return (
            f"PolyRLActionNoise({self.dim}, n_envs={self.n_envs}, "
            f"explorer={self.explorer_name!r}, scale={self.scale})"
        )


def chain_time_scale_params(params: dict[str, Any], width: float) -> dict[str, Any]:
    """``params`` of the ``polyrl`` chain with its step and persistence length in action
    units: ``step_size`` as given, else ``relative_step`` x ``width``; ``persistence_length``
    as given, else ``persistence_steps`` x the step (the drop-in defaults where neither
    form is given). Giving both forms of one is refused."""
    params = dict(params)
    persistence_steps = params.pop("persistence_steps", None)
    relative_step = params.pop("relative_step", None)
    for given, other in (("step_size", relative_step), ("persistence_length", persistence_steps)):
        if given in params and other is not None:
            twin = "relative_step" if given == "step_size" else "persistence_steps"
            raise ValueError(f"give {given} or {twin}, not both")
    if "step_size" not in params:
        share = DROP_IN_RELATIVE_STEP if relative_step is None else relative_step
        params["step_size"] = require_positive("relative_step", share) * width
    if "persistence_length" not in params:
        steps = DROP_IN_PERSISTENCE_STEPS if persistence_steps is None else persistence_steps
        params["persistence_length"] = require_positive("persistence_steps", steps) * float(
            params["step_size"]
        )
    return params


def action_noise_for(model_or_env: Any, **kwargs: Any) -> PolyRLActionNoise:
    """A ``PolyRLActionNoise`` sized for an SB3 model, an SB3 vector env or a gymnasium env.

    Reads the action dim from the action space (a Box) and the env count from the vector
    env's ``num_envs`` (a model's ``get_env()``; a plain gymnasium env is one env);
    ``kwargs`` are ``PolyRLActionNoise``'s others (``seed``, ``explorer``, ``scale``, the
    strategy's parameters).
    """
    target = model_or_env
    if hasattr(target, "get_env"):  # an SB3 model: the vector env it trains on
        target = target.get_env()
        if target is None:
            raise ValueError("the model has no env; give it one, or pass the vector env")
    space = getattr(target, "action_space", None)
    if not isinstance(space, gymnasium.spaces.Box):
        raise ValueError(
            f"action noise needs a Box action space, got {space!r} from "
            f"{type(model_or_env).__name__}"
        )
    for name in ("action_dim", "n_envs"):
        if name in kwargs:
            raise ValueError(f"action_noise_for reads {name} from the env; do not pass it")
    n_envs = int(getattr(target, "num_envs", 1))
    return PolyRLActionNoise(int(np.prod(space.shape)), n_envs=n_envs, **kwargs)


def _old_call_message(first: Any, old_positional: tuple[Any, ...], params: dict[str, Any]) -> str:
    """What the refused call looked like and the call that replaces it."""
    # PolyRLActionNoise(n_envs, dim, ...): the env count came first.
    new = [repr(old_positional[0]), f"n_envs={first!r}"] if old_positional else [repr(first)]
    if "rng" in params:
        new.append("seed=rng")
    return (
        "PolyRLActionNoise takes the action dim first and the rest by keyword: "
        f"PolyRLActionNoise({', '.join(new)}, ...) (seed: an int, a Generator or None; "
        "it was n_envs, dim, rng=...), or action_noise_for(model_or_env, seed=...) to read "
        "both from SB3"
    )
