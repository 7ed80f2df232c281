"""Work-precision of every integrator on the major loop (smasim solvers).

    PYTHONPATH=build/python /usr/bin/python3 python/examples/work_precision.py [out.png]
"""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import smasim

study = smasim.solvers(cases=["major_loop/modified"], repeats=1)
table = study.table
fig, ax = plt.subplots(figsize=(3.5, 3.0), constrained_layout=True)
for solver in dict.fromkeys(table["solver"]):
    rows = table[(table["solver"] == solver) & (table["completed"] == 1)]
    ax.loglog(rows["evaluations"], rows["max_angle_error"], "o-", ms=3, label=solver)
    best = rows[(rows["max_angle_error"] <= 1e-6) & (rows["same_events"] == 1)]
    least = f"{best['evaluations'].min():.0f}" if len(best) else "not reached"
    print(f"{solver:12s} least evaluations to 1e-6 deg: {least}")
ax.set(xlabel="residual/RHS evaluations", ylabel="max |theta - theta_ref| [deg]", title="major loop")
ax.legend(fontsize=6)
out = sys.argv[1] if len(sys.argv) > 1 else "work_precision.png"
fig.savefig(out, dpi=150)
print("wrote", out, "and", study.file)
