"""The same run on a dask.distributed LocalCluster (2 worker processes, loopback) as on loky."""

import os

import pytest

from hybrid.runner import RunConfig, run
from tests.hybrid import runner_helpers as h
from tests.hybrid.test_runner import comparable

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as local:
        yield local


def test_dask_cluster_gives_the_same_log_as_loky(cluster, tmp_path):
    def records(name, **kwargs):
        config = RunConfig(budget=24, batch_size=8, seed=21, out_dir=tmp_path / name, **kwargs)
        return run(
            h.make_optimizer(5), h.pendulum_trial, config, physical=h.physical_names, progress=False
        ).records

    on_dask = records("dask", backend="dask", scheduler=cluster.scheduler_address)
    on_loky = records("loky", backend="loky", n_jobs=2)
    assert comparable(on_dask) == comparable(on_loky)
    workers = {(r["worker"]["host"], r["worker"]["pid"]) for r in on_dask}
    assert os.getpid() not in {pid for _, pid in workers}
    assert len(workers) == 2  # both cluster workers ran trials


def test_dask_records_trial_failures_like_loky(cluster):
    from functools import partial

    from hybrid.runner import trial_seed

    faulty = partial(h.faulty_trial, raise_seeds={trial_seed(0, 1)}, nan_seeds={trial_seed(0, 2)})
    result = run(
        h.make_optimizer(),
        faulty,
        RunConfig(budget=4, backend="dask", scheduler=cluster.scheduler_address),
        progress=False,
    )
    assert [r["status"] for r in result.records] == ["ok", "error", "nonfinite", "ok"]


@pytest.mark.slow
def test_private_local_cluster_attributes_a_segfault_to_its_trial():
    """scheduler=None: the run starts (and closes) its own LocalCluster; a dead worker is told
    as that trial's failure and the innocent trials of the batch are run again."""
    from functools import partial

    from hybrid.runner import trial_seed

    faulty = partial(
        h.faulty_trial, segfault_seeds={trial_seed(0, 1)}, raise_seeds={trial_seed(0, 4)}
    )
    result = run(
        h.make_optimizer(),
        faulty,
        RunConfig(budget=8, batch_size=6, n_jobs=2, backend="dask", timeout_s=5.0),
        progress=False,
    )
    statuses = [r["status"] for r in result.records]
    assert statuses == ["ok", "worker-died", "ok", "ok", "error", "ok", "ok", "ok"]
    assert "KilledWorker" in result.records[1]["error"]
