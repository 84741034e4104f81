"""A run's TensorBoard events, written with tensorboardX's ``SummaryWriter`` (no torch).

What a run logs: every numeric column of its metrics rows (returns, losses, steps per
second, the update accounting where the rows have it); each training episode's return
and length at the env step it ended; each evaluation's returns as a histogram with their
mean, spread and range; the run's settings as a text summary, and as TensorBoard hparams
with the final evaluation when the run ends, in the same run (one run per run directory,
one tag per quantity).

Event files are append-only streams, not atomic files: a killed run may leave events past
its last checkpoint. A resumed run opens its writer with ``purge_step`` at the first step
after the rows it keeps, so TensorBoard hides what the killed process wrote beyond them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

# Columns of metrics.csv that are not scalars to plot, or are plotted under another name
# already: eval_return is the evaluation's mean, eval/return_mean (``write_evaluation``).
NOT_SCALARS = ("env_step", "phase", "wall_time", "eval_return")


class TensorBoardEvents:
    """Writes a run's events under ``folder``; ``purge_step`` hides events the run wrote at
    that step or later before it was resumed."""

    def __init__(self, folder: str | Path, purge_step: int | None = None) -> None:
        from tensorboardX import SummaryWriter  # imported only where a run logs

        self.folder = Path(folder)
        self._writer = SummaryWriter(str(self.folder), purge_step=purge_step, flush_secs=30)

    def write(self, row: dict[str, str]) -> None:
        """Add the numeric columns of one metrics row (strings, as in metrics.csv)."""
        step = int(row["env_step"])
        for name, text in row.items():
            if name not in NOT_SCALARS and text not in ("", "nan"):
                self._writer.add_scalar(name, float(text), step)

    def write_episodes(self, episodes: list[tuple[int, float, int]]) -> None:
        """Training episodes as (env step at their end, return, length in steps)."""
        for step, episode_return, length in episodes:
            self._writer.add_scalar("train/episode_return", episode_return, step)
            self._writer.add_scalar("train/episode_length", length, step)

    def write_evaluation(self, step: int, returns: np.ndarray) -> None:
        """One evaluation's returns (K,): their histogram, mean, std, min and max."""
        returns = np.asarray(returns, dtype=np.float64)
        self._writer.add_histogram("eval/returns", returns, step)
        for name, value in (
            ("mean", returns.mean()),
            ("std", returns.std()),
            ("min", returns.min()),
            ("max", returns.max()),
        ):
            self._writer.add_scalar(f"eval/return_{name}", float(value), step)

    def write_settings(self, config: dict[str, Any]) -> None:
        """The run's resolved config as a text summary (JSON)."""
        text = json.dumps(config, indent=2, sort_keys=True, default=str)
        self._writer.add_text("settings", f"```json\n{text}\n```", 0)

    def write_hparams(
        self, config: dict[str, Any], metrics: dict[str, float], step: int | None = None
    ) -> None:
        """The run's settings as TensorBoard hparams, beside its final ``metrics`` (at env
        step ``step``), in the run's own event stream: ``SummaryWriter.add_hparams`` would
        open a second run (a subfolder), listing every run twice in TensorBoard."""
        from tensorboardX.summary import hparams

        flat = {
            f"{section}.{key}": value if isinstance(value, bool | int | float | str) else str(value)
            for section, values in config.items()
            if isinstance(values, dict)
            for key, value in values.items()
        }
        finite = {f"hparam/{k}": float(v) for k, v in metrics.items() if np.isfinite(v)}
        for summary in hparams(flat, finite):  # experiment, session start, session end
            self._writer.file_writer.add_summary(summary)
        for tag, value in finite.items():
            self._writer.add_scalar(tag, value, step)

    def flush(self) -> None:
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()
