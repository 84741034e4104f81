"""polyrl from Python: train, sweep, report and load, each in one call.

    import polyrl
    run = polyrl.train("Hopper-v5", explorer="polyrl", agent="ddpg", preset="fast",
                       steps=20_000, seed=0, out="runs/h0")
    agent = run.agent                      # or polyrl.load("runs/h0")
    action, _ = agent.predict(obs, deterministic=True)

Every setting of ``polyrl train`` is a keyword argument of ``train``, named as its flag
(``learning_starts=1000``, ``hidden_sizes=(64, 64)``, ``persistence_length=0.04``) and
validated the same way; a strategy's setting named like a loop setting takes the
prefix ``explorer_`` (``explorer_steps``), as its flag does. The command line calls these
same functions.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.agents import learner_names
from polyrl.checks import (
    require_choice,
    require_int_at_least,
    require_output_dir,
    unknown_name_message,
)
from polyrl.integrations import SB3_AGENTS
from polyrl.training import DEFAULT_PRESET, LoopConfig, get_preset, load_toml, resolve_config
from polyrl.training.config import (
    LOOP_FIELDS,
    RENAMED_LOOP_FIELDS,
    agent_fields,
    explorer_params,
    merge_layers,
)
from polyrl.training.environment import check_env
from polyrl.training.external_learners import default_explorer, is_external, refuse_inexpressible

Sections = dict[str, dict[str, Any]]


@dataclass(frozen=True)
class Run:
    """A finished (or stopped) run.

    Attributes:
        path: its run directory.
        env_step: env steps it took.
        last_eval: its last mean evaluation return (None where it never evaluated).
        sps: env steps per second over its last interval (None for SB3 runs).
    """

    path: Path
    env_step: int
    last_eval: float | None
    sps: float | None

    @property
    def agent(self) -> Any:
        """The trained policy (``polyrl.load(path)``): ``act(obs)`` and ``predict(obs)``."""
        from polyrl.integrations.loading import load  # JAX or torch: loaded when asked for

        return load(self.path)


def train(
    env: str,
    *,
    out: str | os.PathLike,
    preset: str = DEFAULT_PRESET,
    config: str | os.PathLike | None = None,
    force: bool = False,
    progress: bool = True,
    callback: Callable[[Any], Any] | None = None,
    **settings: Any,
) -> Run:
    """Train on ``env`` into the run directory ``out``.

    Args:
        env: a gymnasium id with a Box action space.
        out: the run directory; refused where it holds a run already, unless ``force``.
        preset: the named configuration the other settings override (``paper``, ``fast``).
        config: a TOML settings file, between the preset and ``settings``.
        force: overwrite the run already in ``out``.
        progress: draw a progress bar on stderr.
        callback: for polyrl's own learners, called at each evaluation and checkpoint
            with a ``polyrl.training.session.RunEvent``; returning False stops the run.
        **settings: any setting of ``polyrl train`` (``explorer``, ``agent``, ``steps``,
            ``seed``, ``env_kwargs`` (a dict of the task's keyword arguments), learner
            and strategy settings, ...).

    Raises:
        ValueError: for any bad setting, before anything is written.
    """
    out = require_output_dir("out", out)
    file_values = load_toml(config) if config is not None else None
    given = split_settings({"env": env, **settings}, preset, file_values)
    return train_from_layers(
        preset, file_values, given, out=out, force=force, progress=progress, callback=callback
    )


def train_from_layers(
    preset: str,
    file_values: Sections | None,
    given: Sections,
    *,
    out: str | os.PathLike,
    force: bool = False,
    progress: bool = True,
    callback: Callable[[Any], Any] | None = None,
) -> Run:
    """Train from the three layers (preset < file < given), polyrl's learners or SB3's."""
    preset_values = get_preset(preset)
    agent = merge_layers(preset_values, file_values, given)["loop"].get("agent", LoopConfig.agent)
    if agent in SB3_AGENTS:
        if callback is not None:
            raise ValueError(f"{agent} runs Stable-Baselines3's own loop and takes no callback")
        return _train_sb3(agent, preset_values, file_values, given, out, force, progress)
    config = resolve_config(preset_values, file_values, given)
    check_env(config.loop.env, config.loop.env_kwargs)
    # Imported once the settings are valid: the loops import JAX.
    from polyrl.training.launch import start_run as _start_run

    result = _start_run(config, out, force=force, progress=progress, callback=callback)
    return Run(result.path, result.env_step, result.last_eval, result.sps)


def train_config(
    config: Any, out: str | os.PathLike, *, force: bool = False, progress: bool = True
) -> Run:
    """Train a resolved ``TrainConfig`` into ``out``, with polyrl's learner or SB3's (the
    way a sweep's runs start)."""
    if is_external(config.loop.agent):
        # Imported here: torch and SB3 load only for these runs.
        from polyrl.integrations.sb3_baselines import train_sb3_config
        from polyrl.training.run_lock import held

        with held(out, "--out"):  # one process per run directory, as for polyrl's learners
            train_sb3_config(config, Path(out), force=force, progress=progress)
        status = _status(Path(out))
        return Run(Path(out), int(status["env_step"]), status.get("last_eval"), None)
    from polyrl.training.launch import start_run as _start_run

    result = _start_run(config, out, force=force, progress=progress)
    return Run(result.path, result.env_step, result.last_eval, result.sps)


def resume(out: str | os.PathLike, *, progress: bool = True, callback: Any = None) -> Run:
    """Continue the run in ``out`` from its last checkpoint (``polyrl train --resume``)."""
    from polyrl.training.launch import resume_run as _resume_run

    result = _resume_run(out, progress=progress, callback=callback)
    return Run(result.path, result.env_step, result.last_eval, result.sps)


def split_settings(
    settings: dict[str, Any], preset: str = DEFAULT_PRESET, file_values: Sections | None = None
) -> Sections:
    """Flat keyword settings into the loop, agent and explorer sections, by name: a loop
    setting, a setting of the chosen learner, or one of the chosen strategy (``explorer_X``
    for a strategy setting ``X`` named like a loop setting)."""
    chosen = merge_layers(get_preset(preset), file_values, {"loop": settings})["loop"]
    agent = chosen.get("agent", LoopConfig.agent)
    explorer = chosen.get("explorer", default_explorer(agent, LoopConfig.explorer))
    require_choice("agent", agent, [*learner_names(), *SB3_AGENTS])
    # SB3's learners take the settings of their JAX twins.
    agent_keys = agent_fields(agent)
    explorer_keys = explorer_params(explorer)
    sections: Sections = {"loop": {}, "agent": {}, "explorer": {}}
    for key, value in settings.items():
        prefixed = key.removeprefix("explorer_")
        if key in LOOP_FIELDS or key in RENAMED_LOOP_FIELDS:
            sections["loop"][key] = value
        elif key in agent_keys:
            sections["agent"][key] = value
        elif key in explorer_keys or (prefixed != key and prefixed in explorer_keys):
            sections["explorer"][prefixed if prefixed in explorer_keys else key] = value
        else:
            valid = [*LOOP_FIELDS, *agent_keys, *explorer_keys]
            raise ValueError(
                unknown_name_message(f"setting (for {agent} with {explorer})", key, valid)
            )
    return sections


def sweep(
    file: str | os.PathLike,
    *,
    out: str | os.PathLike | None = None,
    backend: str = "local",
    workers: int | None = None,
    threads: int = 1,
    address: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> Any:
    """Run the grid of sweep file ``file`` (``polyrl sweep``); returns its summary
    (total, completed, failed, skipped). Rerunning skips what is done."""
    from polyrl.experiments.backends import BACKENDS, make_backend
    from polyrl.experiments.grid import expand
    from polyrl.experiments.runner import run_sweep
    from polyrl.experiments.store import SweepStore
    from polyrl.experiments.sweep_file import load_sweep

    require_choice("backend", backend, BACKENDS)
    if workers is not None:
        require_int_at_least("workers", workers, 1)
    require_int_at_least("threads", threads, 1)
    file = Path(file)
    runs = expand(load_sweep(file))
    store = SweepStore(Path(out) if out is not None else Path("sweeps") / file.stem)
    engine = make_backend(backend, store.path, workers=workers, address=address, threads=threads)
    return run_sweep(store, runs, file, engine, retry_failed=retry_failed, progress=progress)


def load(path: str | os.PathLike, policy: str = "final") -> Any:
    """A trained policy, ready to act: ``polyrl.load("runs/hopper").act(obs)``.

    ``path`` is a run directory (its ``policy-final``, or ``policy-best`` with
    ``policy="best"``; an SB3 run's model.zip) or a policy file. Returns a
    ``polyrl.agents.policy_file.Policy`` or a ``polyrl.integrations.sb3_policy.SB3Policy``
    (see ``polyrl.integrations.loading.load``).
    """
    # Imported here so that `import polyrl` loads neither JAX nor torch.
    from polyrl.integrations.loading import load as load_any

    return load_any(path, policy=policy)


def report(*paths: str | os.PathLike, out: str | os.PathLike = "report") -> Any:
    """Figures, tables and statistics of run and sweep directories (``polyrl report``);
    returns what it wrote (``html`` and ``markdown`` paths) and the runs it left out or
    flagged (``polyrl.reporting.build.BuiltReport``)."""
    from polyrl.reporting.build import build_report

    return build_report([Path(p) for p in paths], Path(out))


# --- Stable-Baselines3 baselines ------------------------------------------------------------


def _train_sb3(
    agent: str,
    preset_values: Sections,
    file_values: Sections | None,
    given_values: Sections,
    out: str | os.PathLike,
    force: bool,
    progress: bool,
) -> Run:
    """Train a Stable-Baselines3 baseline into a run directory of polyrl's format, from
    the same layers and resolved config as a JAX run of its twin learner
    (``polyrl.training.external_learners``)."""
    refuse_inexpressible(agent, merge_layers({}, file_values, given_values))
    config = resolve_config(preset_values, file_values, given_values)
    check_env(config.loop.env, config.loop.env_kwargs)
    return train_config(config, out, force=force, progress=progress)


def _status(path: Path) -> dict[str, Any]:
    from polyrl.training import RunDirectory

    return RunDirectory(path).status() or {}
