"""The house: imports run one way (docs/design.md 8.3). The commands sit on top; the
wings (diffuse, parametric) and the graphics below them import neither each other nor
the commands; grid, shapes, scenario and the core import no wing, no graphics and no
command (the registry in core.solvers reaches the wings only by name, at run time).
Each wing's registration names modules inside that wing."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _imports(path):
    """Absolute names of the modules a file imports (relative imports resolved)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def _modules(folder):
    return sorted((ROOT / folder).rglob("*.py"))


FORBIDDEN = {
    "parametric": ("phasetumour.diffuse", "phasetumour.grid", "phasetumour.graphics",
                   "phasetumour.commands"),
    "phasetumour/diffuse": ("parametric", "phasetumour.graphics", "phasetumour.commands"),
    "phasetumour/core": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                         "phasetumour.commands", "phasetumour.simulation"),
    "phasetumour/scenario": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                             "phasetumour.commands", "phasetumour.simulation"),
    "phasetumour/grid": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                         "phasetumour.commands", "phasetumour.simulation"),
    "phasetumour/shapes": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                           "phasetumour.commands", "phasetumour.simulation"),
    "phasetumour/graphics": ("parametric", "phasetumour.diffuse", "phasetumour.commands",
                             "phasetumour.simulation"),
    # the shape analysis reads run files: no solver, no picture, no command
    "phasetumour/analysis": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                             "phasetumour.commands", "phasetumour.simulation",
                             "phasetumour.sweep"),
    # sweeps run simulations and analyse them, below the commands
    "phasetumour/sweep": ("parametric", "phasetumour.diffuse", "phasetumour.graphics",
                          "phasetumour.commands"),
}


@pytest.mark.parametrize("folder", FORBIDDEN)
def test_imports_run_one_way(folder):
    assert len(_modules(folder)) >= 2  # a renamed folder is not silently unchecked
    bad = [(path.relative_to(ROOT).as_posix(), name)
           for path in _modules(folder) for name in _imports(path)
           if any(name == f or name.startswith(f + ".") for f in FORBIDDEN[folder])]
    assert bad == []


def test_each_wing_registers_callables_of_its_own():
    from phasetumour.core.solvers import WINGS, solvers

    for solver in solvers().values():
        wing = next(w for w in WINGS if solver.stepper.startswith(w + "."))
        for name in (solver.stepper, solver.bench, solver.quick, solver.warnings):
            if name is not None:
                assert name.startswith(wing + "."), (solver.name, name)


def test_a_parametric_run_loads_no_phase_field_numerics():
    code = ("import sys\n"
            "from phasetumour.scenario import load_scenario\n"
            "from phasetumour.simulation import prepare\n"
            f"s = load_scenario({str(ROOT / 'runs' / 'radial-a1-b0.1.toml')!r}, "
            "overrides=['solver=parametric'])\n"
            "prepare(s)\n"
            "print(sorted(m for m in sys.modules if m.startswith(('phasetumour.diffuse.', "
            "'phasetumour.grid'))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    # the registry imports the phase-field wing's settings (its scenario table), nothing else
    assert out.strip() == "['phasetumour.diffuse.settings']"


def test_no_maths_docstring_loses_a_backslash():
    """A maths docstring that is not raw turns the \\v of \\varphi, the \\t of
    \\tau, the \\n of \\nabla (\\a, \\b, \\f, \\r too) into a control character,
    which the rendered docs then lose: any such escape in one is refused."""
    escape = re.compile(r"(?<!\\)\\[abfnrtv]")
    found = []
    for folder in ("phasetumour", "parametric"):
        for path in _modules(folder):
            source = path.read_text()
            for node in ast.walk(ast.parse(source)):
                if not isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Module,
                                         ast.AsyncFunctionDef)):
                    continue
                body = getattr(node, "body", [])
                if not (body and isinstance(body[0], ast.Expr)
                        and isinstance(body[0].value, ast.Constant)
                        and isinstance(body[0].value.value, str)):
                    continue
                literal = ast.get_source_segment(source, body[0].value) or ""
                if "math" in literal and not literal[:1] in "rR" and escape.search(literal):
                    found.append(f"{path.relative_to(ROOT)}:{body[0].value.lineno}")
    assert not found, found
