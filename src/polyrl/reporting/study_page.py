"""What a report says first of the study its runs belong to: what the study is, and the
figures a reader of it wants before the per-task sections (``StudyPage``).

A benchmark suite's page (``suite_page``) names the suite, its budget and the command
that ran it, opens with the goals reached in training in each maze it runs, and gives
each run the command that trains it again.
"""

from __future__ import annotations

import shlex
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from polyrl.experiments.study import study_command
from polyrl.experiments.suites import SuiteRuns
from polyrl.reporting.coverage_section import goal_episodes_section, state_coverage_section
from polyrl.reporting.document import Document
from polyrl.reporting.exploration_runs import ExplorationRecord
from polyrl.reporting.methods import group_by_method
from polyrl.reporting.run_records import RunRecord
from polyrl.reporting.task_labels import task_label


@dataclass(frozen=True)
class StudyPage:
    """The opening of a study's report.

    Attributes:
        paragraph: what the study is and how it was run.
        goal_tasks: the tasks whose goals reached in training are counted first (the
            mazes', in goal episodes or steps at the goal; other tasks have no goal and
            are passed over).
        coverage_first: the state coverage of each strategy alone (the study's coverage
            runs) comes next, before the learning.
        commands: run directory name -> the command that trains that run again (runs.csv).
    """

    paragraph: str
    goal_tasks: list[str] = field(default_factory=list)
    coverage_first: bool = False
    commands: dict[str, str] = field(default_factory=dict)


def suite_page(suite: SuiteRuns, commands: dict[str, str], steps: int | None) -> StudyPage:
    """The page of benchmark suite ``suite`` (at its budget), run with ``--steps steps``
    where given; ``commands`` gives each run's command (``experiments.study``)."""
    budget = f" ({suite.budget_description})" if suite.budget_description else ""
    paragraph = (
        f"Benchmark suite {suite.name}: {suite.description}. Budget {suite.budget}{budget}; "
        f"{suite.seeds} seed(s) per cell. Command: `{shlex.join(study_command(suite, steps))}`."
    )
    # A suite with a [coverage] table opens with each strategy alone on each task.
    return StudyPage(
        paragraph,
        goal_tasks=_training_tasks(suite),
        coverage_first=suite.coverage_steps > 0,
        commands=commands,
    )


def _training_tasks(suite: SuiteRuns) -> list[str]:
    """The tasks of the suite's training runs as the report labels them
    (``reporting.task_labels``), in the suite's order."""
    loops = [r.config.loop for r in suite.runs if hasattr(r.config, "loop")]
    return list(dict.fromkeys(task_label(x.env, x.env_kwargs, x.wrappers) for x in loops))


def write_opening(
    doc: Document,
    out: Path,
    page: StudyPage,
    records: list[RunRecord],
    explorations: list[ExplorationRecord],
) -> None:
    """The page's blocks, and the figures and CSVs they show, into ``doc`` and ``out``."""
    doc.paragraph(page.paragraph)
    if page.coverage_first:
        for task, traces in coverage_by_strategy(explorations).items():
            steps = next(e.steps for e in explorations if e.task == task)
            state_coverage_section(doc, out, task, traces, steps)
    for task in page.goal_tasks:
        runs = [r for r in records if r.task == task]
        if runs:
            goal_episodes_section(doc, out, task, group_by_method(runs))


def coverage_by_strategy(explorations: list[ExplorationRecord]) -> dict[str, dict[str, list]]:
    """Task -> strategy -> the traces of its seeds, in seed order; a strategy measured at
    several settings on one task is labelled by its parameters too."""
    settings: dict[str, dict[tuple[str, str], list[ExplorationRecord]]] = defaultdict(dict)
    for e in explorations:
        settings[e.task].setdefault(e.setting[1:], []).append(e)
    out: dict[str, dict[str, list]] = {}
    for task, by_setting in settings.items():
        counts = defaultdict(int)
        for explorer, _ in by_setting:
            counts[explorer] += 1
        out[task] = {
            (explorer if counts[explorer] == 1 else f"{explorer} {key}"): [
                e.trace for e in sorted(found, key=lambda e: e.seed)
            ]
            for (explorer, key), found in by_setting.items()
        }
    return out
