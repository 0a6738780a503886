"""``hybrid``: a CMA-ES phase training the maps, then the region phase (the report, Sec. 3.5).

The region phase is, by default, CMA-ES continued inside the success region with every sample
screened by eq. (3) (``region_search="screened_cma"``, ``hybrid.screened_cma``); what follows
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

Two options beyond the seeds are this optimizer's defaults (the seeds' choices remain options):

Sampling: ``sampling="near_success"`` draws half of the QARL candidates around success-map
neurons (``"uniform"``: the paper). Measured (ball, 200 trials): the QARL phase's failure share
fell from ~100 % to 10-30 % in dim 10 (3 seeds) and its median from 0.38 to 0.05 in dim 3
(6 seeds; cmaes over the same trials: 0.10).

Success map start: ``success_map_init="first_success"`` moves every success neuron next to the
first success found (spread ``first_success_spread``), so no neuron claims success where none was
ever seen; ``"omega"`` is the seeds' behaviour (maps initialised uniformly in Omega). Measured
(ball, dim 3, 200 trials, 6 seeds, uniform sampling): with "omega" the success map holds ~5
trained neurons among ~120 untrained ones scattered over Omega, eq. (3) favours those far from
the CMA-ES failures, and the QARL phase failed 100 % of its trials in 5 of 6 seeds; with
"first_success" 30-47 %.
"""
from __future__ import annotations

from dataclasses import asdict
from typing import Mapping

import numpy as np

from .base import Optimizer, Outcome
from .cmaes import DEFAULT_SIGMA0, CMAConfig, CMAEngine
from .qarl import QARLConfig, SuccessFailureLearner
from .registry import register
from .presets import apply_preset
from .screened_cma import ScreenConfig, ScreenedCMA

PHASES = ("cmaes", "qarl", "region")
REGION_SEARCHES = ("screened_cma", "qarl")
# preset="paper": the report's hybrid (Sec. 3.5) -- CMA-ES hands off to pure QARL on the maps,
# uniform QARL sampling, maps initialised in Omega, a stop of pycma hands off too.
PAPER_PRESET = {"region_search": "qarl", "handoff_successes": 3, "restart_without_success": False,
                "sampling": "uniform", "success_map_init": "omega", "target_success_ratio": 1.0}


@register("hybrid")
class HybridCMAQARL(Optimizer):
    """CMA-ES until ``handoff_successes`` successes (or pycma stops), then QARL on the trained maps.

    Options: ``region_search`` ("screened_cma", default: CMA-ES goes on in the region, every
    sample screened by eq. (3), see ``hybrid.screened_cma``; "qarl": the report's pure QARL phase)
    with ``target_success_ratio`` (Algorithm 1's N_s / N_f, default 4), ``screen_vigilance_step``,
    ``screen_max_rejections``, ``screen_memory`` ("trials" | "maps") and ``restart_sigma``;
    ``preset`` ("paper": the report's choices for every option left at its default); those of
    ``cmaes`` (sigma0, popsize, x0); those of ``qarl`` (with ``failure_reward="adaptive"`` (the
    report), ``success_map_init="first_success"`` and ``sampling="near_success"`` as the
    defaults); ``handoff_successes`` (default 1) and ``handoff_on_stop`` (default True).
    ``restart_without_success`` (default True): when pycma stops before any success, restart
    CMA-ES from a new random mean (its random stream continues) instead of handing off, since
    QARL has no success region to work in yet; False hands off on any stop, as the report does.
    """

    def __init__(self, bounds, seed: int = 0, *, preset: str = "default",
                 region_search: str = "screened_cma", target_success_ratio: float = 4.0,
                 screen_vigilance_step: float = 0.02, screen_max_rejections: int = 1000,
                 screen_memory: str = "trials", restart_sigma: float = 0.05,
                 sigma0: float = DEFAULT_SIGMA0,
                 popsize: int | None = None, x0: str = "random", handoff_successes: int = 1,
                 handoff_on_stop: bool = True, restart_without_success: bool = True,
                 map_shape=None, vigilance: float = 0.0,
                 adaptive_vigilance: bool = True, vigilance_step: float = 0.01,
                 max_rejections: int = 1000, qarl: bool = True, rho_min: float = 0.1,
                 rho_max: float = 2.5, failure_reward: str = "adaptive",
                 sampling: str = "near_success", near_success_share: float = 0.5,
                 near_success_sigma: float = 0.05, explore: str = "maps",
                 explore_sigma: float = 0.1, candidate_block: int = 4096,
                 success_map_init: str = "first_success", first_success_spread: float = 0.02,
                 som_learning_rate: float = 0.5, som_decay_steps: float = 100.0,
                 som_decay: str = "inverse", som_radius: float | None = None,
                 recommendation: str = "best"):
        super().__init__(bounds, seed)
        if region_search not in REGION_SEARCHES:
            raise ValueError(f"region_search={region_search!r} is not valid; expected one of "
                             f"{list(REGION_SEARCHES)}")
        self.preset = preset
        chosen = apply_preset(type(self), preset, dict(
            region_search=region_search, handoff_successes=handoff_successes,
            restart_without_success=restart_without_success, sampling=sampling,
            success_map_init=success_map_init, target_success_ratio=target_success_ratio),
            PAPER_PRESET)
        region_search, handoff_successes = chosen["region_search"], chosen["handoff_successes"]
        restart_without_success = chosen["restart_without_success"]
        sampling, success_map_init = chosen["sampling"], chosen["success_map_init"]
        target_success_ratio = chosen["target_success_ratio"]
        self.region_search = region_search
        self.screen_config = ScreenConfig(target_success_ratio, screen_vigilance_step,
                                          screen_max_rejections, screen_memory, restart_sigma)
        if isinstance(handoff_successes, bool) or not isinstance(handoff_successes, int) \
                or handoff_successes < 1:
            raise ValueError(f"handoff_successes={handoff_successes!r}: expected an int >= 1")
        if not isinstance(handoff_on_stop, bool):
            raise ValueError(f"handoff_on_stop={handoff_on_stop!r}: expected True or False")
        if not isinstance(restart_without_success, bool):
            raise ValueError(f"restart_without_success={restart_without_success!r}: "
                             "expected True or False")
        self.handoff_successes = handoff_successes
        self.handoff_on_stop = handoff_on_stop
        self.restart_without_success = restart_without_success
        self.cma_restarts = 0
        self.cma_config = CMAConfig(sigma0, popsize, x0)
        self.qarl_config = QARLConfig(
            recommendation=recommendation, map_shape=map_shape, vigilance=vigilance,
            adaptive_vigilance=adaptive_vigilance,
            vigilance_step=vigilance_step, max_rejections=max_rejections, qarl=qarl,
            rho_min=rho_min, rho_max=rho_max, failure_reward=failure_reward, sampling=sampling,
            near_success_share=near_success_share, near_success_sigma=near_success_sigma,
            explore=explore, explore_sigma=explore_sigma,
            target_success_ratio=target_success_ratio, candidate_block=candidate_block,
            success_map_init=success_map_init,
            first_success_spread=first_success_spread, som_learning_rate=som_learning_rate,
            som_decay_steps=som_decay_steps, som_decay=som_decay, som_radius=som_radius)
        # CMA-ES draws from the stream ``cmaes`` uses for the same seed, so until the handoff the
        # hybrid asks exactly the points plain ``cmaes`` would: its first success is cmaes's.
        _, qarl_seed = np.random.SeedSequence(self.seed).spawn(2)
        self.cma: CMAEngine | None = CMAEngine(self.dim, np.random.default_rng(self.seed),
                                               self.cma_config)
        self.learner = SuccessFailureLearner(self.dim, np.random.default_rng(qarl_seed),
                                             self.qarl_config)
        self.phase = "cmaes"
        self.region: ScreenedCMA | None = None
        self.trial_points: list[np.ndarray] = []   # every told unit point (the trial memory)
        self.trial_success: list[bool] = []
        self.handoff_trial: int | None = None
        self.cma_successes = 0
        self.best_cma_reward: float | None = None   # best success quality of the CMA phase

    def options(self) -> dict:
        screen = self.screen_config
        return {"preset": self.preset, "region_search": self.region_search,
                "target_success_ratio": screen.target_success_ratio,
                "screen_vigilance_step": screen.vigilance_step,
                "screen_max_rejections": screen.max_rejections, "screen_memory": screen.memory,
                "restart_sigma": screen.restart_sigma,
                **asdict(self.cma_config), "handoff_successes": self.handoff_successes,
                "handoff_on_stop": self.handoff_on_stop,
                "restart_without_success": self.restart_without_success,
                **self.qarl_config.to_options()}

    def status(self) -> dict:
        return {"phase": self.phase, "handoff_trial": self.handoff_trial,
                "cma_successes": self.cma_successes, "best_cma_reward": self.best_cma_reward,
                "cma_restarts": self.cma_restarts, **self.learner.status(),
                **({} if self.region is None else self.region.status())}

    def recommend(self):
        """Sec. II-F on the success map (which learnt the CMA-phase successes too)."""
        unit = self.learner.recommend_unit()
        return None if unit is None else self.to_physical(unit)

    # ----- ask / tell --------------------------------------------------------------------------
    def _ask_unit(self, n: int) -> np.ndarray:
        if self.phase == "cmaes":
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
        adapt = self.phase == "qarl" and self.qarl_config.adaptive_vigilance
        self.learner.learn(U, outcomes, adapt_vigilance=adapt)
        if in_cma_phase and self._handoff_due():
            self._hand_off(self.n_told + len(outcomes))
        elif in_cma_phase and self.cma.stopped and self.cma_successes == 0 \
                and self.restart_without_success:
            self.cma = CMAEngine(self.dim, self.cma.rng, self.cma_config)
            self.cma_restarts += 1

    def _handoff_due(self) -> bool:
        if self.region_search == "screened_cma" and self.cma.pending:
            return False   # the region phase takes over a generation whose asks are all told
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
        self.region = self._new_region(self.cma)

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
        s, f = self.learner.success_map.weights, self.learner.failure_map.weights
        flags = np.r_[np.ones(len(s), dtype=bool), np.zeros(len(f), dtype=bool)]
        if self.learner.n_success == 0:
            flags[:len(s)] = False   # an untrained success map claims nothing
        return np.vstack([s, f]), flags

    def _best_point(self) -> np.ndarray:
        best = self.best
        return self.to_unit(best[0]) if best is not None else self.trial_points[-1]

    # ----- state --------------------------------------------------------------------------------
    def _state(self) -> dict:
        return {"phase": self.phase, "handoff_trial": self.handoff_trial,
                "cma_successes": self.cma_successes, "best_cma_reward": self.best_cma_reward,
                "cma_restarts": self.cma_restarts,
                "cma": None if self.cma is None or self.region is not None else self.cma.state(),
                "region": None if self.region is None else self.region.state(),
                "trial_points": [u.tolist() for u in self.trial_points],
                "trial_success": list(self.trial_success),
                "learner": self.learner.state()}

    def _load_state(self, state: Mapping) -> None:
        if state["phase"] not in PHASES:
            raise ValueError(f"state phase={state['phase']!r}; expected one of {list(PHASES)}")
        self.phase = state["phase"]
        self.handoff_trial = state["handoff_trial"]
        self.cma_successes = int(state["cma_successes"])
        self.best_cma_reward = state["best_cma_reward"]
        self.cma_restarts = int(state["cma_restarts"])
        if state.get("region") is not None:
            self.region = self._new_region(self.cma)
            self.region.load_state(state["region"])
        elif state["cma"] is None:
            self.cma = None
        else:
            self.cma.load_state(state["cma"])
        points, flags = state.get("trial_points", []), state.get("trial_success", [])
        if len(points) != len(flags) or any(len(u) != self.dim for u in points) \
                or any(not isinstance(f, bool) for f in flags):
            raise ValueError("state trial_points / trial_success: expected matching lists of "
                             f"{self.dim}-number points and booleans")
        self.trial_points = [np.asarray(u, dtype=float) for u in points]
        self._trial_arrays = None
        self.trial_success = list(flags)
        self.learner.load_state(state["learner"])
