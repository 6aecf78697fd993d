"""Sweep files (problems.sweep): the runs they list, their identities, and the errors of a bad
file (one line each: the file, the key path, the value, what was expected; exit code 1)."""

import dataclasses

import pytest
import yaml

from hyperjump import cli
from hyperjump.problems.sweep import SweepFileError, load_sweep, parameter_value
from tests.paths import BATON, PLANAR, TASKS

BUNDLED = TASKS / "sweeps" / "baton_radii.yaml"


def _sweep(tmp_path, data, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def _error(tmp_path, data) -> str:
    with pytest.raises(SweepFileError) as caught:
        load_sweep(_sweep(tmp_path, data))
    return str(caught.value)


def test_the_bundled_sweep_is_the_baton_over_two_radii_and_two_seeds():
    sweep = load_sweep(BUNDLED)
    assert [(dict(r.params), r.seed) for r in sweep.runs] == [
        ({"r_o": "0.010", "half_turns": "1"}, 0),
        ({"r_o": "0.010", "half_turns": "1"}, 1),
        ({"r_o": "0.012", "half_turns": "1"}, 0),
        ({"r_o": "0.012", "half_turns": "1"}, 1),
    ]
    assert {r.task for r in sweep.runs} == {"../baton.yaml"}  # as the file gives it
    assert {r.task_path for r in sweep.runs} == {BATON.resolve()}  # relative to the sweep file
    assert {tuple(r.settings.items()) for r in sweep.runs} == {(("time_limit", 60.0),)}
    assert sweep.parameters == ("r_o", "half_turns")
    assert sweep.timeout_s == 120
    assert len({r.digest for r in sweep.runs}) == 4
    assert all(r.name.startswith("baton-") for r in sweep.runs)


def test_grid_zip_seeds_and_settings_multiply_in_order(tmp_path):
    data = {
        "tasks": [str(BATON), str(PLANAR)],
        "seeds": {"count": 2, "start": 5},
        "settings": [{"time_limit": 5}, {"time_limit": 5, "smooth": True}],
    }
    sweep = load_sweep(_sweep(tmp_path, data))
    assert len(sweep.runs) == 2 * 2 * 2
    assert [r.task_path.name for r in sweep.runs[:4]] == ["baton.yaml"] * 4
    assert [r.seed for r in sweep.runs[:4]] == [5, 6, 5, 6]
    assert [dict(r.settings) for r in sweep.runs[:4:2]] == [
        {"time_limit": 5.0},
        {"time_limit": 5.0, "smooth": True},
    ]
    data = {
        "tasks": [str(BATON)],
        "grid": {"r_o": [0.01, "0.012"], "half_turns": 1},
        "zip": {"r_f": ["0.008", "0.009"], "h": [0.1, "12*r_f"]},
    }
    sweep = load_sweep(_sweep(tmp_path, data))
    assert [dict(r.params) for r in sweep.runs] == [
        {"r_o": "0.01", "half_turns": "1", "r_f": "0.008", "h": "0.1"},
        {"r_o": "0.01", "half_turns": "1", "r_f": "0.009", "h": "12*r_f"},
        {"r_o": "0.012", "half_turns": "1", "r_f": "0.008", "h": "0.1"},
        {"r_o": "0.012", "half_turns": "1", "r_f": "0.009", "h": "12*r_f"},
    ]
    assert {r.seed for r in sweep.runs} == {None}  # no seeds: each task's own


def test_a_runs_identity_is_its_task_text_parameters_seed_and_settings(tmp_path):
    task = tmp_path / "task.yaml"
    task.write_text(BATON.read_text())
    data = {"tasks": ["task.yaml"], "grid": {"r_o": ["0.01"]}, "seeds": [0]}
    (run,) = load_sweep(_sweep(tmp_path, data)).runs
    assert load_sweep(_sweep(tmp_path, data)).runs[0].digest == run.digest  # stable
    changed = [
        dataclasses.replace(run, params={"r_o": "0.011"}),
        dataclasses.replace(run, seed=1),
        dataclasses.replace(run, settings={"smooth": True}),
    ]
    task.write_text(BATON.read_text() + "\n# a comment changes the text\n")
    changed.append(load_sweep(_sweep(tmp_path, data)).runs[0])
    assert len({run.digest, *(r.digest for r in changed)}) == 5
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    (moved / "task.yaml").write_text(BATON.read_text())
    data["tasks"] = ["elsewhere/task.yaml"]
    assert load_sweep(_sweep(tmp_path, data)).runs[0].digest == run.digest  # text, not path


def test_values_are_set_strings():
    assert parameter_value(0.012) == "0.012"
    assert parameter_value(1) == "1"
    assert parameter_value(" 2*r_f ") == "2*r_f"
    for bad in (True, float("nan"), float("inf"), "", "0.01+", [1]):
        with pytest.raises(ValueError, match="expected"):
            parameter_value(bad)


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"tasks": [str(BATON)], "grids": {}}, "grids = {}: unknown key; expected one of:"),
        ({"grid": {}}, "tasks: missing; expected task files, relative to the sweep file"),
        ({"tasks": []}, "tasks = []: expected at least 1 items"),
        ({"tasks": ["absent.yaml"]}, "tasks[0] = 'absent.yaml': expected a task file; there is"),
        (
            {"tasks": [str(BATON)], "grid": {"r_o": ["0.01", True]}},
            "grid.r_o[1] = True: expected a number or an expression string",
        ),
        (
            {"tasks": [str(BATON)], "grid": {"r_o": "0.01+"}},
            "grid.r_o = '0.01+': expected a number or an expression string: invalid expression",
        ),
        (
            {"tasks": [str(BATON)], "grid": {"r_x": [0.01]}},
            "grid.r_x: unknown parameter of",
        ),
        (
            {"tasks": [str(BATON)], "zip": {"r_o": [0.01, 0.02], "r_f": [0.008]}},
            "zip: expected lists of one length, got r_o 2, r_f 1",
        ),
        (
            {"tasks": [str(BATON)], "grid": {"r_o": [0.01]}, "zip": {"r_o": [0.02]}},
            "zip.r_o: expected a parameter in grid or zip, not both",
        ),
        (
            {"tasks": [str(BATON)], "grid": {"r_o": ["0.01", "0.012", "0.01"]}},
            "grid.r_o[2] = '0.01': expected each value once (grid.r_o[0] has it)",
        ),
        ({"tasks": [str(BATON)], "seeds": [0, 1, 0]}, "seeds[2] = 0: expected each seed once"),
        ({"tasks": [str(BATON)], "seeds": [-1]}, "seeds[0] = -1: expected a value >= 0"),
        ({"tasks": [str(BATON)], "seeds": ["1"]}, "seeds[0] = '1': expected an integer"),
        (
            {"tasks": [str(BATON)], "seeds": {"count": 0}},
            "seeds = {'count': …}: expected count to be an integer >= 1",
        ),
        (
            {"tasks": [str(BATON)], "settings": [{"time_limit": -1}]},
            "settings[0].time_limit = -1: expected a value > 0",
        ),
        (
            {"tasks": [str(BATON)], "settings": [{"smooth": "yes"}]},
            "settings[0].smooth = 'yes': expected a valid boolean",
        ),
        (
            {"tasks": [str(BATON)], "settings": [{"solver": "rrt"}]},
            "settings[0].solver = 'rrt': unknown key; expected one of: planner, time_limit, smooth",
        ),
        ({"tasks": [str(BATON)], "timeout": 0}, "timeout = 0: expected a value > 0"),
        ({"tasks": [str(BATON), str(BATON)]}, "tasks[1] = "),
        ("tasks: [a\n", "not valid YAML"),
        ("tasks: []\ntasks: []\n", "duplicate key 'tasks'"),
        ("- a list\n", "expected a mapping of keys at the top level"),
    ],
)
def test_a_bad_sweep_file_names_its_key(tmp_path, data, expected):
    message = _error(tmp_path, data)
    assert expected in message
    assert all(line.startswith(str(tmp_path / "sweep.yaml")) for line in message.splitlines())


def test_a_task_that_is_not_yaml_is_named(tmp_path):
    (tmp_path / "broken.yaml").write_text("object: [\n")
    message = _error(tmp_path, {"tasks": ["broken.yaml"]})
    assert "tasks[0] = 'broken.yaml': expected a readable task file:" in message
    assert "not valid YAML" in message


def test_a_bad_sweep_file_exits_1_naming_its_key(tmp_path, capsys):
    path = _sweep(tmp_path, {"tasks": [str(BATON)], "grid": {"r_o": [0.01, None]}})
    out = tmp_path / "results"
    assert cli.main(["batch", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"hyperjump: {path}: grid.r_o[1] = None: expected a number or an expression" in err
    assert "Traceback" not in err
    assert not out.exists()  # nothing was written


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["batch"], "give SWEEP.yaml --out RESULTS_DIR, or --summary RESULTS_DIR"),
        (["batch", str(BUNDLED)], "--out RESULTS_DIR is required"),
        (["batch", str(BUNDLED), "--out", "x", "--ray", "--ray-address", "a"], "not both"),
        (["batch", str(BUNDLED), "--out", "x", "--by", "r_x"], "--by r_x: not a key of the"),
        (["batch", str(BUNDLED), "--out", "x", "--jobs", "0"], "expected at least 1"),
        (["batch", "--summary", "nowhere"], "nowhere: no results table"),
        (["batch", "SETTINGS", "--out", "x"], "settings[1].planner = 'rrt': expected one of"),
        (["batch", "--summary", "nowhere", "--ray"], "--ray is for running a sweep"),
    ],
)
def test_bad_batch_arguments_are_bad_input(argv, expected, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    settings = [{"planner": "gaiting"}, {"planner": "rrt"}]
    _sweep(tmp_path, {"tasks": [str(BATON)], "settings": settings}, "SETTINGS")
    assert cli.main(argv) == 1
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
