"""The coordination sweep's figure: the neighbours' phases and the duty
factor against the walking drive, from a batch's results.csv.

    stickleg batch examples/coordination_sweep.json --out sweep
    python examples/coordination_figure.py sweep/results.csv figure.svg

The bands are the thresholds docs/coordination.md declares: tetrapod-like
within 1/12 cycle of 1/3, tripod-like within 1/12 of 1/2.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def main(results: str, out: str) -> None:
    t = pd.read_csv(results, comment="#")
    x = t["legs.middle.drives.gapp4.g"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
    top.axhspan(1 / 3 - 1 / 12, 1 / 3 + 1 / 12, color="tab:blue", alpha=0.12, label="tetrapod-like")
    top.axhspan(1 / 2 - 1 / 12, 1 / 2 + 1 / 12, color="tab:orange", alpha=0.12, label="tripod-like")
    top.plot(x, t["middle.phase_in_hind"], "o-", label="middle in hind's cycle")
    top.plot(x, t["front.phase_in_middle"], "s--", label="front in middle's cycle")
    top.set_ylabel("neighbour phase [cycle]")
    top.set_ylim(0.15, 0.7)
    top.legend(fontsize=8, loc="upper right")
    for leg, mark in [("front", "o-"), ("middle", "s--"), ("hind", "^:")]:
        bottom.plot(x, t[f"{leg}.duty_factor"], mark, label=leg)
    period = bottom.twinx()
    period.plot(x, t["middle.period_ms"], "k.", label="period (middle)")
    period.set_ylabel("step period [ms]")
    bottom.set_ylabel("duty factor")
    bottom.set_xlabel("walking drive gapp4 onto C4 of every leg [nS]")
    bottom.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, metadata={"Date": None})


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
