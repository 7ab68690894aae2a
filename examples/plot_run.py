#!/usr/bin/env python3
"""Plot a run, or a sweep, from its CSV tables with pandas and matplotlib.

A run folder (`spatial-ee run` or `ecosystem.sh`) holds `generations.csv`,
one row per finished generation (population, births, deaths, matings,
fitness statistics, ...; configs/README.md lists the columns). A sweep
folder (`spatial-ee sweep`), once `spatial-ee analyze SWEEP` has run, holds
`SWEEP/report/runs.csv` (every run: its folder, status and outcome) and
`SWEEP/report/cells.csv` (per cell of the grid: how many runs completed,
died out or exploded).

    python examples/plot_run.py runs/quickstart-20261224-101500
    python examples/plot_run.py sweeps/smoke --out smoke.png

The first draws population and fitness against generation; the second
draws every finished run's population curve, coloured by its outcome, and
the outcome counts of each cell. It writes a PNG (default: plot.png in the
folder) and prints its path.
"""

import argparse
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

OUTCOME_COLOURS = {"completed": "tab:blue", "extinct": "tab:red", "exploded": "tab:orange"}


def plot_run(run: pathlib.Path, out: pathlib.Path) -> None:
    gens = pd.read_csv(run / "generations.csv")
    fig, (pop, fit) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    pop.plot(gens["generation"], gens["population"], color="black")
    pop.set_ylabel("population")
    # fitness_* are empty (NaN) in a generation without robots.
    fit.plot(gens["generation"], gens["fitness_mean"], label="mean")
    fit.plot(gens["generation"], gens["fitness_max"], label="best")
    fit.set_ylabel("fitness")
    fit.set_xlabel("generation")
    fit.legend()
    fig.suptitle(run.name)
    fig.savefig(out, dpi=100)


def plot_sweep(sweep: pathlib.Path, out: pathlib.Path) -> None:
    report = sweep / "report"
    if not (report / "runs.csv").exists():
        sys.exit(f"{report}/runs.csv is missing: run `spatial-ee analyze {sweep}` first")
    runs = pd.read_csv(report / "runs.csv")
    cells = pd.read_csv(report / "cells.csv")
    fig, (curves, counts) = plt.subplots(1, 2, figsize=(12, 5))
    finished = runs[runs["status"] == "finished"]
    for _, run in finished.iterrows():
        gens = pd.read_csv(sweep / run["dir"] / "generations.csv")
        curves.plot(gens["generation"], gens["population"],
                    color=OUTCOME_COLOURS.get(run["outcome"], "grey"), alpha=0.6)
    curves.set_xlabel("generation")
    curves.set_ylabel("population")
    curves.set_title(f"{len(finished)} finished runs, coloured by outcome")
    # The cell's label: the values of its grid axes (the columns before
    # `listed`), e.g. "zones.count=2".
    axes = list(cells.columns[: list(cells.columns).index("listed")])
    labels = [", ".join(f"{a}={row[a]}" for a in axes) for _, row in cells.iterrows()]
    bottom = [0] * len(cells)
    for outcome, colour in OUTCOME_COLOURS.items():
        counts.bar(labels, cells[outcome], bottom=bottom, color=colour, label=outcome)
        bottom = [b + v for b, v in zip(bottom, cells[outcome])]
    counts.set_ylabel("runs")
    counts.set_title("outcomes per cell")
    counts.legend()
    fig.suptitle(sweep.name)
    fig.tight_layout()
    fig.savefig(out, dpi=100)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=pathlib.Path, help="a run folder or a sweep folder")
    ap.add_argument("--out", type=pathlib.Path, help="the PNG to write (default: FOLDER/plot.png)")
    args = ap.parse_args()
    out = args.out or args.folder / "plot.png"
    if (args.folder / "generations.csv").exists():
        plot_run(args.folder, out)
    elif (args.folder / "sweep.yaml").exists():
        plot_sweep(args.folder, out)
    else:
        sys.exit(f"{args.folder} is neither a run folder (generations.csv) nor a sweep folder (sweep.yaml)")
    print(out)


if __name__ == "__main__":
    main()
