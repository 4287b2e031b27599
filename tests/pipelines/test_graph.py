import json
import subprocess
import sys

import pytest

from pipelines import SceneError, plan, scene_from_dict
from pipelines.graph import downstream
from pipelines.registry import Params, get_stage, stage
from stages_for_tests import scene_dict


def keys(scene_raw, **kw):
    return {p.name: p.key for p in plan(scene_from_dict(scene_raw), **kw)}


def test_plan_holds_only_what_the_outputs_need_in_order():
    assert list(keys(scene_dict(outputs=["t_ramp"]))) == ["t_ramp"]
    assert list(keys(scene_dict(outputs=["t_slow"]))) == ["t_ramp", "t_scale", "t_slow"]
    assert list(keys(scene_dict(outputs=["t_slow"]), until="t_scale")) == ["t_ramp", "t_scale"]


def test_key_is_independent_of_unit_spelling_and_not_keyed_fields():
    a = keys(scene_dict(t_ramp={"length": "1 mm"}))
    b = keys(scene_dict(t_ramp={"length": 0.001}))
    c = keys(scene_dict(t_ramp={"length": "0.1 cm", "threads": 8}))
    assert a == b == c


def test_a_late_parameter_changes_only_late_keys():
    a = keys(scene_dict(outputs=["t_slow"]))
    b = keys(scene_dict(outputs=["t_slow"], t_scale={"factor": 3.0}))
    assert a["t_ramp"] == b["t_ramp"]
    assert a["t_scale"] != b["t_scale"] and a["t_slow"] != b["t_slow"]  # through its input key


def test_version_is_part_of_the_key(monkeypatch):
    from dataclasses import replace

    from pipelines import registry

    before = keys(scene_dict())
    monkeypatch.setitem(registry._REGISTRY, "t_scale", replace(get_stage("t_scale"), version=2))
    after = keys(scene_dict())
    assert before["t_ramp"] == after["t_ramp"] and before["t_scale"] != after["t_scale"]


def test_downstream_closure():
    planned = plan(scene_from_dict(scene_dict(outputs=["t_slow"])))
    assert downstream(planned, {"t_scale"}) == {"t_scale", "t_slow"}


def test_cycle_is_reported(monkeypatch):
    from pipelines import registry

    class P(Params):
        pass

    stage("t_cyc_a", version=1, params=P, inputs=("t_cyc_b",))(lambda p, b: None)
    stage("t_cyc_b", version=1, params=P, inputs=("t_cyc_a",))(lambda p, a: None)
    try:
        with pytest.raises(SceneError, match="cycle: t_cyc_a -> t_cyc_b -> t_cyc_a"):
            plan(scene_from_dict(scene_dict(outputs=["t_cyc_a"])))
    finally:
        del registry._REGISTRY["t_cyc_a"], registry._REGISTRY["t_cyc_b"]


def test_a_scene_imports_only_what_its_stages_need(tmp_path):
    """A lattice report needs no mesh library, no boolean engine and no cluster."""
    code = f"""
import sys, json
from pipelines import load_scene, run_scene, scene_from_dict
from pipelines.cli import app  # the CLI module too
raw = {{"scene": {{"name": "m", "outputs": ["morphology"]}},
       "lattice": {{"kind": "kelvin", "cell_size": "2 mm"}}, "morphology": {{"render": False}}}}
run_scene(scene_from_dict(raw), cache={str(tmp_path)!r})
# (dask core itself may appear: pint imports it when installed, for its dask support)
print(json.dumps(sorted(m for m in ("gmsh", "pyvista", "vtk", "distributed",
      "manifold3d", "trimesh") if m in sys.modules)))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_not_keyed_is_refused_where_it_would_be_ignored():
    from typing import Annotated

    from pipelines.registry import NOT_KEYED

    class Inner(Params):
        threads: Annotated[int, NOT_KEYED] = 1

    class Nested(Params):
        inner: Inner = Inner()

    class InUnion(Params):
        threads: Annotated[int, NOT_KEYED] | None = None

    with pytest.raises(ValueError, match="nested field 'threads'"):
        stage("t_bad_nested", version=1, params=Nested)
    with pytest.raises(ValueError, match="whole field 'threads'"):
        stage("t_bad_union", version=1, params=InUnion)


def test_unit_spellings_share_a_key():
    a = keys(scene_dict(t_ramp={"length": "0.07 cm"}))
    b = keys(scene_dict(t_ramp={"length": "0.7 mm"}))
    c = keys(scene_dict(t_ramp={"length": "700 um"}))
    d = keys(scene_dict(t_ramp={"length": 7e-4}))
    assert a == b == c == d
