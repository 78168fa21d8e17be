"""Scenario files: the shipped runs load, the serializer round-trips, bad input is refused
with a one-line message naming the key."""

import copy
import tomllib
from pathlib import Path

import pytest

from phasetumour.diffuse.settings import PhaseFieldConfig
from phasetumour.scenario import (
    OutputConfig,
    Scenario,
    ScenarioError,
    dumps,
    list_scenarios,
    load_scenario,
    loads_scenario,
    simulation_text,
)

RUNS = Path(__file__).resolve().parent.parent / "runs"
RUN_FILES = sorted(RUNS.glob("*.toml"))

BASE = {
    "name": "test-case",
    "description": "a small valid scenario",
    "model": {"Q": 1.5, "alpha": 1, "beta": 0.1},
    "initial": {"shape": "circle", "radius": 1.5},
    "phase_field": {
        "epsilon": 0.075,
        "dt": 0.001,
        "box": 3.0,
        "h_fine": 0.024,
        "h_interior": 0.05,
        "h_coarse": 0.4,
    },
    "output": {"t_end": 0.5, "snapshot_every": 0.1},
}


def doc_with(**sections):
    """BASE with some tables updated; a value of None deletes that key."""
    doc = copy.deepcopy(BASE)
    for section, changes in sections.items():
        if section == "top":
            target = doc
        else:
            target = doc.setdefault(section, {})
        for key, value in changes.items():
            if value is None:
                target.pop(key, None)
            else:
                target[key] = value
    return doc


def refused(doc_or_text, *, overrides=(), t_end=None):
    text = doc_or_text if isinstance(doc_or_text, str) else dumps(doc_or_text)
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, overrides, t_end)
    message = str(info.value)
    assert "\n" not in message and message.strip() == message
    return message


# ----------------------------------------------------------------- shipped scenarios


def test_there_are_enough_run_files():
    assert len(RUN_FILES) >= 11


@pytest.mark.parametrize("path", RUN_FILES, ids=lambda p: p.name)
def test_run_file_loads(path):
    s = load_scenario(path)
    assert s.name == path.stem  # the file name is the scenario name
    assert s.solver in ("phase-field", "parametric")
    assert s.path == str(path)
    assert path.read_text().startswith("#")  # each file explains itself
    assert set(s.model) == {"Q", "alpha", "beta", "gamma"}
    if s.phase_field is not None:
        bound = s.phase_field.epsilon**2 / (s.model["beta"] + s.model["gamma"])
        # "auto": the stepper keeps below half the bound (tests/test_timestep.py)
        assert s.phase_field.dt == "auto" or s.phase_field.dt < bound
    # the stored text reloads to the same scenario
    again = loads_scenario(s.text, path=s.path)
    assert again == s


def test_defaults_and_types():
    s = loads_scenario(dumps(BASE))
    assert isinstance(s, Scenario)
    assert s.solver == "phase-field"
    assert s.model == {"Q": 1.5, "alpha": 1.0, "beta": 0.1, "gamma": 0.0}
    assert type(s.model["alpha"]) is float
    assert s.initial == {"shape": "circle", "radius": 1.5, "center": [0.0, 0.0]}
    assert s.phase_field == PhaseFieldConfig(
        epsilon=0.075, dt=0.001, box=3.0, h_fine=0.024, h_interior=0.05, h_coarse=0.4,
        buffer=4 * 0.024, pressure_tol=1e-8, ac_tol=1e-5,
    )
    assert s.output == OutputConfig(t_end=0.5, snapshot_every=0.1)
    assert s.path is None


def test_shapes_are_normalised():
    polar = doc_with(initial={"shape": "polar", "radius": 1, "center": [0, 1],
                              "modes": [[2, 0.1, 0], [3, 0, 0.05]]})
    s = loads_scenario(dumps(polar))
    assert s.initial["modes"] == [[2, 0.1, 0.0], [3, 0.0, 0.05]]
    assert type(s.initial["modes"][0][0]) is int and type(s.initial["modes"][0][2]) is float
    assert s.initial["center"] == [0.0, 1.0]
    pe = doc_with(initial={"shape": "perturbed-ellipse", "radius": None, "semi_axes": [1, 0.5],
                           "amplitude": 0.1, "mode": 4})
    s = loads_scenario(dumps(pe))
    assert s.initial == {"shape": "perturbed-ellipse", "semi_axes": [1.0, 0.5],
                         "center": [0.0, 0.0], "amplitude": 0.1, "mode": 4}
    circles = doc_with(initial={"shape": "circles", "radius": None,
                                "centers": [[-1, 0], [1, 0]], "radii": [0.5, 0.5]})
    assert loads_scenario(dumps(circles)).initial["centers"] == [[-1.0, 0.0], [1.0, 0.0]]


def test_overrides_and_t_end():
    s = loads_scenario(
        dumps(BASE),
        overrides=["model.alpha=0.5", "name = other", "initial.center=[0.1, 0]",
                   "phase_field.buffer=0.2", 'description="quoted"'],
        t_end=2,
    )
    assert s.model["alpha"] == 0.5 and s.name == "other" and s.description == "quoted"
    assert s.initial["center"] == [0.1, 0.0]
    assert s.phase_field.buffer == 0.2
    assert s.output.t_end == 2.0
    doc = tomllib.loads(s.text)  # the text records the overridden document
    assert doc["model"]["alpha"] == 0.5 and doc["output"]["t_end"] == 2
    assert doc["phase_field"]["buffer"] == 0.2


def test_list_scenarios(tmp_path):
    (tmp_path / "b.toml").write_text(dumps(BASE))
    (tmp_path / "a.toml").write_text(dumps(doc_with(model={"alpha": -1})))
    (tmp_path / "notes.txt").write_text("not a scenario")
    rows = list_scenarios(tmp_path)
    assert [Path(p).name for p, _, _ in rows] == ["a.toml", "b.toml"]
    assert rows[0][2] == "INVALID: model.alpha: must be > 0, got -1.0"
    assert rows[1][1:] == ("test-case", "a small valid scenario")


# ----------------------------------------------------------------------- serializer


def test_dumps_round_trip():
    doc = {
        "name": 'quo"te\\back\nnew\ttab\x00\x7f é ✓',
        "flag": True,
        "count": -3,
        "big": 10**18,
        "floats": [0.1, -0.0, 1e-300, 1.5e300, 3.0, 1e16, float("inf")],
        "nested": [[1, 0.5, -2.0], [], ["a", True]],
        "weird key.x": "v",
        "model": {"Q": 1.5, "alpha": 1, "empty": [], "s": ""},
        "empty table": {},
    }
    text = dumps(doc)
    assert tomllib.loads(text) == doc
    # top-level values come before the first table
    assert text.index("[model]") > text.index("count =")
    with pytest.raises(TypeError):
        dumps({"t": {"sub": {"x": 1}}})


@pytest.mark.parametrize("path", RUN_FILES[:3], ids=lambda p: p.name)
def test_dumps_round_trips_run_files(path):
    doc = tomllib.loads(path.read_text())
    assert tomllib.loads(dumps(doc)) == doc


# ----------------------------------------------------------------------- bad inputs


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match="nope.toml") as info:
        load_scenario(missing)
    assert "\n" not in str(info.value)


def test_bad_toml_syntax(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[model\nQ = 1\n')
    with pytest.raises(ScenarioError, match="bad.toml: invalid TOML") as info:
        load_scenario(bad)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "doc, expected",
    [
        (doc_with(phase_field={"foo": 1}), "phase_field.foo: unknown key"),
        (doc_with(top={"colour": "red"}), "colour: unknown key"),
        (doc_with(initial={"semi_axes": [1, 1]}),
         "initial.semi_axes: unknown key for shape = 'circle'"),
        (doc_with(extra={"x": 1}), "extra: unknown table"),
        (doc_with(initial={"radius": None}),
         "initial.radius: missing (shape = 'circle' needs it)"),
        (doc_with(top={"name": None}), "name: missing"),
        (doc_with(output={"t_end": None}), "output.t_end: missing"),
        (doc_with(initial={"shape": None}), "initial.shape: missing"),
        ({k: v for k, v in BASE.items() if k != "output"}, "output: missing table"),
    ],
)
def test_unknown_and_missing(doc, expected):
    assert refused(doc) == expected


@pytest.mark.parametrize(
    "doc, key",
    [
        (doc_with(model={"alpha": "one"}), "model.alpha: must be a number"),
        (doc_with(model={"alpha": True}), "model.alpha: must be a number, got boolean true"),
        (doc_with(top={"name": 3}), "name: must be a string"),
        (doc_with(initial={"center": [0, "y"]}), "initial.center[1]: must be a number"),
        (doc_with(initial={"center": [0, 0, 0]}), "initial.center: must be an array"),
        (doc_with(initial={"shape": "polar", "radius": 1, "modes": [[2.0, 0.1, 0]]}),
         "initial.modes[0][0]: must be an integer"),
        (doc_with(top={"model": 3}), "model: must be a table"),
    ],
)
def test_wrong_type(doc, key):
    assert refused(doc).startswith(key)


@pytest.mark.parametrize(
    "doc, expected",
    [
        (doc_with(model={"alpha": -1}), "model.alpha: must be > 0, got -1.0"),
        (doc_with(model={"beta": -0.5}), "model.beta: must be >= 0, got -0.5"),
        (doc_with(phase_field={"pressure_tol": 1}), "phase_field.pressure_tol: must be in (0, 1)"),
        (doc_with(initial={"radius": 0}), "initial.radius: must be > 0"),
        (doc_with(top={"name": "a b"}), "name: must match [A-Za-z0-9._-]+"),
        (doc_with(top={"solver": "spectral"}), "solver: must be one of"),
        (doc_with(top={"description": "two\nlines"}), "description: must be a single line"),
        (doc_with(initial={"shape": "square"}), "initial.shape: must be one of"),
        (doc_with(initial={"shape": "polar", "modes": [[0, 0.1, 0]]}),
         "initial.modes[0][0]: must be a positive integer"),
        (doc_with(initial={"shape": "circles", "radius": None, "centers": [[0, 0]],
                           "radii": [0.5, 0.5]}), "initial.radii: must have as many entries"),
        (doc_with(model={"beta": 0}), "model.beta: beta + gamma must be > 0"),
        (doc_with(top={"figure_times": [0, 2, 1]}), "figure_times: must be increasing"),
        (doc_with(top={"figure_times": [-1, 2]}), "figure_times[0]: must be >= 0"),
        (doc_with(top={"figure_times": 3}), "figure_times: must be an array of times"),
    ],
)
def test_out_of_range(doc, expected):
    assert refused(doc).startswith(expected)


def test_curvature_message_says_why():
    assert "no curvature term" in refused(doc_with(model={"beta": 0.0, "gamma": 0.0}))


@pytest.mark.parametrize(
    "changes, key",
    [
        ({"h_fine": 0.06}, "phase_field.h_fine: must be <= h_interior"),
        ({"h_coarse": 0.04}, "phase_field.h_interior: must be <= h_coarse"),
        ({"epsilon": 0.02}, "phase_field.h_fine: must be < epsilon"),
    ],
)
def test_h_ordering(changes, key):
    assert refused(doc_with(phase_field=changes)).startswith(key)


def test_dt_bound_sentence():
    doc = doc_with(model={"beta": 1.0}, phase_field={"dt": 0.01})
    assert refused(doc) == (
        "phase_field.dt: 0.01 >= epsilon^2/(beta+gamma) = 0.0056; "
        "the Allen-Cahn problem is strictly monotone only when dt < epsilon^2/b"
    )
    # gamma counts too, and the bound itself is refused (strict inequality)
    doc = doc_with(model={"beta": 0.0, "gamma": 0.1}, phase_field={"dt": 0.06})
    assert refused(doc).startswith("phase_field.dt: 0.06 >= epsilon^2/(beta+gamma) = 0.056;")
    doc = doc_with(model={"beta": 0.5, "gamma": 0.5}, phase_field={"epsilon": 0.5, "dt": 0.25})
    assert refused(doc).startswith("phase_field.dt: 0.25 >= epsilon^2/(beta+gamma) = 0.25;")


@pytest.mark.parametrize(
    "initial, key",
    [
        ({"radius": 2.9}, "initial.radius"),
        ({"radius": 1.0, "center": [2.0, 0.0]}, "initial.radius"),
        ({"shape": "ellipse", "radius": None, "semi_axes": [0.5, 2.9]}, "initial.semi_axes"),
        ({"shape": "circles", "radius": None, "centers": [[0, 0], [0, -2.5]],
          "radii": [1, 0.5]}, "initial.radii"),
        ({"shape": "polar", "radius": 2.5, "modes": [[3, 0.2, -0.2]]}, "initial.radius"),
        ({"shape": "perturbed-ellipse", "radius": None, "semi_axes": [2.5, 1],
          "amplitude": -0.5, "mode": 3}, "initial.amplitude"),
    ],
)
def test_shape_outside_box(initial, key):
    message = refused(doc_with(initial=initial))
    assert message.startswith(key + ": ") and "phase_field.box" in message


def test_shape_fits_with_exact_bounding_box():
    # radius 2.8 + pi*0.075/2 = 2.918 <= 3: an exact bounding box lets it through
    loads_scenario(dumps(doc_with(initial={"radius": 2.8})))


@pytest.mark.parametrize(
    "override, key",
    [
        ("model.alpha", "model.alpha"),
        ("model.alpha.x=1", "model.alpha.x"),
        ("=1", "'=1'"),
        ("model..alpha=1", "model..alpha"),
        ("name.x=1", "name.x"),
    ],
)
def test_bad_override(override, key):
    message = refused(dumps(BASE), overrides=[override])
    assert message.startswith("override") and key in message


def test_override_cannot_add_unknown_keys():
    assert refused(dumps(BASE), overrides=["phase_field.foo=1"]) == "phase_field.foo: unknown key"
    assert refused(dumps(BASE), overrides=["model.alpha=abc"]).startswith(
        "model.alpha: must be a number, got string 'abc'"
    )


def test_simulation_text_ignores_only_how_the_paper_shows_a_run():
    shown = dumps(doc_with(top={"figure": "f:radial", "figure_times": [0, 0.5],
                                "description": "other words"}))
    assert simulation_text(shown) == simulation_text(dumps(BASE))
    assert loads_scenario(shown).figure_times == (0.0, 0.5)
    assert loads_scenario(dumps(BASE)).figure_times == ()
    assert simulation_text(dumps(doc_with(phase_field={"dt": 0.0005}))) != simulation_text(
        dumps(BASE))
    # a parametric run does not read [phase_field]
    parametric = {"solver": "parametric", "parametric": {"dt": 1e-3, "vertices": 64,
                                                          "h_bulk": 0.05}}
    assert simulation_text(dumps(doc_with(top=parametric, phase_field={"box": 6.0}))) == (
        simulation_text(dumps(doc_with(top=parametric))))
    assert simulation_text(dumps(doc_with(top=parametric))) != simulation_text(dumps(
        doc_with(top={**parametric, "parametric": {"dt": 1e-3, "vertices": 80,
                                                   "h_bulk": 0.05}})))
