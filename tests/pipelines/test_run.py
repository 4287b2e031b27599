import json

import pytest

from pipelines import SceneError, grid, load_scene, run_scene, run_sweep, scene_from_dict
from stages_for_tests import scene_dict


def statuses(result):
    return {r.name: r.status for r in result.records}


def test_second_run_is_all_cached_and_writes_identical_summary(cache, tmp_path):
    scene = scene_from_dict(scene_dict())
    first = run_scene(scene, cache=cache, out=tmp_path / "o")
    summary = (tmp_path / "o" / "summary.json").read_bytes()
    second = run_scene(scene, cache=cache, out=tmp_path / "o")
    assert statuses(first) == {"t_ramp": "ran", "t_scale": "ran"}
    assert statuses(second) == {"t_ramp": "cached", "t_scale": "cached"}
    assert (tmp_path / "o" / "summary.json").read_bytes() == summary
    s = json.loads(summary)
    assert s["outputs"]["t_scale"]["sum"] == pytest.approx(1000.0)  # 2 * sum(linspace(0, 1, 1000))
    assert (tmp_path / "o" / "t_ramp" / "ramp.txt").read_text() == "1000\n"
    run = json.loads((tmp_path / "o" / "run.json").read_text())
    assert [st["status"] for st in run["stages"]] == ["cached", "cached"]


def test_changing_a_late_parameter_reruns_only_that_stage(cache):
    run_scene(scene_from_dict(scene_dict()), cache=cache)
    r = run_scene(scene_from_dict(scene_dict(t_scale={"factor": 3.0})), cache=cache)
    assert statuses(r) == {"t_ramp": "cached", "t_scale": "ran"}
    assert r.summary["outputs"]["t_scale"]["sum"] == pytest.approx(1500.0)


def test_force_reruns_the_stage_and_those_after_it(cache):
    scene = scene_from_dict(scene_dict(outputs=["t_slow"], t_slow={"seconds": 0.0}))
    run_scene(scene, cache=cache)
    r = run_scene(scene, cache=cache, force=["t_scale"])
    assert statuses(r) == {"t_ramp": "cached", "t_scale": "ran", "t_slow": "ran"}
    with pytest.raises(SceneError, match="--force"):
        run_scene(scene, cache=cache, force=["lattice"])


def test_until_stops_early_and_summarises_that_stage(cache):
    scene = scene_from_dict(scene_dict(outputs=["t_slow"]))
    r = run_scene(scene, cache=cache, until="t_scale")
    assert list(statuses(r)) == ["t_ramp", "t_scale"]
    assert list(r.summary["outputs"]) == ["t_scale"]


def test_local_sweep_shares_common_stages(cache, tmp_path):
    scene = scene_from_dict(scene_dict())
    results = run_sweep(scene, grid({"t_scale.factor": [1.0, 2.0, 4.0]}), cache=cache,
                        out=tmp_path / "sw")
    sums = [r.summary["outputs"]["t_scale"]["sum"] for r in results]
    assert sums == pytest.approx([500.0, 1000.0, 2000.0])
    assert len({r.plan[0].key for r in results}) == 1       # one ramp for all three
    rows = (tmp_path / "sw" / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("variant,t_scale.factor") and len(rows) == 4
    assert rows[1].startswith("v000,1.0,")
    assert (tmp_path / "sw" / "v002" / "summary.json").is_file()


def test_lattice_report_scene_reports_the_lattice_it_built(cache):
    r = run_scene(load_scene("lattice-report"), cache=cache)
    m = r.summary["outputs"]["morphology"]
    # lattice-report: 3 x 3 x 3 Weaire-Phelan periods: 27 x (46 nodes, 92 struts, 8 cells)
    assert (m["nodes"], m["struts"], m["cells"]) == (27 * 46, 27 * 92, 27 * 8)
    assert m["node_degree_min"] == m["node_degree_max"] == 4
    assert m["ligament_length_mean_mm"] == pytest.approx(0.707, rel=1e-12)


def test_progress_shows_only_for_stages_longer_than_a_second():
    import io
    import time

    from rich.console import Console

    from pipelines.progress import report, stage_progress

    def shown(seconds):
        buf = io.StringIO()
        console = Console(file=buf, force_terminal=True, width=100)
        with stage_progress(console, "t_long_stage"):
            time.sleep(seconds)
            report(1, 2)
            time.sleep(0.3 if seconds else 0)
        return buf.getvalue()

    assert "t_long_stage" not in shown(0.0)
    out = shown(1.3)
    assert "t_long_stage" in out and "50%" in out


def test_two_runs_writing_one_output_folder_do_not_collide(cache, tmp_path):
    import threading

    scene = scene_from_dict(scene_dict())
    run_scene(scene, cache=cache)
    errors = []

    def again():
        for _ in range(15):
            try:
                run_scene(scene, cache=cache, out=tmp_path / "o")
            except Exception as exc:  # noqa: BLE001
                errors.append(repr(exc))

    threads = [threading.Thread(target=again) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [] and json.loads((tmp_path / "o" / "summary.json").read_text())["scene"] == "t"
    assert not list((tmp_path / "o").glob(".*.tmp"))


def test_until_writes_its_own_summary_and_refuses_stages_outside_the_plan(cache, tmp_path):
    scene = scene_from_dict(scene_dict(outputs=["t_slow"], t_slow={"seconds": 0.0}))
    run_scene(scene, cache=cache, out=tmp_path / "o", until="t_scale")
    assert (tmp_path / "o" / "summary.until-t_scale.json").is_file()
    assert not (tmp_path / "o" / "summary.json").exists()
    with pytest.raises(SceneError, match="not a stage of this plan"):
        run_scene(scene_from_dict(scene_dict()), cache=cache, until="t_slow")


def test_figures_become_plain_json_and_nan_is_named():
    import numpy as np

    from pipelines import Artefact

    a = Artefact(figures={"n": np.int64(3), "x": np.float64(0.5), "v": np.arange(2), "t": (1, 2)})
    assert a.figures == {"n": 3, "x": 0.5, "v": [0, 1], "t": [1, 2]}
    assert type(a.figures["n"]) is int
    with pytest.raises(ValueError, match="figure 'bad' is nan"):
        Artefact(figures={"bad": float("nan")})
