"""Figures of results with matplotlib (an optional dependency: ``pip install matplotlib``).

``plot_margins(result)`` draws what ``hybrid margins`` draws: per ``[[margins]]`` family, a
box per controller of its margins over the seeds (``kind="box"``), or the share of seeds
surviving each level (``kind="survival"``). It returns the matplotlib ``Figure``; nothing is
shown or saved (``fig.savefig("margins.png")``).
"""

import typing as _t

if _t.TYPE_CHECKING:  # pragma: no cover
    from ._core import MarginResult


def plot_margins(result: "MarginResult", kind: str = "box") -> _t.Any:
    """The margins of ``result`` (a ``MarginResult``) as a matplotlib Figure, one panel per
    family: ``kind="box"`` (quartiles, median, range and every seed) or ``"survival"`` (the
    share of seeds whose margin is at least each level)."""
    if kind not in ("box", "survival"):
        raise ValueError(f'kind: "box" or "survival" (got {kind!r})')
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError("plot_margins needs matplotlib: pip install matplotlib") from e
    import numpy as np

    campaign = result.campaign
    families = campaign.margin_families
    labels = [g["controller"] + (f", {g['describe']}" if g["describe"] else "")
              for g in campaign.groups]
    fig, axes = plt.subplots(len(families), 1, figsize=(9, 2.8 * len(families)), squeeze=False)
    seeds = result.seeds_dict()
    for ax, fam in zip(axes[:, 0], families):
        unit = f" [{fam['unit']}]" if fam["unit"] else ""
        per_group = [seeds["margin"][(seeds["family"] == fam["name"]) & (seeds["group"] == g)]
                     for g in range(len(labels))]
        if kind == "box":
            ax.boxplot(per_group, whis=(0, 100))
            ax.set_xticks(range(1, len(labels) + 1), labels)
            for i, m in enumerate(per_group):
                ax.plot(np.full(len(m), i + 1.3), m, "o", mfc="none", ms=4)
            ax.set_ylabel(f"{fam['name']}{unit}")
        else:
            lo, hi = sorted((fam["from"], fam["to"]))
            levels = np.linspace(lo, hi, 400)
            harsher_up = fam["to"] >= fam["from"]
            for label, m in zip(labels, per_group):
                ok = [(m >= x) if harsher_up else (m <= x) for x in levels]
                ax.step(levels, [100.0 * o.mean() for o in ok], where="post", label=label)
            ax.set_xlabel(f"{fam['name']}{unit} ({fam['parameter']})")
            ax.set_ylabel("survive [% of seeds]")
            ax.set_ylim(-3, 103)
            ax.legend(loc="best", fontsize="small")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{campaign.name}: margins over {campaign.seeds} seeds per group")
    fig.tight_layout()
    return fig
