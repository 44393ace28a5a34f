"""A walk through stickleg from Python: run forward walking, plot it in the
style of the paper's Fig. 6, and see what a looser tolerance changes.

    python examples/tour.py        # writes tour_fig6.png (or into $STICKLEG_OUT)
"""
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt
import numpy as np

import stickleg

here = os.path.dirname(os.path.abspath(__file__))
forward = os.path.join(here, "..", "models", "forward.json")
out = os.environ.get("STICKLEG_OUT", ".")

# 1. A run: the default solver (partitioned CVODE, rtol 1e-7).
r = stickleg.run(forward, t_end_ms=3000)
print(r)
for t in r.targets[:4]:
    print(f"  {t['id']:<28} {t['shown']:<34} needs {t['requirement']:<14} {t['verdict']}")

# 2. Fig. 6-style: the PR motoneurons' spikes over alpha, the LD ones over beta.
tr = r.trace
window = (tr["t_ms"] >= 1500) & (tr["t_ms"] <= 2500)
fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 7))
axes[0].plot(tr["t_ms"][window], tr["alpha_deg"][window], color="green")
axes[0].set_ylabel("alpha [deg]")
for ax, names, colours in ((axes[1], ("MN_pro", "MN_ret"), ("red", "blue")), (axes[3], ("MN_lev", "MN_dep"), ("blue", "red"))):
    for row, (name, colour) in enumerate(zip(names, colours)):
        s = r.spikes[name]
        s = s[(s >= 1500) & (s <= 2500)]
        ax.vlines(s, row, row + 0.8, color=colour, linewidth=0.6)
    ax.set_yticks([0.4, 1.4], names)
axes[2].plot(tr["t_ms"][window], tr["beta_deg"][window], color="black")
axes[2].axhline(stickleg.Model().beta_trigger_deg, color="grey", linestyle="--", linewidth=0.8)
axes[2].set_ylabel("beta [deg]")
axes[3].set_xlabel("t [ms]")
fig.suptitle("forward walking (as Fig. 6)")
path = os.path.join(out, "tour_fig6.png")
fig.savefig(path, dpi=100)
print("wrote", path)

# 3. Two tolerances: how far does rtol 1e-5 move the step period and the onsets?
loose = stickleg.run(forward, t_end_ms=3000, rtol=1e-5, atol=1e-5)
for name in ("MN_ret", "MN_dep"):
    a, b = r.spikes[name], loose.spikes[name]
    n = min(a.size, b.size)
    print(f"{name}: {a.size} vs {b.size} onsets, largest shift {np.max(np.abs(a[:n] - b[:n])):.3g} ms")
p1, p2 = r.metrics["step_period_ms"]["mean"], loose.metrics["step_period_ms"]["mean"]
print(f"step period {p1:.3f} ms at rtol 1e-7, {p2:.3f} ms at rtol 1e-5")
