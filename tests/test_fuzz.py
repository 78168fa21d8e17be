"""Bad input, fuzzed (issue 15): scenario files and command lines made by hypothesis.

The shipped scenarios are mutated (a value replaced by a random TOML value of any type,
a key deleted, an unknown key added, the text truncated or sprinkled with bytes that
are not UTF-8) and command lines are made of random overrides, ``--t-end`` values and
tokens. Each goes through :func:`phasetumour.commands.cli.main` in the test process.
Whatever it is, the command exits with status 2 and one line on stderr naming the key
(or the file, or the argument), with no traceback and no file written; an existing run
file is left as it was; or the input is accepted.

Mostly nothing is simulated: the function that would start the work (``prepare`` or
``resume`` of a run, and that of ``bench``, ``converge``, ``paper`` and ``sweep``, which
also connects to no Dask scheduler) is replaced by one that raises
:class:`Accepted`. ``test_accepted_scenarios_prepare_and_run`` mutates coarse versions
of the scenarios, builds the stepper of those that are cheap to build and runs those of
at most two steps: a run that started ends (0) or is stopped by its solver (1), and
``show`` reads its file.

The examples are the same at every run (``derandomize``); ``HYPOTHESIS_PROFILE=explore``
draws new ones, twenty times as many. What they found is in ``test_fuzz_found.py``.
"""

import contextlib
import datetime
import io
import json
import math
import os
import re
import tempfile
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import phasetumour.simulation
from phasetumour.commands.cli import main
from phasetumour.core.solvers import Solver, solvers
from phasetumour.scenario import loads_scenario
from phasetumour.scenario.schema import _TABLES, _TOP, SHAPE_TABLE

RUNS = Path(__file__).resolve().parent.parent / "runs"
SHIPPED = {path.name: path.read_text(encoding="utf-8") for path in sorted(RUNS.glob("*.toml"))}
DOCS = {name: tomllib.loads(text) for name, text in SHIPPED.items()}
PRECIOUS = b"\x89HDF\r\n\x1a\n" + bytes(range(256)) + b"a week of computing"
PREFIX = "phasetumour: error: "

settings.register_profile("ci", derandomize=True, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)


def examples(n):
    """``n`` examples in CI (about 2 s of each property), 20 times as many new ones
    when exploring (a minute or two of each)."""
    return settings(max_examples=n * (20 if PROFILE == "explore" else 1))


# ------------------------------------------------------------------ TOML of any value

def toml_string(s):
    # JSON's escapes are TOML's; TOML also forbids a raw DEL
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_string(k)


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)  # repr: inf, -inf, 1e+308, -0.0
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, (datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(map(toml_value, v)) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_doc(doc):
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict)]
    for name, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"[{toml_key(name)}]")
            lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


WORDS = ["auto", "circle", "ellipse", "polar", "circles", "perturbed-ellipse", "paper",
         "consistent", "phase-field", "parametric", "", "radial-a1-b0.1", "é\u2028x"]
FLOATS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1.7976931348623157e308, 5e-324,
          1e-300, -0.0, 0.0, 1e-9, 0.5, 1.0, 3.0, 100.0]
INTS = [10**400, -10**400, 2**63, 2**63 - 1, -2**63, 2**64, 2**31, 0, -1, 1, 3, 8, 1024, 1025]
scalars = st.one_of(
    st.text(max_size=12), st.sampled_from(WORDS), st.integers(), st.sampled_from(INTS),
    st.floats(), st.sampled_from(FLOATS), st.booleans(),
    st.datetimes(), st.dates(), st.times(),
)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=6)
FACTORS = [10.0, 1e3, 1e100, 1e300, 0.1, 1e-3, 1e-100, 1e-300, -1.0, 0.0, 0.999, 1.001]


def scaled(old):
    """``old`` (a number or nested list of numbers) times a factor: passes the type
    checks, so the ranges and the rules between keys are what is tested."""
    def times(v, f):
        if isinstance(v, list):
            return [times(x, f) for x in v]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return v
        return v * round(f) if isinstance(v, int) and abs(f) >= 1 else v * f
    return st.sampled_from(FACTORS).map(lambda f: times(old, f))


def like(old):
    """A value of the kind of ``old``: it passes the type checks, so that the ranges, the
    rules between keys and the solvers meet it."""
    if isinstance(old, str):
        return st.text(max_size=12) | st.sampled_from(WORDS)
    if isinstance(old, bool):
        return st.booleans()
    if isinstance(old, float):
        return scaled(old) | st.sampled_from(FLOATS) | st.floats()
    if isinstance(old, int):
        return scaled(old) | st.sampled_from(INTS) | st.integers()
    if isinstance(old, list) and old:
        return scaled(old) | st.lists(like(old[0]), max_size=len(old) + 1)
    return values


def key_paths(doc):
    """(table or None, key) of every key and table of a document."""
    paths = [(None, k) for k in doc]
    paths += [(t, k) for t, table in doc.items() if isinstance(table, dict) for k in table]
    return paths


def _known_names():
    names = set(_TOP) | set(_TABLES) | {"shape"}
    for shape in SHAPE_TABLE.values():
        names |= set(shape.fields)
    for solver in solvers().values():
        names |= {solver.table} | set(solver.settings)
    for table in _TABLES.values():
        if isinstance(table, dict):
            names |= set(table)
    return names


KNOWN = _known_names()


@st.composite
def mutated_scenarios(draw):
    """``(file name, bytes, needles)``: a shipped scenario with one mutation, and the
    words of which the refusal must name one (None: the key it names is unknowable, so
    it must start with the file or a key of the schema)."""
    name = draw(st.sampled_from(sorted(SHIPPED)))
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DOCS[name].items()}
    kind = draw(st.sampled_from(["replace", "replace", "like", "like", "like", "delete",
                                 "add", "truncate", "bytes"]))
    if kind in ("replace", "like", "delete"):
        table, key = draw(st.sampled_from(key_paths(doc)))
        where = doc if table is None else doc[table]
        if kind == "delete":
            del where[key]
        else:
            where[key] = draw(values if kind == "replace" else like(where[key]))
        return name, toml_doc(doc).encode(), {key}
    if kind == "add":
        tables = [None, *(t for t, v in doc.items() if isinstance(v, dict))]
        table = draw(st.sampled_from(tables) | st.text(min_size=1, max_size=6))
        key = draw(st.sampled_from(sorted(KNOWN)) | st.text(max_size=8))
        where = doc if table is None else doc.setdefault(table, {})
        if not isinstance(where, dict):
            where = doc
            table = None
        where[key] = draw(values)
        return name, toml_doc(doc).encode(), {key} | ({table} if table else set())
    data = SHIPPED[name].encode()
    if kind == "truncate":
        return name, data[:draw(st.integers(0, len(data) - 1))], None
    cut = draw(st.integers(0, len(data)))
    return name, data[:cut] + draw(st.binary(min_size=1, max_size=6)) + data[cut:], None


# ------------------------------------------------------------------- the CLI, in process

class Accepted(Exception):
    """Raised where a command would start its work: the input passed every check."""


def _accept(*args, **kwargs):
    raise Accepted(*args)


@contextlib.contextmanager
def nothing_runs():
    """Replace the start of every command's work by :class:`Accepted`."""
    import phasetumour.commands.converge as converge
    import phasetumour.commands.paper as paper
    import phasetumour.commands.sweep as sweep

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(phasetumour.simulation, "prepare", _accept)
        mp.setattr(phasetumour.simulation, "resume", _accept)
        mp.setattr(converge, "prepare", _accept)
        mp.setattr(paper, "main", _accept)
        mp.setattr(sweep, "connect", _accept)  # a Dask scheduler at a random address
        mp.setattr(sweep, "_sweep", _accept)
        mp.setattr(Solver, "run_bench", _accept)
        yield


def call(argv):
    """``(status, stdout, stderr)`` of ``main(argv)``; status ``"accepted"`` when
    :class:`Accepted` was raised, with the exception as ``call.accepted``."""
    out, err = io.StringIO(), io.StringIO()
    call.accepted = None
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main([str(a) for a in argv])
        except Accepted as exc:
            status, call.accepted = "accepted", exc
        except SystemExit as exc:  # --help: argparse exits by itself, with status 0
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def one_line(err):
    """The one line of a refusal on stderr, without its prefix."""
    assert "Traceback" not in err, err
    assert err.endswith("\n") and len(err.splitlines()) == 1, repr(err)
    assert err.startswith(PREFIX), err
    return err[len(PREFIX):-1]


def names_one_of(line, needles):
    # the command line joins a message on whitespace: compare as it does, and a key that
    # is not bare is quoted as in TOML (an escape's hex digits in either case)
    words = {" ".join(w.split()).lower() for n in needles for w in (n, toml_key(n))}
    assert any(w in line.lower() for w in words), (line, needles)


def names_a_key_or_the_file(line, path, data):
    """The line starts with the file, a key of the schema or a key the file has."""
    head = re.sub(r"\[\d+\]", "", line.split(": ", 1)[0])
    if head == str(path) or all(p in KNOWN for p in head.split(".")):
        return
    try:
        doc = tomllib.loads(data.decode())
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        doc = {}
    keys = {toml_key(k) for k in doc}
    keys |= {f"{toml_key(t)}.{toml_key(k)}" for t, v in doc.items() if isinstance(v, dict)
             for k in v}
    assert " ".join(head.split()) in {" ".join(k.split()) for k in keys}, line


@contextlib.contextmanager
def workspace(scenario_name="radial-a1-b0.1.toml"):
    """A temporary working directory with an output directory holding one precious
    run file; on leaving, check that it was not touched and nothing was added."""
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        tmp = Path(tmp)
        out = tmp / "out"
        out.mkdir()
        precious = out / f"{DOCS[scenario_name]['name']}.h5"
        precious.write_bytes(PRECIOUS)
        before = sorted(p.relative_to(tmp) for p in tmp.rglob("*"))
        yield tmp
        assert precious.read_bytes() == PRECIOUS
        after = sorted(p.relative_to(tmp) for p in tmp.rglob("*"))
        assert after == before or set(after) - set(before) <= {Path("scenario.toml")}


def check_stored_text(scenario):
    """What a run file stores of an accepted scenario is UTF-8 (h5py stores no other
    text) and loads again, to the same scenario."""
    scenario.text.encode("utf-8")
    again = loads_scenario(scenario.text)
    for field in ("name", "description", "solver", "model", "initial", "output", "settings",
                  "figure", "paper_solvers", "figure_times"):
        assert getattr(again, field) == getattr(scenario, field), field


# ----------------------------------------------------------------------- the properties

def check_outcome(status, out, err, needles=None, path=None, data=b""):
    """Accepted, or refused as promised; returns the refusal's line (or None)."""
    if status == "accepted":
        assert err == "", err
        return None
    assert status == 2, (status, err)
    assert out == ""
    line = one_line(err)
    if needles is not None:
        names_one_of(line, needles)
    elif path is not None:
        names_a_key_or_the_file(line, path, data)
    return line


@examples(300)
@given(mutated_scenarios())
def test_mutated_scenario_files(case):
    name, data, needles = case
    with workspace(name) as tmp, nothing_runs():
        path = tmp / "scenario.toml"
        path.write_bytes(data)
        status, out, err = call(["run", path, "--out", tmp / "out", "--quiet"])
        check_outcome(status, out, err, needles, path, data)
    if status == "accepted":
        check_stored_text(call.accepted.args[0])


def arg_text(max_size):
    # a command line holds no NUL: its arguments are C strings
    return st.text(st.characters(exclude_characters="\x00"), max_size=max_size)


# every key of the shipped files, with a value it has in one of them
KEYS = {f"{t}.{k}" if t else k: doc[k] if t is None else doc[t][k]
        for doc in DOCS.values() for t, k in key_paths(doc)
        if not (t is None and isinstance(doc[k], dict))}
override_keys = st.sampled_from(sorted(KEYS)) | arg_text(max_size=10) | st.sampled_from(
    ["a.b.c", "", ".x", "model.", "model", "initial.shape", "solver", "name"])
# what a command line's bytes that are not UTF-8 become in Python: lone surrogates
not_utf8 = st.text(st.characters(min_codepoint=0xDC80, max_codepoint=0xDCFF)
                   | st.sampled_from("ab é"), min_size=1, max_size=4)
override_values = (values.map(toml_value) | arg_text(max_size=12) | not_utf8
                   | st.sampled_from(["nan", "inf", "-inf", "1e999", "10" * 200, "1979-05-27",
                                      "[1, 2]", "{a = 1}", "'x'", '"unterminated', "é",
                                      "\udcff", "[[1, 0.1, 0.0]]", "ellipse", "parametric"]))
# most overrides set a key of a shipped file, to a value of any kind; the rest are
# malformed or name keys that do not exist
well_formed = st.sampled_from(sorted(KEYS)).flatmap(lambda key: st.tuples(
    st.just(key), like(KEYS[key]).map(toml_value) | override_values
    | (not_utf8 if isinstance(KEYS[key], str) else st.nothing())).map("=".join))
overrides = st.one_of(well_formed, well_formed, arg_text(max_size=16), st.tuples(
    override_keys, st.sampled_from(["=", "", "==", " = "]), override_values).map("".join))
t_ends = (st.sampled_from(["nan", "inf", "-1", "0", "1e308", "1e-300", "abc", "", "0x10",
                           "1_000", "-0", "5e-324"])
          | st.floats().map(repr) | arg_text(max_size=6))
run_options = st.one_of(
    well_formed.map(lambda o: ["--set", o]),
    well_formed.map(lambda o: ["--set", o]),
    well_formed.map(lambda o: ["--set", o]),
    overrides.map(lambda o: ["--set", o]),
    t_ends.map(lambda t: ["--t-end", t]),
    (st.sampled_from(["phase-field", "parametric", "spectral", ""]) | arg_text(max_size=6))
    .map(lambda s: ["--solver", s]),
    st.sampled_from([["--set"], ["--t-end"], ["--bogus"], ["-x"], ["--quiet"], ["extra"]]),
)


def _needles(options):
    """Words that name the options: each token, each override's key and its last part."""
    needles = {"override", "run: "}
    for option in options:
        needles |= {t.strip() for t in option if t.strip()}
        if option[0] == "--set" and len(option) > 1:
            key = option[1].partition("=")[0].strip()
            # the key, its table (a key of a table the file has not is 'missing') or
            # its name (which a rule between keys names)
            needles |= {key, key.partition(".")[0], key.rpartition(".")[2]} - {""}
        if option[0] == "--t-end":
            needles.add("t_end")
        if option[0] == "--solver":
            needles.add("solver")
    return needles


@examples(250)
@given(st.sampled_from(sorted(SHIPPED)), st.lists(run_options, min_size=1, max_size=3))
def test_random_run_options(name, options):
    argv = ["run", RUNS / name, "--out", "out", "--quiet"] + [t for o in options for t in o]
    with workspace(name), nothing_runs():
        status, out, err = call(argv)
    check_outcome(status, out, err, _needles(options))
    if status == "accepted":
        check_stored_text(call.accepted.args[0])


COMMANDS = ["run", "list", "show", "plot", "compare", "movie", "converge", "bench", "paper",
            "sweep", "atlas", "xdmf"]
TOKENS = ["--out", "--t-end", "--set", "--solver", "--times", "--epsilon", "--h-per-epsilon",
          "--coupling", "--fps", "--format", "--grid", "--json", "--plot", "--only", "--runs",
          "--quick", "--rerun", "--estimate", "--draw-only", "--quiet", "-h", "--help",
          "--resume", "--workers", "--scheduler", "--return-files", "--x", "--y",
          "--radius", "steady", "ellipse-ab", "merging", "results.csv",
          "nothing.h5", "scenario.toml", "notes.txt", "adir", ".", "out", "x.png", "nan",
          "inf", "-1", "0", "1e308", "0.05", "3", "both", "gif", "mp4", "phase-field",
          "parametric", "model.Q=1"]


@examples(200)
@given(st.sampled_from(COMMANDS) | arg_text(max_size=8),
       st.lists(st.sampled_from(TOKENS) | arg_text(max_size=8), max_size=6))
def test_random_command_lines(command, tokens):
    with workspace() as tmp, nothing_runs():
        (tmp / "adir").mkdir()
        (tmp / "notes.txt").write_text("not a run file\n")
        (tmp / "scenario.toml").write_text(SHIPPED["radial-a1-b0.1.toml"])
        status, out, err = call([command, *tokens])
        assert status in ("accepted", 0, 2), (status, err)
        if status == 2:
            assert out == ""
            one_line(err)
        (tmp / "adir").rmdir()
        (tmp / "notes.txt").unlink()


# ------------------------------------------- accepted scenarios, prepared and run for real

COARSE = {"phase_field": {"epsilon": 0.15, "h_fine": 0.05, "h_interior": 0.1, "h_coarse": 0.4},
          "parametric": {"dt": 0.005, "vertices": 48, "h_bulk": 0.1}}


def coarse(doc):
    """A shipped document made cheap: coarse grids, and two steps."""
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in doc.items()}
    for table, changes in COARSE.items():
        if table in doc:
            doc[table].update(changes)
    pf = doc.get("phase_field")
    if pf is not None and pf["dt"] != "auto":
        pf["dt"] = 0.002
    table = doc.get("parametric") if doc["solver"] == "parametric" else pf
    dt = 0.002 if table["dt"] == "auto" else table["dt"]
    doc["output"] = {"t_end": 2 * dt, "snapshot_every": dt}
    return doc


COARSE_DOCS = {name: coarse(doc) for name, doc in DOCS.items()}


def cheap(scenario):
    """Whether building the stepper takes a fraction of a second."""
    pf, p = scenario.phase_field, scenario.parametric
    if scenario.solver == "phase-field":
        return 2 * pf.box / pf.h_fine <= 2**8 and 2 * pf.box / pf.h_interior <= 2**7
    span = max(max(h) for _, h in SHAPE_TABLE[scenario.initial["shape"]].pieces(
        scenario.initial)) * 2
    return p.vertices <= 400 and span / p.h_bulk <= 100


@examples(40)
@given(st.sampled_from(sorted(COARSE_DOCS)), st.data())
def test_accepted_scenarios_prepare_and_run(name, data):
    from phasetumour.core.timeloop import step_count

    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in COARSE_DOCS[name].items()}
    table = data.draw(st.sampled_from([t for t, v in doc.items() if isinstance(v, dict)]))
    key = data.draw(st.sampled_from(sorted(doc[table])))
    doc[table][key] = data.draw(like(doc[table][key]) | values)
    real_prepare = phasetumour.simulation.prepare

    def prepare(scenario):
        if not cheap(scenario):
            raise Accepted(scenario)
        job = real_prepare(scenario)
        stepper, out = job.stepper, scenario.output
        if (getattr(stepper, "adaptive", False) or step_count(out.t_end, stepper.dt) > 2
                or out.t_end / out.snapshot_every > 4):
            raise Accepted(scenario)
        return job

    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        path = Path(tmp) / "scenario.toml"
        path.write_text(toml_doc(doc), encoding="utf-8")
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(phasetumour.simulation, "prepare", prepare)
            status, out, err = call(["run", path, "--out", "out", "--quiet"])
        written = sorted(Path(tmp, "out").glob("*.h5"))
        if status in ("accepted", 2):
            check_outcome(status, out, err, {key, table, str(path)})
            assert written == []
            return
        # the run started: it ended (0) or its solver stopped it (1), and its file reads
        assert status in (0, 1), (status, err)
        assert "Traceback" not in err, err
        if status == 1:
            assert err.splitlines()[-1].startswith("phasetumour: "), err
        assert len(written) == 1
        assert call(["show", written[0]])[0] == 0
