"""Walk a persistent action chain on its own, with no environment, and draw it.

Writes chain.png (the heatmap of visited actions), correlation.png (measured bond
correlation beside the theory curve) and chain.npz (the positions) into --out, and prints
the chain's diagnostics and its time scale: persistence in steps (Lp / b0), the contour and
end-to-end distance of an episode of --episode-steps steps, and the step relative to the box.
"""

from __future__ import annotations

import argparse

from polyrl import atomic
from polyrl.chain import BOUNDARIES, PersistentChain
from polyrl.chain.time_scale import chain_time_scale
from polyrl.checks import format_bytes, machine_memory, require_int_at_least, require_output_dir
from polyrl.diagnostics import (
    bond_correlation,
    coverage,
    end_to_end_distance,
    persistence_length,
    radius_of_gyration,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dim", type=int, default=2, help="action dimension d")
    p.add_argument("--steps", type=int, default=20000, help="number of chain steps")
    p.add_argument("--persistence-length", type=float, default=0.08, help="Lp, action units")
    p.add_argument("--step-size", type=float, default=0.0004, help="bond length b0")
    p.add_argument("--angle-std", type=float, default=0.05, help="σ of the bond angle, rad")
    p.add_argument("--low", type=float, default=-1.0, help="lower bound of the action box")
    p.add_argument("--high", type=float, default=1.0, help="upper bound of the action box")
    p.add_argument("--boundary", default="reflect", help=f"one of {', '.join(BOUNDARIES)}")
    p.add_argument(
        "--no-calibrate",
        dest="calibrate",
        action="store_false",
        help="use the paper's uncalibrated bond angle θ̄ = arccos(exp(-b0/Lp))",
    )
    p.add_argument(
        "--episode-steps",
        type=int,
        default=1000,
        help="episode length T for the time-scale lines (1000: the MuJoCo tasks)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    # A string, not a Path: Path("") would turn an empty --out into the current folder.
    p.add_argument("--out", default="chain-demo", help="output folder")


# The walk and the diagnostics hold about this many arrays the size of the positions at
# once (peak memory measured at 5.3 times the positions' size for d = 1000, 20000 steps).
POSITION_COPIES = 6


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl --help` builds every command's options and
    # must not wait for matplotlib.
    from polyrl.reporting.action_maps import action_heatmap
    from polyrl.reporting.chain_plots import correlation_figure

    if args.steps < 2:
        raise ValueError(f"--steps must be an integer >= 2, got {args.steps}")
    # Before the chain, and the folder is checked before anything is written.
    require_int_at_least("--episode-steps", args.episode_steps, 1)
    out = require_output_dir("--out", args.out)
    positions = (args.steps + 1) * max(args.dim, 1) * 8  # float64 A_0 .. A_steps
    if POSITION_COPIES * positions > machine_memory():
        raise ValueError(
            f"--dim {args.dim} with --steps {args.steps} needs about "
            f"{format_bytes(POSITION_COPIES * positions)} (the positions are "
            f"{format_bytes(positions)}, and the diagnostics hold about {POSITION_COPIES} "
            f"arrays that size) but this machine's memory is {format_bytes(machine_memory())}; "
            "lower --steps or --dim"
        )
    # Building the chain validates every parameter before anything is written.
    chain = PersistentChain(
        dim=args.dim,
        persistence_length=args.persistence_length,
        step_size=args.step_size,
        angle_std=args.angle_std,
        low=args.low,
        high=args.high,
        boundary=args.boundary,
        calibrate=args.calibrate,
        seed=args.seed,
    )
    positions = chain.walk(args.steps + 1)[:, 0]  # A_0 .. A_steps
    lags, corr = bond_correlation(
        positions, max_lag=int(3 * chain.effective_persistence_length / chain.step_size)
    )
    measured = persistence_length(positions)
    rows = [
        ("steps", f"{args.steps}"),
        ("requested persistence length", f"{args.persistence_length:.4g}"),
        ("chain persistence length (theory)", f"{chain.effective_persistence_length:.4g}"),
        ("measured persistence length", f"{measured:.4g}"),
        ("mean bond angle θ̄ (rad)", f"{chain.mean_angle:.4g}"),
        # The same chain in steps, episodes and box widths (the theory persistence length).
        *chain_time_scale(
            chain.effective_persistence_length,
            chain.step_size,
            args.episode_steps,
            args.high - args.low,
        ).lines(),
        ("radius of gyration", f"{radius_of_gyration(positions):.4g}"),
        ("end-to-end distance", f"{end_to_end_distance(positions):.4g}"),
        ("coverage of the box (20 bins/dim)", f"{coverage(positions, args.low, args.high):.3f}"),
    ]
    fig = action_heatmap(
        positions,
        args.low,
        args.high,
        title=(
            f"Persistent chain, d={args.dim}, Lp={args.persistence_length:g}, b0={args.step_size:g}"
        ),
    )
    atomic.save_figure(out / "chain.png", fig)
    fig = correlation_figure(lags, corr, chain.step_size, chain.effective_persistence_length)
    atomic.save_figure(out / "correlation.png", fig)
    atomic.save_npz(out / "chain.npz", positions=positions)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    print(f"wrote {out / 'chain.png'}, {out / 'correlation.png'} and {out / 'chain.npz'}")
    return 0
