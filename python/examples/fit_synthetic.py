"""Identify the material parameters from the synthetic isobaric dataset
(smasim fit) and compare with the parameters it was generated from.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/fit_synthetic.py
"""
from pathlib import Path

import smasim

root = Path(__file__).resolve().parents[2] / "data"
dataset = root / "measured" / "synthetic_isobaric" / "dataset.toml"
truth = smasim.Parameters.from_toml(dataset.parent / "true_parameters.toml")

result = smasim.fit(dataset, root / "fit" / "default.toml")
print(result, f"({result.iterations} iterations, {result.wall_time:.1f} s)")
print(f"{'':8s}{'fitted':>12s}{'+-':>10s}{'true':>12s}{'(fit-true)/se':>15s}")
for row in result.values:
    name = str(row["name"])
    if name.startswith("offset."):
        continue
    group = "material"
    true = getattr(getattr(truth, group), name)
    z = (row["value"] - true) / row["standard_error"]
    print(f"{name:8s}{row['value']:12.5g}{row['standard_error']:10.2g}{true:12.5g}{z:15.2f}")
for name, test in result.tests.items():
    print(f"{name}: strain RMSE {test.metrics['rmse']:.2e}")
