"""The Stable-Baselines3 callback that writes a baseline run's metrics rows and status, as
polyrl's own loop does (``polyrl.integrations.sb3_baselines``).

Rows and evaluations follow the JAX session's schedule (``polyrl.training.session``): a row
every ``log_every`` env steps and at the end, an evaluation every ``eval_every`` steps and
at the end, by polyrl's own ``Evaluator`` (K episodes of the deterministic policy, each
reset seeded from the run's ``eval_env`` stream, at most ``eval_max_steps`` steps; the
first filmed where ``capture_video`` chooses the evaluation). So an SB3 run and a JAX run
of one config evaluate at the same env steps on the same episodes' starts.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from polyrl.explore import Explorer, end_episodes
from polyrl.integrations.sb3_models import update_counts
from polyrl.settings import LoopConfig
from polyrl.training.evaluation import Evaluator, films
from polyrl.training.interruption import StopRequest
from polyrl.training.run_dir import PHASES, RunDirectory


class RunRecorder(BaseCallback):
    """Writes metrics rows and status.json for an SB3 run, as polyrl's own loop does.

    Each row holds the evaluation at its step (where one ran), the mean return of the
    training episodes that ended in the interval, the learner's latest losses, the
    interval's env steps per second (evaluation time left out) and the accounting
    columns (``polyrl.training.run_dir.ACCOUNTING_COLUMNS``).

    Args:
        run_dir: the run directory.
        evaluator: polyrl's evaluation envs.
        eval_rng: the run's ``eval_env`` stream.
        loop: the run's loop settings: its budget (the end of training is evaluated and
            logged), ``eval_every`` and ``log_every``.
        random_steps: the first steps of uniform (or warm-up) actions, phase ``random``.
        warmup: SAC's warm-up strategy, told where episodes end; None otherwise.
        bar: the progress bar.
        stop: set by SIGINT or SIGTERM (``polyrl.training.lifecycle``): SB3's loop stops
            at the next step.
        bonus: a reward bonus among the run's callbacks (VIME's,
            ``polyrl.integrations.sb3_vime.VimeBonus``), whose latest figures go into the
            rows and whose model updates into the accounting; None without one.
    """

    def __init__(
        self,
        run_dir: RunDirectory,
        evaluator: Evaluator,
        eval_rng: np.random.Generator,
        loop: LoopConfig,
        random_steps: int,
        warmup: Explorer | None,
        bar: tqdm,
        stop: StopRequest,
        bonus: Any = None,
    ) -> None:
        super().__init__()
        self.bonus = bonus
        self.bar = bar
        self.run_dir = run_dir
        self.evaluator = evaluator
        self.eval_rng = eval_rng
        self.stop = stop
        self.steps = loop.steps
        self.loop = loop
        self.eval_every, self.log_every = loop.eval_every, loop.log_every
        self.random_steps = random_steps
        self.warmup = warmup
        self.episodes = 0
        self.returns: list[float] = []
        self.next_eval, self.next_log = self.eval_every, self.log_every
        self.last_eval: float | None = None
        self.first_actor_update: int | None = None
        self.started = time.perf_counter()
        self._interval = (0, self.started)
        self._excluded = 0.0  # evaluation seconds in the interval

    def _on_training_start(self) -> None:
        self.started = time.perf_counter()
        self._interval = (self.num_timesteps, self.started)

    def _on_rollout_start(self) -> None:
        # SB3 trains between rollouts: here the env steps taken are those it trained on.
        if self.first_actor_update is None and update_counts(self.model)[0] > 0:
            self.first_actor_update = self.num_timesteps

    def _on_step(self) -> bool:
        if self.stop.requested:
            return False  # an SB3 run keeps no checkpoint: it stops here, interrupted
        self.bar.update(self.num_timesteps - self.bar.n)
        dones = np.asarray(self.locals["dones"], dtype=bool)
        if self.warmup is not None and dones.any():
            end_episodes(self.warmup, dones)
        for info, done in zip(self.locals["infos"], dones, strict=True):
            if done and "episode" in info:
                self.episodes += 1
                self.returns.append(float(info["episode"]["r"]))
        step = self.num_timesteps
        if step >= self.steps:
            return True  # the last row comes after the last updates: _on_training_end
        evaluated = False
        if step >= self.next_eval:
            self._evaluate(films(self.loop, self.next_eval, last=False))
            evaluated = True
            while self.next_eval <= step:
                self.next_eval += self.eval_every
        if step >= self.next_log:
            self._log_row(evaluated)
            while self.next_log <= step:
                self.next_log += self.log_every
        return True

    def _on_training_end(self) -> None:
        # As a JAX run's last evaluation, after the last block's updates (SB3 trains after
        # the callback's last step). TRPO collects whole rollouts, so it may end past the
        # budget.
        if self.stop.requested:
            return
        self._evaluate(films(self.loop, self.next_eval, last=True))
        self._log_row(True)

    def _evaluate(self, film: bool) -> None:
        start = time.perf_counter()  # rendering and encoding included
        video = self.run_dir.video(self.num_timesteps) if film else None
        returns = self.evaluator.evaluate(_act, self.model, self.eval_rng, video)
        self.last_eval = float(np.mean(returns))
        self.bar.set_postfix(eval=f"{self.last_eval:.1f}", refresh=False)
        self._excluded += time.perf_counter() - start

    def accounting(self) -> dict[str, Any]:
        """Updates and env steps per phase so far, as a JAX run records them."""
        actor, critic = update_counts(self.model)
        random = min(self.num_timesteps, self.random_steps)
        steps = {"random": random, "train": self.num_timesteps - random}
        return {
            "actor_updates": actor,
            "critic_updates": critic,
            "first_actor_update": self.first_actor_update,
            **{f"steps_{p}": steps.get(p, 0) for p in PHASES},
            "invalid_actions": 0,
            "model_updates": 0 if self.bonus is None else self.bonus.model_updates,
        }

    def _log_row(self, evaluated: bool) -> None:
        step0, time0 = self._interval
        busy = time.perf_counter() - time0 - self._excluded
        losses = self.model.logger.name_to_value
        step = self.num_timesteps
        self.run_dir.append_metrics(
            {
                "env_step": step,
                "phase": "random" if step <= self.random_steps else "train",
                "cycle": 0,
                "episode": self.episodes,
                "eval_return": self.last_eval if evaluated else None,
                "train_return": float(np.mean(self.returns)) if self.returns else None,
                # TRPO's critic is its value function; its actor has no loss of its own.
                "critic_loss": losses.get("train/critic_loss", losses.get("train/value_loss")),
                "actor_loss": losses.get("train/actor_loss"),
                "sps": (step - step0) / max(busy, 1e-9),
                "wall_time": time.perf_counter() - self.started,
                **({} if self.bonus is None else self.bonus.metrics()),
                **self.accounting(),
            }
        )
        self.returns = []
        self.run_dir.write_status(
            "running", env_step=step, last_eval=self.last_eval, **self.accounting()
        )
        self._interval, self._excluded = (step, time.perf_counter()), 0.0


def _act(model: Any, obs: np.ndarray) -> np.ndarray:
    """The deterministic policy's actions (K, d) in the env's units, for ``Evaluator``."""
    return model.predict(obs, deterministic=True)[0]
