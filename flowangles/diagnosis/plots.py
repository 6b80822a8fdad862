"""Figures of a diagnosis: residuals before and after each finding, its evidence, the cost at
each step and where the residuals sit above the noise floor.

Every ``plot_*`` takes a :class:`~flowangles.diagnosis.result.DiagnosisResult` and an
optional matplotlib axis and returns the artists it drew; :func:`write_figures` draws them all
into the PNG files ``flowangles diagnose`` writes beside ``diagnosis.json``::

    DIR/diagnosis_cost.png           cost of the starting model and after each finding
    DIR/diagnosis_localisation.png   residual RMS over the noise floor per channel and
                                     maneuver, starting and final model
    DIR/diagnosis_finding_<k>_<effect>_<channel>.png
                                     residuals before/after and the evidence of finding k
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flowangles.diagnosis.effects import CHANNEL_UNITS
from flowangles.figure_files import write_png
from flowangles.model.probe import DEG
from flyby.io.result_set import safe_name

__all__ = ["main_channel", "plot_cost_steps", "plot_evidence", "plot_finding",
           "plot_localisation", "plot_residuals", "write_figures"]


#: At most this many maneuver names along a residual plot's top edge (every k-th beyond).
MAX_MANEUVER_LABELS = 12

def _ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def _finding(result, k: int):
    if not 0 <= k < len(result.findings):
        raise ValueError(f"k must index one of the {len(result.findings)} findings, got {k!r}")
    return result.findings[k]


def main_channel(finding) -> str:
    """The output channel whose residual RMS the finding lowered most (relative)."""
    drop = {c: 1 - finding.rms_after[c] / finding.rms_before[c]
            for c in finding.rms_before if finding.rms_before.get(c, 0) > 0
            and c in finding.rms_after}
    return max(drop, key=drop.get) if drop else str(finding.channel)


def plot_residuals(result, k: int, ax=None) -> list:
    """Residual of the finding's main channel before and after modelling it, per maneuver
    (maneuvers side by side, time from each one's start)."""
    f = _finding(result, k)
    ax = _ax(ax)
    if f.residuals_before is None:
        return []
    ch = main_channel(f)
    j = result.outputs.index(ch)
    unit = CHANNEL_UNITS.get(ch, "")
    scale = 1.0 / DEG if unit == "rad" else 1.0
    unit = "deg" if unit == "rad" else unit
    arts, offset = [], 0.0
    every = -(-len(result.maneuvers) // MAX_MANEUVER_LABELS)    # names that stay readable
    for i, ((a, b), name) in enumerate(zip(result.segments, result.maneuvers, strict=True)):
        t = result.t[a:b] - result.t[a] + offset
        lab = name == result.maneuvers[0]
        arts += ax.plot(t, f.residuals_before[a:b, j] * scale, color="tab:red", lw=0.6,
                        label="before" if lab else None)
        arts += ax.plot(t, f.residuals_after[a:b, j] * scale, color="tab:blue", lw=0.6,
                        label="after" if lab else None)
        arts.append(ax.axvline(offset, color="0.7", lw=0.5))
        if i % every == 0:
            arts.append(ax.text(offset, 1.0, f" {name}", transform=ax.get_xaxis_transform(),
                                va="top", fontsize=7))
        offset = t[-1] + 2.0
    ax.set_xlabel("time in maneuver [s] (maneuvers side by side)")
    ax.set_ylabel(f"{ch} residual [{unit}]")
    ax.set_title(f"{f.effect} on {f.channel or '-'}: RMS {f.rms_before[ch] * scale:.3g} -> "
                 f"{f.rms_after[ch] * scale:.3g} {unit}", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    return arts


def plot_evidence(result, k: int, ax=None) -> list:
    """The finding's evidence: for delays, lags and lever arms the cross-correlation of the
    recording with the starting model against lag (its peak at the delay); otherwise the
    score and the scaled likelihood-ratio statistics, each bar labelled (log axis only where they
    differ by decades)."""
    f = _finding(result, k)
    ax = _ax(ax)
    if f.evidence.get("lags"):
        lags, xc = np.asarray(f.evidence["lags"]), np.asarray(f.evidence["xcorr"])
        i = int(np.argmax(xc))
        arts = ax.plot(lags, xc, color="k")
        arts.append(ax.axvline(lags[i], color="tab:red", ls="--"))
        arts.append(ax.axvline(f.value if f.unit == "s" else 0.0, color="tab:blue", ls=":"))
        ax.set_xlabel("lag of the recording [s]")
        ax.set_ylabel(f"cross-correlation, {f.evidence['channel']}")
        ax.set_title(f"peak at {lags[i]:.3f} s (sample grid); estimate {f.value:.4g} {f.unit}",
                     fontsize=9)
        return arts
    stat = f.tests.get("score", 0.0)
    lr = f.tests.get("lr", 0.0)
    arts = list(ax.bar(["score test", "LR (scaled)"], [stat, lr], color=["0.5", "tab:blue"]))
    if min(stat, lr) > 0 and max(stat, lr) > 100 * min(stat, lr):
        ax.set_yscale("log")        # only where the two differ by decades; else from zero
    for bar, v in zip(list(arts), (stat, lr), strict=True):
        arts.append(ax.annotate(f"{v:.3g}", (bar.get_x() + bar.get_width() / 2, v),
                                ha="center", va="bottom", fontsize=8))
    ax.set_ylabel("chi-square statistic")
    ax.set_title(f"{f.effect}: score {stat:.3g}, likelihood ratio {lr:.3g}", fontsize=9)
    return arts


def plot_finding(result, k: int, axes=None) -> list:
    """Residuals before/after (left) and evidence (right) of finding `k`."""
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, 2, figsize=(11, 3.5), gridspec_kw={"width_ratios": [3, 1]})
    return plot_residuals(result, k, axes[0]) + plot_evidence(result, k, axes[1])


def plot_cost_steps(result, ax=None) -> list:
    """Cost (Eq. 10) of the starting model and after each accepted finding."""
    ax = _ax(ax)
    labels = ["start"] + [f"+{f.effect}\n{f.channel or '-'}" for f in result.findings
                          if f.cost_after != f.cost_before]
    costs = [result.initial_cost] + [f.cost_after for f in result.findings
                                     if f.cost_after != f.cost_before]
    arts = ax.plot(range(len(costs)), costs, "o-", color="k")
    ax.set_xticks(range(len(costs)), labels, fontsize=7)
    ax.set_ylabel("cost J (Eq. 10)")
    ax.set_title(f"cost {result.initial_cost:.6g} -> {result.final_cost:.6g}", fontsize=9)
    return arts


def plot_localisation(result, ax=None, after: bool = False) -> list:
    """Residual RMS over the noise floor per channel (rows) and maneuver (columns), log colour
    scale: the floor of the noise model (white plus integrated IMU noise) where there is
    one, else the white floor."""
    ax = _ax(ax)
    rows = result.localisation_after if after else result.localisation_before
    chans, mans = list(result.outputs), list(result.maneuvers)
    grid = np.full((len(chans), len(mans)), np.nan)
    model = any(np.isfinite(r.excess_model) for r in rows)
    for r in rows:
        grid[chans.index(r.channel), mans.index(r.maneuver)] = (
            r.excess_model if model else r.excess)
    im = ax.imshow(np.log10(np.clip(grid, 1.0, None)), cmap="viridis", vmin=0.0,
                   vmax=max(1.0, float(np.nanmax(np.log10(np.clip(grid, 1.0, None))))),
                   aspect="auto")
    arts = [im]
    for i in range(len(chans)):
        for j in range(len(mans)):
            if np.isfinite(grid[i, j]):
                arts.append(ax.text(j, i, f"{grid[i, j]:.1f}", ha="center", va="center",
                                    fontsize=7, color="w" if grid[i, j] < 10 else "k"))
    ax.set_xticks(range(len(mans)), mans, fontsize=7)
    ax.set_yticks(range(len(chans)), chans, fontsize=7)
    floor = "white + integrated IMU noise" if model else "white noise"
    ax.set_title(f"residual RMS / noise floor ({floor}),\n{'final' if after else 'starting'} "
                 "model; above 2: not explained by noise", fontsize=9)
    return arts


def write_figures(out_dir: str | os.PathLike, result) -> dict[str, Path]:
    """Draw the figures of `result` (module docstring) into PNG files in `out_dir`.

    Returns the paths written by name: ``cost``, ``localisation``, ``finding_<k>``. No
    pyplot: the caller's backend stays as it is.
    """
    from matplotlib.figure import Figure

    out = Path(out_dir)
    paths = {}
    fig = Figure(figsize=(6, 3.5))
    plot_cost_steps(result, fig.subplots())
    paths["cost"] = write_png(out / "diagnosis_cost.png", fig, tight=True)
    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, 2)
    plot_localisation(result, axes[0])
    plot_localisation(result, axes[1], after=True)
    paths["localisation"] = write_png(out / "diagnosis_localisation.png", fig, tight=True)
    for k, f in enumerate(result.findings):
        fig = Figure(figsize=(11, 3.5))
        axes = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 1]})
        plot_finding(result, k, axes)
        name = safe_name(f"diagnosis_finding_{k + 1}_{f.effect}_{f.channel or 'none'}") + ".png"
        paths[f"finding_{k + 1}"] = write_png(out / name, fig, tight=True)
    return paths
