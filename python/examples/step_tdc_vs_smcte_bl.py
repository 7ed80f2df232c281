"""The 80 deg step under TDC and SMCTE-BL (paper Figs. 6 and 8), built in Python.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/step_tdc_vs_smcte_bl.py [out.png]
"""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import smasim

fig, (a, b) = plt.subplots(2, 1, figsize=(7.2, 4.5), sharex=True, constrained_layout=True)
for law, style in (("tdc", "-"), ("smcte_bl", "--")):
    s = smasim.Scenario.build(f"step_{law}", 30.0,
                              controller={"law": law, "reference": 80.0, "period": 0.05})
    r = smasim.run(s)
    m = r.metrics
    print(f"{law}: t_settle {m['t_settle']:.2f} s, mean error {m['mean_error']:.3f} deg, "
          f"{r.stats['steps']:.0f} steps")
    a.plot(r.t_sample, r.measured, style, label=law)
    b.plot(r.t_sample, r.u, style, label=law)
a.axhline(80.0, color="k", lw=0.5)
a.set(ylabel="measured angle [deg]")
b.set(xlabel="t [s]", ylabel=f"u [{r.units['u'].split()[0]}]")
a.legend()
out = sys.argv[1] if len(sys.argv) > 1 else "step_tdc_vs_smcte_bl.png"
fig.savefig(out, dpi=150)
print("wrote", out)
