"""FMU-backed ship component: other models swapped in through the mapping table, and bad FMUs."""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from coupling.component import ComponentError
from coupling.fmu_ship_component import FmuShip
from ship_dynamics.errors import FmuCheckError, FmuError, FmuStepError
from ship_dynamics.fmu_export import export_ship_fmu

# A different ship model: linear drag, M du/dt = T - k u + F, other variable names.
MASS, THRUST, DAMPING = 2.0e8, 5.0e5, 2.0e6  # kg, N, N s/m
LINEAR_DRAG_MAPPING = {"hydro_force": "F_hull", "velocity": "u", "displacement": "y"}

LINEAR_DRAG_FMI2 = '''
import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class LinearDragShip(Fmi2Slave):
    """M du/dt = T - k u + F_hull, dy/dt = u, solved exactly over each step (F_hull held)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mass, self.thrust, self.damping = {mass!r}, {thrust!r}, {damping!r}
        self.fail_time, self.fail_status = 1.0e30, 2
        self.F_hull, self.u, self.y = 0.0, 0.0, 0.0
        for name in ("mass", "thrust", "damping", "fail_time"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(
            Integer("fail_status", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )
        self.register_variable(Real("F_hull", causality=Fmi2Causality.input))
        self.register_variable(Real("u", causality=Fmi2Causality.output))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, t, dt):
        if t >= self.fail_time:
            if self.fail_status == 4:
                raise RuntimeError("linear drag model failed on purpose")
            return False  # pythonfmu 0.7 reports this as Discard
        rate = self.damping / self.mass
        u_end = (self.thrust + self.F_hull) / self.damping
        decay = math.exp(-rate * dt)
        self.y += u_end * dt + (self.u - u_end) * (1.0 - decay) / rate
        self.u = u_end + (self.u - u_end) * decay
        return True
'''.format(mass=MASS, thrust=THRUST, damping=DAMPING)

LINEAR_DRAG_FMI3 = '''
import math
from pythonfmu3 import (Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3StepResult, Fmi3Variability, Float64, Int32,
                        Unit)


class LinearDragShip3(Fmi3Slave):
    """The FMI 3.0 twin of LinearDragShip; it names its velocity unit "m.s-1"."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.mass, self.thrust, self.damping = {mass!r}, {thrust!r}, {damping!r}
        self.fail_time, self.fail_status = 1.0e30, 2
        self.F_hull, self.u, self.y = 0.0, 0.0, 0.0
        self.register_units([Unit("N", kg=1, m=1, s=-2), Unit("m.s-1", m=1, s=-1), Unit("m", m=1)])
        self.register_variable(
            Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous)
        )
        for name in ("mass", "thrust", "damping", "fail_time"):
            self.register_variable(Float64(name, causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed))
        self.register_variable(
            Int32("fail_status", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed)
        )
        self.register_variable(Float64("F_hull", causality=Fmi3Causality.input, unit="N"))
        self.register_variable(Float64("u", causality=Fmi3Causality.output, unit="m.s-1"))
        self.register_variable(Float64("y", causality=Fmi3Causality.output, unit="m"))

    def do_step(self, t, dt):
        if t >= self.fail_time:
            return Fmi3StepResult(status=Fmi3Status(self.fail_status))
        rate = self.damping / self.mass
        u_end = (self.thrust + self.F_hull) / self.damping
        decay = math.exp(-rate * dt)
        self.y += u_end * dt + (self.u - u_end) * (1.0 - decay) / rate
        self.u = u_end + (self.u - u_end) * decay
        return True
'''.format(mass=MASS, thrust=THRUST, damping=DAMPING)


def build(script: str, module: str, folder: Path, builder, **options) -> Path:
    """Build an FMU from model source with pythonfmu or pythonfmu3, leaving no import behind."""
    source = folder / f"{module}.py"
    source.write_text(script)
    path_before = list(sys.path)
    try:
        return Path(builder.build_FMU(source, dest=folder, **options))
    finally:
        sys.path[:] = path_before
        sys.modules.pop(module, None)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Path]:
    from pythonfmu import FmuBuilder

    folder = tmp_path_factory.mktemp("fmus")
    out = {
        "ship": export_ship_fmu(folder / "ship.fmu"),
        "linear2": build(LINEAR_DRAG_FMI2, "LinearDragShip", folder, FmuBuilder, canGetAndSetFMUstate=True),
    }
    try:
        from pythonfmu3 import FmuBuilder as Fmu3Builder
    except ImportError:
        pass  # FMI 3.0 cases skip
    else:
        out["linear3"] = build(LINEAR_DRAG_FMI3, "LinearDragShip3", folder, Fmu3Builder, canGetAndSetFMUState=True)
    return out


def fmu_of(fmus, key: str) -> Path:
    if key not in fmus:
        pytest.skip("pythonfmu3 is not installed, so no FMI 3.0 test FMU can be built")
    return fmus[key]


def linear_drag_closed_form(t: float, force: float = 0.0) -> tuple[float, float]:
    tau = MASS / DAMPING
    u_end = (THRUST + force) / DAMPING
    return u_end * (1 - math.exp(-t / tau)), u_end * (t - tau * (1 - math.exp(-t / tau)))


def rewrite(src: Path, dst: Path, xml=None, drop: str | None = None) -> Path:
    """Copy an FMU, editing modelDescription.xml with xml(text) and leaving out entries under drop."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop and item.filename.startswith(drop):
                continue
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml" and xml is not None:
                data = xml(data.decode()).encode()
            zout.writestr(item, data)
    return dst


# a different model swapped in


@pytest.mark.parametrize("key", ["linear2", "linear3"])
def test_linear_drag_fmu_swapped_in_gives_its_own_closed_form(fmus, key):
    ship = FmuShip(fmu_of(fmus, key), mapping=LINEAR_DRAG_MAPPING)
    assert sorted(p.name for p in ship.ports()) == ["displacement", "hydro_force", "velocity"]
    assert ship.model_description.fmiVersion == ("2.0" if key == "linear2" else "3.0")
    ship.initialise(0.0)
    try:
        t = 0.0
        for _ in range(300):
            ship.advance(t, 4.0)
            t += 4.0
            u, y = linear_drag_closed_form(t)
            out = ship.get_outputs()
            assert out["velocity"] == pytest.approx(u, rel=1e-9)
            assert out["displacement"] == pytest.approx(y, rel=1e-9)
        # a quadratic-drag ship with the same thrust would sit at 0.494 m/s, this one at T/k
        assert out["velocity"] == pytest.approx(THRUST / DAMPING, rel=1e-3)
        # the hull force goes to the FMU's own input variable
        saved = ship.save_state()
        ship.set_inputs({"hydro_force": 2.0e5})
        ship.advance(t, 5000.0)
        assert ship.get_outputs()["velocity"] == pytest.approx((THRUST + 2.0e5) / DAMPING, rel=1e-9)
        ship.restore_state(saved)
        assert ship.get_outputs() == out
    finally:
        ship.finalise()


# bad FMUs: each is refused with a message naming the file and what is wrong


def raises_fmu_check_error(path: Path, text: str):
    """Expect FmuCheckError with the message 'FMU file <path>: <text>'."""
    return pytest.raises(FmuCheckError, match=re.escape(f"FMU file {path}: {text}"))


def test_missing_file(tmp_path):
    missing = tmp_path / "nowhere.fmu"
    with raises_fmu_check_error(missing, "does not exist"):
        FmuShip(missing)


def test_not_a_zip_and_zip_without_model_description(tmp_path):
    text = tmp_path / "notes.fmu"
    text.write_text("not an FMU")
    with raises_fmu_check_error(text, "is not an FMU (not a zip archive)"):
        FmuShip(text)
    bare = tmp_path / "bare.fmu"
    with zipfile.ZipFile(bare, "w") as z:
        z.writestr("readme.txt", "hello")
    with raises_fmu_check_error(bare, "is not an FMU (the zip archive has no modelDescription.xml)"):
        FmuShip(bare)


def test_model_exchange_only_fmu(fmus, tmp_path):
    def model_exchange_only(s: str) -> str:
        return re.sub(r"<CoSimulation [^>]*/>", '<ModelExchange modelIdentifier="KolkShipSway"/>', s)

    me_only = rewrite(fmus["ship"], tmp_path / "me.fmu", xml=model_exchange_only)
    with raises_fmu_check_error(me_only, "does not support co-simulation (it declares model exchange only)"):
        FmuShip(me_only)


def test_missing_variable(fmus):
    ship = fmus["ship"]
    with raises_fmu_check_error(ship, "has no variable 'sway_speed' (needed for port 'velocity')"):
        FmuShip(ship, mapping={"velocity": "sway_speed", "displacement": "displacement"})
    with raises_fmu_check_error(ship, "has no variable 'hull_colour' (needed for a parameter)"):
        FmuShip(ship, parameters={"hull_colour": 3.0})


def test_wrong_causality(fmus):
    ship = fmus["ship"]
    with raises_fmu_check_error(ship, "variable 'ship_mass' (for port 'velocity') has causality 'parameter', expected 'output'"):
        FmuShip(ship, mapping={"velocity": "ship_mass"})
    with raises_fmu_check_error(ship, "variable 'thrust' (for port 'hydro_force') has causality 'output', expected 'input'"):
        FmuShip(ship, mapping={"hydro_force": "thrust", "velocity": "velocity"})
    with raises_fmu_check_error(ship, "variable 'velocity' (for a parameter) has causality 'output'"):
        FmuShip(ship, parameters={"velocity": 1.0})


def test_unit_mismatch(fmus, tmp_path):
    ship = fmus["ship"]
    with raises_fmu_check_error(ship, "variable 'displacement' (for port 'velocity') has unit 'm', expected 'm/s'"):
        FmuShip(ship, mapping={"velocity": "displacement"})

    # the same name is not required, the same SI unit is: km/h is refused, m.s-1 accepted
    def retag(unit: str, factor: str):
        def edit(s: str) -> str:
            definition = f'<Unit name="{unit}"><BaseUnit m="1" s="-1" factor="{factor}"/></Unit>'
            s = s.replace("<UnitDefinitions>", "<UnitDefinitions>" + definition)
            return re.sub(r'(name="velocity".*?<Real) unit="m/s"', rf'\1 unit="{unit}"', s, flags=re.S)

        return edit

    kmh = rewrite(ship, tmp_path / "kmh.fmu", xml=retag("km/h", "0.2777777777777778"))
    with raises_fmu_check_error(kmh, "variable 'velocity' (for port 'velocity') has unit 'km/h', expected 'm/s'"):
        FmuShip(kmh)
    si = rewrite(ship, tmp_path / "si.fmu", xml=retag("m.s-1", "1"))
    FmuShip(si)  # accepted


def test_missing_platform_binary(fmus, tmp_path):
    windows_only = rewrite(fmus["ship"], tmp_path / "win.fmu", drop="binaries/linux64/")
    expected = "has no binary for this platform (expected binaries/linux64/KolkShipSway.so; binaries present: win64)"
    with raises_fmu_check_error(windows_only, expected):
        FmuShip(windows_only)


def test_wrong_mapping_keys():
    with pytest.raises(ComponentError, match=re.escape("mapping names unknown port(s) ['rudder']")):
        FmuShip("whatever.fmu", mapping={"rudder": "delta"})


def test_fmu_without_state_support_cannot_save_state(fmus, tmp_path):
    def stateless_xml(s: str) -> str:
        return s.replace('canGetAndSetFMUstate="true"', 'canGetAndSetFMUstate="false"')

    stateless = rewrite(fmus["ship"], tmp_path / "stateless.fmu", xml=stateless_xml)
    ship = FmuShip(stateless)
    ship.initialise(0.0)
    try:
        ship.advance(0.0, 1.0)  # it still runs
        with pytest.raises(FmuError, match=re.escape(f"FMU file {stateless}: the FMU cannot get and set its state")):
            ship.save_state()
        with pytest.raises(ComponentError, match="needs a snapshot of this run's FMU instance"):
            ship.restore_state((0.0, None))
    finally:
        ship.finalise()


@pytest.mark.parametrize(
    "key, status, name",
    [("linear2", 2, "Discard"), ("linear2", 4, "Fatal"), ("linear3", 2, "Discard"), ("linear3", 3, "Error")],
)
def test_failed_do_step_raises_with_status_and_time(fmus, key, status, name):
    path = fmu_of(fmus, key)
    ship = FmuShip(path, mapping=LINEAR_DRAG_MAPPING, parameters={"fail_time": 2.0, "fail_status": status})
    ship.initialise(0.0)
    try:
        ship.advance(0.0, 1.0)
        ship.advance(1.0, 1.0)  # the FMU fails from t = 2 s on
        with pytest.raises(FmuStepError) as info:
            ship.advance(2.0, 1.0)
    finally:
        ship.finalise()
    message = str(info.value)
    assert f"FMU file {path}: doStep from t = 2 s over 1 s returned status {name}" in message
    assert info.value.status == status and info.value.time == 2.0
    if status == 4:
        assert "failed on purpose" in message  # the Python error reaches the message through the FMU log


# the process's exit after PythonFMU binaries were loaded

EXIT_SCRIPT = f'''
import sys, tempfile
from pathlib import Path
import fmpy
from coupling.fmu_ship_component import FmuShip
from ship_dynamics.fmi import FmiCallError, FmiSlave
for fmu in sys.argv[1:]:
    freed, kept = FmuShip(fmu, {LINEAR_DRAG_MAPPING!r}), FmuShip(fmu, {LINEAR_DRAG_MAPPING!r})
    for ship in (freed, kept):
        ship.initialise(0.0)
        ship.advance(0.0, 0.5)
    freed.finalise()  # kept is never freed
    broken = Path(fmpy.extract(fmu, unzipdir=tempfile.mkdtemp()))  # a model that raises as it is made
    module = (broken / "resources" / "slavemodule.txt").read_text().strip()
    source = broken / "resources" / (module + ".py")
    source.write_text(source.read_text().replace("super().__init__(**kwargs)", "raise RuntimeError('broken')"))
    sys.modules.pop(module)  # imported from the first copy: the binary would not import it again
    try:
        FmiSlave(str(broken), kept.model_description, "broken").instantiate()
    except FmiCallError:
        pass
    else:
        raise SystemExit("the broken model was instantiated")
'''


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_a_process_that_loaded_pythonfmu_binaries_exits_without_touching_freed_memory(fmus, tmp_path):
    """PythonFMU binaries free their static state at exit before their destructor resets it (the
    fmi module's docstring): valgrind sees that write into freed memory unless FmiSlave reset it,
    here for an instance freed, one never freed and one whose instantiation failed, FMI 2 and 3."""
    log = tmp_path / "valgrind.log"
    fmus = [str(fmus[key]) for key in ("linear2", "linear3") if key in fmus]
    r = subprocess.run(["valgrind", f"--log-file={log}", "--undef-value-errors=no", "--num-callers=20",
                        sys.executable, "-c", EXIT_SCRIPT, *fmus],
                       env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    reports = re.split(r"==\d+== \n", log.read_text())  # valgrind ends each report with an empty line
    in_fmu = [e for e in reports if re.search(r"^==\d+== Invalid", e, re.M) and "/binaries/" in e]
    assert not in_fmu, in_fmu[0]
