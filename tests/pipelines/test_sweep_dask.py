"""The dask executor gives the same keys and summaries as the local one."""

import pytest

from pipelines import DaskExecutor, grid, load_scene, run_scene, run_sweep

pytest.importorskip("distributed")

VARIANTS = grid({"lattice.kind": ["kelvin", "weaire_phelan"], "lattice.cells": [[1, 1, 1], [2, 1, 1]]})


def test_sweep_of_four_variants_matches_local(tmp_path):
    scene = load_scene("lattice-report")
    local = run_sweep(scene, VARIANTS, cache=tmp_path / "local")
    dask = run_sweep(scene, VARIANTS, cache=tmp_path / "dask", executor=DaskExecutor())
    assert len(local) == len(dask) == 4
    for a, b in zip(local, dask, strict=True):
        assert a.summary == b.summary
        assert {r.status for r in b.records} == {"ran"}
    cells = [r.summary["outputs"]["morphology"]["cells"] for r in dask]
    assert cells == [2, 4, 8, 16]
    # shared cache: a rerun on dask finds everything cached
    again = run_sweep(scene, VARIANTS, cache=tmp_path / "dask", executor=DaskExecutor())
    assert {r.status for res in again for r in res.records} == {"cached"}


def test_single_scene_on_dask_shares_the_local_cache(tmp_path):
    scene = load_scene("lattice-report")
    local = run_scene(scene, cache=tmp_path / "c")
    dask = run_scene(scene, cache=tmp_path / "c", executor=DaskExecutor())
    assert dask.summary == local.summary and {r.status for r in dask.records} == {"cached"}


def test_sweep_on_a_scheduler_with_worker_processes_matches_local(tmp_path):
    """Workers in other processes: parameters travel pickled, artefacts through the cache."""
    from distributed import LocalCluster

    scene = load_scene("lattice-report")
    variants = VARIANTS[:2]
    local = run_sweep(scene, variants, cache=tmp_path / "local")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:
        remote = run_sweep(scene, variants, cache=tmp_path / "remote",
                           executor=DaskExecutor(cluster.scheduler_address))
    assert [r.summary for r in remote] == [r.summary for r in local]


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    from pipelines import PipelineError

    executor = DaskExecutor("tcp://127.0.0.1:9", connect_timeout="1s")
    with pytest.raises(PipelineError, match="cannot reach the dask scheduler"):
        run_scene(load_scene("lattice-report"), cache=tmp_path, executor=executor)
