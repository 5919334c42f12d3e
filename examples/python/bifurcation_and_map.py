# %% [markdown]
# # A bifurcation diagram and a regime map with saltus
#
# Notebook-style script (cells marked `# %%`, run it whole or cell by cell in Jupyter/VS Code):
# the paper's Fig. 6 (the floor amplitude `eta` swept at `Omega = 0.9`, `gamma = 0.1`), its
# period-1 branch continued with the period doublings marked, and an `(Omega, eta)` regime map.
#
#     pip install matplotlib
#     python examples/python/bifurcation_and_map.py [--out DIR] [--n 120]

# %%
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import saltus  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--out", default="saltus-python-figures")
ap.add_argument("--n", type=int, default=120, help="map resolution (n x n)")
ap.add_argument("--steps", type=int, default=1501, help="sweep values")
args = ap.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)
base = saltus.Params(gamma=0.1, omega=0.9, eta=1.0)

# %% [markdown]
# ## Bifurcation diagram: `z` at the Poincare section against `eta`

# %%
s = saltus.sweep("eta", 0.0, 3.0, args.steps, base=base, keep=60)
pc = s["poincare"]  # a saltus.Table: one row per kept Poincare point (pc.to_pandas() for pandas)
cont = saltus.continuation("eta", 0.1, 2.1, base=base)

fig, ax = plt.subplots(figsize=(8, 5), dpi=150)
ax.plot(pc["eta"], pc["z"], ",", color="k", alpha=0.5, label="sweep (Poincare points)")
pts = cont["points"]  # every point of every branch, with its branch number
for b in cont["branches"]:
    mine = pts["branch"] == b["branch"]
    v, z, stable = pts["eta"][mine], pts["z"][mine], pts["stable"][mine]
    ax.plot(np.where(stable, v, np.nan), np.where(stable, z, np.nan), "-", lw=1.2, color="tab:blue")
    ax.plot(np.where(~stable, v, np.nan), np.where(~stable, z, np.nan), "--", lw=0.8, color="tab:blue")
for bif in cont["bifurcations"]:
    ax.plot(bif["value"], bif["x"][0], "o", ms=4, color="tab:red")
eta_g = saltus.grazing_eta(base.omega, base.gamma)
ax.axvline(eta_g, color="tab:green", lw=0.8, ls=":", label=f"grazing eta_g = {eta_g:.4f}")
ax.set_xlabel("floor amplitude eta")
ax.set_ylabel("z at tau = 0 mod T")
ax.set_title("Fig. 6: Omega = 0.9, gamma = 0.1 (branches: continuation; dots: bifurcations)")
ax.legend(loc="lower left", fontsize=8)
fig.tight_layout()
fig.savefig(out / "bifurcation.png")
print("doublings of the cascade:", ", ".join(f"{v:.10f}" for v in cont["cascade"]["doublings"]))

# %% [markdown]
# ## Regime map over `(Omega, eta)`

# %%
m = saltus.map(("omega", 0.5, 1.5, args.n), ("eta", 0.0, 3.0, args.n), base=base)
cells = m["cells"]  # one row per cell, row-major (cells.to_xarray() gives the 2-D grid)
code = cells["code"].reshape(len(m["y_values"]), len(m["x_values"]))
codes = sorted(set(code.ravel().tolist()))
index = {c: i for i, c in enumerate(codes)}
img = np.vectorize(index.get)(code)
fig, ax = plt.subplots(figsize=(7, 5.5), dpi=150)
cmap = plt.get_cmap("tab20", len(codes))
im = ax.imshow(img, origin="lower", aspect="auto", cmap=cmap, interpolation="nearest",
               extent=(m["x_values"][0], m["x_values"][-1], m["y_values"][0], m["y_values"][-1]),
               vmin=-0.5, vmax=len(codes) - 0.5)
cb = fig.colorbar(im, ticks=range(len(codes)))
name_of = {c: r for c, r in zip(cells["code"].tolist(), cells["regime"].tolist())}
cb.ax.set_yticklabels([name_of[c] for c in codes], fontsize=7)
omega = np.linspace(0.5, 1.5, 200)
ax.plot(omega, [saltus.grazing_eta(w, base.gamma) for w in omega], "w-", lw=1, label="eta_g")
ax.set_ylim(0, 3)
ax.set_xlabel("Omega")
ax.set_ylabel("eta")
ax.set_title(f"regime map, gamma = {base.gamma}, {args.n} x {args.n}")
ax.legend(loc="upper right", fontsize=8)
fig.tight_layout()
fig.savefig(out / "regime_map.png")
print(f"wrote {out / 'bifurcation.png'} and {out / 'regime_map.png'}")
