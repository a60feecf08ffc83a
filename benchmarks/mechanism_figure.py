"""The mechanism figure of ``python -m benchmarks mechanism --figure FILE``: the maps, with the
default twin marked and the paper's ratio band (0.10-0.30) contoured where the map reaches
it, the one-at-a-time axes, the decomposition and the force error's autocorrelation."""

from __future__ import annotations

import math

import numpy as np

from benchmarks.mechanism import MODES

_COLOURS = {"estimated": "tab:blue", "oracle": "tab:green", "without": "tab:gray"}


def _grid(doc: dict, key: str):
    """The 3 x 3 stiffness x lambda map of one figure of the cells (rows: stiffness multiple)."""
    cells = [c for c in doc["cells"] if c["axis"] in ("default", "stiffness_lambda")]
    ks = sorted({c["multiple"][0] for c in cells})
    ls = sorted({c["multiple"][1] for c in cells})
    z = np.full((len(ks), len(ls)), np.nan)
    for c in cells:
        value = c["modes"]["without"]["variance_n2"] if key == "without" else c[key]
        z[ks.index(c["multiple"][0]), ls.index(c["multiple"][1])] = value if value is not None else np.nan
    return ks, ls, z


def _map(ax, fig, doc, key, title, cmap, band: bool):
    ks, ls, z = _grid(doc, key)
    base = doc["defaults"]
    kx = [m * base["plant.pad_stiffness_n_per_mm"] for m in ks]
    lx = [m * base["lambda_mm_per_n"] for m in ls]
    im = ax.imshow(z, origin="lower", cmap=cmap, aspect="auto",
                   extent=(-0.5, len(ls) - 0.5, -0.5, len(ks) - 0.5))
    fig.colorbar(im, ax=ax, fraction=0.046)
    for i in range(len(ks)):
        for j in range(len(ls)):
            if math.isfinite(z[i, j]):
                ax.text(j, i, f"{z[i, j]:.2f}" if key != "without" else f"{z[i, j]:.4f}", ha="center",
                        va="center", fontsize=8, color="white" if band else "black")
    ax.set_xticks(range(len(ls)), [f"{v:.3g}" for v in lx])
    ax.set_yticks(range(len(ks)), [f"{v:.3g}" for v in kx])
    ax.set_xlabel("lambda [mm/N]")
    ax.set_ylabel("pad stiffness at 4 N [N/mm]")
    ax.plot([ls.index(1.0)], [ks.index(1.0)], marker="o", ms=18, mfc="none", mec="red", mew=2)
    note = ""
    if band:
        lo, hi = doc["paper_band"]
        finite = z[np.isfinite(z)]
        if finite.size and finite.min() <= hi:
            ax.contour(np.arange(len(ls)), np.arange(len(ks)), z, levels=[lo, hi], colors="red",
                       linestyles=["--", "-"])
        else:
            note = f"\n(the paper's {lo:.2f}-{hi:.2f}: not reached, min {np.nanmin(z):.2f})"
    ax.set_title(title + note, fontsize=9)


def _axis(ax, doc, axis, label, scale):
    pts = [c for c in doc["cells"] if c["axis"] == axis] + [next(c for c in doc["cells"] if c["axis"] == "default")]
    pts.sort(key=lambda c: (c["multiple"][0] if c["axis"] == axis else 1.0))
    x = [(c["multiple"][0] if c["axis"] == axis else 1.0) * scale for c in pts]
    for key, colour, name in (("oracle_ratio", _COLOURS["oracle"], "oracle / without"),
                              ("estimated_ratio", _COLOURS["estimated"], "estimated / without")):
        y = [c[key] for c in pts]
        lo = [c[f"{key}_ci95"][0] if c[f"{key}_ci95"] else np.nan for c in pts]
        hi = [c[f"{key}_ci95"][1] if c[f"{key}_ci95"] else np.nan for c in pts]
        ax.errorbar(x, y, yerr=[np.subtract(y, lo), np.subtract(hi, y)], marker="o", capsize=3, color=colour,
                    label=name)
    lo, hi = doc["paper_band"]
    ax.axhspan(lo, hi, color="red", alpha=0.15, label=f"Table I {lo:.2f}-{hi:.2f}")
    ax.axhline(1.0, color="black", lw=0.5)
    ax.axvline(scale, color="red", lw=1, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel(label)
    ax.set_ylabel("variance ratio")
    ax2 = ax.twinx()
    ax2.plot(x, [c["modes"]["without"]["variance_n2"] for c in pts], color="black", ls="--", marker="s", ms=3)
    ax2.set_ylabel("var without [N^2] (dashed)", fontsize=8)
    ax.legend(fontsize=7, loc="upper left")


def draw(doc: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    base = doc["defaults"]
    full = any(c["axis"] != "default" for c in doc["cells"])
    if full:
        _map(axes[0, 0], fig, doc, "oracle_ratio", "oracle / without: variance ratio", "viridis", True)
        _map(axes[0, 1], fig, doc, "without", "variance without curvatures [N^2]", "magma_r", False)
        _axis(axes[1, 0], doc, "response_scale", "pad lag: sensor.response_scale", base["sensor.response_scale"])
        _axis(axes[1, 1], doc, "joint_stiffness", "joint stiffness, proximal [N m/rad]",
              base["plant.joint_stiffness_nm_per_rad"][0])
    default = next(c for c in doc["cells"] if c["axis"] == "default")
    ax = axes[0, 2]
    shares = [[default["modes"][m]["decomposition"].get(k, np.nan) for m in MODES]
              for k in ("geometric_share", "rest_share", "cross_share")]
    x = np.arange(len(MODES))
    for n, (name, s) in enumerate(zip(("geometric (K g through the loop)", "rest (loop, lag, noise)", "2 cov"),
                                      shares)):
        ax.bar(x + (n - 1) * 0.27, s, 0.27, label=name)
    ax.set_xticks(x, [f"{m}\nvar {default['modes'][m]['variance_n2']:.4f}" for m in MODES])
    ax.axhline(0, color="black", lw=0.5)
    ax.set_ylabel("share of the force error's variance")
    ax.set_title("the force error, decomposed (default twin)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[1, 2]
    lags = np.arange(1, len(default["modes"]["without"]["autocorrelation"]) + 1)
    for m in MODES:
        ax.plot(lags, default["modes"][m]["autocorrelation"], marker="o", color=_COLOURS[m], label=m)
    ax.axhline(0, color="black", lw=0.5)
    ax.set_xlabel("lag [iterations]")
    ax.set_ylabel("autocorrelation of F_k - F_d")
    ax.set_title("force error autocorrelation (default twin)", fontsize=9)
    ax.legend(fontsize=7)
    if not full:
        for a in (axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]):
            a.set_axis_off()
    fig.suptitle(f"{doc['profile']}: {', '.join(doc['objects'])}, {doc['seeds']} seeds each; red circle / dotted "
                 "line: the default twin", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
