"""``hybrid``: a CMA-ES phase training the maps, then the region phase (the report, Sec. 3.5).

The region phase is, by default, CMA-ES continued inside the success region with every sample
screened by eq. (3) (``region_search="screened_cma"``, ``hybrid.optimizers.screened_cma``); what follows
describes the report's pure QARL phase, ``region_search="qarl"`` (and ``preset="paper"``).

Phase "cmaes": pycma searches (ranking as in ``cmaes``: every success above every failure). Every
told trial also trains the maps: the failure map learns each failure weighted by the adaptive
reward of its survival reward (``failure_reward="adaptive"``, the report's Sec. 3.5.2.2; the
paper's ``"constant"`` is the alternative), the success map learns each success with the adaptive
success reward (eqs. (4)-(6)). Vigilance is not used and not adapted while CMA-ES decides.

Handoff: after the tell that brings the number of CMA-phase successes to ``handoff_successes``
(or, with ``handoff_on_stop``, when pycma's termination criteria hold) CMA-ES is switched off for
good; ``handoff_trial`` is the index of the first QARL trial (= trials told before it). From there
on pure QARL runs on the maps as trained: eq. (3) screening, Algorithm 1 on N_s / N_f counted over
all trials (so the failures of the CMA phase make the QARL phase start cautious), success map
learning with the success reward.

Confirming the handoff (``region_confirm_trials``, default 40; 0 is the report's handoff, never
taken back): the region phase assumes that the success it starts from lies in a region with an
interior. When its first ``region_confirm_trials`` trials all fail, that success was isolated
(on the NAO a walk that succeeded once had every one of its next 292 neighbours fall, up to
0.001 away): the search phase resumes from its CMA-ES as it was at the handoff (drawing on from
the stream as it is), those successes never start a region again nor are recommended, and the
search hands off anew once it has found ``handoff_successes`` new successes (counted from zero:
the isolated ones do not count towards it). Until its first success the first region is not left for an
exploration (``explore_regions``), which would otherwise keep the isolated success as a region
to return to. On the toy landscapes and COCO the region phase's first success came within 34
failures in every run measured, so there the rule never fires.

Two options beyond the seeds are this optimizer's defaults (the seeds' choices remain options):

Sampling: ``sampling="near_success"`` draws half of the QARL candidates around success-map
neurons (``"uniform"``: the paper), which keeps the QARL phase's failure share far lower on the
toy landscapes (``tests/hybrid/test_regression_qarl_phase.py``).

Success map start: ``success_map_init="first_success"`` moves every success neuron next to the
first success found (spread ``first_success_spread``), so no neuron claims success where none was
ever seen; ``"omega"`` is the seeds' behaviour (maps initialised uniformly in Omega): there the
few trained success neurons sit among many untrained ones scattered over Omega, and eq. (3)
favours the untrained ones far from the CMA-ES failures.

Several regions (``explore_regions`` > 0; ``hybrid_regions`` is ``hybrid`` with 3): by default
the hybrid keeps to the first region it finds. With explorations it leaves a region once its
CMA-ES step has fallen below ``converged_step_ratio`` x its start step or its best success has
stagnated (``converged_stagnation_trials``) and starts CMA-ES (step ``restart_sigma``, its start
not tried again) at the failure with the highest unexplained reward among those farther from every
success than the median failure: near a known region failures do well because they are near it,
and what a failure earns beyond what its distance to the known successes explains
(``hybrid.regions.unexplained_rewards``) is the trace of another region. That search ranks its
failures, and pre-selects its samples by a model of the failures, by the same unexplained reward,
so it climbs towards what the known regions do not explain instead of back to them. The first success of
that search opens a new region if it is not connected
to a known one (``hybrid.regions``: successes whose failure-free balls overlap are one region);
a success in a known region, a pycma stop or ``explore_trials`` trials send it back to the best
region found. Each region keeps its own success map (the map learnt so far is frozen when a
region is left, a fresh one starts in the next), so no region's neurons are pulled into
another; ``success_regions()`` lists the regions and the neurons in each. When no exploration
is left and a region left earlier was better, the search returns there once.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Mapping

import numpy as np

import checks
from som import SOM

from ..base import Optimizer, Outcome
from ..declaration import option
from ..regions import region_labels, summarize_regions, unexplained_rewards
from ..registry import register
from .cma_state import check_engine_state
from .cmaes import CMAConfig, CMAEngine
from .preselection import RankSurrogate, fit_rank_surrogate
from .qarl import QARLConfig, SuccessFailureLearner, SuccessFailureMaps
from .screened_cma import ScreenConfig, ScreenedCMA

PHASES = ("cmaes", "qarl", "region", "explore")
STAGNATION_GAIN = 0.02  # the share of a region's gain that its last trials must still add
REGION_SEARCHES = ("screened_cma", "qarl")
# ScreenConfig's fields under the names the hybrid's options give them (the rest are the same):
# screen_config() builds the region phase's config and names a bad value through it
SCREEN_OPTION_NAMES = {
    "vigilance_step": "screen_vigilance_step",
    "max_rejections": "screen_max_rejections",
    "memory": "screen_memory",
    "vigilance_go_floor": "screen_go_floor",
    "collapse_ratio": "screen_collapse_ratio",
    "collapse_unscreened": "screen_collapse_unscreened",
}
# preset="paper": the report's hybrid (Sec. 3.5) -- CMA-ES hands off to pure QARL on the maps,
# uniform QARL sampling, maps initialised in Omega, a stop of pycma hands off too.
PAPER_PRESET = {
    "region_search": "qarl",
    "handoff_successes": 3,
    "restart_without_success": False,
    "sampling": "uniform",
    "success_map_init": "omega",
    "target_success_ratio": 1.0,
    "search_candidates": 1,
}


@dataclass(frozen=True)
class HybridConfig(QARLConfig, CMAConfig):
    """The options of ``hybrid``: those of ``cmaes`` and ``qarl`` (``target_success_ratio`` also
    steers the screened region phase) and the hybrid's own."""

    region_search: str = option(
        "screened_cma",
        'after the handoff: "screened_cma" (CMA-ES '
        "goes on, every sample screened by eq. (3)) or "
        '"qarl" (the report\'s pure QARL phase)',
    )
    screen_vigilance_step: float = option(
        ScreenConfig.vigilance_step,
        "the screened phase's vigilance step, in units of the CMA-ES step",
    )
    screen_max_rejections: int = option(
        ScreenConfig.max_rejections,
        "the screened phase's saturation rule, in consecutive no-go samples",
    )
    screen_memory: str = option(
        ScreenConfig.memory,
        'what the screened phase measures against: "trials" or "maps" (neurons)',
    )
    region_sigma_factor: float = option(
        ScreenConfig.region_sigma_factor,
        "the screened phase starts CMA-ES at the best success "
        "with sigma = this x its distance to the nearest "
        "failure / sqrt(dim) (0: the search's CMA-ES goes on)",
    )
    success_step_rate: float = option(
        ScreenConfig.success_step_rate,
        "c of the screened phase's success-share step rule: sigma x exp(c (successes - "
        "r/(1+r) x evaluated)) per generation (0: CMA-ES's own step size only)",
    )
    screen_go_floor: float = option(
        ScreenConfig.vigilance_go_floor,
        "the screened phase's vigilance rises only while at least this share of the "
        "generation's samples passes the screen, and a generation refused whole keeps "
        "its step size (0: Algorithm 1 unbounded, pycma's step always)",
    )
    screen_collapse_ratio: float = option(
        0.01,
        "the screened phase's step-collapse rule: once its step is below this x its start "
        "step while fewer than half of its last 20 trials succeeded, CMA-ES restarts at the "
        "best success and the success-share step rule is off for the region (0: off)",
        previous=0.0,  # version 0.3.8
    )
    screen_collapse_unscreened: bool = option(
        True,
        "after a step collapse the screened phase tries every sample (the collapse showed "
        "that the nearest trial's outcome does not foretell a sample's; False: the screen "
        "stays on)",
        previous=False,  # version 0.3.9
    )
    restart_sigma: float = option(
        ScreenConfig.restart_sigma,
        "unit-box step size of a region-phase restart at the best success",
    )
    explore_regions: int = option(
        0,
        "times the hybrid leaves a converged region to search for another one "
        "(0: it stays in the first region it finds; see success_regions())",
    )
    converged_step_ratio: float = option(
        0.3,
        "a region has converged when its CMA-ES step is below this x its start step",
    )
    converged_stagnation_trials: int = option(
        48,
        "a region has also converged when its best success gained at most 2 % of the "
        "region's whole gain over this many trials (0: the step rule alone)",
    )
    region_visit_share: float | None = option(
        None,
        "while explorations remain, a region is also left once it has taken this share of the "
        "planned budget (None: the step and stagnation rules alone)",
    )
    explore_trials: int | None = option(
        None,
        "trials one search for another region may take (None: twice the trials "
        "the first search took, at least 10 x dim)",
    )
    search_candidates: int = option(
        1,
        "candidates CMA-ES draws per trial in the search phase; the trials are those an RBF "
        "surrogate of the told trials' ranks predicts best, but for one pycma sample per draw "
        "(1: pycma's samples as drawn; hybrid.optimizers.preselection)",
    )
    handoff_successes: int = option(1, "CMA-phase successes after which the region phase starts")
    region_confirm_trials: int = option(
        40,
        "region-phase trials that may fail before the region's first success: once this many "
        "have failed, the handoff's successes are judged isolated (a lucky or chaotic outcome, "
        "not a region) and the search phase resumes from where it handed off (0: never)",
        previous=0,  # version 0.3.8
    )
    handoff_on_stop: bool = option(True, "hand off when pycma's termination criteria hold")
    restart_without_success: bool = option(
        True,
        "when pycma stops before any success, restart "
        "CMA-ES from a new random mean instead of "
        "handing off",
    )

    def __post_init__(self):
        CMAConfig.__post_init__(self)
        QARLConfig.__post_init__(self)
        checks.choice("region_search", self.region_search, REGION_SEARCHES)
        self._check_screen_options()
        checks.integer("search_candidates", self.search_candidates, 1)
        checks.integer("handoff_successes", self.handoff_successes, 1)
        checks.integer("region_confirm_trials", self.region_confirm_trials, 0)
        checks.integer("explore_regions", self.explore_regions, 0)
        checks.positive("converged_step_ratio", self.converged_step_ratio, 1.0)
        checks.integer("converged_stagnation_trials", self.converged_stagnation_trials, 0)
        checks.integer("explore_trials", self.explore_trials, 1, none=True)
        checks.positive("region_visit_share", self.region_visit_share, 1.0, none=True)
        checks.flag("handoff_on_stop", self.handoff_on_stop)
        checks.flag("restart_without_success", self.restart_without_success)

    def _check_screen_options(self) -> None:
        """``screen_config()``'s checks, a bad value named as the user spelt it."""
        try:
            self.screen_config()
        except ValueError as error:
            message = str(error)
            for field, name in SCREEN_OPTION_NAMES.items():
                if message.startswith(f"{field}="):
                    raise ValueError(name + message[len(field) :]) from None
            raise

    def screen_config(self) -> ScreenConfig:
        return ScreenConfig(
            **{
                field.name: getattr(self, SCREEN_OPTION_NAMES.get(field.name, field.name))
                for field in fields(ScreenConfig)
            }
        )


@register("hybrid")
class HybridCMAQARL(SuccessFailureMaps, Optimizer):
    """CMA-ES until ``handoff_successes`` successes (or pycma stops), then the region phase.

    Options: ``HybridConfig`` (``hybrid.options("hybrid")``); its defaults depart from ``qarl``'s in
    ``failure_reward="adaptive"`` (the report), ``explore="maps"`` and ``target_success_ratio=6`` (a
    region-phase failure share of 1/7; 9 before version 0.3.0: measured in docs/measurements.md, 9
    fell less but ended with worse best successes where the best success lies on the region's
    boundary, as on the robot and COCO), and from ``cmaes``'s in ``x0="center"``: without knowledge
    of where the success region lies, the box centre is the start with the smallest expected (and
    worst-case) distance to it (``x0="random"`` is ``cmaes``'s uniform start, drawn from the same
    stream), and ``evaluate_x0=True``: that start is the first trial, as in Nevergrad's CMA. The
    region phase restarts CMA-ES at the best success on the scale of its clearance
    (``region_sigma_factor=0.5``) and lets the success share grow or shrink that step
    (``success_step_rate=0.1``): measured in docs/measurements.md, this falls less and ends better
    on the toy landscapes and COCO than continuing the search's CMA-ES (``region_sigma_factor=0,
    success_step_rate=0``), and on the compliant robot it falls a little more often with the same
    median best gait. The vigilance's anti-windup (``screen_go_floor=0.5``; 0 is the previous
    version's region phase) cut the robot's falls from 83 to 54 by median over five seeds and raised
    its median best gait. ``restart_without_success=False`` hands off on any stop, as the report
    does (QARL has no success region to work in yet otherwise). ``search_candidates=4``: the search
    phase pre-selects its samples by a surrogate of the told trials' ranks
    (``hybrid.optimizers.preselection``), one sample per draw left as pycma drew it; measured in
    docs/measurements.md, it finds the first success far sooner and falls far less on COCO and the
    toy landscapes, whose failure reward grows towards the region (``search_candidates=1``: pycma's
    samples as drawn, the report's search). The robot study ``studies.atlas`` sets 1: on the
    compliant robot, whose failure reward (survival time) is highest for gaits that stand,
    pre-selection fell more often.
    """

    Options = HybridConfig
    defaults = replace(
        HybridConfig(),
        failure_reward="adaptive",
        explore="maps",
        target_success_ratio=6.0,
        x0="center",
        evaluate_x0=True,
        region_sigma_factor=0.5,
        success_step_rate=0.1,
        screen_go_floor=0.5,
        search_candidates=4,
    )
    presets = {"paper": PAPER_PRESET}

    def __init__(self, bounds, seed: int = 0, **options):
        super().__init__(bounds, seed, **options)
        config = self.config
        self.region_search = config.region_search
        self.screen_config = config.screen_config()
        self.handoff_successes = config.handoff_successes
        self.handoff_on_stop = config.handoff_on_stop
        self.restart_without_success = config.restart_without_success
        self.cma_restarts = 0
        self.cma_config = self.qarl_config = config
        # CMA-ES draws from the stream ``cmaes`` uses for the same seed: with the same x0 (e.g.
        # x0="random") and search_candidates=1, until the handoff the hybrid asks exactly the
        # points plain ``cmaes`` would.
        _, qarl_seed = np.random.SeedSequence(self.seed).spawn(2)
        self.cma: CMAEngine | None = self._search_engine(np.random.default_rng(self.seed))
        self.learner = SuccessFailureLearner(
            self.dim, np.random.default_rng(qarl_seed), self.qarl_config
        )
        self.phase = "cmaes"
        self.region: ScreenedCMA | None = None
        self.trial_points: list[np.ndarray] = []  # every told unit point (the trial memory)
        self.trial_success: list[bool] = []
        self.trial_rewards: list[float] = []
        # Several regions (explore_regions > 0): the region being searched starts at
        # region_start ([unit point, reward]; None: the first region, whose best is the best
        # success) and holds the trials from region_first_trial on; region_records keeps the
        # best [unit point, reward] of every region left for an exploration.
        self.explorations = 0
        self.explore_start: int | None = None
        self.region_start: list | None = None
        self.region_first_trial = 0
        self.region_records: list[list] = []
        self.region_maps: list[SOM] = []  # the success maps of the regions left, kept frozen
        self.handoff_trial: int | None = None
        # region_confirm_trials: the search's CMA-ES as it handed off (its state_dict), the
        # successes judged isolated (trial indices) and how many handoffs were taken back
        self.search_state: dict | None = None
        self.isolated: list[int] = []
        self.handoffs_undone = 0
        self.cma_successes = 0
        self.best_cma_reward: float | None = None  # best success quality of the CMA phase

    def status(self) -> dict:
        return {
            "phase": self.phase,
            "handoff_trial": self.handoff_trial,
            "cma_successes": self.cma_successes,
            "best_cma_reward": self.best_cma_reward,
            "cma_restarts": self.cma_restarts,
            "handoffs_undone": self.handoffs_undone,
            "explorations": self.explorations,
            **self.learner.status(),
            **({} if self.region is None else self.region.status()),
        }

    def recommend(self):
        """Sec. II-F on the success map (which learnt the CMA-phase successes too); after
        explorations, on every region's map: the neuron nearest the best success. Once the
        region's step collapsed with the screen off (``screen_collapse_unscreened``), the
        best told success of the region itself: there a point's neighbours do not foretell
        its outcome, so a neuron, a point never tried, falls as often as any untried point
        (7 in 10 on the "coins" landscape)."""
        chaotic = self.region is not None and self.region.unscreened
        if chaotic and self.learner.config.recommendation == "best":
            return self.to_physical(np.array(self._region_best()[0]))
        unit = self.learner.recommend_unit()
        best = self.learner.best_unit
        if self.region_maps and self.learner.config.recommendation == "best" and best is not None:
            neurons = self._success_neurons()
            unit = neurons[np.argmin(np.sum((neurons - best) ** 2, axis=1))].copy()
        return None if unit is None else self.to_physical(unit)

    def _success_neurons(self) -> np.ndarray:
        """The live success map's neurons and those of the regions left."""
        maps = [self.learner.success_map, *self.region_maps]
        return np.vstack([m.weights for m in maps])

    def success_regions(self) -> list[dict]:
        """The distinct success regions among the told trials (``hybrid.regions``), best
        first: successes, best reward, best point (physical), first trial, and how many
        success-map neurons lie in the region."""
        if not self.trial_points:
            return []
        regions = summarize_regions(
            np.array(self.trial_points),
            np.array(self.trial_success, dtype=bool),
            np.array(self.trial_rewards),
            neurons=self._success_neurons(),
        )
        for region in regions:
            region["best_point"] = self.to_physical(np.array(region["best_point"])).tolist()
        return regions

    # ----- ask / tell --------------------------------------------------------------------------
    def _ask_unit(self, n: int) -> np.ndarray:
        if self.phase in ("cmaes", "explore"):
            return self.cma.ask(n)
        if self.phase == "region":
            return self.region.ask(n)
        return self.learner.screen(n)

    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        in_cma_phase = self.phase == "cmaes"
        if in_cma_phase:
            self.cma.tell(U, outcomes)
            for o in outcomes:
                if o.success:
                    self.cma_successes += 1
                    if self.best_cma_reward is None or o.reward > self.best_cma_reward:
                        self.best_cma_reward = o.reward
        elif self.phase == "region":
            self.region.tell(U, outcomes)
        self.trial_points.extend(np.array(u) for u in U)
        self.trial_success.extend(o.success for o in outcomes)
        self.trial_rewards.extend(float(o.reward) for o in outcomes)
        if self.phase == "explore":
            self.cma.tell(U, self._unexplained_outcomes(outcomes))
        adapt = self.phase == "qarl" and self.qarl_config.adaptive_vigilance
        if self.phase == "explore" and not self.cma.pending:
            # judged before the maps learn: a success that opens a region is learnt by that
            # region's fresh success map, not by the map of the region left (which would be
            # pulled out of its own region by it)
            self._judge_exploration()
            self.learner.learn(U, outcomes, adapt_vigilance=adapt)
            return
        self.learner.learn(U, outcomes, adapt_vigilance=adapt)
        if self.phase == "region" and self.search_state is not None:  # not yet confirmed
            if any(o.success for o in outcomes):
                self.search_state = None  # confirmed: the handoff stands
            elif self._confirmation_failed():
                self._resume_search()
                return
        if in_cma_phase and self._handoff_due():
            self._hand_off(self.n_told + len(outcomes))
        elif (
            in_cma_phase
            and self.cma.stopped
            and self.cma_successes == 0
            and self.restart_without_success
        ):
            self.cma = self._search_engine(self.cma.rng)
            self.cma_restarts += 1
        if self.phase == "region" and self._exploration_due():
            self._explore()
        elif self.phase == "region" and self._return_due():
            self._open_region(max(self.region_records, key=lambda r: r[1]), len(self.trial_points))
            self.region_records = []  # once: the last region searched is the best one

    def _search_engine(self, rng: np.random.Generator, config=None, mean=None) -> CMAEngine:
        """A search's CMA-ES (the first one, or one for another region: ``config`` and
        ``mean``), its samples pre-selected by ``_search_surrogate``."""
        return CMAEngine(
            self.dim,
            rng,
            self.cma_config if config is None else config,
            mean=mean,
            surrogate=self._search_surrogate,
            candidates=self.config.search_candidates,
        )

    def _search_surrogate(self, es) -> RankSurrogate | None:
        """The searches' model of the told trials: every trial in the first search; in a
        search for another region the failures alone, by their unexplained reward, where the
        known regions' successes and the failures near them would lead the model back to
        them. None in any other phase."""
        if self.phase == "cmaes":
            return fit_rank_surrogate(self.trial_points, self.trial_success, self.trial_rewards, es)
        if self.phase != "explore":
            return None
        failures = [i for i, ok in enumerate(self.trial_success) if not ok]
        _, unexplained = self._unexplained_rewards()
        return fit_rank_surrogate(
            [self.trial_points[i] for i in failures], [False] * len(failures), unexplained, es
        )

    def _handoff_due(self) -> bool:
        if self.region_search == "screened_cma" and self.cma.pending:
            return False  # the region phase takes over a generation whose asks are all told
        if self.cma_successes >= self.handoff_successes:
            return True
        if self.cma_successes == 0 and self.restart_without_success:
            return False
        return self.handoff_on_stop and self.cma.stopped

    def _hand_off(self, trial_index: int) -> None:
        """End the search phase. ``"qarl"``: CMA-ES off for good (points it handed out but not
        yet told go to the maps); ``"screened_cma"``: CMA-ES goes on, screened, in the region."""
        self.handoff_trial = trial_index
        if self.region_search == "qarl" or self.cma_successes == 0:
            # no success yet (a pycma stop with restart_without_success=False): there is no
            # region to screen CMA-ES in, so QARL takes over, as in the report
            self.phase = "qarl"
            self.cma = None
            return
        self.phase = "region"
        if self.config.region_confirm_trials:
            self.search_state = self.cma.state_dict()  # before the region restarts its CMA-ES
        self.region = self._new_region(self.cma)

    def _confirmation_failed(self) -> bool:
        """The first region (the one the search handed off to; its snapshot ``search_state``
        is kept until its first success) has told ``region_confirm_trials`` trials, every one
        a failure, and none is waiting to be told.

        Its CMA-ES started at the best success on the scale of that success's clearance and
        the success-share rule has shrunk its step about 30-fold since (x exp(-c r/(1+r)) a
        failure, 0.92 with the defaults): a region with any interior would have given a
        success at one of those scales. On the toy landscapes and COCO the region phase's
        first success comes within 34 failures (docs/measurements.md); on the NAO a walk that
        succeeded once by luck had 292 neighbours in a row fall, up to 0.001 away from it."""
        if self.region.handed:
            return False  # the region's asked trials are told to it first
        told = len(self.trial_success) - self.handoff_trial
        return told >= self.config.region_confirm_trials

    def _resume_search(self) -> None:
        """Take the handoff back: the successes so far are isolated (never a region restart's
        start again) and the search's CMA-ES goes on from its state at the handoff, drawing
        from the stream as it is now (no draw repeats one the region phase made)."""
        known = set(self.isolated)
        self.isolated += [i for i, ok in enumerate(self.trial_success) if ok and i not in known]
        # the snapshot's mean: building the engine draws nothing from the stream
        rng, mean = self.cma.rng, np.full(self.dim, 0.5)
        config = replace(self.cma_config, evaluate_x0=False)
        engine = self._search_engine(rng, config, mean=mean)
        engine.load_state_dict(self.search_state)
        engine.randn.rng = rng
        engine.generation, engine.handed, engine.told = [], 0, []
        self.cma, self.region, self.phase = engine, None, "cmaes"
        self.search_state, self.handoff_trial = None, None
        self.cma_successes = 0
        self.best_cma_reward = None
        self.learner.forget_best()  # recommend() no longer points at an isolated success
        self.handoffs_undone += 1

    # ----- several regions (explore_regions) ----------------------------------------------------
    def _exploration_due(self) -> bool:
        # an unconfirmed first region (its snapshot still kept) is not left for an exploration
        if self.explorations >= self.config.explore_regions or self.search_state is not None:
            return False
        if self.planned_budget is not None:
            left = self.planned_budget - len(self.trial_points)
            if left <= self._explore_cap() // 2:
                return False  # too few trials left to find a region and search it
        return self._region_converged() or self._region_visit_spent()

    def _region_converged(self) -> bool:
        """The region's CMA-ES step fell below ``converged_step_ratio`` x its start step, or its
        best success stagnated (``_region_stagnant``)."""
        return self.region.converged(self.config.converged_step_ratio) or (
            not self.region.handed and self._region_stagnant()
        )

    def _region_entered(self) -> int | None:
        """The index of the region's first trial: the handoff for the first region."""
        return self.region_first_trial if self.region_start is not None else self.handoff_trial

    def _region_visit_spent(self) -> bool:
        """The region has taken ``region_visit_share`` of the planned budget: its visit has shown
        what it is worth, the last return to the best region refines that one."""
        share, budget = self.config.region_visit_share, self.planned_budget
        first = self._region_entered()
        if share is None or budget is None or first is None or self.region.handed:
            return False
        return len(self.trial_points) - first >= share * budget

    def _region_stagnant(self) -> bool:
        """Over the last ``converged_stagnation_trials`` trials the region's best success gained
        at most ``STAGNATION_GAIN`` of what it gained since the region was entered (a region
        whose quality has converged while its step, restarted on the scale of its clearance,
        is still large: the step rule alone took the whole budget there)."""
        window = self.config.converged_stagnation_trials
        first = self._region_entered()
        if window == 0 or first is None or len(self.trial_points) - first <= window:
            return False
        start = self.best_cma_reward if self.region_start is None else self.region_start[1]
        rewards = np.where(self.trial_success[first:], self.trial_rewards[first:], -np.inf)
        best = np.maximum.accumulate(np.r_[start, rewards])
        return best[-1] - best[-1 - window] <= STAGNATION_GAIN * (best[-1] - best[0])

    def _return_due(self) -> bool:
        """No exploration left, this region converged, and a region left earlier was better."""
        if not self.region_records or self._exploration_due():
            return False
        better = max(r[1] for r in self.region_records) > self._region_best()[1]
        return better and self._region_converged()

    def _explore(self) -> None:
        """Leave the converged region for the failure with the highest unexplained reward
        (``hybrid.regions.unexplained_rewards``) among the failures farther from every success
        than the median failure is: a survival that the distance to the known regions does not
        explain is the trace of another region. CMA-ES (as in the search phase, step
        ``restart_sigma``) starts there."""
        success = np.array(self.trial_success, dtype=bool)
        failures = np.array(self.trial_points)[~success]
        far = np.array([], dtype=int)
        if len(failures):
            gaps, unexplained = self._unexplained_rewards()
            far = np.flatnonzero(gaps > np.median(gaps))
        if len(far) == 0:  # no failure farther than the others: nothing points elsewhere
            self.explorations = self.config.explore_regions
            return
        self.region_records.append(self._region_best())
        start = failures[far[np.argmax(unexplained[far])]]
        # the start is a told failure: evaluating it again would repeat a known fall
        config = replace(
            self.cma_config, sigma0=self.screen_config.restart_sigma, evaluate_x0=False
        )
        self.cma = self._search_engine(self.cma.rng, config, mean=start)
        self.region, self.phase = None, "explore"
        self.explore_start = len(self.trial_points)
        self.explorations += 1

    def _judge_exploration(self) -> None:
        """A success not connected to a known region opens a new region there; a success in
        a known region, a pycma stop or the trial cap sends the search back to the best region."""
        success = np.array(self.trial_success, dtype=bool)
        found = np.flatnonzero(success[self.explore_start :]) + self.explore_start
        if len(found):
            labels = region_labels(np.array(self.trial_points), success)
            first = int(found[0])
            if labels[first] not in set(labels[: self.explore_start]):
                point = [self.trial_points[first].tolist(), self.trial_rewards[first]]
                self._open_region(point, first)
                return
        elif not self.cma.stopped and len(self.trial_points) - self.explore_start < (
            self._explore_cap()
        ):
            return
        best = max(self.region_records, key=lambda record: record[1])
        self._open_region(best, len(self.trial_points))

    def _unexplained_rewards(self) -> tuple[np.ndarray, np.ndarray]:
        """``hybrid.regions.unexplained_rewards`` of the told failures."""
        return unexplained_rewards(self.trial_points, self.trial_success, self.trial_rewards)

    def _unexplained_outcomes(self, outcomes: list[Outcome]) -> list[Outcome]:
        """The last told failures ranked by their unexplained reward (``hybrid.regions``): a
        search for another region climbs what the known regions do not explain, not back
        towards them."""
        _, unexplained = self._unexplained_rewards()
        new_failures = sum(not o.success for o in outcomes)  # the last of the told failures
        told = iter(unexplained[len(unexplained) - new_failures :])
        return [o if o.success else replace(o, reward=float(next(told))) for o in outcomes]

    def _explore_cap(self) -> int:
        if self.config.explore_trials is not None:
            return self.config.explore_trials
        return max(2 * (self.handoff_trial or 0), 10 * self.dim)

    def _open_region(self, start: list, first_trial: int) -> None:
        """Search the region at ``start``; the success map learnt so far is kept, frozen, and
        a fresh one starts there, so no region's map is pulled into another region."""
        self.region_maps.append(SOM.from_state_dict(self.learner.success_map.state_dict()))
        self.learner.restart_success_map_at(np.array(start[0]))
        self.region_start, self.region_first_trial = start, first_trial
        self.explore_start, self.phase = None, "region"
        self.region = self._new_region(self.cma)

    def _region_best(self) -> list:
        """[unit point, reward] of the best success of the region being searched."""
        best = self.region_start
        first = 0 if best is None else self.region_first_trial
        isolated = set(self.isolated)
        for i in range(first, len(self.trial_points)):
            reward = self.trial_rewards[i]
            if self.trial_success[i] and i not in isolated and (best is None or reward > best[1]):
                best = [self.trial_points[i].tolist(), reward]
        return best

    def _new_region(self, engine: CMAEngine) -> ScreenedCMA:
        return ScreenedCMA(engine, self.screen_config, self._memory, self._best_point)

    def _memory(self) -> tuple[np.ndarray, np.ndarray]:
        """The points eq. (3) measures against: every trial, or the two maps' neurons."""
        if self.screen_config.memory == "trials":
            # screening asks several times per generation: build the arrays once per tell
            cached = getattr(self, "_trial_arrays", None)
            if cached is None or len(cached[1]) != len(self.trial_success):
                cached = (np.array(self.trial_points), np.array(self.trial_success, dtype=bool))
                self._trial_arrays = cached
            return cached
        s, f = self._success_neurons(), self.learner.failure_map.weights
        flags = np.r_[np.ones(len(s), dtype=bool), np.zeros(len(f), dtype=bool)]
        if self.learner.n_success == 0:
            flags[: len(s)] = False  # an untrained success map claims nothing
        return np.vstack([s, f]), flags

    def _best_point(self) -> np.ndarray:
        """The unit point of the best success told so far (of this region, after explorations),
        from the trial memory: ``self.best`` does not hold the batch being told yet."""
        return np.array(self._region_best()[0])

    # ----- state --------------------------------------------------------------------------------
    def _state(self) -> dict:
        return {
            "phase": self.phase,
            "handoff_trial": self.handoff_trial,
            "cma_successes": self.cma_successes,
            "best_cma_reward": self.best_cma_reward,
            "cma_restarts": self.cma_restarts,
            "cma": None if self.cma is None or self.region is not None else self.cma.state_dict(),
            "region": None if self.region is None else self.region.state_dict(),
            "trial_points": [u.tolist() for u in self.trial_points],
            "trial_success": list(self.trial_success),
            "trial_rewards": list(self.trial_rewards),
            "explorations": self.explorations,
            "explore_start": self.explore_start,
            "region_start": self.region_start,
            "region_first_trial": self.region_first_trial,
            "region_records": self.region_records,
            "region_maps": [m.state_dict() for m in self.region_maps],
            "search_state": self.search_state,
            "isolated": list(self.isolated),
            "handoffs_undone": self.handoffs_undone,
            "learner": self.learner.state_dict(),
        }

    def _load_state(self, state: Mapping) -> None:
        if state["phase"] not in PHASES:
            raise ValueError(f"state phase={state['phase']!r}; expected one of {list(PHASES)}")
        self.phase = state["phase"]
        self.handoff_trial = state["handoff_trial"]
        self.cma_successes = int(state["cma_successes"])
        self.best_cma_reward = state["best_cma_reward"]
        self.cma_restarts = int(state["cma_restarts"])
        self._load_regions_state(state)
        self._load_confirmation_state(state)
        if state.get("region") is not None:
            self.region = self._new_region(self.cma)
            self.region.load_state_dict(state["region"])
        elif state["cma"] is None:
            self.cma = None
        else:
            self.cma.load_state_dict(state["cma"])
        points, flags = state.get("trial_points", []), state.get("trial_success", [])
        rewards = state.get("trial_rewards", [])
        if (
            len(points) != len(flags)
            or len(rewards) != len(flags)
            or any(len(u) != self.dim for u in points)
            or any(not isinstance(f, bool) for f in flags)
            or any(isinstance(r, bool) or not isinstance(r, (int, float)) for r in rewards)
        ):
            raise ValueError(
                "state trial_points / trial_success / trial_rewards: expected matching lists "
                f"of {self.dim}-number points, booleans and numbers"
            )
        self.trial_points = [np.asarray(u, dtype=float) for u in points]
        self._trial_arrays = None
        self.trial_success = list(flags)
        self.trial_rewards = [float(r) for r in rewards]
        self.learner.load_state_dict(state["learner"])

    def _load_confirmation_state(self, state: Mapping) -> None:
        """``region_confirm_trials``' part of the state (absent from states stored before it:
        nothing undone, no snapshot)."""
        search_state = state.get("search_state")
        if search_state is not None:
            search_state = check_engine_state(search_state, self.dim)
        isolated = state.get("isolated", [])
        if not isinstance(isolated, list):
            raise ValueError(f"state isolated={isolated!r}: expected a list of trial indices")
        self.isolated = [checks.integer("state isolated[]", i, 0) for i in isolated]
        self.handoffs_undone = checks.integer(
            "state handoffs_undone", state.get("handoffs_undone", 0), 0
        )
        self.search_state = search_state

    def _load_regions_state(self, state: Mapping) -> None:
        explorations, start = state["explorations"], state["explore_start"]
        first = state["region_first_trial"]
        for key, value, low in (
            ("explorations", explorations, 0),
            ("region_first_trial", first, 0),
        ):
            checks.integer(f"state {key}", value, low)
        checks.integer("state explore_start", start, 0, none=True)

        def record(value, key):
            if (
                not isinstance(value, list)
                or len(value) != 2
                or len(value[0]) != self.dim
                or isinstance(value[1], bool)
                or not isinstance(value[1], (int, float))
            ):
                raise ValueError(
                    f"state {key}={value!r}: expected [a {self.dim}-number point, a reward]"
                )
            return [[float(v) for v in value[0]], float(value[1])]

        region_start = state["region_start"]
        self.region_start = None if region_start is None else record(region_start, "region_start")
        self.region_records = [record(r, "region_records") for r in state["region_records"]]
        self.region_maps = [SOM.from_state_dict(m) for m in state["region_maps"]]
        self.explorations, self.explore_start, self.region_first_trial = explorations, start, first


@register("hybrid_regions")
class HybridRegions(HybridCMAQARL):
    """``hybrid`` configured to look for further success regions: ``explore_regions=3``, each
    region searched by a CMA-ES restarted at its first success (``region_sigma_factor=0.5``),
    and a region left, while explorations remain, once it has taken a fifth of the planned
    budget (``region_visit_share=0.2``): a first visit need only show what a region is worth,
    and the last return to the best region found refines it.

    It finds the best of several separated regions far more often than ``hybrid`` (which keeps
    to the first region it finds) and fails more often for it, also where there is only one
    region: a search for a region costs trials that mostly fail (docs/measurements.md,
    "Several regions"; the visit share ends the best island in 98 of 120 runs at dims 2 and 3
    instead of 90, at 0.44 instead of 0.36 of the trials failed).
    """

    defaults = replace(
        HybridCMAQARL.defaults, explore_regions=3, region_sigma_factor=0.5, region_visit_share=0.2
    )
