"""A notebook-style sweep: success rate against the grip force with its Wilson 95 % band,
and the failure breakdown per value. Run from the repository (after `pip install ./python`
and `pip install matplotlib`):

    python examples/python_sweep.py [TRIALS]

Writes results/py-sweep/ (the sweep folder) and examples/out/python_sweep.png. Paste the
cells into a notebook as they are (drop the Agg line there).
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a PNG file, no display needed
import matplotlib.pyplot as plt

import grasp_harness as gh

# %% the sweep: every value runs the same trials (same seed: trial k, same cylinder)
trials = int(sys.argv[1]) if len(sys.argv) > 1 else 40
forces = [2, 5, 10, 20]
s = gh.sweep("scenes/default.toml", vary={"physics.grip_force": forces}, trials=trials,
             out="results/py-sweep", force=True)
print(s.table[["value", "successes", "trials", "rate", "wilson95_low", "wilson95_high"]])

# %% success rate with the Wilson band
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
t = s.table
ax1.fill_between(forces, t["wilson95_low"], t["wilson95_high"], alpha=0.25,
                 label="Wilson 95 %")
ax1.plot(forces, t["rate"], "o-", label="success rate")
ax1.set(xlabel="physics.grip_force (N)", ylabel="success rate", ylim=(0, 1),
        title=f"{trials} trials per value")
ax1.legend()

# %% the failure breakdown: outcome counts per value (every outcome is a category)
counts = (s.trials().groupby(["value", "outcome"], observed=False).size()
          .unstack("outcome"))
failures = counts.drop(columns="success")
failures = failures.loc[:, failures.sum() > 0]
failures.index = forces
failures.plot.bar(stacked=True, ax=ax2, rot=0)
ax2.set(xlabel="physics.grip_force (N)", ylabel="trials", title="failures by outcome")
print(counts)

out = Path("examples/out/python_sweep.png")
out.parent.mkdir(parents=True, exist_ok=True)
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"wrote {out}")
