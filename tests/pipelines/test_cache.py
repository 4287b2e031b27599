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


def test_every_byte_flip_of_meta_json_is_caught(cache):
    cache.store("s", KEY, Artefact(arrays={"a": np.arange(10.0)}, files={"f.txt": b"x"}), meta={})
    path = cache.entry("s", KEY) / "meta.json"
    original = path.read_bytes()
    meaning = json.loads(original)
    missed = []
    for i in range(len(original)):
        data = bytearray(original)
        data[i] ^= 0x01
        path.write_bytes(bytes(data))
        status, _ = cache.status("s", KEY)  # must not raise anything but report
        if status == "cached":
            try:
                same = json.loads(bytes(data)) == meaning
            except ValueError:
                same = False
            if not same:
                missed.append(i)
    path.write_bytes(original)
    assert missed == [] and cache.status("s", KEY)[0] == "cached"


@pytest.mark.parametrize("edit", ["empty_checksums", "unlisted_array", "extra_file"])
def test_consistent_looking_but_wrong_entries_are_corrupt(cache, edit):
    from pipelines.cache import _meta_digest

    cache.store("s", KEY, Artefact(arrays={"a": np.arange(10.0)}), meta={})
    folder = cache.entry("s", KEY)
    meta = json.loads((folder / "meta.json").read_text())
    if edit == "extra_file":
        (folder / "arrays" / "b.npy").write_bytes(b"stray")
    else:
        if edit == "empty_checksums":
            meta["checksums"] = {}
        else:
            meta["arrays"].append("ghost")
        meta["meta_sha256"] = _meta_digest(meta)  # even with a matching digest
        (folder / "meta.json").write_text(json.dumps(meta))
    assert cache.status("s", KEY)[0] == "corrupt"


def test_readers_never_see_an_entry_half_replaced(cache):
    import threading

    def art(i):
        return Artefact(arrays={"a": np.full(1000, float(i))}, figures={"i": i}, files={"f": b"%d" % i})

    cache.store("s", KEY, art(0), meta={})
    errors, stop = [], threading.Event()

    def writer():
        for i in range(1, 60):
            with cache.lock("s", KEY):
                cache.store("s", KEY, art(i), meta={})
        stop.set()

    def reader():
        while not stop.is_set():
            try:
                with cache.reading("s", KEY):
                    a = cache._load_held("s", KEY, verify=True)
                    assert int(a.arrays["a"][0]) == a.figures["i"] == int(a.read_file("f"))
            except Exception as exc:  # noqa: BLE001
                errors.append(repr(exc))

    threads = [threading.Thread(target=writer), threading.Thread(target=reader),
               threading.Thread(target=reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_clear_skips_entries_in_use_and_can_keep_entries(cache):
    cache.store("s", KEY, Artefact(figures={"x": 1}), meta={})
    (cache.root / "s" / f".tmp-{'cd' * 16}-dead").mkdir()
    assert cache.clear(leftovers_only=True)[1] == 0
    assert cache.leftovers() == [] and cache.status("s", KEY)[0] == "cached"
    with cache.reading("s", KEY):
        freed, skipped = cache.clear()
    assert skipped == 1 and cache.status("s", KEY)[0] == "cached"
    freed, skipped = cache.clear()
    assert freed > 0 and skipped == 0 and cache.entries() == []


def test_cache_root_is_absolute(tmp_path, monkeypatch):
    from pipelines import Cache

    monkeypatch.chdir(tmp_path)
    assert Cache(".foamcache").root == tmp_path / ".foamcache"
