"""The scenario format's JSON Schema (`quadflat schema`) checked by an independent
validator (the `jsonschema` package, draft 2020-12): every preset is valid, and what the
engine refuses for its type or range (a string mass, a zero mass, a negative noise level,
an unknown key) the schema refuses too. The Rust side checks every bound in the schema
against the engine (`tests/tests/integration/schema.rs`)."""

import json
import os
import subprocess

import jsonschema
import pytest

CLI = os.environ.get("QUADFLAT_BIN", "quadflat")


def cli(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def validator():
    r = cli("schema")
    assert r.returncode == 0, r.stderr
    schema = json.loads(r.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def preset_names():
    r = cli("presets")
    assert r.returncode == 0, r.stderr
    return [line.split()[0] for line in r.stdout.splitlines() if line.strip()]


def preset(name):
    r = cli("export-preset", name)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_every_preset_is_valid_under_the_schema(validator):
    names = preset_names()
    assert len(names) >= 18
    for name in names:
        errors = [e.message for e in validator.iter_errors(preset(name))]
        assert errors == [], f"{name}: {errors}"


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda s: s["vehicle"].__setitem__("mass", "heavy"), "vehicle.mass"),
        (lambda s: s["vehicle"].__setitem__("mass", 0), "vehicle.mass"),
        (lambda s: s["sim"]["noise"].__setitem__("gyro", -0.1), "sim.noise.gyro"),
        (lambda s: s["sim"].__setitem__("state_delay", 2.0), "sim.state_delay"),
        (lambda s: s.__setitem__("colour", "red"), "colour"),
        (lambda s: s["controller"].__setitem__("strategy", "fastest"), "controller.strategy"),
    ],
)
def test_what_the_engine_refuses_the_schema_refuses(validator, edit, field, tmp_path):
    sc = preset("nguyen-waypoints")
    edit(sc)
    assert not validator.is_valid(sc), f"the schema accepts the edit of {field}"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(sc))
    r = cli("run", str(path), "--out", str(tmp_path / "bad.csv"))
    assert r.returncode == 1, r.stderr
    assert field.split(".")[-1] in r.stderr, r.stderr
    assert not (tmp_path / "bad.csv").exists()


def test_a_scenario_naming_the_schema_is_valid_and_runs(validator, tmp_path):
    sc = preset("faessler-circle")
    sc["$schema"] = "scenario.schema.json"
    sc["sim"]["duration"] = 0.5
    assert validator.is_valid(sc)
    path = tmp_path / "named.json"
    path.write_text(json.dumps(sc))
    r = cli("run", str(path), "--out", str(tmp_path / "named.csv"))
    assert r.returncode == 0, r.stderr
