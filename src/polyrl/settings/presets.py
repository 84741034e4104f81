"""Named configurations: ``paper`` (the PolyRL paper: its numbers and its chain's rules),
``polyrl`` (the paper with polyrl's two corrections to the chain) and ``fast``.

A preset is data, not a code path: three sections of values (see ``polyrl.settings``)
that a TOML file and the command line override. Its agent values apply to whichever
learner the run uses, where that one has the field; its explorer values are given per
strategy name.
"""

from __future__ import annotations

from typing import Any

from polyrl.checks import require_choice

# The PolyRL paper (Section 3), and the DDPG paper (Lillicrap et al., 2016) where it is
# silent.
PAPER: dict[str, dict[str, Any]] = {
    "loop": {
        "exploration_steps": 20_000,  # "20,000 exploratory steps per every episode"
        "policy_steps": 1_000,  # "a fixed length of 1000 steps per epoch"
        "block_size": 1_000,  # "samples were added to the replay buffer after every 1000 steps"
        "buffer_size": 1_000_000,  # "Both replay buffers had a maximum size of 10^6"
        "exploration_buffer_size": 1_000_000,
        "learning_starts": 10_000,  # "trained when the buffer size exceeded 10,000"
        # random_steps is left to each learner's reference (none for DDPG, and none in
        # Algorithm 1, whose exploration phase comes first).
        # Algorithm 1 updates the networks at every step of the DDPG phase (lines 32-35).
        "updates_per_step": 1,
        "train_every": 1,
        "eval_max_steps": 1_000,  # "average return over ... (typically 1000) steps"
        # Silent in the paper: TD3's protocol of 10 episodes every 5000 steps.
        "eval_every": 5_000,
        "eval_episodes": 10,
        # Silent: "Gaussian noise on the controls" of σ = 0.1, TD3's "our DDPG" value.
        "policy_noise": 0.1,
        # The paper trains for M = 15000 "epochs" of 1000 steps (15M steps, or 315M if
        # each epoch is one of Algorithm 1's cycles of E + T = 21000 steps), and shows
        # Hopper after 1000 of them. Neither fits a 2-core budget: 1M steps, the usual
        # MuJoCo budget (TD3's protocol, and the 2021 form's), which is about 48 cycles.
        "steps": 1_000_000,
        # Bookkeeping, not learning: 20,000 exploration steps a cycle add up, so keep every
        # 10th for the plots; checkpoint about once a cycle (21,000 steps).
        "record_exploration_every": 10,
        "log_every": 1_000,
        "checkpoint_every": 20_000,
    },
    "agent": {
        "batch_size": 32,  # "batch samples of size 32"
        "actor_lr": 1e-3,  # "the same learning rate for the actor critic ... 10^-3", Adam
        "critic_lr": 1e-3,
        "gamma": 0.99,  # "The discount factor γ ... 0.99"
        "hidden_sizes": (400, 300),  # silent: the DDPG paper's two hidden layers
        "tau": 0.001,  # silent: the DDPG paper's soft target update rate
    },
    "explorer": {  # per strategy
        "polyrl": {
            "persistence_length": 0.08,  # "L_p = 0.08"
            "step_size": 0.0004,  # "b_0 = 0.0004"
            # σ of the bond angle: silent in both papers; polyrl's chain default of 0.05 rad.
            "angle_std": 0.05,
            # The paper's θ̄ = arccos(exp(-b0/Lp)), whose chain is shorter than Lp when σ > 0.
            "calibrate": False,
            # Algorithm 1 lines 14-16: an action out of the box ends the episode.
            "boundary": "restart",
        },
        "gaussian": {"sigma": 0.1},  # the baseline's noise: TD3's "our DDPG" value
    },
}

# The paper's numbers with polyrl's corrections to its chain: θ̄ calibrated so that the
# chain's persistence length is Lp exactly, and a walk mirrored at the walls (the episode
# goes on). Measured in README.md ("Presets").
POLYRL: dict[str, dict[str, Any]] = {
    "loop": {**PAPER["loop"]},
    "agent": {**PAPER["agent"]},
    "explorer": {
        **PAPER["explorer"],
        "polyrl": {**PAPER["explorer"]["polyrl"], "calibrate": True, "boundary": "reflect"},
    },
}

# Learns within minutes on 2 CPU cores: 100k steps of Hopper-v5 take about five minutes
# with PolyRL-DDPG, whose evaluation return passes 500 within them. Each choice trades the
# paper's fidelity for wall time:
FAST: dict[str, dict[str, Any]] = {
    "loop": {
        **PAPER["loop"],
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
        **PAPER["agent"],
        # Smaller networks and TD3's batch and τ: about as sample-efficient on the MuJoCo
        # tasks, several times cheaper per update on a CPU than (400, 300) at batch 32.
        "hidden_sizes": (256, 256),
        "batch_size": 128,
        "tau": 0.005,
    },
    # polyrl's chain (calibrated, reflected at the walls), as fast has always run.
    "explorer": {**POLYRL["explorer"]},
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
