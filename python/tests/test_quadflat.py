"""The Python package against the command line: every preset's run columns equal the CSV
of `quadflat run --out` value for value and the summaries are equal; references equal
`quadflat reference --out`; bad input raises ValueError naming the field; sweeps equal
single runs and do not depend on the thread count."""

import csv
import json
import math
import os
import subprocess

import numpy as np
import pytest

import quadflat

CLI = os.environ.get("QUADFLAT_BIN", "quadflat")


def cli(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in data]) for i, name in enumerate(header)}, header


def without_wall(summary):
    return {k: v for k, v in summary.items() if k != "wall_s"}


@pytest.mark.parametrize("name", quadflat.presets())
def test_every_preset_run_equals_the_cli_csv_and_summary(name, tmp_path):
    out = tmp_path / "run.csv"
    p = cli("run", name, "--out", str(out))
    assert p.returncode in (0, 3), p.stderr
    cols, header = read_csv(out)
    r = quadflat.run(name)
    assert list(r.columns) == header
    assert [c.name for c in r.schema] == header
    for k in header:
        a, b = r.columns[k], cols[k]
        assert a.dtype == np.float64 and a.shape == b.shape, k
        # Bit for bit: the CSV writes the shortest text that reads back as the same f64.
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), k
    assert without_wall(r.summary) == without_wall(json.loads(p.stdout))
    assert r.status == r.summary["status"]


@pytest.mark.parametrize("name", ["faessler-circle", "nguyen-waypoints", "leg-stance-3d"])
def test_reference_equals_the_cli_csv(name, tmp_path):
    out = tmp_path / "ref.csv"
    p = cli("reference", name, "--dt", "0.02", "--out", str(out))
    assert p.returncode == 0, p.stderr
    cols, header = read_csv(out)
    ref = quadflat.reference(name, dt=0.02)
    assert list(ref.columns) == header
    for k in header:
        assert np.array_equal(ref.columns[k].view(np.uint64), cols[k].view(np.uint64)), k


def test_scenarios_load_set_and_round_trip(tmp_path):
    s = quadflat.Scenario.preset("nguyen-waypoints")
    assert s.name == "nguyen-waypoints" and s.model == "euler_quad"
    t = s.with_set({"controller.kp[0]": 7.5, "controller.strategy": "flat_angle"})
    assert t.to_dict()["controller"]["kp"][0] == 7.5
    assert s.to_dict()["controller"]["kp"][0] != 7.5, "with_set leaves the original"
    assert s.set("sim.duration", 2.0) is s and s.to_dict()["sim"]["duration"] == 2.0
    path = tmp_path / "s.json"
    path.write_text(s.to_json())
    assert quadflat.Scenario.load(path) == s
    assert quadflat.Scenario.from_json(s.to_json()) == s
    r = quadflat.run(s, set={"sim.duration": 1.0})
    assert r.columns["t"][-1] == 1.0
    assert len(r) == len(r.columns["t"])


@pytest.mark.parametrize(
    "change, says",
    [
        ({"controller.nope": 1}, "nope"),
        ({"controller.kp[0]": "fast"}, "controller.kp"),
        ({"vehicle.mass": float("nan")}, "vehicle.mass"),
        ({"vehicle.mass": float("inf")}, "vehicle.mass"),
        ({"vehicle.mass": -1.0}, "vehicle.mass"),
        ({"sim.duration": 0.0}, "sim.duration"),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(change, says):
    with pytest.raises(ValueError, match=None) as e:
        quadflat.run("faessler-circle", set=change)
    assert says in str(e.value), str(e.value)
    with pytest.raises(ValueError):
        quadflat.Scenario.preset("faessler-circle").with_set(change).validate()


def test_bad_files_and_names_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="no-such"):
        quadflat.Scenario.preset("no-such-preset")
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "model": "rigid_drag"')
    with pytest.raises(ValueError):
        quadflat.Scenario.load(bad)
    with pytest.raises(ValueError, match="dt"):
        quadflat.reference("faessler-circle", dt=-1.0)
    with pytest.raises(TypeError):
        quadflat.run(42)


def test_a_sweep_equals_single_runs_on_any_number_of_threads():
    grid = {"controller.kp[0]": [4, 8, 12], "sim.seed": [1, 2]}
    base = quadflat.Scenario.preset("nguyen-waypoints-wind").set("sim.duration", 2.0)
    one = quadflat.sweep(base, grid, jobs=1)
    two = quadflat.sweep(base, grid, jobs=2)
    assert one == two
    assert [r["set"] for r in one[:3]] == [
        {"controller.kp[0]": 4, "sim.seed": 1},
        {"controller.kp[0]": 4, "sim.seed": 2},
        {"controller.kp[0]": 8, "sim.seed": 1},
    ]
    for row in one:
        single = quadflat.run(base, set=row["set"])
        assert row["summary"] == without_wall(single.summary)
    listed = quadflat.sweep(base, variants=[{"controller.kp[0]": 12, "sim.seed": 2}])
    assert listed[0]["summary"] == one[-1]["summary"]
    with pytest.raises(ValueError, match="variant 1"):
        quadflat.sweep(base, {"vehicle.mass": [1.0, -1.0]})


def test_to_pandas_has_the_columns():
    pd = pytest.importorskip("pandas")
    r = quadflat.run("leg-stance-2d")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == list(r.columns)
    assert math.isclose(df["t"].iloc[-1], r.columns["t"][-1])
