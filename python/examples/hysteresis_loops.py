"""Major and minor hysteresis loops with both Liang variants (paper Figs. 3-4).

    PYTHONPATH=build/python /usr/bin/python3 python/examples/hysteresis_loops.py [out.png]
"""
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import smasim

scenarios = Path(__file__).resolve().parents[2] / "data" / "scenarios"
major = smasim.run(scenarios / "major_loop.toml")
minor = smasim.run(scenarios / "minor_isobaric.toml")

fig, (a, b) = plt.subplots(1, 2, figsize=(7.2, 3.0), constrained_layout=True)
for variant, style in (("modified", "-"), ("original", "--")):
    r = major[variant]
    a.plot(r.T, r.theta_deg, style, label=variant)
    m = minor[variant]
    b.plot(m.T, m.xi, style, label=variant)
    jumps = abs(m.events["xi_after"] - m.events["xi_before"])
    print(f"{variant}: stroke {r.theta_deg.max() - r.theta_deg.min():.1f} deg, "
          f"largest minor-loop xi jump {jumps.max():.3f}")
a.set(xlabel=f"T [{major['modified'].units['T']}]", ylabel="theta [deg]", title="major loop (Fig. 3)")
b.set(xlabel="T [degC]", ylabel="xi [-]", title="minor loops, 150 MPa (Fig. 4a)")
a.legend()
b.legend()
out = sys.argv[1] if len(sys.argv) > 1 else "hysteresis_loops.png"
fig.savefig(out, dpi=150)
print("wrote", out)
