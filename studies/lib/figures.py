"""Figures of a learning run, drawn from the runner's trial records (matplotlib, Agg backend)."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SUCCESS_COLOUR = "tab:green"
FAILURE_COLOUR = "tab:red"


def _series(records: Sequence[Mapping]):
    index = np.array([r["index"] for r in records], dtype=int)
    success = np.array([bool(r["success"]) for r in records])
    reward = np.array([float(r["reward"]) for r in records])
    return index, success, reward


def _mark_handoff(axes, handoff_trial, label: str = "handoff") -> None:
    """A dashed line at the hybrid's handoff trial (none without one)."""
    if handoff_trial is not None:
        for ax in axes:
            ax.axvline(handoff_trial, ls="--", c="tab:blue", label=label)


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def reward_per_trial(
    records,
    path: Path,
    *,
    handoff_trial=None,
    title="",
    success_label="success reward",
    failure_label="survival (s)",
) -> Path:
    """The report's Fig. 12: reward of every trial, successes and failures apart, handoff marked."""
    index, success, reward = _series(records)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.scatter(index[success], reward[success], s=14, c=SUCCESS_COLOUR, label="success")
    if success.any():
        top.plot(
            index[success], np.maximum.accumulate(reward[success]), c="k", lw=1, label="best so far"
        )
    top.set_ylabel(success_label)
    bottom.scatter(index[~success], reward[~success], s=10, c=FAILURE_COLOUR, label="failure")
    bottom.set_ylabel(failure_label)
    bottom.set_xlabel("trial")
    _mark_handoff((top, bottom), handoff_trial, "CMA-ES off (handoff)")
    for ax in (top, bottom):
        ax.legend(loc="best", fontsize=8)
    top.set_title(title or "reward per trial")
    return _save(fig, path)


def cumulative_counts(records, path: Path, *, handoff_trial=None, title="") -> Path:
    """Cumulative successes and failures, and N_s/N_f (the paper's Fig. 10)."""
    index, success, _ = _series(records)
    n_s = np.cumsum(success)
    n_f = np.cumsum(~success)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.plot(index, n_s, c=SUCCESS_COLOUR, label="successes N_s")
    top.plot(index, n_f, c=FAILURE_COLOUR, label="failures N_f")
    top.set_ylabel("count")
    ratio = np.where(n_f > 0, n_s / np.maximum(n_f, 1), np.nan)
    bottom.plot(index, ratio, c="k")
    bottom.axhline(1.0, c="grey", lw=0.8, ls=":")
    bottom.set_ylabel("N_s / N_f")
    bottom.set_xlabel("trial")
    _mark_handoff((top, bottom), handoff_trial)
    top.legend(loc="best", fontsize=8)
    top.set_title(title or "successes and failures")
    return _save(fig, path)


def ratio_curves(
    curves: Mapping[str, Sequence[Mapping]],
    path: Path,
    *,
    title="",
    reference: Mapping[str, float] | None = None,
) -> Path:
    """N_s/N_f over trials for several runs side by side (the paper's Figs. 10 and 12)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, records in curves.items():
        index, success, _ = _series(records)
        n_s, n_f = np.cumsum(success), np.cumsum(~success)
        ax.plot(index, np.where(n_f > 0, n_s / np.maximum(n_f, 1), np.nan), label=label)
    for label, value in (reference or {}).items():
        ax.axhline(value, ls=":", c="grey")
        ax.annotate(label, (0, value), fontsize=7, color="grey")
    ax.set_xlabel("trial")
    ax.set_ylabel("N_s / N_f")
    ax.set_title(title or "success to failure ratio")
    ax.legend(fontsize=8)
    return _save(fig, path)


def vigilance_trace(records, path: Path, *, handoff_trial=None, title="") -> Path:
    index = np.array([r["index"] for r in records])
    vig = np.array(
        [np.nan if r.get("vigilance") is None else float(r["vigilance"]) for r in records]
    )
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(index, vig, c="tab:purple")
    if handoff_trial is not None:
        ax.axvline(handoff_trial, ls="--", c="tab:blue", label="handoff")
        ax.legend(fontsize=8)
    ax.set_xlabel("trial")
    ax.set_ylabel("vigilance s_vig")
    ax.set_title(title or "vigilance threshold (Algorithm 1)")
    return _save(fig, path)


def map_projections(
    records, success_weights, failure_weights, names: Sequence[str], path: Path, *, title=""
) -> Path:
    """Success and failure maps projected on every pair of parameters, trials behind them."""
    units = np.array([r["unit"] for r in records], dtype=float)
    success = np.array([bool(r["success"]) for r in records])
    pairs = list(itertools.combinations(range(units.shape[1]), 2))
    cols = min(3, len(pairs))
    rows = int(np.ceil(len(pairs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.8 * rows), squeeze=False)
    for ax, (i, j) in zip(axes.flat, pairs):
        ax.scatter(
            units[~success, i],
            units[~success, j],
            s=6,
            c=FAILURE_COLOUR,
            alpha=0.25,
            label="failed trial",
        )
        ax.scatter(
            units[success, i],
            units[success, j],
            s=10,
            c=SUCCESS_COLOUR,
            alpha=0.5,
            label="successful trial",
        )
        for weights, marker, colour, label in (
            (failure_weights, "x", "darkred", "failure map"),
            (success_weights, "o", "darkgreen", "success map"),
        ):
            if weights is not None:
                w = np.asarray(weights)
                ax.scatter(w[:, i], w[:, j], marker=marker, s=18, c=colour, label=label)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
    for ax in list(axes.flat)[len(pairs) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.suptitle(title or "success and failure maps (normalised parameters)")
    return _save(fig, path)


def torso_trajectory(trace: Mapping[str, Sequence[float]], path: Path, *, title="") -> Path:
    """Torso position and attitude over a trial: x-y path, height and pitch/roll over time."""
    t = np.asarray(trace["t"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    axes[0].plot(trace["x"], trace["y"], c="k")
    axes[0].set_xlabel("x (m, walking direction)")
    axes[0].set_ylabel("y (m)")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_title("torso path")
    axes[1].plot(t, trace["z"], c="tab:blue")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("torso height (m)")
    axes[2].plot(t, np.degrees(trace["pitch"]), label="pitch")
    axes[2].plot(t, np.degrees(trace["roll"]), label="roll")
    axes[2].set_xlabel("time (s)")
    axes[2].set_ylabel("deg")
    axes[2].legend(fontsize=8)
    fig.suptitle(title or "torso trajectory")
    return _save(fig, path)


def comparison_curves(runs: Mapping[str, Sequence[Mapping]], path: Path, *, title="") -> Path:
    """Several optimizers side by side: best success reward so far, and cumulative failures."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for label, records in runs.items():
        index, success, reward = _series(records)
        best = np.full(index.shape, np.nan)
        running = -np.inf
        for k, (s, r) in enumerate(zip(success, reward)):
            if s:
                running = max(running, r)
            best[k] = running if np.isfinite(running) else np.nan
        left.plot(index, best, label=label)
        right.plot(index, np.cumsum(~success), label=label)
    left.set_xlabel("trial")
    left.set_ylabel("best success reward so far")
    right.set_xlabel("trial")
    right.set_ylabel("cumulative failures")
    left.legend(fontsize=8)
    fig.suptitle(title or "optimizers compared at the same budget")
    return _save(fig, path)


# ----- the QARL paper's figures (studies.nao, studies.slopes) -----------------------------------
def _axes_3d(fig, position, names: Sequence[str]):
    ax = fig.add_subplot(*position, projection="3d")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_zlim(0, 1)
    ax.set_xlabel(names[0], fontsize=8)
    ax.set_ylabel(names[1], fontsize=8)
    ax.set_zlabel(names[2], fontsize=8)
    return ax


def reward_spheres(
    panels: Mapping[str, tuple], names: Sequence[str], path: Path, *, title=""
) -> Path:
    """The paper's Fig. 8: successful trials as spheres sized by their reward, panel by panel.

    ``panels``: label -> (units (n, 3) of the successes so far, rewards rho (n,) as the success
    map saw them at that point, index of the best trial of that panel or None), in panel order.
    """
    fig = plt.figure(figsize=(4.2 * max(1, len(panels)), 4.2))
    for k, (label, (units, rewards, best)) in enumerate(panels.items()):
        ax = _axes_3d(fig, (1, len(panels), k + 1), names)
        units, rewards = np.asarray(units, dtype=float).reshape(-1, 3), np.asarray(rewards, float)
        if len(units):
            ax.scatter(
                units[:, 0],
                units[:, 1],
                units[:, 2],
                s=8 + 60 * rewards,
                c=SUCCESS_COLOUR,
                alpha=0.45,
                edgecolors="k",
                linewidths=0.3,
            )
        if best is not None and len(units):
            ax.scatter(
                *units[best], s=160, facecolors="none", edgecolors="tab:blue", linewidths=1.5
            )
        ax.set_title(f"{label} ({len(units)} successes)", fontsize=9)
    fig.suptitle(title or "successful trials sized by their reward (paper Fig. 8)")
    return _save(fig, path)


def success_maps_3d(
    maps: Mapping[str, tuple], names: Sequence[str], path: Path, *, title=""
) -> Path:
    """The paper's Figs. 9 and 11: success-map neurons over the successful trials (grey).

    ``maps``: label -> (success map weights (n, 3) or None, units (m, 3) of the successes).
    """
    fig = plt.figure(figsize=(4.6 * max(1, len(maps)), 4.4))
    for k, (label, (weights, successes)) in enumerate(maps.items()):
        ax = _axes_3d(fig, (1, len(maps), k + 1), names)
        successes = np.asarray(successes, dtype=float).reshape(-1, 3)
        if len(successes):
            ax.scatter(
                successes[:, 0],
                successes[:, 1],
                successes[:, 2],
                s=6,
                c="grey",
                alpha=0.35,
                label="successful trials",
            )
        if weights is not None:
            w = np.asarray(weights, dtype=float)
            ax.scatter(w[:, 0], w[:, 1], w[:, 2], s=14, c="darkgreen", label="success map")
        ax.set_title(label, fontsize=9)
        if len(successes) or weights is not None:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "success maps")
    return _save(fig, path)


def switching_pitch(
    runs: Mapping[str, Mapping],
    path: Path,
    *,
    title="",
    threshold: float | Sequence[float] | None = None,
    ylabel: str = "torso pitch (deg, + forward)",
) -> Path:
    """The paper's Fig. 13 (a, c): torso pitch over time with and without switching.

    ``runs``: label -> {"t": [...], "pitch": [...] (rad), "switch_t": float | None,
    "fell_t": float | None}; ``threshold``: the detector's threshold (rad), or both ends of
    its band.
    """
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, run in runs.items():
        t = np.asarray(run["t"], dtype=float)
        pitch = np.array([np.nan if p is None else p for p in run["pitch"]], dtype=float)
        (line,) = ax.plot(
            t, np.degrees(pitch), label=label, ls="--" if run.get("fell_t") is not None else "-"
        )
        if run.get("switch_t") is not None:
            ax.axvline(run["switch_t"], c=line.get_color(), ls=":", lw=1)
            ax.annotate(
                "switch",
                (run["switch_t"], ax.get_ylim()[1]),
                fontsize=7,
                color=line.get_color(),
                va="top",
            )
        if run.get("fell_t") is not None and len(t):
            ax.scatter(
                [run["fell_t"]],
                [np.degrees(pitch[-1])],
                marker="x",
                s=50,
                color=line.get_color(),
                zorder=3,
            )
    lines = [] if threshold is None else np.atleast_1d(np.asarray(threshold, dtype=float))
    for i, value in enumerate(lines):
        label = "detector threshold" if i == 0 else None
        ax.axhline(np.degrees(value), c="grey", lw=0.8, ls=":", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.set_title(title or "torso pitch with and without switching (paper Fig. 13)")
    return _save(fig, path)
