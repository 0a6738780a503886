"""Run (or resume) a runner study in its own process, for the SIGKILL test.

python runner_script.py OUT_DIR BUDGET BATCH_SIZE N_JOBS DELAY_S
"""

import functools
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.hybrid

from hybrid.runner import RunConfig, run  # noqa: E402
from tests.hybrid import runner_helpers as h  # noqa: E402


def main(out_dir, budget, batch_size, n_jobs, delay_s):
    config = RunConfig(
        budget=int(budget),
        batch_size=int(batch_size),
        n_jobs=int(n_jobs),
        seed=7,
        out_dir=out_dir,
        describe={"script": "runner_script"},
    )
    trial = functools.partial(h.slow_trial, delay_s=float(delay_s))
    run(h.make_optimizer(3), trial, config, resume=True, progress=False)


if __name__ == "__main__":
    main(*sys.argv[1:])
