"""Strides from foot touch-downs, and whether a walk settled into a steady rhythm.

A foot *touches down* when it carries load (a ground contact with a positive normal force, the
same contact test the CPG's sensors use) after at least ``MIN_SWING_S`` without any: shorter
losses of contact are contact chatter, not a step. A *stride* of a foot is the time from one of
its touch-downs to the next, and its length is how far that foot moved along the surface in +x
between them. Both feet's strides are listed, ordered by the time they end.

The rule for ``steady`` (``judge``): the walk did not fall, leave the lane or turn unstable, it
holds at least ``STEADY_STRIDES`` strides, and over its last ``STEADY_STRIDES`` strides the
coefficient of variation (std / mean) of the stride times is at most ``STEADY_TIME_CV`` and that
of the stride lengths at most ``STEADY_LENGTH_CV``, with a mean stride length of at least
``MIN_STRIDE_M`` (stepping in place is not a walk), and the feet alternate: in at least
``MIN_ALTERNATION`` of those strides the other foot touched down exactly once, in the stride's
middle half (``ALTERNATION_BAND`` of its duration; a walk's is near 0.5).  Two feet that lift and
land together (a hop or a shuffle) have an alternation near 0 and are not a steady walk.

The log also measures how much the feet slide (``stance_slip_share``): of each foot's travel
along the surface between control steps, the share made while it carried load at both ends of
the step. A walk whose stance foot stays put and whose swing foot is lifted scores near 0; a
gait that shuffles or skates its feet over the ground scores high, and depends on the floor's
friction.
"""

from __future__ import annotations

import math

import numpy as np

MIN_SWING_S = 0.05  # a foot unloaded for less than this did not take a step
STEADY_STRIDES = 10  # the last strides judged (5 per foot)
STEADY_TIME_CV = 0.10
STEADY_LENGTH_CV = 0.15
MIN_STRIDE_M = 0.05
# which rule ``steady`` is: a study whose reward reads it stores this, so a folder scored by an
# older rule is refused on --resume instead of mixing two rules in one search
RULE = "0.3.4: CVs, mean stride and alternating feet"
ALTERNATION_BAND = (0.25, 0.75)  # where the other foot's touch-down falls in a stride (share)
MIN_ALTERNATION = 0.8


def check_rule(stored) -> None:
    """Refuse a study's stored ``stride_rule`` that is not this ``RULE`` (one line)."""
    if stored != RULE:
        raise ValueError(
            f"stride_rule {stored!r}: the folder's rewards were scored by another stride rule; "
            f"expected {RULE!r} (start the study in a new folder)"
        )


class StrideLog:
    """Touch-downs of each foot, fed once per control step by the trial loop."""

    def __init__(self, n_feet: int = 2) -> None:
        self.unloaded_since: list[float | None] = [None] * n_feet
        self.touchdowns: list[list[tuple[float, float]]] = [[] for _ in range(n_feet)]
        self._last: list[tuple[bool, float] | None] = [None] * n_feet  # (loaded, position)
        self.travel_m = 0.0  # the feet's travel along the surface
        self.slip_m = 0.0  # of it, made while loaded at both ends of a control step

    def update(self, t: float, loaded: tuple, foot_position) -> None:
        """``loaded[i]``: foot i carries load at time t; ``foot_position(i)``: its surface position
        along +x."""
        for i, on in enumerate(loaded):
            position = float(foot_position(i))
            last = self._last[i]
            if last is not None:
                moved = abs(position - last[1])
                self.travel_m += moved
                if on and last[0]:
                    self.slip_m += moved
            self._last[i] = (bool(on), position)
            since = self.unloaded_since[i]
            if not on:
                if since is None:
                    self.unloaded_since[i] = t
            elif since is not None:
                if t - since >= MIN_SWING_S:
                    self.touchdowns[i].append((t, position))
                self.unloaded_since[i] = None

    def stance_slip_share(self) -> float | None:
        """The share of the feet's travel made while loaded (module docstring); None if they
        did not move."""
        return self.slip_m / self.travel_m if self.travel_m > 0 else None

    def strides(self) -> list[tuple[int, float, float, float]]:
        """(foot, end time s, duration s, length m) of every stride, ordered by end time."""
        rows = []
        for foot, events in enumerate(self.touchdowns):
            for (t0, x0), (t1, x1) in zip(events, events[1:]):
                rows.append((foot, t1, t1 - t0, x1 - x0))
        rows.sort(key=lambda r: r[1])
        return rows


def _cv(values: np.ndarray) -> float | None:
    mean = float(np.mean(values))
    if mean <= 0:
        return None
    return float(np.std(values) / mean)


def judge(strides: list, walked_through: bool) -> dict:
    """The stride report: ``stride_times_s``, ``stride_lengths_m``, their CVs over the last
    ``STEADY_STRIDES`` strides, the mean stride and the feet's alternation over those, and
    ``steady`` (module docstring)."""
    report = {
        "n_strides": len(strides),
        "stride_times_s": [round(float(s[2]), 4) for s in strides],
        "stride_lengths_m": [round(float(s[3]), 4) for s in strides],
        "stride_feet": [int(s[0]) for s in strides],
        "stride_end_s": [round(float(s[1]), 4) for s in strides],
        "stride_time_cv": None,
        "stride_length_cv": None,
        "stride_time_mean_s": None,
        "stride_length_mean_m": None,
        "stride_alternation": None,
        "steady": False,
    }
    if len(strides) < STEADY_STRIDES:
        return report
    report.update(judge_window(strides[-STEADY_STRIDES:], touchdown_times(strides)))
    report["steady"] = bool(walked_through and report["steady"])
    return report


def touchdown_times(strides: list) -> tuple[np.ndarray, np.ndarray]:
    """Each foot's touch-down times (sorted): its first stride's start, then every stride's end.
    (Only the first start is used: a later start is the previous stride's end, and computing it
    as end - duration from rounded report fields would count it twice, a hair apart.)"""
    out = []
    for foot in (0, 1):
        own = sorted((float(s[1]), float(s[2])) for s in strides if int(s[0]) == foot)
        times = [own[0][0] - own[0][1]] + [end for end, _ in own] if own else []
        out.append(np.array(times, dtype=float))
    return tuple(out)


def alternation(window: list, touchdowns: tuple) -> float:
    """The share of the window's strides (foot, end, duration, length) in which the other foot
    touched down exactly once, inside the stride's ``ALTERNATION_BAND``."""
    lo, hi = ALTERNATION_BAND
    hits = 0
    for foot, end, duration, _ in window:
        start = end - duration
        other = touchdowns[1 - int(foot)]
        inside = other[(other > start + 1e-9) & (other < end - 1e-9)]
        if len(inside) == 1 and lo <= (inside[0] - start) / duration <= hi:
            hits += 1
    return hits / len(window)


def judge_window(window: list, touchdowns: tuple) -> dict:
    """The rule on one window of strides (foot, end, duration, length) (module docstring), apart
    from the walk's own condition (up to its end): the window's CVs, means, alternation and
    ``steady``; ``touchdowns``: both feet's touch-down times (``touchdown_times``)."""
    times = np.array([s[2] for s in window], dtype=float)
    lengths = np.array([s[3] for s in window], dtype=float)
    time_cv, length_cv = _cv(times), _cv(lengths)
    mean_length = float(np.mean(lengths))
    alternating = alternation(window, touchdowns)
    return {
        "stride_time_cv": time_cv,
        "stride_length_cv": length_cv,
        "stride_time_mean_s": float(np.mean(times)),
        "stride_length_mean_m": mean_length,
        "stride_alternation": alternating,
        "steady": bool(
            time_cv is not None
            and length_cv is not None
            and time_cv <= STEADY_TIME_CV
            and length_cv <= STEADY_LENGTH_CV
            and mean_length >= MIN_STRIDE_M
            and alternating >= MIN_ALTERNATION
        ),
    }


def plot_strides(result, path: str, title: str = "") -> str:
    """Stride times and lengths against the time each stride ended, per foot (PNG at ``path``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_l) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    feet = np.array(result.stride_feet, dtype=int)
    ends = np.array(result.stride_end_s, dtype=float)
    for foot, (name, marker) in enumerate((("left", "o"), ("right", "s"))):
        chosen = feet == foot
        ax_t.plot(
            ends[chosen],
            np.array(result.stride_times_s)[chosen],
            marker,
            ms=3,
            label=f"{name} foot",
        )
        ax_l.plot(ends[chosen], np.array(result.stride_lengths_m)[chosen], marker, ms=3)
    ax_t.set_ylabel("stride time (s)")
    ax_l.set_ylabel("stride length (m)")
    ax_l.set_xlabel("time the stride ended (s)")
    ax_t.legend(fontsize=8)
    cv = (
        f"CV of the last {STEADY_STRIDES}: time {_fmt(result.stride_time_cv)}, "
        f"length {_fmt(result.stride_length_cv)}, alternation {_fmt(result.stride_alternation)}"
    )
    verdict = "steady" if result.steady else "not steady"
    fall = f", fell at {result.survival_s:.1f} s" if result.fell else ""
    fig.suptitle(f"{title}\n{result.n_strides} strides, {verdict}{fall}; {cv}".strip(), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _fmt(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.3f}"
