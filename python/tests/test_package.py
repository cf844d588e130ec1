"""The package as a user meets it: typed (the stubs name exactly what the module exports),
documented (every public function and class has a docstring citing its source), and the
example runs."""

import ast
import inspect
import pathlib
import runpy

import walker
from walker import _walker

PACKAGE = pathlib.Path(walker.__file__).parent


def test_the_stubs_name_exactly_what_the_module_exports():
    stub = ast.parse((PACKAGE / "_walker.pyi").read_text())
    stubbed = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stubbed |= {n.target.id for n in stub.body if isinstance(n, ast.AnnAssign)}
    exported = {name for name in dir(_walker) if not name.startswith("_")}
    assert stubbed - {"ArrayLike", "Array", "PathArg"} == exported
    assert (PACKAGE / "py.typed").exists()


def test_every_public_name_is_documented():
    for name in walker.__all__:
        doc = inspect.getdoc(getattr(walker, name))
        if not isinstance(getattr(walker, name), int):
            assert doc and len(doc) > 20, name
    assert "(2.9)" in walker.Model.mass_matrix.__doc__
    assert "(2.18)" in walker.Model.impact.__doc__
    assert "(3.85)" in walker.Model.flight_acceleration.__doc__
    assert "(3.98)" in walker.Model.landing.__doc__
    assert "9.18" in walker.Model.centroidal_momentum.__doc__


def test_the_example_runs_and_draws(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    out = tmp_path / "push.png"
    monkeypatch.setattr("sys.argv", ["push_recovery.py", str(out)])
    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "push_recovery.py"
    runpy.run_path(str(example), run_name="__main__")
    assert out.stat().st_size > 10_000
