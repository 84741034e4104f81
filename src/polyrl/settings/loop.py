"""The training loop's settings (``LoopConfig``): task, learner and strategy names,
budgets, buffers, the two phases of Algorithm 1, evaluation, logging."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from polyrl.checks import (
    require_bool,
    require_int_at_least,
    require_non_negative,
    require_seed,
)
from polyrl.envs.kwargs import check_env_kwargs_values
from polyrl.envs.wrappers import check_wrapper_values
from polyrl.settings.choice import choose
from polyrl.settings.schema import described_field as _setting


@dataclass(frozen=True)
class LoopConfig:
    """The training loop's settings. Defaults are the paper's (see ``presets.PAPER``).

    Steps are environment steps; every env step counts, exploration phase included.
    """

    env: str = _setting(
        "Hopper-v5",
        "gymnasium id of the task (its action space a Box), or module:id for an env that "
        "module registers",
    )
    # Not hashed: a dict. Checked against the env's constructor where the env is made.
    env_kwargs: dict[str, Any] = dataclasses.field(
        default_factory=dict,
        hash=False,
        metadata={"help": "keyword arguments of the task, gymnasium.make(env, **env_kwargs)"},
    )
    # Not hashed: a list. Each checked where the env is made (polyrl.envs.wrappers).
    wrappers: list[dict[str, Any]] = dataclasses.field(
        default_factory=list,
        hash=False,
        metadata={
            "help": "gymnasium wrappers applied to the task in order, each a table of name "
            "('module:Class') and kwargs"
        },
    )
    agent: str = _setting(
        "ddpg",
        "learner (an sb3-* one takes its JAX twin's settings, and trains on one torch "
        "thread, as a sweep's workers do; OMP_NUM_THREADS=N gives it N)",
    )
    explorer: str | None = _setting(
        None, "exploration strategy (default: the learner's; polyrl for polyrl's learners)"
    )
    algorithm: str = _setting(
        "auto",
        "training loop: polyrl-ddpg (Algorithm 1: exploration phase, then the policy "
        "phase), off-policy (the plain loop), or auto: polyrl-ddpg for --explorer polyrl, "
        "else off-policy",
    )
    seed: int = _setting(0, "the one seed every random stream of the run is split from")
    steps: int = _setting(1_000_000, "total env steps, every phase included")
    buffer_size: int = _setting(1_000_000, "capacity of the replay buffer (B^d)")
    learning_starts: int = _setting(
        10_000, "a buffer trains the learner once it holds more transitions than this"
    )
    random_steps: int | None = _setting(
        None,
        "the plain loop's first N env steps act uniformly at random; default the learner's "
        "reference (ddpg 0, td3 25000, sac 10000); none in Algorithm 1 or with warmup",
    )
    updates_per_step: int = _setting(1, "gradient updates per env step")
    train_every: int = _setting(
        1, "k: collect k env steps, add them, then run k * updates-per-step updates in one call"
    )
    exploration_steps: int = _setting(20_000, "E: exploration-phase steps per cycle")
    policy_steps: int = _setting(1_000, "T: policy-phase (the paper's DDPG-phase) steps per cycle")
    block_size: int = _setting(1_000, "exploration transitions go to B^e in blocks of this many")
    exploration_buffer_size: int = _setting(1_000_000, "capacity of B^e")
    policy_noise: float = _setting(
        0.1, "σ of the Gaussian noise on the actor in the policy phase, action units (0: none)"
    )
    record_exploration_every: int = _setting(
        1, "keep every n-th exploration step in exploration.npz"
    )
    eval_every: int = _setting(5_000, "env steps between evaluations")
    eval_episodes: int = _setting(10, "K: evaluation episodes of the deterministic actor")
    eval_max_steps: int = _setting(1_000, "steps per evaluation episode, at most")
    capture_video: bool = _setting(
        False,
        "film the first episode of evaluations (those video_every picks) into "
        'RUN/videos/eval-step-N-episode-0.mp4 (pip install "polyrl[video]"); the returns '
        "are unchanged; rendering (without a GPU, some 240 ms of CPU a 480x480 MuJoCo "
        "frame) counts as evaluation time, left out of sps",
    )
    video_every: int = _setting(
        1, "with capture_video: film the first evaluation, every n-th after it and the last"
    )
    log_every: int = _setting(1_000, "env steps between rows of metrics.csv")
    checkpoint_every: int = _setting(
        10_000, "env steps between checkpoints, at least (taken between episodes or cycles)"
    )

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.env, str) or not self.env:
            raise ValueError(f"env must be a non-empty gymnasium id, got {self.env!r}")
        set_(self, "env_kwargs", check_env_kwargs_values(self.env_kwargs))
        set_(self, "wrappers", check_wrapper_values(self.wrappers))
        for name, minimum in _INT_MINIMA.items():
            set_(self, name, require_int_at_least(name, getattr(self, name), minimum))
        set_(self, "seed", require_seed("seed", self.seed))
        set_(self, "capture_video", require_bool("capture_video", self.capture_video))
        if self.eval_episodes > MAX_EVAL_EPISODES:
            raise ValueError(
                f"eval_episodes must be <= {MAX_EVAL_EPISODES} (each episode steps an env of "
                f"its own, all at once), got {self.eval_episodes}"
            )
        # The run's choices, made in one place for every path (polyrl.settings.choice).
        chosen = choose(self.agent, self.explorer, self.algorithm, self.random_steps)
        for name in ("agent", "explorer", "algorithm", "random_steps"):
            set_(self, name, getattr(chosen, name))
        set_(self, "_family", chosen.family)
        set_(self, "policy_noise", require_non_negative("policy_noise", self.policy_noise))
        # A block is added to a buffer in one piece, so it must fit.
        pairs = (("train_every", "buffer_size"), ("block_size", "exploration_buffer_size"))
        for block, buffer in pairs:
            if getattr(self, block) > getattr(self, buffer):
                raise ValueError(
                    f"{block} must be <= {buffer} ({getattr(self, buffer)}), "
                    f"got {getattr(self, block)}"
                )
        # A buffer trains once it holds more than learning_starts (polyrl.training.idle).
        if self.buffer_size <= self.learning_starts:
            raise ValueError(
                f"buffer_size must be > learning_starts ({self.learning_starts}), got "
                f"{self.buffer_size}: the buffer could never hold enough to train the learner"
            )

    @property
    def family(self) -> str:
        """The learner's family: ``jax`` (polyrl's own) or the other library's (``sb3``),
        chosen with the rest (``polyrl.settings.choice``)."""
        return self._family  # type: ignore[attr-defined]


# Evaluation steps one env per episode in lockstep, all built at the start: 1,000 MuJoCo
# envs are about a gigabyte, and 1,000 episodes put a mean return's standard error at 3%
# of an episode's spread.
MAX_EVAL_EPISODES = 1000
_INT_MINIMA = {
    "seed": 0,
    "steps": 1,
    "buffer_size": 1,
    "learning_starts": 0,
    "updates_per_step": 1,
    "train_every": 1,
    "exploration_steps": 1,
    "policy_steps": 1,
    "block_size": 1,
    "exploration_buffer_size": 1,
    "record_exploration_every": 1,
    "eval_every": 1,
    "eval_episodes": 1,
    "eval_max_steps": 1,
    "video_every": 1,
    "log_every": 1,
    "checkpoint_every": 1,
}

LOOP_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(LoopConfig))
# Loop settings renamed since runs were first written; their old names are still read.
RENAMED_LOOP_FIELDS = {"ddpg_steps": "policy_steps", "ddpg_noise": "policy_noise"}


def current_loop_names(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with loop settings of their old names under their current ones."""
    return {RENAMED_LOOP_FIELDS.get(k, k): v for k, v in values.items()}
