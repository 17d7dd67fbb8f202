"""Dependencies run one way: coupling wraps the plain models; sph_core, ship_dynamics and waves never
import coupling, and sph_core imports neither of the other model packages."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "ship_dynamics": {"coupling"},
    "waves": {"coupling"},
    "sph_core": {"coupling", "ship_dynamics", "waves"},
}
IMPORT_FUNCTIONS = {"import_module", "__import__"}  # importlib.import_module("x"), __import__("x")


def imported_modules(path: Path) -> set[str]:
    """Absolute module names a source file imports: import statements anywhere (lazy ones in
    functions too) and import_module / __import__ calls with a literal name."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            function = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
            if function in IMPORT_FUNCTIONS and isinstance(node.args[0].value, str):
                names.add(node.args[0].value)
    return names


def top_level(module: str) -> str:
    return module.split(".", 1)[0]


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_model_packages_do_not_import_what_depends_on_them(package):
    sources = sorted((ROOT / package).rglob("*.py"))
    assert sources, f"no sources under {package}/"
    offending = {
        f"{path.relative_to(ROOT)} imports {module}"
        for path in sources
        for module in imported_modules(path)
        if top_level(module) in FORBIDDEN[package]
    }
    assert not offending, sorted(offending)


def test_the_scan_sees_lazy_imports(tmp_path):
    source = tmp_path / "lazy.py"
    source.write_text("import importlib\n\ndef f():\n    from coupling.component import Port\n"
                      "    return importlib.import_module('waves.paddle')\n")
    assert imported_modules(source) == {"importlib", "coupling.component", "waves.paddle"}


def test_importing_the_models_loads_no_coupling_and_waves_no_numba():
    program = ("import json, sys; import ship_dynamics, waves; "
               "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & {'coupling', 'numba'})))")
    done = subprocess.run([sys.executable, "-c", program], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []  # waves takes g from sph_core.constants, which imports nothing
