# %% [markdown]
# # Fig. 3 of the paper from Python: ROV depth and its desired trajectory
#
# The three Table III runs behind `etsdre reproduce-paper`'s fig3_depth.png, on
# scenarios/rov-paper.yaml: sigma = 1, sigma = 0.35 (the file's value) and the periodic SDRE
# baseline (`controller.trigger=periodic`). Cells are marked `# %%` (Jupyter, VS Code, Spyder).
#
#     PYTHONPATH=build/python /usr/bin/python3 examples/python/fig3_depth.py [OUT.png]
#
# writes fig3_depth.png (default: in the current folder) and prints each run's transmissions
# and cost J, the numbers of Table III (docs/paper-scenario.md).

# %%
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt

import etsdre

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "rov-paper.yaml"
OUT = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("fig3_depth.png")

# %% The three designs: the same overrides as reproduce-paper's Table III jobs.
designs = {
    "sigma = 1": {"controller.sigma": 1},
    "sigma = 0.35": {"controller.sigma": 0.35},
    "periodic": {"controller.trigger": "periodic", "controller.report_gamma_star": True},
}
runs = {label: etsdre.simulate(SCENARIO, sets) for label, sets in designs.items()}
for label, r in runs.items():
    print(f"{label:>13}: {r.transmissions:3d} of {r.summary['samples']} samples transmitted "
          f"({r.reduction_percent:.1f} % fewer), J = {r.cost:.4f}, gamma = {r.gamma_used:.4g}")

# %% Depth z against the reference beta(t), as fig3_depth.gp draws it.
fig, ax = plt.subplots(figsize=(9, 5), dpi=100)
styles = {"sigma = 1": {}, "sigma = 0.35": {}, "periodic": {"ls": ":", "color": "0.4"}}
for label, r in runs.items():
    ax.plot(r.t, r.column("z"), lw=2, label=label, **styles[label])
ref = runs["sigma = 1"]
ax.plot(ref.t, ref.column("ref_z"), "k--", lw=2, label="reference")
ax.set_xlabel("t [s]")
ax.set_ylabel("depth z [m]")
ax.set_title("Fig. 3: ROV depth and its desired trajectory")
ax.grid(True)
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.tight_layout()
fig.savefig(OUT)
print(f"wrote {OUT}")
