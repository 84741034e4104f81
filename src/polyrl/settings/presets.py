"""Named configurations: ``paper`` (the PolyRL paper: its text, and the authors' code
where the text is silent), ``polyrl`` (the paper's numbers with polyrl's two corrections
to the chain) and ``fast``.

A preset is data, not a code path: three sections of values (see ``polyrl.settings``)
that a TOML file and the command line override. Its agent values apply to whichever
learner the run uses, where that one has the field; its explorer values are given per
strategy name. Each value of ``paper`` carries its source (``PAPER_SOURCES``): the
paper's text, the authors' code, or ours, with the words or the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from polyrl.checks import require_choice

# Where a setting of the ``paper`` preset comes from.
PAPER_TEXT = "paper"  # the seed paper's text: Section 3 or Algorithm 1
AUTHORS_CODE = "authors' code"  # where the text is silent: what the authors' code ran
OURS = "ours"  # where both are silent, or where neither fits a 2-core budget
SOURCE_KINDS = (PAPER_TEXT, AUTHORS_CODE, OURS)


@dataclass(frozen=True)
class Sourced:
    """One value of a preset with where it comes from.

    Attributes:
        value: the setting's value.
        source: ``paper``, ``authors' code`` or ``ours`` (``SOURCE_KINDS``).
        note: the paper's words (with where they stand), what the authors' code ran
            (docs/compare-polyrl-ddpg.md has the sources), or why we chose it.
    """

    value: Any
    source: str
    note: str

    def __post_init__(self) -> None:
        require_choice("source", self.source, SOURCE_KINDS)
        if not self.note:
            raise ValueError("a preset value's source needs a note")


def _paper(value: Any, quote: str) -> Sourced:
    return Sourced(value, PAPER_TEXT, quote)


def _code(value: Any, note: str) -> Sourced:
    return Sourced(value, AUTHORS_CODE, note)


def _ours(value: Any, why: str) -> Sourced:
    return Sourced(value, OURS, why)


# The PolyRL paper (Section 3 and Algorithm 1) where its text gives a number or a rule;
# the authors' code (afcarl/polyRL, 2017; /work/shared/reference/authors-code-notes.md)
# where the text is silent; our choice where both are. Where the code contradicts the text
# (the actor's rate, the exploration pool, the updates while exploring, the wall) the text
# wins: docs/compare-polyrl-ddpg.md tabulates each.
PAPER_SOURCED: dict[str, dict[str, Any]] = {
    "loop": {
        "exploration_steps": _paper(
            20_000, '"built with 20,000 exploratory steps per every episode" (Section 3)'
        ),
        "policy_steps": _paper(
            1_000, '"a fixed length of 1000 steps per epoch" (Section 3); T of Algorithm 1'
        ),
        "block_size": _paper(
            1_000,
            '"samples were added to the replay buffer after every 1000 steps" (Section 3); '
            "the code adds every step",
        ),
        "buffer_size": _paper(
            1_000_000, '"Both replay buffers had a maximum size of 10^6" (Section 3)'
        ),
        "exploration_buffer_size": _paper(
            1_000_000,
            '"Both replay buffers had a maximum size of 10^6" (Section 3); the code starts '
            "a fresh pool each exploration phase",
        ),
        "learning_starts": _paper(
            10_000, '"The networks were trained when the buffer size exceeded 10,000" (Section 3)'
        ),
        # random_steps is left to each learner's reference (none for DDPG, and none in
        # Algorithm 1, whose exploration phase comes first).
        "updates_per_step": _paper(
            1, "Algorithm 1 lines 32-35: an update at every step of the DDPG phase"
        ),
        "train_every": _paper(1, "Algorithm 1 lines 32-35: an update at every step"),
        "eval_max_steps": _paper(
            1_000, '"the average return over fixed number of steps (typically 1000)" (Section 3)'
        ),
        "eval_every": _ours(5_000, "the paper is silent: TD3's protocol, every 5000 steps"),
        "eval_episodes": _ours(10, "the paper is silent: TD3's protocol, 10 episodes"),
        "policy_noise": _ours(
            0.1,
            'the paper "can also add a Gaussian noise on the controls" (Section 2.2) with no '
            'σ: TD3\'s "our DDPG" σ = 0.1; the code adds OU noise (April) or none (May)',
        ),
        "steps": _ours(
            1_000_000,
            "the paper trains 15000 epochs of 1000 steps and shows Hopper after 1000; 1M "
            "steps (about 48 cycles of E + T) is the usual MuJoCo budget and fits 2 cores",
        ),
        # Bookkeeping, not learning: 20,000 exploration steps a cycle add up, so keep every
        # 10th for the plots; checkpoint about once a cycle (21,000 steps).
        "record_exploration_every": _ours(10, "bookkeeping: every 10th exploration step kept"),
        "log_every": _ours(1_000, "bookkeeping: a metrics row every 1000 steps"),
        "checkpoint_every": _ours(20_000, "bookkeeping: a checkpoint about once a cycle"),
    },
    "agent": {
        "batch_size": _paper(32, '"using batch samples of size 32" (Section 3)'),
        "actor_lr": _paper(
            1e-3,
            '"the same learning rate for the actor critic with a starting value of 10^-3", '
            "Adam (Section 3); the code's actor runs at 1e-4",
        ),
        "critic_lr": _paper(1e-3, '"the same learning rate for the actor critic ... 10^-3"'),
        "gamma": _paper(0.99, '"The discount factor γ ... was chosen to be 0.99" (Section 3)'),
        "hidden_sizes": _code(
            (32, 32),
            "the paper is silent; (32, 32) actor and critic in most scripts (a (400, 300) "
            "actor for Hopper 3D and Walker)",
        ),
        "tau": _code(0.001, "the paper is silent; τ = 0.001, as the DDPG paper's"),
        "reward_scale": _code(
            0.01, "the paper is silent; rllab DDPG's scale_reward = 0.01 in the DDPG phase"
        ),
    },
    "explorer": {  # per strategy
        "polyrl": {
            "persistence_length": _paper(0.08, '"L_p = 0.08" (Section 3)'),
            "step_size": _paper(0.0004, '"a step size b_0 = 0.0004" (Section 3)'),
            "angle_std": _code(
                0.1, "the paper is silent on σ of the bond angle; 0.1 rad in every version"
            ),
            "calibrate": _code(
                False,
                "the paper gives no θ̄; the code's θ̄ = arccos(exp(-b0/Lp)), uncalibrated, "
                "whose chain is shorter than Lp when σ > 0",
            ),
            "boundary": _paper(
                "restart",
                'Algorithm 1 lines 14-16: "if A_e is not valid then Terminate the episode"; '
                "the code clips the action instead",
            ),
        },
        "gaussian": {  # the DDPG baseline's noise
            "sigma": _ours(
                0.1,
                'the paper\'s DDPG has "Gaussian noise added to the controls" (Section 3.1) '
                'with no σ: TD3\'s "our DDPG" value',
            )
        },
    },
}


def _values(sourced: Any) -> Any:
    """The plain values of a nest of ``Sourced`` values."""
    if isinstance(sourced, dict):
        return {k: _values(v) for k, v in sourced.items()}
    return sourced.value


def _sources(sourced: dict[str, Any], prefix: str = "") -> dict[str, Sourced]:
    """``section.name`` (``explorer.STRATEGY.name``) -> its ``Sourced``."""
    out: dict[str, Sourced] = {}
    for key, value in sourced.items():
        if isinstance(value, dict):
            out.update(_sources(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


PAPER: dict[str, dict[str, Any]] = _values(PAPER_SOURCED)
# Each PAPER setting's source, keyed "loop.steps", "agent.tau", "explorer.polyrl.angle_std".
PAPER_SOURCES: dict[str, Sourced] = _sources(PAPER_SOURCED)

# polyrl's chain settings before the paper preset followed the authors' code where the
# paper is silent: (400, 300) networks, σ = 0.05 rad, no reward scale. The polyrl and fast
# presets keep them, so that their runs and every result they made stay as they were.
_LOOP_BEFORE: dict[str, Any] = {
    "exploration_steps": 20_000,
    "policy_steps": 1_000,
    "block_size": 1_000,
    "buffer_size": 1_000_000,
    "exploration_buffer_size": 1_000_000,
    "learning_starts": 10_000,
    "updates_per_step": 1,
    "train_every": 1,
    "eval_max_steps": 1_000,
    "eval_every": 5_000,
    "eval_episodes": 10,
    "policy_noise": 0.1,
    "steps": 1_000_000,
    "record_exploration_every": 10,
    "log_every": 1_000,
    "checkpoint_every": 20_000,
}
_AGENT_BEFORE: dict[str, Any] = {
    "batch_size": 32,
    "actor_lr": 1e-3,
    "critic_lr": 1e-3,
    "gamma": 0.99,
    "hidden_sizes": (400, 300),  # the DDPG paper's two hidden layers
    "tau": 0.001,  # the DDPG paper's
}
_CHAIN_BEFORE: dict[str, Any] = {
    "persistence_length": 0.08,
    "step_size": 0.0004,
    "angle_std": 0.05,  # polyrl's chain default
}

# The paper's stated numbers, our (400, 300) networks and σ = 0.05 rad where it is silent,
# and polyrl's corrections to its chain: θ̄ calibrated so that the chain's persistence
# length is Lp exactly, and a walk mirrored at the walls (the episode goes on). Measured in
# README.md ("Presets").
POLYRL: dict[str, dict[str, Any]] = {
    "loop": {**_LOOP_BEFORE},
    "agent": {**_AGENT_BEFORE},
    "explorer": {
        "polyrl": {**_CHAIN_BEFORE, "calibrate": True, "boundary": "reflect"},
        "gaussian": {"sigma": 0.1},  # TD3's "our DDPG" value
    },
}

# Learns within minutes on 2 CPU cores: 100k steps of Hopper-v5 take about five minutes
# with PolyRL-DDPG, whose evaluation return passes 500 within them. Each choice trades the
# paper's fidelity for wall time:
FAST: dict[str, dict[str, Any]] = {
    "loop": {
        **_LOOP_BEFORE,
        "steps": 100_000,
        # Short cycles: with E = 20000 a 100k-step run would have five DDPG phases. Here
        # 40% of the steps explore, in cycles of 5000.
        "exploration_steps": 2_000,
        "policy_steps": 3_000,
        # A 100k run never fills more; smaller buffers keep checkpoints small.
        "buffer_size": 100_000,
        "exploration_buffer_size": 100_000,
        "learning_starts": 1_000,  # train from the first thousand steps on
        # k = 50: one jitted call of 50 updates per 50 env steps (same update-to-data ratio).
        "train_every": 50,
        "eval_every": 5_000,
        "eval_episodes": 5,
        "record_exploration_every": 1,
        "checkpoint_every": 5_000,
    },
    "agent": {
        **_AGENT_BEFORE,
        # Smaller networks and TD3's batch and τ: about as sample-efficient on the MuJoCo
        # tasks, several times cheaper per update on a CPU than (400, 300) at batch 32.
        "hidden_sizes": (256, 256),
        "batch_size": 128,
        "tau": 0.005,
    },
    # polyrl's chain (calibrated, reflected at the walls), as fast has always run.
    "explorer": {
        "polyrl": {**POLYRL["explorer"]["polyrl"]},
        "gaussian": {**POLYRL["explorer"]["gaussian"]},
    },
}

PRESETS: dict[str, dict[str, dict[str, Any]]] = {"paper": PAPER, "polyrl": POLYRL, "fast": FAST}
# The one default of `polyrl train`, `polyrl.train` and sweep files: the paper's numbers,
# so a run that names no preset is the seed paper's experiment (1M env steps); `fast` is
# named where minutes matter, as the suites, the demo and the tests do.
DEFAULT_PRESET = "paper"


def get_preset(name: str) -> dict[str, dict[str, Any]]:
    """The preset called ``name`` (``paper``, ``polyrl`` or ``fast``); an unknown name is
    refused with the closest ones."""
    return PRESETS[require_choice("preset", name, PRESETS)]
