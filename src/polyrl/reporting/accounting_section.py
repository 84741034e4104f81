"""The report's accounting table: what each method spent its env steps on and how often
it trained, beside its returns.

Two methods of one budget can differ widely in how many updates they make and when they
start: by the ``paper`` preset's arithmetic, Algorithm 1's B^d grows by 1,000 steps per
21,000-step cycle and trains once it holds 10,000, so its first actor update comes at env
step 230,001, and over 1M steps it makes 37,000 actor updates where DDPG with Gaussian
noise makes 990,000. A reader comparing returns should see that, so every
task section shows it right under its final returns (the columns are those of
``polyrl.training.run_dir.ACCOUNTING_COLUMNS``, read from each run's last metrics row).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from polyrl.reporting.document import Document
from polyrl.reporting.outputs import write_csv
from polyrl.reporting.run_records import RunRecord

# (column of metrics.csv, heading in the table)
_SHOWN = (
    ("actor_updates", "actor updates"),
    ("critic_updates", "critic updates"),
    ("first_actor_update", "first actor update (env step)"),
    ("steps_explore", "exploration-phase steps"),
    ("steps_policy", "policy-phase steps"),
    ("steps_random", "uniform random steps"),
    ("steps_train", "plain-loop steps"),
    ("invalid_actions", "episodes ended at invalid actions"),
    ("model_updates", "dynamics-model updates (VIME's BNN)"),
    ("steps_chain", "steps the 2021 chain acted"),
    ("chain_exits", "exits from the 2021 chain to the policy"),
)
# (RunRecord attribute, heading): a reward bonus's figures over the whole run, beside the
# accounting because they say what the learner learned from.
_BONUS = (
    ("bonus_mean", "mean bonus per step (VIME)"),
    ("bonus_share", "bonus's share of the reward learned from"),
)


def accounting_table(
    doc: Document, slug: str, methods: dict[str, list[RunRecord]], out: Path
) -> None:
    """Add the accounting table of one task's ``methods`` to ``doc``, its CSV to ``out``."""
    header = ["method", "seeds", "final return (mean)", *(h for _, h in _SHOWN + _BONUS)]
    rows, cells = [], []
    for label, runs in sorted(methods.items()):
        final = float(np.mean([r.final_return for r in runs]))
        values = [_mean([r.accounting.get(c) for r in runs]) for c, _ in _SHOWN]
        bonus = [_mean([getattr(r, a) for r in runs]) for a, _ in _BONUS]
        rows.append([label, len(runs), final, *values, *bonus])
        cells.append(
            [label, str(len(runs)), f"{final:.1f}", *(_cell(v) for v in values),
             *(_small(v) for v in bonus)]
        )  # fmt: skip
    columns = ["method", "seeds", "final_return", *(c for c, _ in _SHOWN + _BONUS)]
    write_csv(out / f"{slug}_accounting.csv", columns, rows)
    doc.paragraph(
        "Accounting: what each method did with its env steps, the mean over its seeds. "
        "Equal budgets of env steps need not be equal training: count the updates, and "
        "see when the first actor update came, before comparing the returns above "
        "(\u2014: the run never made one, or its metrics predate these columns). A reward "
        "bonus's share is of the reward its learner learned from: the bonus over the "
        "bonus plus the env's reward, on the same transitions."
    )
    doc.table(header, cells, f"{slug}_accounting.csv")


def _mean(values: list[float | None]) -> float | None:
    """The mean of ``values``; None where any run lacks the value."""
    if not values or any(v is None for v in values):
        return None
    return float(np.mean(values))


def _small(value: float | None) -> str:
    """A bonus's figure, which is often far below 1: three significant digits."""
    return "\u2014" if value is None else f"{value:.3g}"


def _cell(value: float | None) -> str:
    if value is None:
        return "\u2014"
    return f"{value:,.0f}" if float(value).is_integer() else f"{value:,.1f}"
