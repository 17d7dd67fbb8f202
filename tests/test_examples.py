"""The scripts in examples/ run as a user runs them (a fresh interpreter, from the repository
root), at their smoke size (--quick), and write what their docstrings say."""
import subprocess
import sys
from pathlib import Path


from tests.test_validation_coarse import needs_reference

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run_example(name: str, out: Path) -> str:
    done = subprocess.run([sys.executable, str(EXAMPLES / name), "--quick", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_examples_folder_holds_scripts_not_a_package():
    assert not (EXAMPLES / "__init__.py").exists()
    assert {p.name for p in EXAMPLES.glob("*.py")} >= {"dambreak.py", "unberthing.py", "validate_dambreak.py"}


def test_dambreak_example_runs_the_scene_file(tmp_path):
    text = run_example("dambreak.py", tmp_path)
    assert "surge front at x" in text
    assert (tmp_path / "timeseries.h5").is_file() and (tmp_path / "run.json").is_file()
    assert (tmp_path / "front.png").stat().st_size > 5_000


def test_unberthing_example_runs_the_coupled_scene(tmp_path):
    text = run_example("unberthing.py", tmp_path)
    assert "to t = 0.1 s" in text and "fluid.scour_x0_5" in text
    assert (tmp_path / "timeseries.h5").is_file()
    assert any((tmp_path / "fluid" / "snapshots").glob("snap_*.h5"))


@needs_reference
def test_validation_example_runs_the_dambreak_case(tmp_path):
    text = run_example("validate_dambreak.py", tmp_path)
    assert "dambreak (Martin & Moyce" in text and "front RMS error" in text
    assert (tmp_path / "dambreak.png").is_file()
