"""The comparisons a report gives besides its primary one, and how many of their intervals
would miss 0.5 by chance alone.

A report gives many intervals of P(X > Y): each method under study against each baseline
on each task, and across the tasks against the best baseline. A suite file may declare one
comparison primary before its runs (``polyrl.reporting.primary_comparison``); every other
is secondary, exploratory. Were every pair of methods alike, a 95% interval would lie
wholly above 0.5 with probability about (1 - 0.95) / 2 = 0.025, and wholly below with the
same: of m secondary intervals, about 0.025·m would lie on each side by chance alone. The
report sets the count it found on each side beside that number, so that a reader can judge
how many of the intervals that miss 0.5 to discount. The intervals share runs, so they are
not independent: the number is a yardstick, not a test.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from polyrl.reporting.document import Document
from polyrl.reporting.outputs import write_csv
from polyrl.reporting.statistics import CONFIDENCE

PRIMARY = "primary"
SECONDARY = "secondary"
# Where an interval was computed when it is not one task's: pooled over the tasks.
ACROSS_TASKS = "across the tasks"
# The chance that a 95% interval lies wholly on one given side of 0.5 where the two
# methods are alike: half of what the interval leaves out.
CHANCE_PER_SIDE = (1.0 - CONFIDENCE) / 2


@dataclass(frozen=True)
class ComparisonInterval:
    """One P(method > against) a report gives, with its 95% CI.

    Attributes:
        where: the task, or ``ACROSS_TASKS``.
        method, against: the two methods, as the report labels them.
        p, low, high: the estimate and its interval.
        role: ``PRIMARY`` (the comparison the suite file declared, on a pooled task or
            across them) or ``SECONDARY``.
    """

    where: str
    method: str
    against: str
    p: float
    low: float
    high: float
    role: str

    @property
    def side(self) -> str:
        """The side of 0.5 the interval lies wholly on, "above" or "below"; "" if it holds 0.5."""
        return side_of_half(self.low, self.high)


@dataclass(frozen=True)
class SecondaryCount:
    """What the secondary-comparisons section counted.

    Attributes:
        intervals: m, the secondary intervals.
        above, below: how many lie wholly above and wholly below 0.5.
        expected_per_side: the number expected on each side by chance alone, 0.025·m.
    """

    intervals: int
    above: int
    below: int
    expected_per_side: float


def side_of_half(low: float, high: float) -> str:
    """The side of 0.5 that [low, high] lies wholly on, "above" or "below"; "" where it
    holds 0.5."""
    return "above" if low > 0.5 else "below" if high < 0.5 else ""


def comparison_role(method: str, against: str, primary: tuple[str, str] | None) -> str:
    """``PRIMARY`` where (``method``, ``against``) is the declared pair, in either order (the
    same comparison read from the other side), else ``SECONDARY``; ``primary`` is None on a
    task reported apart and where none is declared."""
    if primary is not None and {method, against} == set(primary):
        return PRIMARY
    return SECONDARY


def chance_count_section(
    doc: Document, intervals: list[ComparisonInterval], primary_declared: bool, out: Path
) -> SecondaryCount | None:
    """The section that counts the secondary intervals above and below 0.5 beside the
    number expected on each side by chance alone, and their CSV (secondary_comparisons.csv);
    nothing, and None, where ``intervals`` hold no secondary one (a report of one method).

    Returns:
        the counts, None where there was no secondary interval.
    """
    secondary = [c for c in intervals if c.role == SECONDARY]
    m = len(secondary)
    if m == 0:
        return None
    above = sum(c.side == "above" for c in secondary)
    below = sum(c.side == "below" for c in secondary)
    write_csv(
        out / "secondary_comparisons.csv",
        ["where", "method", "against", "p", "ci_low", "ci_high", "side"],
        [[c.where, c.method, c.against, c.p, c.low, c.high, c.side] for c in secondary],
    )
    doc.heading("Secondary comparisons")
    which = (
        "besides the primary comparison, which the suite file declared before the runs"
        if primary_declared
        else "and declares none of them primary (a suite file's [report] primary does, "
        "before the runs)"
    )
    expected = CHANCE_PER_SIDE * m
    doc.paragraph(
        f"The report gives m = {m} intervals of P(X > Y) {which}: each is secondary, "
        f"exploratory. Were every pair of methods alike, each {CONFIDENCE:.0%} interval "
        f"would lie wholly above 0.5 with probability about (1 - {CONFIDENCE:g}) / 2 = "
        f"{CHANCE_PER_SIDE:g}, and wholly below with the same: about {CHANCE_PER_SIDE:g}·m "
        f"= {expected:.2f} would lie on each side by chance alone. The intervals share runs "
        "and are not independent, so this is a yardstick for how many to discount, not a "
        "test:"
    )
    doc.table(
        ["side of 0.5", f"intervals wholly on it (of m = {m})", "expected by chance"],
        [["above", str(above), f"{expected:.2f}"], ["below", str(below), f"{expected:.2f}"]],
        "secondary_comparisons.csv",
    )
    return SecondaryCount(m, above, below, expected)
