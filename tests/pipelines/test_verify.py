"""``foamgeo verify --quick`` writes the table (CSV/JSON, with an order column) and the plot."""

import csv
import json
import subprocess
import sys


def test_verify_quick_writes_three_files(tmp_path):
    out = tmp_path / "v"
    r = subprocess.run([sys.executable, "-m", "pipelines.cli", "verify", "--quick", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("verification.csv", "verification.json", "error_vs_time.png"):
        assert (out / name).stat().st_size > 0
    rows = list(csv.DictReader((out / "verification.csv").open()))
    assert {"case", "resolution", "error", "wall_seconds", "order"} <= set(rows[0])
    assert {r["case"] for r in rows} == {"bar_vibration", "neo_hookean_compression", "sphere_collision"}
    assert all(len([x for x in rows if x["case"] == c]) >= 4 for c in {r["case"] for r in rows})
    data = json.loads((out / "verification.json").read_text())
    assert len(data) == len(rows) and "order" in data[1]
    assert "neo_hookean_compression" in r.stderr  # progress printed per run
