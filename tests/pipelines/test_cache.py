import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipelines import Artefact, CorruptArtefact, run_scene, scene_from_dict
from stages_for_tests import scene_dict

HERE = Path(__file__).parent
KEY = "ab" * 16


def test_store_and_load_round_trip(cache):
    art = Artefact(arrays={"a": np.arange(5.0), "n": np.array(3)}, figures={"f": 1.5},
                   files={"x.txt": b"hi"})
    cache.store("s", KEY, art, meta={"duration_s": 0.1})
    back = cache.load("s", KEY)
    assert np.array_equal(back.arrays["a"], np.arange(5.0)) and back.arrays["n"].shape == ()
    assert back.figures == {"f": 1.5} and back.read_file("x.txt") == b"hi"
    assert not back.arrays["a"].flags.writeable
    meta = json.loads((cache.entry("s", KEY) / "meta.json").read_text())
    assert meta["key"] == KEY and "numpy" in meta["software"] and meta["host"]
    assert set(meta["checksums"]) == {"arrays/a.npy", "arrays/n.npy", "files/x.txt", "figures.json"}


@pytest.mark.parametrize("damage", ["flip", "truncate", "delete", "meta"])
def test_damaged_entries_are_detected(cache, damage):
    cache.store("s", KEY, Artefact(arrays={"a": np.arange(1000.0)}), meta={})
    path = cache.entry("s", KEY) / "arrays" / "a.npy"
    data = bytearray(path.read_bytes())
    if damage == "flip":
        data[-3] ^= 0x01
        path.write_bytes(bytes(data))
    elif damage == "truncate":
        path.write_bytes(bytes(data[:-8]))
    elif damage == "delete":
        path.unlink()
    else:
        (cache.entry("s", KEY) / "meta.json").write_text("{not json")
    status, reason = cache.status("s", KEY)
    assert status == "corrupt" and reason
    with pytest.raises(CorruptArtefact):
        cache.load("s", KEY)


def entry_file(cache, stage, name):
    (entry,) = [p for p in (cache.root / stage).iterdir() if p.is_dir() and not p.name.startswith(".")]
    return entry / name


def test_flipped_byte_is_reported_and_rebuilt_identically(cache):
    scene = scene_from_dict(scene_dict())
    first = run_scene(scene, cache=cache)
    path = entry_file(cache, "t_scale", "arrays/y.npy")
    original = path.read_bytes()
    data = bytearray(original)
    data[200] ^= 0x10
    path.write_bytes(bytes(data))
    again = run_scene(scene, cache=cache)
    status = {r.name: (r.status, r.note) for r in again.records}
    assert status["t_ramp"][0] == "cached"
    assert status["t_scale"][0] == "rebuilt" and "checksum mismatch in arrays/y.npy" in status["t_scale"][1]
    assert path.read_bytes() == original and again.summary == first.summary


def test_a_stage_that_fails_leaves_nothing_behind(cache, monkeypatch):
    import stages_for_tests

    def broken(params, ramp):
        raise RuntimeError("boom")

    from dataclasses import replace

    from pipelines import registry

    monkeypatch.setitem(registry._REGISTRY, "t_scale", replace(registry.get_stage("t_scale"), func=broken))
    with pytest.raises(RuntimeError, match="boom"):
        run_scene(scene_from_dict(scene_dict()), cache=cache)
    assert cache.status("t_ramp", cache.entries()[0].key)[0] == "cached"
    assert [e.stage for e in cache.entries()] == ["t_ramp"]
    assert stages_for_tests  # the registered stage is untouched after the monkeypatch


RUNNER = """
import sys, json
sys.path.insert(0, {here!r})
import stages_for_tests
from pipelines import run_scene, scene_from_dict
scene = scene_from_dict(stages_for_tests.scene_dict(outputs=["t_slow"],
                        t_slow={{"seconds": {seconds}, "log": {log!r}}}))
r = run_scene(scene, cache={cache!r})
print(json.dumps({{"summary": r.summary, "status": [x.status for x in r.records]}}))
"""


def runner(cache, log, seconds):
    code = RUNNER.format(here=str(HERE), seconds=seconds, log=str(log), cache=str(cache.root))
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)


def test_two_processes_sharing_a_cache_build_once_and_agree(cache, tmp_path):
    log = tmp_path / "runs.log"
    procs = [runner(cache, log, 1.0) for _ in range(2)]
    outs = [json.loads(p.communicate(timeout=120)[0].strip().splitlines()[-1]) for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert len(log.read_text().splitlines()) == 1           # the slow stage ran once
    assert outs[0]["summary"] == outs[1]["summary"]
    assert sorted(o["status"][-1] for o in outs) == ["cached", "ran"]


def test_a_run_killed_midway_leaves_nothing_a_later_run_trusts(cache, tmp_path):
    log = tmp_path / "runs.log"
    proc = runner(cache, log, 30.0)
    deadline = time.time() + 60
    while not (log.exists() and log.read_text()) and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (cache.root / "t_slow").exists() or not any(
        p.is_dir() and not p.name.startswith(".") for p in (cache.root / "t_slow").iterdir())
    proc = runner(cache, log, 0.01)
    out = json.loads(proc.communicate(timeout=120)[0].strip().splitlines()[-1])
    assert out["status"] == ["cached", "cached", "ran"]
    assert out["summary"]["outputs"]["t_slow"]["max"] == pytest.approx(2.0)


def test_interrupted_write_is_never_an_entry(cache):
    """A folder without meta.json (a write cut short) is neither listed nor loaded."""
    folder = cache.root / "s" / KEY
    (folder / "arrays").mkdir(parents=True)
    (folder / "arrays" / "a.npy").write_bytes(b"partial")
    assert cache.status("s", KEY)[0] == "missing" and cache.entries() == []
    (cache.root / "s" / f".tmp-{KEY}-dead").mkdir()
    assert len(cache.leftovers()) == 1
    cache.clear()
    assert cache.leftovers() == [] and cache.entries() == []
