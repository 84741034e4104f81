"""Training loops: Algorithm 1 (PolyRL on DDPG) and the plain off-policy loop, their
sessions, evaluation, checkpoints and the run directory.

A run starts and resumes through ``polyrl.launch`` (``start_run``, ``resume_run``), which
runs polyrl's learners here (``jax_run``) and other libraries' through
``polyrl.integrations``.
"""

from polyrl.training.run_dir import METRICS_COLUMNS, TIMING_COLUMNS, RunDirectory

__all__ = ["METRICS_COLUMNS", "TIMING_COLUMNS", "RunDirectory"]
