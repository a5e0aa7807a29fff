"""The plant chooser's third choice: the live rig on the simulated device, always there, and the
environment variables that make it the first choice (notebooks 03-05 run on it in tests)."""

import math

import numpy as np
import pytest

from gprpend.plants import daq
from gprpend.plants.daq import LiveRig, SafetyLimits
from gprpend.plants.simulated_daq import SimulatedDevice
from gprpend.plants.twin import RigTwin
from gprpend.widgets.rig import plant_chooser


@pytest.fixture(autouse=True)
def no_plant_environment(monkeypatch):
    monkeypatch.delenv("GPRPEND_PLANT", raising=False)
    monkeypatch.setenv("GPRPEND_SIM_SPEED", "inf")


def test_the_simulated_device_is_a_choice_without_hardware_and_takes_the_live_path():
    chooser = plant_chooser(seed=0, status=(False, "nidaqmx is not installed: pip install gprpend[daq]"),
                            rig_limits=SafetyLimits(min_angle=-3.0, max_angle=3.0))
    assert chooser.toggle.disabled and not chooser.simulated.disabled
    assert chooser.choice == "twin" and isinstance(chooser.plant, RigTwin)
    chooser.simulated.value = True  # the instructor presses "Live rig (simulated device)"
    assert chooser.choice == "simulated" and chooser.kind == "live" and chooser.toggle.value is None
    rig = chooser.plant
    assert isinstance(rig, LiveRig) and isinstance(rig._nx, SimulatedDevice) and chooser.plant is rig
    assert rig.limits.max_angle == 3.0 and math.isinf(rig._nx.speed)
    rec = rig.run(np.full(200, 0.3))
    assert rec.metadata["live"] is True and rec.metadata["driver"] == "SimulatedDevice"
    chooser.simulated.value = False  # back to the twin, which kept its state
    assert chooser.choice == "twin" and isinstance(chooser.plant, RigTwin)
    chooser.close()
    assert rig._nx.ao_volts == 0.0 and rig._nx.open_tasks() == []


def test_choosing_twin_or_live_releases_the_simulated_button():
    chooser = plant_chooser(status=(True, "Dev1 ready"))
    chooser.simulated.value = True
    chooser.toggle.value = "live"
    assert not chooser.simulated.value and chooser.choice == "live" and chooser.kind == "live"
    chooser.toggle.value = "twin"
    assert chooser.choice == "twin" and chooser.kind == "twin"


def test_gprpend_plant_sets_the_first_choice(monkeypatch):
    monkeypatch.setenv("GPRPEND_PLANT", "simulated")
    chooser = plant_chooser(seed=0, status=(False, "no rig"))
    assert chooser.choice == "simulated" and chooser.kind == "live"
    session = chooser.plant.record(3000)  # the simulated hand pushes during a teaching session
    assert np.count_nonzero(session.fsr > 4.85) > 500 and session.angle[-1] < -0.5
    chooser.close()
    monkeypatch.setenv("GPRPEND_PLANT", "live")
    chooser = plant_chooser(status=(False, "no rig"))
    assert chooser.choice == "twin" and "GPRPEND_PLANT=live" in chooser.info.value
    assert plant_chooser(status=(True, "Dev1 ready")).choice == "live"


@pytest.mark.parametrize("name, value", [("GPRPEND_PLANT", "hardware"), ("GPRPEND_SIM_SPEED", "fast"),
                                         ("GPRPEND_SIM_SPEED", "0"), ("GPRPEND_SIM_SPEED", "nan")])
def test_bad_environment_values_are_named(monkeypatch, name, value):
    monkeypatch.setenv(name, value)
    with pytest.raises(ValueError, match=name):
        plant_chooser(status=(False, "no rig"))


def test_the_calibration_app_records_the_live_rig_period_by_period(monkeypatch):
    """The app's Record button on the live rig (here its simulated device) must not play the
    unbounded excitation: it records the periods one by one, steered back towards the start."""
    from gprpend.widgets.rig import CalibrationApp, PlantChooser

    monkeypatch.setenv("GPRPEND_SIM_SPEED", "inf")
    chooser = PlantChooser(status=(False, "no rig"))
    chooser.simulated.value = True
    try:
        app = CalibrationApp(chooser, seed=0)
        app.n_periods.value = 4
        app.duration.value, app.rest.value = (0.8, 1.2), 0.5   # calibration.LIVE_PERIODS
        app.record()                       # the steering assumes +V raises the angle: refused unchecked
        assert isinstance(app.record.last_error, daq.LoopSignUnchecked)
        assert "first_move_check" in str(app.record.last_error)
        assert daq.first_move_check(chooser.plant).passed
        rec = app.record()
        assert app.record.last_error is None
        assert rec.metadata["excitation"]["kind"] == "bounded" and rec.metadata["live"]
    finally:
        chooser.close()
