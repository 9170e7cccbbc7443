"""Charts of the speed-against-accuracy suite (matplotlib, Agg backend)."""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def convergence_chart(path, scene, result, strategies, thresholds, colors):
    """relMSE against render time, log-log, every strategy, with the ideal
    slope -1, the thresholds of the summary table and the reference's noise."""
    floor = result["ref_meta"]["noise_relmse"]
    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=110)
    drawn = []
    for s in strategies:
        ladder = result["strategies"][s]["ladder"]
        pts = [(m["render_s"], m["relmse"]) for m in ladder if m["render_s"] > 0 and m["relmse"] > 0]
        if not pts:
            continue
        t, e = zip(*pts)
        ax.loglog(t, e, "o-", color=colors.get(s), label=s, markersize=4, linewidth=1.4)
        eq = result["strategies"][s].get("equal_time")
        if eq and eq["relmse"] > 0 and eq["render_s"] > 0:
            ax.loglog([eq["render_s"]], [eq["relmse"]], "D", color=colors.get(s), markersize=6,
                      markerfacecolor="none")
        drawn += pts
    if drawn:
        # The ideal: error proportional to 1 / time, through the middle of the mis curve (or of everything).
        base = [(m["render_s"], m["relmse"]) for m in result["strategies"].get("mis", {"ladder": []})["ladder"]
                if m["render_s"] > 0 and m["relmse"] > 0] or drawn
        tm, em = base[len(base) // 2]
        ts = np.array([min(t for t, _ in drawn), max(t for t, _ in drawn)])
        ax.loglog(ts, em * tm / ts, "k--", linewidth=1, label="slope -1 (ideal)")
        for th in thresholds:
            ax.axhline(th, color="0.75", linewidth=0.8, zorder=0)
            ax.text(ts[1], th, "%g " % th, va="bottom", ha="right", fontsize=7, color="0.45")
        if floor > 0:
            ax.axhline(floor, color="0.3", linestyle=":", linewidth=1, label="reference noise")
    else:
        ax.text(0.5, 0.5, "exactly black for every strategy\n(relMSE 0: nothing to draw on a log axis)",
                transform=ax.transAxes, ha="center", va="center")
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("render time (s)")
    ax.set_ylabel("relMSE = mean((x - ref)^2 / (ref^2 + 0.01))")
    ax.set_title("%s: %s" % (scene["name"], scene.get("description", "")), fontsize=9)
    ax.grid(True, which="major", alpha=0.3)
    if drawn:
        ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _tonemap(rgb, scale):
    v = np.clip(rgb * scale, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)


def equal_time_grid(path, scene, result, strategies):
    """Top row: the reference and each strategy at (about) equal render time,
    one exposure for all; bottom row: per-pixel relative error."""
    ref = result["ref"]
    lum = ref.mean(axis=-1)
    p = float(np.percentile(lum, 95)) if lum.size else 0.0
    scale = 0.85 / p if p > 0 else 1.0
    n = len(strategies) + 1
    fig, axes = plt.subplots(2, n, figsize=(2.3 * n, 5.0), dpi=110)
    axes = np.atleast_2d(axes)
    axes[0, 0].imshow(_tonemap(ref, scale), interpolation="nearest")
    axes[0, 0].set_title("reference\nmis %d spp" % result["ref_meta"]["spp"], fontsize=8)
    axes[1, 0].axis("off")
    axes[1, 0].text(0.5, 0.5, "relative error\n|x - ref| / (ref + 0.1)\n(0 .. 1)", ha="center", va="center",
                    fontsize=8, transform=axes[1, 0].transAxes)
    for k, s in enumerate(strategies, start=1):
        eq = result["strategies"][s].get("equal_time")
        if eq is None:
            axes[0, k].axis("off")
            axes[1, k].axis("off")
            continue
        img = eq["image"]
        axes[0, k].imshow(_tonemap(img, scale), interpolation="nearest")
        axes[0, k].set_title("%s, %d spp, %.2f s\nrelMSE %.2e" % (s, eq["spp"], eq["render_s"], eq["relmse"]),
                             fontsize=8)
        err = (np.abs(img - ref) / (ref + 0.1)).mean(axis=-1)
        axes[1, k].imshow(np.clip(err, 0, 1), cmap="magma", vmin=0, vmax=1, interpolation="nearest")
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("%s at equal render time (%s)" % (scene["name"], scene.get("description", "")), fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
