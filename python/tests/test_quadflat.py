"""The Python package against the command line: every preset's run columns equal the CSV
of `quadflat run --out` value for value and the summaries are equal; references equal
`quadflat reference --out`; bad input raises ValueError naming the field; sweeps equal
single runs and do not depend on the thread count."""

import csv
import json
import math
import os
import subprocess
import time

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


@pytest.mark.parametrize("name", ["faessler-circle", "faessler-lemniscate-ramp", "nguyen-waypoints"])
def test_the_vectorised_flatness_map_equals_the_reference_csv(name, tmp_path):
    out = tmp_path / "ref.csv"
    p = cli("reference", name, "--dt", "0.01", "--out", str(out))
    assert p.returncode == 0, p.stderr
    cols, header = read_csv(out)
    v = lambda a: np.stack([cols[a + "x"], cols[a + "y"], cols[a + "z"]], axis=1)
    m = quadflat.flat_map(
        name, v("p"), v("v"), v("a"), v("j"), v("s"),
        yaw=cols["yaw"], yaw_rate=cols["yaw_rate"], yaw_acc=cols["yaw_acc"], t=cols["t"],
    )
    assert list(m.columns) == header
    for k in header:
        if name.startswith("faessler"):
            # The rigid map's inputs are the CSV's own columns: the same bits out.
            assert np.array_equal(m.columns[k].view(np.uint64), cols[k].view(np.uint64)), k
        else:
            # The Euler map goes through z4 = tan(psi/2) and its jets; the CSV's yaw
            # columns are the map's outputs, so fed back they differ by rounding.
            assert np.allclose(m.columns[k], cols[k], rtol=1e-12, atol=1e-15), k


def test_the_flatness_map_refuses_bad_shapes_and_the_leg():
    with pytest.raises(ValueError, match="shape"):
        quadflat.flat_map("faessler-circle", np.zeros((4, 2)))
    with pytest.raises(ValueError, match="vel"):
        quadflat.flat_map("faessler-circle", np.zeros((4, 3)), vel=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="spring leg"):
        quadflat.flat_map("leg-stance-2d", np.zeros((4, 3)))
    hover = quadflat.flat_map("faessler-circle", np.array([[0.0, 0.0, 1.0]]))
    assert hover.columns["qw"][0] == 1.0 and hover.columns["feasible"][0] == 1.0


def test_plan_equals_the_cli_plan_and_evaluates_through_the_waypoints(tmp_path):
    out = tmp_path / "plan.json"
    p = cli("plan", "nguyen-waypoints", "--out", str(out))
    assert p.returncode == 0, p.stderr
    want = json.loads(out.read_text())
    got = quadflat.plan("nguyen-waypoints")
    drop = lambda d: {k: v for k, v in d.items() if k != "solve_time_s"}
    assert drop(got.info) == drop(want)
    ts = np.array([w["t"] for w in want["waypoints"]])
    pts = np.array([w["p"] for w in want["waypoints"]])
    assert np.max(np.abs(got.evaluate(ts) - pts)) < 1e-9
    # Derivative 1 against central differences of position.
    t, h = np.array([2.0, 6.3]), 1e-5
    fd = (got.evaluate(t + h) - got.evaluate(t - h)) / (2 * h)
    assert np.max(np.abs(fd - got.evaluate(t, 1))) < 1e-6
    assert abs(got.yaw(10.0)[0] - np.deg2rad(10.0)) < 1e-9
    with pytest.raises(ValueError, match="derivative"):
        got.evaluate(t, 7)
    with pytest.raises(ValueError, match="waypoints"):
        quadflat.plan("faessler-circle")


def test_a_free_time_plan_reports_the_times_and_binding_the_cli_reports(tmp_path):
    free = '{"kind": "free", "margin": 0.9}'
    out = tmp_path / "plan.json"
    p = cli("plan", "nguyen-waypoints", "--set", f"trajectory.path.times={free}", "--out", str(out))
    assert p.returncode == 0, p.stderr
    want = json.loads(out.read_text())
    s = quadflat.Scenario.preset("nguyen-waypoints").set("trajectory.path.times", json.loads(free))
    got = quadflat.plan(s)
    drop = lambda d: {k: v for k, v in d.items() if k != "solve_time_s"}
    assert drop(got.info) == drop(want)
    timing = got.info["timing"]
    assert timing["duration"] < timing["given_duration"] == 10.0
    assert 0.0 < timing["binding"]["usage"] <= 1.0
    # The closed-loop check flew it: within its tolerance, lengthened no less than 1.
    flown = timing["flown"]
    assert flown["max_error_m"] <= flown["tolerance_m"] and flown["lengthened_by"] >= 1.0
    assert timing["duration"] <= 0.85 * timing["given_duration"]
    # The waypoints carry the times found, and the curve passes them there.
    ts = np.array([w["t"] for w in got.info["waypoints"]])
    assert np.allclose(ts, timing["times"])
    pts = np.array([w["p"] for w in got.info["waypoints"]])
    assert np.max(np.abs(got.evaluate(ts) - pts)) < 1e-9


def test_identify_equals_the_cli(tmp_path):
    args = ["faessler-circle", "--set", "sim.duration=4", "--max-runs", "12"]
    p = cli("identify", *args)
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    s = quadflat.Scenario.preset("faessler-circle").set("sim.duration", 4)
    assert quadflat.identify(s, max_runs=12) == want
    with pytest.raises(ValueError, match="params"):
        quadflat.identify(s, params=["dq"])
    with pytest.raises(ValueError, match="rigid_drag"):
        quadflat.identify("nguyen-waypoints")


def test_the_hoppers_events_are_the_clis():
    r = quadflat.run("leg-hopping-path")
    p = cli("run", "leg-hopping-path")
    assert r.events == json.loads(p.stdout)["events"]
    kinds = [e["event"] for e in r.events]
    assert kinds[:2] == ["touchdown", "liftoff"] and kinds.count("touchdown") == 8
    times = [e["t"] for e in r.events]
    assert times == sorted(times)
    # Each touchdown is where the run's foot is when the phase turns to stance.
    c = r.columns
    first = np.argmax(c["phase"] > 0.5)
    assert abs(c["t"][first] - r.events[0]["t"]) < 0.011
    assert quadflat.run("faessler-circle", set={"sim.duration": 1.0}).events == []


def test_a_panic_comes_back_as_runtime_error_not_panic_exception():
    from quadflat import _quadflat

    with pytest.raises(RuntimeError, match="internal error") as e:
        _quadflat._panic_for_test()
    assert type(e.value) is RuntimeError


def test_ctrl_c_interrupts_a_long_run():
    import signal
    import sys

    code = (
        "import quadflat, sys\n"
        "print('flying', flush=True)\n"
        "try:\n"
        "    quadflat.run('faessler-circle', set={'sim.duration': 36000})\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True); sys.exit(7)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "flying"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        rc = p.wait(timeout=10)
        assert rc == 7 and p.stdout.read().strip() == "interrupted"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_a_sink_that_fails_after_n_rows_ends_the_python_run_there():
    # The arrays `run` fills are the run harness's sink; a failing sink (here one that
    # refuses its 11th row) ends the run at that row with its error, the simulation
    # stopped within one slice (4,096 steps) instead of flying its hour on.
    from quadflat import _quadflat

    sc = json.loads(_quadflat.preset_json("faessler-circle"))
    sc["sim"]["duration"] = 3600.0
    message, rows, steps = _quadflat._fly_failing_after_for_test(json.dumps(sc), 10)
    assert "sink full at row 11" in message
    assert rows == 11
    every = round(sc["sim"]["log_hz"] and 1.0 / (sc["sim"]["physics_dt"] * sc["sim"]["log_hz"]))
    assert steps <= 11 * every + 4096, steps
    # Without a failure the same path flies to the end.
    sc["sim"]["duration"] = 1.0
    message, rows, steps = _quadflat._fly_failing_after_for_test(json.dumps(sc), 10**9)
    assert message == "" and rows == round(sc["sim"]["log_hz"]) + 1


def test_obstacles_through_set_clearance_columns_and_the_collision_outcome():
    # Obstacles are scenario fields like any other: a whole list, or one of them moved.
    s = quadflat.Scenario.preset("nguyen-forest")
    with pytest.raises(ValueError) as e:
        s.with_set({"obstacles[1].center": [0.4, 0.9]}).validate()
    assert "waypoints[1]" in str(e.value) and "`oak`" in str(e.value), str(e.value)
    r = quadflat.run(s)
    radius = r.summary["vehicle_radius_m"]
    assert r.status == "completed"
    assert "clearance_m" in r.columns
    assert r.columns["clearance_m"].min() >= radius
    assert r.summary["min_clearance_m"] >= radius and r.summary["plan_min_clearance_m"] >= radius
    # Strategy 4.4 (no position feedback) is carried by the wind into a trunk: the run ends
    # there, typed.
    wind = {"controller.strategy": "flat_angle"}
    hit = quadflat.run(s, set=wind)
    assert hit.status == "collided"
    assert "(a cylinder)" in hit.summary["obstacle"] and hit.summary["penetration_m"] > 0
    assert hit.columns["t"][-1] <= hit.summary["collided_at_s"]
    # Without obstacles the columns are as before.
    free = quadflat.run(s, set={"obstacles": []})
    assert "clearance_m" not in free.columns
