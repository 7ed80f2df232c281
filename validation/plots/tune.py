"""Map of the gain-tuning study from tune.h5, drawn by plot_file.py: TDC
settling time over (b̂, ω_n) and the SMCTE-BL boundary layer (figure tune).
"""
import matplotlib.pyplot as plt
import numpy as np

from figure_output import PAGE_IN

FIGURES = ["tune"]


def draw(f, out):
    g = f["tdc_map"]
    b, w = g["b_hat"][()], g["omega_n"][()]
    ts, ov = g["t_settle"][()], g["overshoot"][()]
    bs, ws = np.unique(b), np.unique(w)
    grid = np.full((len(ws), len(bs)), np.nan)
    for bi, wi, t in zip(b, w, ts):
        grid[np.searchsorted(ws, wi), np.searchsorted(bs, bi)] = t if np.isfinite(t) else np.nan
    chosen = (g.attrs["chosen_b_hat"], g.attrs["chosen_omega_n"])
    p = f["smcte_bl_phi"]
    phis, phi_ts = p["phi"][()], p["t_settle"][()]
    chosen_phi = p.attrs["chosen_phi"]
    fig, axes = plt.subplots(1, 2, figsize=(PAGE_IN, 3.0), gridspec_kw={"width_ratios": [3, 2]})
    im = axes[0].pcolormesh(bs, ws, np.log10(grid), shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=axes[0], label="log10 T_settle [s] (blank: not settled in 100 s)")
    axes[0].plot(*chosen, "r*", ms=14, label=f"chosen b̂ = {chosen[0]:g}, ω_n = {chosen[1]:g}")
    over = ov > 4.0
    axes[0].plot(b[over], w[over], "wx", ms=5, label="overshoot > 5 %")
    axes[0].set_xlabel("b̂ [deg/s² per °C]")
    axes[0].set_ylabel("ω_n [rad/s] (ζ = 1)")
    axes[0].set_title("TDC settling time, 80° step")
    axes[0].grid(False)
    axes[0].legend(loc="upper right")
    axes[1].semilogx(phis, phi_ts, "o-")
    axes[1].axvline(chosen_phi, color="r", ls="--", label=f"chosen Φ = {chosen_phi:g} deg/s")
    axes[1].set_xlabel("boundary layer Φ [deg/s]")
    axes[1].set_ylabel("SMCTE-BL T_settle [s]")
    axes[1].set_title("SMCTE-BL tuned against TDC (Eq. 17)")
    axes[1].legend()
    fig.tight_layout()
    out.save(fig, "tune")
