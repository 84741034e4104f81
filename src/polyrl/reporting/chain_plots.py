"""Chain diagnostics as pictures: measured bond correlation against theory."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from polyrl.diagnostics import theory_correlation


def correlation_figure(
    lags: np.ndarray,
    correlation: np.ndarray,
    step_size: float,
    persistence_length: float,
    *,
    title: str = "Bond correlation",
    label: str = "measured",
) -> Figure:
    """Measured <u_i · u_(i+k)> against lag k, beside exp(-k b0 / Lp)."""
    fig, ax = plt.subplots(figsize=(5.8, 3.8), dpi=110)
    ax.plot(lags, correlation, "-", color="#0072B2", lw=2, label=label)
    ax.plot(
        lags,
        theory_correlation(lags, step_size, persistence_length),
        "--",
        color="black",
        lw=1.5,
        label=f"theory exp(−k b0/Lp), Lp={persistence_length:.3g}",
    )
    ax.axhline(0, color="grey", lw=0.5)
    ax.set(xlabel="lag k (bonds)", ylabel="bond correlation ⟨u_i·u_{i+k}⟩", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
