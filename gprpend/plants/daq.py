"""The live rig: the robotic pendulum on an NI ELVIS II+ board, driven through NI-DAQmx.

Same face as the digital twin (:class:`gprpend.plants.twin.RigTwin`), so a notebook flips one
switch::

    from gprpend.plants.daq import LiveRig, first_move_check, hardware_status, live_allowed
    ok, reason = hardware_status()          # never raises; says what to install or connect
    ok, reason = live_allowed()             # the notebooks' chooser: also needs GPRPEND_ALLOW_LIVE=1
    with LiveRig() as rig:                  # RigUnavailable (a RuntimeError) with that reason if not ok
        rec = rig.run(volts)                # buffered, hardware-timed playback at 500 Hz
        print(first_move_check(rig).message)       # +V must read positive, or closed loop is refused
        rec = rig.run(controller=c, n_samples=n)   # closed loop (LoopSignUnchecked before a pass)
        rec = rig.record(n)                 # teaching session: 0 V out, encoder + FSR recorded

Needs the optional extra ``pip install gprpend[daq]`` (the ``nidaqmx`` package) *and* NI's
NI-DAQmx driver; ``nidaqmx`` is imported only when a rig is checked or opened. Without hardware,
``LiveRig(nidaqmx_module=SimulatedDevice())`` (:mod:`gprpend.plants.simulated_daq`) runs this same
code on a simulated device backed by the twin.

**Wiring (ELVIS II+ defaults, all changeable in** :class:`DaqConfig` **):** AO0 -> servo drive
command input (-10..10 V); counter ctr0 as an angular encoder, X4 decoding of a 1024-pulse-per-rev
quadrature encoder, read in ticks; AI0 <- force-sensing resistor divider (+-10 V range,
referenced single-ended by default).

**Encoder to angle.** With X4 decoding the counter moves 4 ticks per encoder pulse. If the encoder
sits on the motor shaft (the thesis's rig, and the default) one output-shaft revolution is
``1024 * 4 * gear_ratio`` ticks; if it sits on the output shaft it is ``1024 * 4``. The link angle
is ``encoder_sign * ticks * 2 pi / counts_per_output_rev`` rad, the same conversion as the twin;
``encoder_sign`` (default +1, the raw encoder direction the thesis used: a counterclockwise push
reads negative) flips it if your encoder is wired the other way.

**Polarity and the loop-sign gate.** The package's target (``spec.POLARITY``, the twin's): +1 V
turns the link clockwise seen from the front, and the angle reads positive. The drive's direction
is fixed in the wiring, the encoder's with ``encoder_sign``. With either reversed, any feedback
(the package's PD) is positive feedback: it runs at the clamp to the speed trip, then coasts. So a
closed-loop run on a LiveRig raises :class:`LoopSignUnchecked` until :func:`first_move_check` has
passed on that rig since it was opened, which needs +V to move the angle positive and -V negative.

**One angle reference, counted all the time.** The angle is 0 where the link was when the rig was
opened, or where :meth:`LiveRig.home` declared it; nothing else moves that reference, so the soft
limits of :class:`SafetyLimits` are absolute. Between runs an on-demand counter task counts the
encoder (read by :attr:`LiveRig.angle`); each run hands the count over to its hardware-timed
counter and back. The board has one counter for the encoder, so ticks in a hand-over are not
counted (two driver calls at the start of a run, three at its end: 6 and 9 ms at 3 ms per USB
call; at 6 rad/s a hand-over on the move loses about 0.06 rad). So neither happens on the move:
at its end, every run's counter follows the link until it rests (its last 25 samples within 2
ticks; at most 1.5 s; another signal shortens it to 25 more samples, 50 ms), and a run
refuses to start (:class:`RigTripped`, "not started: the link is moving", nothing sent) if two reads of the idle counter differ by more than 2 ticks
(0.03 rad/s at 3 ms per read). On the simulated device, back-to-back 0.12 s pushes at 1.2 V keep
the count within 2 ticks of the true angle (``tests/test_rig_review.py``). If the count is handed
back with the link still moving (a second Ctrl-C during the coast, a teacher still turning the
link 1.5 s after a session, a drive still pushing after a :class:`RigFault`), or counting stops
for any other reason (a driver error), the rig says so (logged critical, and in the trip's
reason) and refuses to run until it is homed again; a link at rest is never flagged.
Only one LiveRig per device can be open (it keeps ctr0 reserved), in this process or another. The rig cannot move the link or set its state (``can_set_state`` is False, and
:meth:`LiveRig.reset` refuses): library code starts runs with :func:`gprpend.plants.base.start_at`,
which leaves the live rig where it is.

**Timing.** One 500 Hz clock: AI is the master; the counter and AO take ``/Dev1/ai/SampleClock`` as
their sample clock, and AI is started last, so sample k of the angle, of the FSR and of the command
all happen on the same clock edge, which is the timing convention of :mod:`gprpend.plants.base`
(angle[k] measured at t[k], command[k] applied from t[k]). AI and the counter run continuously (so
the counter can follow a coast after a stop); a playback's AO plays exactly its ``n + 1`` samples,
the last one 0 V. Every loop reads whatever samples have arrived (two driver calls), so it never
falls behind the clock. In closed loop the controller is called once per sample, in order, and the
command computed from the newest sample is written on demand as soon as it returns; with a few ms
per USB call that is one command update every few samples (``metadata["cycles"]``; ``late_cycles``
counts the updates that covered more than one sample), and ``command[k]`` records what AO0 held.

**Safety.** Commands are clamped to ``SafetyLimits.max_volts`` (at most 10 V) and slew-limited to
``max_slew`` V per update; soft position limits, a speed trip and (closed loop) a command update
spanning more than ``max_lag`` stop a run, set AO0 to 0 V and raise :class:`RigTripped` with the
reason and the partial recording. A run that would start outside the soft limits is refused before
anything moves. The stop writes 0 V through the task that owns AO0 (stopping a buffered
generation first), falls back to a fresh task if the driver refuses, and retries with a pause
doubling from 2 ms to 0.25 s (20 attempts, about 3.3 s); only if the driver still refuses does it
raise :class:`RigFault`, loudly, saying what AO0 may still be at, and every later call on the rig
(and Python's exit) tries 0 V again before anything else. From the sample where a limit is
crossed to 0 V on AO0, measured on the simulated device at 3 ms per driver call
(``benchmarks/bench_rig.py latency``): 13-17 ms in playback (two reads, then stop, on-demand timing
and the zero through the generation's own task), 6-14 ms in closed loop. The trips act between
driver calls: while a closed-loop controller computes, AO0 holds its last command, so a controller
that takes longer than ``max_lag`` trips only when it returns (keep controllers fast; the
package's PD takes microseconds). ``close_all()`` closes every rig the process has open.

**Signals.** While a run (or opening, homing, reading the angle, closing) is active in the main
thread, SIGINT, SIGTERM and SIGHUP are held by :class:`gprpend.plants.signal_guard.SignalGuard`:
the first stops the run within one driver read (a controller is interrupted at once), every further
one waits until AO0 is at 0 V, every task of the run is closed and the counter is handed back; then
the original handlers are restored and the signals delivered to them: a notebook cell still ends
with KeyboardInterrupt, and a SIGTERM or SIGHUP with its default action closes every open rig and
ends the process (a Jupyter server shuts a busy kernel down with SIGINT, then SIGTERM after 2.5 s,
then SIGKILL). A :class:`RigFault` (AO0 could not be set to 0 V) is never hidden by a held Ctrl-C:
the cell ends with the RigFault, the KeyboardInterrupt as its ``__context__``. Off the main thread no handler can be installed: the run ends on its own, on a trip,
on an exception or when another thread calls :meth:`LiveRig.stop`. AO0 is also set to 0 V when
Python exits with a rig open (``atexit``). A signal the process ignores (``nohup``) stays ignored.

**What software cannot cover:** SIGKILL, a crashed interpreter or kernel, a power cut of the PC, an
unplugged USB cable or a hung driver leave AO0 at its last value. Keep the servo drive's enable
switch or e-stop within reach: it is the protection for those.
"""

from __future__ import annotations

import atexit
import dataclasses
import itertools
import logging
import math
import numbers
import os
import threading
import time
from dataclasses import dataclass

import numpy as np

from gprpend.checks import as_float_array, finite, positive
from gprpend.plants import spec
from gprpend.plants.base import Controller, controller_output, drive_plan
from gprpend.plants.signal_guard import Interrupted, SignalGuard, signal_name
from gprpend.recording import Recording, base_metadata

log = logging.getLogger(__name__)

INSTALL_NIDAQMX = "nidaqmx is not installed: pip install gprpend[daq]"
INSTALL_DRIVER = ("install NI-DAQmx from https://www.ni.com/en/support/downloads/drivers/download.ni-daq-mx.html "
                  "(on Linux, `python -m nidaqmx installdriver` fetches it), then restart the kernel")
ABSOLUTE_MAX_VOLTS = spec.COMMAND_LIMIT
"""The servo drive's command range, V: no limit may exceed it."""

_TIMEOUT_MARGIN = 2.0  # s added to every read timeout: USB transfers arrive in bursts
_COAST_SECONDS = 1.5  # after a stop, the run's counter follows a coasting link this long at most
_REST_SAMPLES, _REST_TICKS = 25, 2  # at rest: the last 25 samples within 2 ticks
_TERMINALS = ("RSE", "NRSE", "DIFF")


class RigUnavailable(RuntimeError):
    """The live rig cannot be opened: nidaqmx, the NI-DAQmx driver or the device is missing."""


class LoopSignUnchecked(RuntimeError):
    """A closed-loop run, or a calibration or playback steered by the sign of the volts, was refused:
    :func:`first_move_check` has not passed on this rig since it was opened (with a reversed loop
    sign the package's PD is positive feedback and runs away, and a bounded calibration steers away
    from its start)."""


class RigNotAtStart(RuntimeError):
    """The link is too far from where a run must start (:func:`require_start`); nothing moved."""


class RigTripped(RuntimeError):
    """A safety trip (or a signal, or :meth:`LiveRig.stop`) stopped a run, or refused to start it;
    AO0 was set to 0 V. ``reason`` says why; ``recording`` holds the samples read up to the trip
    (at least one; its metadata has ``trip``, ``trip_sample``, the index of the sample that tripped
    or None, and ``coast``, the rad the link turned after the stop until it came to rest)."""

    def __init__(self, reason: str, recording: Recording):
        super().__init__(f"rig tripped, AO0 set to 0 V: {reason}")
        self.reason = reason
        self.recording = recording


@dataclass(frozen=True)
class DaqConfig:
    """Where the rig is wired and how it is sampled (defaults: NI ELVIS II+ and the thesis's rig).

    - ``device``: NI-DAQmx device name (NI MAX shows it), e.g. ``"Dev1"``;
    - ``command_channel``, ``command_range``: the AO channel to the servo drive and its range, V;
    - ``counter``, ``pulses_per_rev``: the counter used as an X4 angular encoder and the encoder's
      pulses per revolution (1024 on the thesis's rig);
    - ``encoder_on``: ``"motor"`` (before the gearbox; the thesis's rig) or ``"output"``;
    - ``gear_ratio``: motor revolutions per output revolution (used only if ``encoder_on="motor"``;
      must match the twin's if you compare them);
    - ``encoder_sign``: +1 or -1 (see the module docstring);
    - ``fsr_channel``, ``fsr_range``, ``fsr_terminal``: the AI channel of the force-sensing
      resistor, its range, V, and its terminal configuration (``"RSE"``, ``"NRSE"`` or ``"DIFF"``);
    - ``sample_rate``: Hz (500 on the thesis's rig).

    Each number has a bound (:mod:`gprpend.plants.spec`), and a value outside it raises ValueError
    naming the field: ``pulses_per_rev`` 100..10,000, ``gear_ratio`` 1..200, ``sample_rate``
    250..1000 Hz, ``command_range`` and ``fsr_range`` inside +-10 V. A wrong encoder count or gear
    ratio scales every angle, and so every soft limit: the bounds catch typos, not a ratio that is
    off by a factor of two, which :func:`first_move_check`'s degrees (compare with the link) show.
    """

    device: str = "Dev1"
    command_channel: str = "ao0"
    command_range: tuple[float, float] = (-spec.COMMAND_LIMIT, spec.COMMAND_LIMIT)
    counter: str = "ctr0"
    pulses_per_rev: int = spec.ENCODER_CPR
    encoder_on: str = spec.ENCODER_ON
    gear_ratio: float = spec.GEAR_RATIO
    encoder_sign: int = 1
    fsr_channel: str = "ai0"
    fsr_range: tuple[float, float] = (-10.0, 10.0)
    fsr_terminal: str = "RSE"
    sample_rate: float = spec.SAMPLE_RATE

    def __post_init__(self):
        for name in ("device", "command_channel", "counter", "fsr_channel"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip() or "/" in value:
                raise ValueError(f"{name} must be a plain name such as 'Dev1' or 'ai0', got {value!r}")
        for name in ("command_range", "fsr_range"):
            lo, hi = _range(name, getattr(self, name))
            object.__setattr__(self, name, (lo, hi))
        lo, hi = self.command_range
        if lo < -ABSOLUTE_MAX_VOLTS or hi > ABSOLUTE_MAX_VOLTS:
            raise ValueError(f"command_range must lie inside [-10, 10] V (the drive's input), got {self.command_range}")
        lo, hi = self.fsr_range
        if lo < spec.AI_RANGE[0] or hi > spec.AI_RANGE[1]:
            raise ValueError(f"fsr_range must lie inside {list(spec.AI_RANGE)} V (the board's widest AI range), "
                             f"got {self.fsr_range}")
        _positive_int("pulses_per_rev", self.pulses_per_rev)
        _within("pulses_per_rev", self.pulses_per_rev, spec.ENCODER_CPR_RANGE,
                "encoder pulses per revolution (1024 on the thesis's rig; pulses, not X4 counts)")
        if self.encoder_on not in spec.ENCODER_PLACEMENTS:
            raise ValueError(f"encoder_on must be 'motor' or 'output', got {self.encoder_on!r}")
        gear = _within("gear_ratio", positive("gear_ratio", self.gear_ratio), spec.GEAR_RATIO_RANGE,
                       "motor revolutions per output revolution (a reduction)")
        object.__setattr__(self, "gear_ratio", gear)
        sign = self.encoder_sign
        if (not isinstance(sign, numbers.Integral) or isinstance(sign, (bool, np.bool_))
                or sign not in (1, -1)):
            raise ValueError(f"encoder_sign must be the integer 1 or -1, got {sign!r}")
        object.__setattr__(self, "encoder_sign", int(sign))
        if self.fsr_terminal not in _TERMINALS:
            raise ValueError(f"fsr_terminal must be one of {_TERMINALS}, got {self.fsr_terminal!r}")
        rate = _within("sample_rate", positive("sample_rate", self.sample_rate), spec.SAMPLE_RATE_RANGE,
                       "Hz (500 on the thesis's rig)")
        object.__setattr__(self, "sample_rate", rate)

    @property
    def counts_per_rad(self) -> float:
        """Encoder ticks per radian of the output shaft (the twin's ``TwinParameters.counts_per_rad``)."""
        return spec.counts_per_rad(self.pulses_per_rev, self.gear_ratio, self.encoder_on)

    @property
    def counts_per_output_rev(self) -> float:
        """Encoder ticks per output-shaft revolution: 4 * pulses_per_rev (* gear_ratio on the motor)."""
        return spec.counts_per_output_rev(self.pulses_per_rev, self.gear_ratio, self.encoder_on)

    def ticks_to_angle(self, ticks) -> np.ndarray:
        """Raw counter ticks -> link angle, rad (sign convention applied)."""
        return self.encoder_sign * np.asarray(ticks, dtype=float) * (2 * math.pi / self.counts_per_output_rev)

    def angle_to_ticks(self, angle: float) -> int:
        """Link angle, rad -> the nearest raw counter tick."""
        return int(round(self.encoder_sign * angle * self.counts_per_output_rev / (2 * math.pi)))

    def physical(self, name: str) -> str:
        """``'ai0'`` -> ``'Dev1/ai0'``."""
        return f"{self.device}/{name}"

    @property
    def clock_source(self) -> str:
        """The shared sample clock terminal, ``/Dev1/ai/SampleClock``."""
        return f"/{self.device}/ai/SampleClock"


@dataclass(frozen=True)
class SafetyLimits:
    """What the live rig never exceeds. Every protection can be tightened; none can be switched off:
    each field has an upper bound from the rig (:mod:`gprpend.plants.spec`), and NaN, inf, values
    <= 0 and values past the bound raise ValueError naming the field.

    - ``max_volts``: commands are clamped to +-this, V; at most 10 V, the servo drive's command range
      (``spec.COMMAND_LIMIT``); the default is half of it, raise it once the rig behaves;
    - ``max_slew``: the command changes by at most this much per update, V (per sample in playback,
      per command update in closed loop); at most ``spec.MAX_SLEW`` = 1 V per sample, full scale in
      20 ms (the default 0.2 V per sample is full scale in 0.1 s); stopping to 0 V is never
      slew-limited;
    - ``min_angle``, ``max_angle``: soft position limits, rad, on the absolute angle (0 where the rig
      was opened or homed, see :class:`LiveRig`); both within +-``spec.MAX_TRAVEL`` = +-8 pi rad, four
      output revolutions (the force sensor's cable), and ``min_angle < max_angle``;
    - ``max_speed``: speed trip, rad/s, on the speed estimated from encoder differences over
      ``speed_window`` samples; at most ``spec.MAX_OUTPUT_SPEED``, the gearmotor's top speed
      (124 rpm = 13.0 rad/s): a trip above it could never fire;
    - ``speed_window``: samples, an integer from 1 to ``spec.MAX_SPEED_WINDOW`` = 25 (50 ms at
      500 Hz): a longer window reacts too late;
    - ``max_lag``: closed loop only, s: trip when one command update has to cover more than this
      many seconds of samples (the loop's angles are that old); at most ``spec.MAX_LAG`` = 0.1 s.

    **A trip does not brake.** It sets AO0 to 0 V; with the drive in current (torque) mode that is
    zero torque, and the link coasts until friction and gravity stop it. On the simulated device
    (the twin's physics, whose friction is a guess), from a position-limit trip at 1 rad: 0.5 rad
    of coast from 3.8 rad/s, 1.4 rad from 6.5 rad/s, 2.6 rad from 8.7 rad/s; from the default
    8 rad/s speed trip 2.3-3.8 rad; a PD with a reversed loop sign runs to the speed trip in 0.3 s
    and coasts 2.4 rad (``python benchmarks/bench_rig.py coast``). So the defaults (+-2 pi rad,
    8 rad/s) are not "safe": a trip at 2 pi rad can end 2-4 rad further on. Set ``min_angle`` and
    ``max_angle`` to the cable's free range measured on your rig MINUS that coast room, and lower
    ``max_speed`` (the coast shrinks fast with the speed) rather than widening the angles.
    """

    max_volts: float = 5.0
    max_slew: float = 0.2
    min_angle: float = -2 * math.pi
    max_angle: float = 2 * math.pi
    max_speed: float = 8.0
    speed_window: int = 5
    max_lag: float = 0.05

    def __post_init__(self):
        bounds = {"max_volts": (spec.COMMAND_LIMIT, "V, the servo drive's command range"),
                  "max_slew": (spec.MAX_SLEW, "V per sample, full scale in 20 ms"),
                  "max_speed": (spec.MAX_OUTPUT_SPEED, "rad/s, the gearmotor's top speed (124 rpm)"),
                  "max_lag": (spec.MAX_LAG, "s")}
        for name, (bound, why) in bounds.items():
            object.__setattr__(self, name, _bounded(name, getattr(self, name), bound, why))
        for name in ("min_angle", "max_angle"):
            value = finite(name, getattr(self, name))
            if abs(value) > spec.MAX_TRAVEL:
                raise ValueError(f"{name} must lie within +-{spec.MAX_TRAVEL:.4g} rad (four output revolutions "
                                 f"from the reference: the force sensor's cable), got {value}")
            object.__setattr__(self, name, value)
        if not self.min_angle < self.max_angle:
            raise ValueError(f"min_angle must be below max_angle, got {self.min_angle} and {self.max_angle}")
        window = _positive_int("speed_window", self.speed_window)
        if window > spec.MAX_SPEED_WINDOW:
            raise ValueError(f"speed_window must be at most {spec.MAX_SPEED_WINDOW} samples (50 ms at 500 Hz), "
                             f"got {window}")
        object.__setattr__(self, "speed_window", window)


def _bounded(name: str, value, bound: float, why: str) -> float:
    """``value`` as a float in (0, bound], or ValueError naming ``name`` and the bound."""
    value = positive(name, value)
    if value > bound:
        raise ValueError(f"{name} must be at most {bound:.4g} {why}; got {value}")
    return value


def _within(name: str, value, bounds: tuple, what: str):
    """``value`` if ``bounds[0] <= value <= bounds[1]``, else ValueError naming ``name`` and the bounds."""
    lo, hi = bounds
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be from {lo:g} to {hi:g}, {what}; got {value!r}. A wrong value scales "
                         f"every angle, and with them the soft limits and the speed trip")
    return value


def _positive_int(name, value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _range(name, value) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a (min, max) pair, got {value!r}") from exc
    lo, hi = finite(f"{name}[0]", lo), finite(f"{name}[1]", hi)
    if not lo < hi:
        raise ValueError(f"{name} must have min < max, got {value!r}")
    return lo, hi


# -- pure safety logic (shared by every path, tested without hardware) -------------------------

def limit_command(requested: float, previous: float, limits: SafetyLimits) -> float:
    """One command after the slew limit (from ``previous``) and the clamp to +-max_volts, V.

    NaN or inf in either argument raises ValueError (``min``/``max`` would let a NaN through).
    """
    requested, previous = finite("requested", requested), finite("previous", previous)
    step = min(max(requested - previous, -limits.max_slew), limits.max_slew)
    return min(max(previous + step, -limits.max_volts), limits.max_volts)


def limit_commands(requested, limits: SafetyLimits, previous: float = 0.0) -> np.ndarray:
    """A whole command sequence after :func:`limit_command`, starting from ``previous`` V."""
    requested = as_float_array("requested", requested, ndim=1)
    sent = np.empty_like(requested)
    for k, u in enumerate(requested):
        previous = sent[k] = limit_command(float(u), previous, limits)
    return sent


def motion_trip(angle: np.ndarray, k: int, sample_rate: float, limits: SafetyLimits) -> str | None:
    """The trip reason at sample ``k`` of ``angle`` (rad), or None if position and speed are safe."""
    a = float(angle[k])
    if not limits.min_angle <= a <= limits.max_angle:
        return (f"soft position limit: angle {a:.3f} rad at sample {k} (t={k / sample_rate:.3f} s) is outside "
                f"[{limits.min_angle:.3f}, {limits.max_angle:.3f}] rad")
    j = max(0, k - limits.speed_window)
    if k > j:
        speed = (a - float(angle[j])) * sample_rate / (k - j)
        if abs(speed) > limits.max_speed:
            return (f"speed trip: {speed:.2f} rad/s at sample {k} (t={k / sample_rate:.3f} s) exceeds "
                    f"{limits.max_speed:.2f} rad/s")
    return None


# -- finding nidaqmx, its driver and the device -------------------------------------------------

def _import_nidaqmx():
    """Import and return the real nidaqmx package (tests pass a fake module instead)."""
    import nidaqmx
    import nidaqmx.constants
    import nidaqmx.errors
    import nidaqmx.system

    return nidaqmx


def hardware_status(config: DaqConfig | None = None, *, nidaqmx_module=None) -> tuple[bool, str]:
    """Whether the live rig can be opened: ``(True, description)`` or ``(False, what to do)``.

    Checks, in order, that nidaqmx imports, that the NI-DAQmx driver answers, that the device is
    connected and that it has the configured channels. Never raises.
    """
    try:
        config = DaqConfig() if config is None else config
        if not isinstance(config, DaqConfig):
            return False, f"config must be a DaqConfig, got {type(config).__name__}"
        try:
            nx = _import_nidaqmx() if nidaqmx_module is None else nidaqmx_module
        except ImportError:
            return False, INSTALL_NIDAQMX
        except Exception as exc:  # a broken install
            return False, (f"nidaqmx could not be imported ({exc}); reinstall it: "
                           f"pip install --force-reinstall gprpend[daq]")
        try:
            system = nx.system.System.local()
            version = _version_text(system.driver_version)
        except Exception as exc:
            if type(exc).__name__ == "DaqNotSupportedError":
                return False, f"NI-DAQmx does not support this operating system ({exc}); use the twin"
            return False, (f"the NI-DAQmx driver is not installed or not found ({type(exc).__name__}); "
                           f"{INSTALL_DRIVER}")
        try:
            names = list(system.devices.device_names)
        except Exception as exc:
            return False, (f"NI-DAQmx {version} could not list devices ({exc}); reconnect the board and "
                           f"restart the kernel")
        if config.device not in names:
            seen = ", ".join(names) if names else "none"
            return False, (f"NI-DAQmx {version} is installed but device {config.device!r} is not connected "
                           f"(devices seen: {seen}). Connect the NI ELVIS II+ by USB, switch on its power and "
                           f"the prototyping board, check its name in NI MAX, or pass DaqConfig(device=...)")
        device = system.devices[config.device]
        missing = _missing_channels(device, config)
        if missing:
            return False, f"device {config.device!r} has no {', '.join(missing)}; check DaqConfig's channel names"
        product = getattr(device, "product_type", "device")
        return True, f"NI-DAQmx {version}, {product} {config.device!r} ready"
    except Exception as exc:  # never let a status check crash a notebook
        return False, f"could not check the rig: {type(exc).__name__}: {exc}"


ALLOW_LIVE_ENV = "GPRPEND_ALLOW_LIVE"
"""Environment variable: ``1`` lets the notebooks' plant chooser offer the live rig (instructors
start JupyterLab with it at the rig; a students' release never sets it)."""


def live_allowed(config: DaqConfig | None = None, *, nidaqmx_module=None) -> tuple[bool, str]:
    """Whether the notebooks' plant chooser may offer the live rig: ``(True, description)`` only
    when ``GPRPEND_ALLOW_LIVE=1`` is set AND :func:`hardware_status` finds the rig; otherwise
    ``(False, why)``. Never raises; checks the variable first, so without it nidaqmx is not even
    imported. (``LiveRig(...)`` itself does not look at the variable: an instructor's deliberate
    call from Python works without it.)
    """
    value = os.environ.get(ALLOW_LIVE_ENV, "").strip()
    if value != "1":
        shown = f" (it is {value!r})" if value else ""
        return False, (f"the live rig is for instructors at the rig: start JupyterLab with {ALLOW_LIVE_ENV}=1 "
                       f"to offer it{shown}")
    return hardware_status(config, nidaqmx_module=nidaqmx_module)


def _version_text(version) -> str:
    parts = [getattr(version, f, None) for f in ("major_version", "minor_version", "update_version")]
    return ".".join(str(p) for p in parts) if None not in parts else str(version)


def _missing_channels(device, config: DaqConfig) -> list[str]:
    wanted = (("ao_physical_chans", config.command_channel), ("ci_physical_chans", config.counter),
              ("ai_physical_chans", config.fsr_channel))
    missing = []
    for collection, name in wanted:
        try:
            have = {c.lower() for c in getattr(device, collection).channel_names}
        except Exception:  # some devices do not report channels; the run will say more
            continue
        if config.physical(name).lower() not in have:
            missing.append(config.physical(name))
    return missing


# -- the rig --------------------------------------------------------------------------------------

class RigFault(RuntimeError):
    """The driver refused every attempt to set AO0 to 0 V for seconds: disable the servo drive now.
    The rig keeps trying on every later call (``run``, ``record``, ``home``, ``angle``, ``close``)
    and at Python's exit, and refuses to run until a 0 V write succeeds."""


def _check_limits(limits, config: DaqConfig) -> None:
    if not isinstance(limits, SafetyLimits):
        raise TypeError(f"limits must be a SafetyLimits, got {type(limits).__name__}")
    lo, hi = config.command_range
    if not (lo <= -limits.max_volts and limits.max_volts <= hi):
        raise ValueError(f"limits.max_volts={limits.max_volts} does not fit config.command_range="
                         f"{config.command_range} V: DAQmx refuses AO data outside the channel's range; "
                         f"widen command_range or lower max_volts")
    fastest = spec.MAX_SLEW * spec.SAMPLE_RATE  # V/s: the slew bound holds at any sample rate
    if limits.max_slew * config.sample_rate > fastest * (1 + 1e-12):
        raise ValueError(f"limits.max_slew={limits.max_slew} V per sample at config.sample_rate="
                         f"{config.sample_rate:g} Hz is {limits.max_slew * config.sample_rate:g} V/s, above the "
                         f"{fastest:g} V/s the rig allows; lower max_slew")


_OPEN_RIGS: "set[LiveRig]" = set()  # kept alive until closed: an open rig holds ctr0 and AO0's zero
_TASK_NUMBERS = itertools.count()
_ZERO_ATTEMPTS = 20  # tries to write 0 V (refused or interrupted) before a RigFault; each later call tries again
_ZERO_BACKOFF = (0.002, 0.25)  # s: the pause after the first refusal, doubling up to the second (3.3 s in all)
_CLOSE_ATTEMPTS = 5


def _at_rest(recent: list) -> bool:
    """Whether the newest counts (ticks) show a link at rest: ``_REST_SAMPLES`` of them within
    ``_REST_TICKS``."""
    return len(recent) >= _REST_SAMPLES and max(recent[-_REST_SAMPLES:]) - min(recent[-_REST_SAMPLES:]) <= _REST_TICKS


def close_all() -> None:
    """Close every LiveRig this process has open (AO0 to 0 V), also those nothing refers to any more.

    Runs at interpreter exit and before a held SIGTERM or SIGHUP ends the process.
    """
    interrupted = None
    for rig in list(_OPEN_RIGS):
        try:
            rig.close()
        except Exception as exc:
            log.error("could not set AO0 of %r to 0 V: %s", rig, exc)
        except BaseException as exc:  # noqa: B036 - a Ctrl-C held while one closed: close the others first
            interrupted = interrupted or exc
    if interrupted is not None:
        raise interrupted


atexit.register(close_all)


def _guard() -> SignalGuard:
    """The rig's signal guard: closes every rig before a fatal signal; a RigFault wins over a Ctrl-C."""
    return SignalGuard(before_fatal=close_all, keep=(RigFault,))


class _Run:
    """The tasks and samples of one run (internal)."""

    def __init__(self, n_samples: int):
        self.tasks: list = []
        self.ai = self.ci = self.ao = self.next_idle = None
        self.ao_buffered = False      # the AO task plays a buffer on the clock (else on demand)
        self.handed_over = False      # the idle counter was closed and the run's counter started
        self.offset = 0               # absolute ticks = offset + the run's counter reading
        self.last_ticks = None        # the newest absolute count known
        self.recent: list = []        # the newest absolute counts, at most _REST_SAMPLES: at rest?
        self.unrested = None          # why the coast-follow ended before the link rested, if it did
        self.ticks = np.zeros(n_samples, dtype=np.int64)
        self.got = 0                  # samples read
        self.complete = False         # every sample of a buffered generation read: AO0 is back at 0 V
        self.trip = None
        self.trip_sample = None       # the sample whose angle or speed tripped
        self.clocked = False          # the AI master (the sample clock) was started
        self.coast = 0.0              # rad the link turned after the stop, until it came to rest
        self.interrupted = None       # an exception (a KeyboardInterrupt) a driver call raised in the stop
        self.peak_command = 0.0       # V: the largest |command| this run sent to AO0
        self.last_command = None      # V: closed loop only, the last command written on demand


class LiveRig:
    """The real robotic pendulum, with the plant protocol of :mod:`gprpend.plants.base`.

    ``LiveRig(config, limits)`` checks :func:`hardware_status` and raises :class:`RigUnavailable`
    with its reason if the rig cannot be used; otherwise it sets AO0 to 0 V and starts counting the
    encoder: angle 0 is where the link is now. Use it as a context manager or call :meth:`close`.
    ``nidaqmx_module`` replaces the real nidaqmx: a
    :class:`~gprpend.plants.simulated_daq.SimulatedDevice` to rehearse, a fake to test.
    See the module docstring for the angle reference, signals, and what software cannot cover.

    Opening a LiveRig from Python is an instructor's deliberate call and works whatever the
    environment says; the notebooks' plant chooser offers the live rig only when
    :func:`live_allowed` says yes (``GPRPEND_ALLOW_LIVE=1`` and the hardware found). Closed-loop
    runs need a passed :func:`first_move_check` first (:class:`LoopSignUnchecked` otherwise).
    """

    command_unit = "V"
    can_set_state = False  # nothing but a hand moves the link; see start_at in gprpend.plants.base

    def __init__(self, config: DaqConfig | None = None, limits: SafetyLimits | None = None, *,
                 nidaqmx_module=None):
        config = DaqConfig() if config is None else config
        limits = SafetyLimits() if limits is None else limits
        if not isinstance(config, DaqConfig):
            raise TypeError(f"config must be a DaqConfig, got {type(config).__name__}")
        _check_limits(limits, config)
        ok, reason = hardware_status(config, nidaqmx_module=nidaqmx_module)
        if not ok:
            raise RigUnavailable(reason)
        self._nx = _import_nidaqmx() if nidaqmx_module is None else nidaqmx_module
        for other in list(_OPEN_RIGS):
            if other._nx is self._nx and other.config.device == config.device:
                raise RigUnavailable(f"{other!r} is still open on this device (it keeps the encoder's counter "
                                     f"reserved): use it, or close it first (gprpend.plants.daq.close_all() closes "
                                     f"every open rig)")
        self._config = config
        self._limits = limits
        self.status = reason
        self._lock = threading.RLock()
        self._tasks: list = []        # every task this rig has open
        self._refused: list = []      # tasks whose close the driver refused: closed again before anything else
        self._idle = None             # the on-demand counter that counts while no run is active
        self._idle_offset = 0         # absolute ticks = idle offset + idle reading
        self._ticks = 0               # the newest absolute count known (ticks from the reference)
        self._reference = "opened"
        self._reference_lost = None   # why counting stopped, if it did
        self._run_thread = None
        self._stop_requested = self._close_requested = False
        self._closed = False
        self._sign_checked = False    # first_move_check passed on this rig (closed loop needs it)
        self._sign_failure = None     # the last failed check's message, for the refusal
        self._ao_unsafe = None        # what AO0 may still be at, while a 0 V write has failed (else None)
        try:
            with _guard():
                try:
                    self._zero_new_task()
                    self._start_idle(None, 0)
                except Exception as exc:
                    self._close_tasks(list(self._tasks))
                    raise RigUnavailable(f"{reason}, but setting {config.physical(config.command_channel)} to 0 V "
                                         f"or starting the encoder counter failed (is the rig open in another "
                                         f"program or notebook kernel? close it there): {exc}") from exc
                _OPEN_RIGS.add(self)
        except BaseException:  # interrupted, or a Ctrl-C held during the open delivered here: undo the open
            if self in _OPEN_RIGS:
                self.close()
            else:
                self._close_tasks(list(self._tasks))
            raise

    def __repr__(self):
        state = "closed" if self._closed else "open"
        return f"LiveRig({self.config.device!r}, {state})"

    def __enter__(self) -> "LiveRig":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def driver(self):
        """The nidaqmx module this rig was opened with: the real one, or a
        :class:`~gprpend.plants.simulated_daq.SimulatedDevice` (a rehearsal), or a test's fake."""
        return self._nx

    @property
    def config(self) -> DaqConfig:
        """The :class:`DaqConfig` this rig was opened with (read-only: it sets the angle scale and sign
        that :func:`first_move_check` checked; a new config means a new LiveRig)."""
        return self._config

    @property
    def sample_rate(self) -> float:
        """Samples per second, Hz: ``config.sample_rate`` (read-only)."""
        return self._config.sample_rate

    @property
    def limits(self) -> SafetyLimits:
        """The :class:`SafetyLimits` every run obeys; assign new ones between runs (checked)."""
        return self._limits

    @limits.setter
    def limits(self, limits: SafetyLimits) -> None:
        _check_limits(limits, self.config)
        self._limits = limits

    @property
    def angle(self) -> float:
        """The link's angle now, rad, from the reference (read from the encoder's counter). A closed
        rig counts nothing: reading it raises RuntimeError."""
        self._check_open()
        if self._lock.acquire(blocking=False):  # a run in another thread: its newest reading
            try:
                if not self._closed and self._run_thread is None:
                    self._retry_zero()
                if not self._closed and self._run_thread is None and self._idle is not None:
                    with _guard():
                        self._ticks = self._read_idle()
            finally:
                self._lock.release()
        return float(self.config.ticks_to_angle(self._ticks))

    @property
    def reference(self) -> str:
        """Where angle 0 comes from: ``"opened"`` (where the link was when the rig opened) or
        ``"homed at ... rad"``; raises if counting was interrupted (home the rig again)."""
        if self._reference_lost:
            raise RuntimeError(self._reference_lost)
        return self._reference

    def home(self, angle: float = 0.0) -> None:
        """Declare that the link, wherever it is now, is at ``angle`` rad: the homing step.

        The only call that moves the angle reference, and with it the soft limits (which stay at
        their values in the new frame). Put the link where you mean by hand first, with the drive
        disabled. Homing also restores a reference lost to a counting error. ``angle`` must lie
        within +-``spec.MAX_TRAVEL`` (8 pi rad, the soft limits' own bound), ValueError otherwise.
        """
        angle = finite("angle", angle)
        if abs(angle) > spec.MAX_TRAVEL:
            raise ValueError(f"home angle must lie within +-{spec.MAX_TRAVEL:.4g} rad (four output revolutions, "
                             f"the bound of the soft limits), got {angle}")
        with self._lock:
            self._check_idle_call("home")
            with _guard():
                self._close_tasks(list(self._refused))  # one of them may hold ctr0
                if self._idle is None:
                    self._start_idle(None, 0)
                target = self.config.angle_to_ticks(angle)
                self._idle_offset += target - self._read_idle()
                self._ticks = target
            self._reference = f"homed at {angle:.6g} rad"
            self._reference_lost = None

    def reset(self, angle: float = 0.0, velocity: float = 0.0) -> None:
        """Refused: the live rig cannot move the link or set its state (``can_set_state`` is False).

        A run starts where the link is; library code uses :func:`gprpend.plants.base.start_at`.
        To declare where the link is (which moves the soft limits with it), call :meth:`home`.
        """
        raise RuntimeError("the live rig cannot set its state (can_set_state is False): runs start where the "
                           "link is. Move it by hand with the drive disabled, and call rig.home(angle) if you mean "
                           "to declare where it is (that moves the soft limits with it)")

    def stop(self) -> None:
        """Ask a run in another thread to stop (AO0 to 0 V within one driver read). Safe from any thread."""
        self._stop_requested = True

    @property
    def first_move_passed(self) -> bool:
        """True once :func:`first_move_check` has passed on this rig (since it was opened; a later
        failed check makes it False again). Closed-loop runs need it."""
        return self._sign_checked

    def require_first_move(self, what: str = "closed loop") -> None:
        """Raise :class:`LoopSignUnchecked` (``what`` refused, and how to run the check) unless
        :func:`first_move_check` passed on this rig since it was opened. Closed loop calls it, and
        so does library code that steers by the sign of the volts (``calibration.record_bounded``,
        ``play_motion``, ``calibrate_plant``, ``teach.play_command``, ``feedback.run_strategy`` and
        ``run_live`` with ``"GP feedforward"``), through :func:`gprpend.plants.base.require_first_move`."""
        self._check_open()
        if self._sign_checked:
            return
        last = (f" The last check said {self._sign_failure!r}: print its .message for what to fix."
                if self._sign_failure else "")
        raise LoopSignUnchecked(
            f"{what} refused: first_move_check has not passed on this rig since it was opened. With the "
            "link hanging free and at rest, run print(first_move_check(rig).message) (from "
            "gprpend.plants.daq): it plays a small +V then -V pulse open loop and passes only if +V moves the "
            "angle positive. With a reversed sign, feedback pushes the link away from its target until the "
            "speed trip, and a calibration steered back towards its start runs away from it." + last)

    def run(self, command=None, *, controller: Controller | None = None,
            n_samples: int | None = None) -> Recording:
        """Play ``command`` (V, one per sample) or run ``controller`` for ``n_samples`` samples.

        A closed-loop run raises :class:`LoopSignUnchecked` unless :func:`first_move_check` passed
        on this rig since it was opened. A raw playback, ``rig.run(volts)``, is always allowed: it is
        how :func:`first_move_check` itself plays its pulses (so an instructor's own call plays
        whatever the sign). The library's open-loop paths that play volts meant for +V raising the
        angle (``teach.play_command``, ``feedback.run_strategy``/``run_live`` with ``"GP
        feedforward"``, the calibration's) call :meth:`require_first_move` first.
        """
        cmd, n = drive_plan(command, controller, n_samples)
        self._check_open()
        if cmd is None:
            self.require_first_move("closed loop")
        if cmd is not None:
            sent = limit_commands(cmd, self.limits)
            return self._operate(lambda guard: self._playback(guard, sent, cmd, "playback", monitor=True))
        return self._operate(lambda guard: self._closed_loop(guard, controller, n))

    def record(self, n_samples: int) -> Recording:
        """A teaching session: hold 0 V on AO0 and record encoder and FSR for ``n_samples`` samples.

        Position and speed trips are not armed: the output is already 0 V, which is all a trip
        could do, and a teacher's push must not abort the session.
        """
        _positive_int("n_samples", n_samples)
        self._check_open()
        zeros = np.zeros(int(n_samples))
        return self._operate(lambda guard: self._playback(guard, zeros, zeros, "teach", monitor=False))

    def close(self) -> None:
        """Set AO0 to 0 V, stop counting and release the rig (safe to call twice, from any thread).

        No run is allowed after the first call; a run active in another thread is stopped first. If
        the 0 V write fails, the rig stays known to the exit hook, which tries again when Python
        exits (and so does a second ``close()``).
        """
        if self._run_thread is threading.current_thread():  # from inside a run (a controller)
            self._stop_requested = self._close_requested = True
            log.warning("close() called from inside a run: the run stops now, and the rig closes (AO0 to 0 V) "
                        "as soon as it has")
            return
        if self._run_thread is not None:
            self._stop_requested = True
        with self._lock:
            if self._closed and self not in _OPEN_RIGS:
                return
            self._closed = True
            with _guard():  # a RigFault raised inside it wins over a signal held meanwhile
                self._close_tasks(list(self._refused))  # one of them may hold AO0
                fault = self._zero(_Run(0))
                self._idle = None
                self._close_tasks(list(self._tasks))
                self._close_tasks(list(self._refused))  # a last try for a close refused just now
                if fault is not None:
                    raise fault
            _OPEN_RIGS.discard(self)

    def wiring(self) -> dict:
        """Where each signal goes, as the driver names it: AO, the encoder's A and B inputs, AI.

        The encoder terminals come from NI-DAQmx itself (``ci_encoder_a_input_term`` and
        ``..._b_input_term`` of a counter channel), so they are right for whatever board is used.
        """
        self._check_open()
        cfg = self.config
        out = {"command": f"{cfg.physical(cfg.command_channel)} (and AGND) -> servo drive command input",
               "fsr": f"{cfg.physical(cfg.fsr_channel)} ({cfg.fsr_terminal}) <- FSR divider"}
        with self._lock, _guard():
            tasks = []
            try:
                channel = self._counter_task(tasks, "terminals").ci_channels[0]
                out["encoder_a"] = str(channel.ci_encoder_a_input_term)
                out["encoder_b"] = str(channel.ci_encoder_b_input_term)
            except Exception as exc:
                log.warning("could not ask NI-DAQmx for the encoder terminals: %s", exc)
                out["encoder_a"] = out["encoder_b"] = (f"{cfg.physical(cfg.counter)} A/B inputs "
                                                       f"(NI MAX > Device Pinouts)")
            finally:
                self._close_tasks(tasks)
        return out

    # -- internals: checks and tasks ------------------------------------------------------------
    def _check_open(self):
        if self._closed:
            raise RuntimeError("this LiveRig is closed; open a new one")

    def _check_idle_call(self, what: str) -> None:
        self._check_open()
        if self._run_thread is not None:
            raise RuntimeError(f"{what}() while a run is active")
        self._retry_zero()

    def _retry_zero(self) -> None:
        """If an earlier 0 V write failed, try again now (holding the lock); RigFault if it fails again."""
        if self._ao_unsafe is None:
            return
        with _guard():  # raised inside: a RigFault wins over a signal held meanwhile
            fault = self._zero(_Run(0))
            if fault is not None:
                raise fault

    def _task(self, tasks: list, role: str):
        """A new task, remembered in ``tasks`` and by the rig the moment it exists."""
        # a fresh name each time: DAQmx refuses a second task of a name that was never cleared
        task = self._nx.Task(f"gprpend_{role}_{next(_TASK_NUMBERS)}")
        tasks.append(task)
        self._tasks.append(task)
        return task

    def _close_tasks(self, tasks: list, run: "_Run | None" = None) -> None:
        """Close each task (last first), retrying one whose close was interrupted; forget them (here,
        in the rig's list and in ``run``'s, so that nothing is closed twice)."""
        for task in reversed(list(tasks)):
            for _attempt in range(_CLOSE_ATTEMPTS):
                try:
                    task.close()  # closing stops the task; AO holds its last value
                    if task in self._refused:
                        self._refused.remove(task)
                    break
                except Exception as exc:  # refused: it may still reserve its channel; try again later
                    log.error("could not close DAQmx task %r (closed again before the next operation): %s",
                              task, exc)
                    if task not in self._refused:
                        self._refused.append(task)
                    break
                except BaseException as exc:  # noqa: B036 - interrupted inside the driver: close again
                    log.warning("closing DAQmx task %r was interrupted (%r): closing it again", task, exc)
            else:
                log.critical("DAQmx task %r could not be closed", task)
            for owner in (tasks, self._tasks, run.tasks if run is not None else []):
                if task in owner:
                    owner.remove(task)

    def _counter_task(self, tasks: list, role: str):
        c, cfg = self._constants(), self.config
        task = self._task(tasks, role)
        task.ci_channels.add_ci_ang_encoder_chan(
            cfg.physical(cfg.counter), decoding_type=c.EncoderType.X_4, units=c.AngleUnits.TICKS,
            pulses_per_rev=cfg.pulses_per_rev, initial_angle=0.0)
        return task

    def _ai_task(self, tasks):
        c, cfg = self._constants(), self.config
        task = self._task(tasks, "fsr")
        task.ai_channels.add_ai_voltage_chan(
            cfg.physical(cfg.fsr_channel), terminal_config=getattr(c.TerminalConfiguration, cfg.fsr_terminal),
            min_val=cfg.fsr_range[0], max_val=cfg.fsr_range[1])
        return task

    def _ao_task(self, tasks, role="command"):
        cfg = self.config
        task = self._task(tasks, role)
        task.ao_channels.add_ao_voltage_chan(cfg.physical(cfg.command_channel),
                                             min_val=cfg.command_range[0], max_val=cfg.command_range[1])
        return task

    def _constants(self):
        return self._nx.constants

    # -- internals: the count between runs ------------------------------------------------------
    def _start_idle(self, task, offset: int) -> None:
        """Start ``task`` (a counter made by :meth:`_counter_task`, or a new one) as the idle counter."""
        if task is None:
            task = self._counter_task([], "idle")
        task.start()
        self._idle, self._idle_offset = task, int(offset)

    def _read_idle(self) -> int:
        """The absolute count now, ticks, from the idle counter."""
        return self._idle_offset + int(round(float(self._idle.read())))

    # -- internals: a run -----------------------------------------------------------------------
    def _operate(self, body) -> Recording:
        """Run ``body(guard)`` holding the rig and the signals; raise RigTripped if it stopped early."""
        with self._lock:
            self._check_open()
            if self._run_thread is not None:
                raise RuntimeError("a run is already active: a controller cannot start another run")
            self._retry_zero()
            if self._reference_lost:
                raise RuntimeError(f"{self._reference_lost}; call rig.home(angle) to set a new reference")
            try:  # set inside the try: an interrupt landing anywhere from here on clears it
                self._run_thread = threading.current_thread()
                self._stop_requested = False
                with _guard() as guard:
                    try:
                        self._close_tasks(list(self._refused))
                        rec = body(guard)
                    finally:  # before the guard delivers a signal that may close every rig and exit
                        self._run_thread = None
            finally:
                self._run_thread = None
                if self._close_requested:
                    self._close_requested = False
                    self.close()
        if rec.metadata["trip"] is not None:
            raise RigTripped(rec.metadata["trip"], rec)
        return rec

    def _poll(self, guard) -> None:
        guard.check()
        if self._stop_requested:
            raise Interrupted(None)

    def _hand_over_in(self, run: _Run, check_limits: bool) -> None:
        """Read the idle counter twice; refuse to start while the link moves (the ticks of the
        hand-over would be lost) or outside the soft limits; else start the run's counter."""
        before = self._read_idle()
        run.last_ticks = start = self._read_idle()
        if abs(start - before) > _REST_TICKS:
            turned = math.degrees(abs(float(self.config.ticks_to_angle(start - before))))
            run.trip = (f"not started: the link is moving ({abs(start - before)} ticks, {turned:.2f} deg, between "
                        f"two reads of the encoder's counter, more than the {_REST_TICKS} allowed): handing the "
                        f"count over to the run's counter on the move would lose ticks, and the soft limits with "
                        f"them. Wait until it rests (or hold it still) and run again")
            return
        if check_limits:
            a = float(self.config.ticks_to_angle(start))
            lim = self.limits
            if not lim.min_angle <= a <= lim.max_angle:
                run.trip = (f"not started: the link is at {a:.3f} rad, outside the soft limits [{lim.min_angle:.3f}, "
                            f"{lim.max_angle:.3f}] rad; move it back by hand with the drive disabled")
                return
        self._close_tasks([self._idle])
        self._idle = None
        run.handed_over = True  # from here until the hand-over back, the run's counter counts
        run.offset = start
        run.ci.start()

    def _hand_over_out(self, run: _Run) -> None:
        """Read the run's counter one last time, close it and start the idle counter from its count."""
        if not run.handed_over:
            return
        if run.ci is not None:
            try:  # samples latched since the last read (the clock runs on): the newest count
                waiting = run.ci.in_stream.avail_samp_per_chan
                if waiting:
                    raw = run.ci.read(number_of_samples_per_channel=waiting, timeout=_TIMEOUT_MARGIN)
                    run.last_ticks = run.offset + int(round(float(raw[-1])))
                    if run.clocked:
                        run.recent = (run.recent + [run.offset + int(v) for v in
                                                    np.rint(np.asarray(raw, dtype=float))])[-_REST_SAMPLES:]
            except BaseException as exc:  # noqa: B036 - best effort: the hand-over goes on
                run.interrupted = run.interrupted or (None if isinstance(exc, Exception) else exc)
                log.warning("could not read the encoder's last samples: %r", exc)
        self._close_tasks([run.ci], run)
        self._ticks = run.last_ticks
        if run.clocked and not _at_rest(run.recent) and not self._reference_lost:
            why = run.unrested or "the link was still moving"
            self._reference_lost = (f"the count was handed back to the idle counter with the link still moving "
                                    f"({why}): the ticks of the hand-over were not counted, so the angle and the "
                                    f"soft limits may be off by a few hundredths of a rad")
            log.critical(self._reference_lost)
        failed = None
        for task in (run.next_idle, run.next_idle, None, None):  # the counter made for this, else a new one
            if task is not None and task not in run.tasks:  # closed after a failed start
                continue
            try:
                self._start_idle(task, run.last_ticks)
                if task is not None:
                    run.tasks.remove(task)  # the rig's now, not the run's
                break
            except Exception as exc:
                failed = failed or f"the driver refused ({exc})"
                log.error("could not restart the idle encoder counter: %s", exc)
                if task is not None:
                    self._close_tasks([task], run)
            except BaseException as exc:  # noqa: B036 - interrupted inside the driver: try again
                failed = failed or f"it was interrupted ({exc!r})"
                run.interrupted = run.interrupted or exc
                log.warning("restarting the idle encoder counter was interrupted (%r): again", exc)
        else:
            self._reference_lost = ("the encoder is no longer counted between runs (its counter could not be "
                                    "restarted): the soft limits are not absolute any more")
            log.critical(self._reference_lost)
            return self._close_spare_idle(run)
        if failed is not None:  # it counts again, but not what the link did while it did not
            self._reference_lost = (f"the encoder's counter did not restart at once after a run ({failed}): the "
                                    f"ticks in between were not counted, so the angle and the soft limits may be "
                                    f"off")
            log.critical(self._reference_lost)
        self._close_spare_idle(run)

    def _close_spare_idle(self, run: _Run) -> None:
        """Close the counter made for the hand-over back if it did not become the idle counter."""
        if self._idle is not run.next_idle and run.next_idle is not None:
            self._close_tasks([run.next_idle], run)

    def _zero(self, run: _Run):
        """Set AO0 to 0 V through the run's AO task (the one that owns AO0), else through a new task.

        Retries up to ``_ZERO_ATTEMPTS`` times: at once after an interrupted write, after a pause
        doubling from 2 ms to 0.25 s after a refusal (about 3.3 s of refusals in all, so a USB hiccup
        passes). Returns None once AO0 is at 0 V, or a RigFault that says what AO0 may still be at
        (logged critical); the rig then remembers it and tries again on every later call.
        """
        owner, refusals = run.ao, []
        pause = _ZERO_BACKOFF[0]
        sample_timing = self._constants().SampleTimingType
        for _attempt in range(_ZERO_ATTEMPTS):
            try:
                if owner is not None:
                    if run.ao_buffered:  # a generation playing: stop it, then write on demand
                        owner.stop()
                        owner.timing.samp_timing_type = sample_timing.ON_DEMAND
                        run.ao_buffered = False
                    owner.write(0.0, auto_start=True)
                else:
                    self._zero_new_task()
                if self._ao_unsafe is not None:
                    log.critical("AO0 is at 0 V again, after %d more attempts (it was %s)", len(refusals) + 1,
                                 self._ao_unsafe)
                self._ao_unsafe = None
                return None
            except Exception as exc:  # the driver refused: drop the owner and write through a new task
                refusals.append(exc)
                log.error("setting AO0 to 0 V failed (%s); trying again in %.0f ms", exc, 1000 * pause)
                if owner is not None:
                    self._close_tasks([owner], run)
                    owner = run.ao = None
                time.sleep(pause)
                pause = min(2 * pause, _ZERO_BACKOFF[1])
            except BaseException as exc:  # noqa: B036 - interrupted inside the driver: write again
                log.warning("setting AO0 to 0 V was interrupted (%r): writing again", exc)
        if run.last_command is not None:
            holding = f"{run.last_command:+.2f} V, the last command written"
        elif run.peak_command:
            holding = f"any value the run was playing, up to {run.peak_command:.2f} V either way"
        else:
            holding = self._ao_unsafe or "the last command of the last run"
        self._ao_unsafe = holding
        last = f"{len(refusals)} refusals, the last: {refusals[-1]}" if refusals else "every write interrupted"
        fault = RigFault(f"AO0 could NOT be set to 0 V after {_ZERO_ATTEMPTS} attempts ({last}). AO0 may still be "
                         f"at {holding}, and nothing is watching the link: DISABLE THE SERVO DRIVE NOW (its enable "
                         f"switch or e-stop). Then check the USB cable and NI MAX. Every later call on this rig "
                         f"(run, home, angle, close) and Python's exit try 0 V again; no run starts until one works")
        log.critical(str(fault))
        return fault

    def _zero_new_task(self) -> None:
        """Set AO0 to 0 V with a short on-demand task (the output holds 0 V after it closes)."""
        tasks = []
        try:
            self._ao_task(tasks, "zero").write(0.0, auto_start=True)
        finally:
            self._close_tasks(tasks)

    def _stop(self, run: _Run, n_kept: int, guard):
        """The end of every run, whatever happened: AO0 to 0 V, the counter handed back, FSR read,
        every task of the run closed. Never interrupted (the guard holds signals). Returns a
        RigFault if AO0 could not be zeroed, else None, and the FSR samples."""
        fault = None
        if run.ao is not None and not run.complete:  # AO0 may be driving: zero first
            fault = self._zero(run)
        self._follow_coast(run, guard)  # every run: the count is handed back with the link at rest
        self._hand_over_out(run)
        if run.ao is not None and run.complete:  # the buffer's last sample already returned AO0 to 0 V
            fault = self._zero(run)
        fsr = np.zeros(n_kept)
        if run.ai is not None and n_kept:
            try:
                fsr[:] = run.ai.read(number_of_samples_per_channel=n_kept, timeout=_TIMEOUT_MARGIN)
            except BaseException as exc:  # noqa: B036 - best effort: the stop goes on
                run.interrupted = run.interrupted or (None if isinstance(exc, Exception) else exc)
                log.warning("could not read the force sensor's samples: %r", exc)
        self._close_tasks(run.tasks)
        return fault, fsr

    def _follow_coast(self, run: _Run, guard) -> None:
        """After a stop, keep reading the run's counter until the link rests (the last
        ``_REST_SAMPLES`` within ``_REST_TICKS``) or ``_COAST_SECONDS`` pass, so that the hand-over
        to the idle counter loses no coasting motion. The run's own last samples count: a run that
        ended at rest hands over after one more read. Another signal (or an interrupted or failed
        read) shortens the follow to ``_REST_SAMPLES`` more samples (50 ms at 500 Hz), enough to
        tell a link at rest from one still turning; ``run.unrested`` says why a follow ended
        without rest, and the hand-over then marks the reference lost."""
        if not (run.handed_over and run.clocked):
            return
        start, signals = run.last_ticks, len(guard.received)
        budget = int(_COAST_SECONDS * self.config.sample_rate)
        run.recent = [int(v) for v in run.ticks[max(0, run.got - _REST_SAMPLES):run.got]]
        why, failures, reads = None, 0, 0  # why the follow was shortened; failed and good reads
        while not (reads and _at_rest(run.recent)):
            if why is None and len(guard.received) != signals:
                why = f"a second {signal_name(guard.received[-1])} ended the follow"
                budget = min(budget, _REST_SAMPLES)
            if budget <= 0:
                run.unrested = why or (f"it was still turning {_COAST_SECONDS:g} s after the stop" + (
                    f"; AO0 could not be set to 0 V: it may be at {self._ao_unsafe}" if self._ao_unsafe else ""))
                break
            try:
                waiting = run.ci.in_stream.avail_samp_per_chan
                m = min(max(int(waiting), 1), budget)
                raw = run.ci.read(number_of_samples_per_channel=m, timeout=m / self.config.sample_rate
                                  + _TIMEOUT_MARGIN)
            except BaseException as exc:  # noqa: B036 - best effort: the stop goes on
                run.interrupted = run.interrupted or (None if isinstance(exc, Exception) else exc)
                log.warning("could not follow the link after the stop: %r", exc)
                failures += 1
                if why is None:
                    why = f"reading the encoder's counter failed ({exc!r})"
                    budget = min(budget, _REST_SAMPLES)
                if failures > 3:
                    run.unrested = why
                    break
                continue
            run.recent = (run.recent + [run.offset + int(v) for v in np.rint(np.asarray(raw, dtype=float))])
            run.recent = run.recent[-_REST_SAMPLES:]
            run.last_ticks = run.recent[-1]
            budget -= m
            reads += 1
        run.coast = float(self.config.ticks_to_angle(run.last_ticks - start))

    def _finish(self, run: _Run, failure, n: int, sent, mode: str, guard, **extra) -> Recording:
        """Stop, then the Recording of the samples read (raising ``failure`` or a RigFault if any)."""
        kept = min(run.got, n)
        lost_before = self._reference_lost
        fault, fsr = self._stop(run, kept, guard)
        if run.trip is not None and self._reference_lost and not lost_before:
            run.trip += f"; and {self._reference_lost}: call rig.home(angle) before the next run"
        if fault is not None:
            raise fault from failure
        if failure is not None:
            raise failure
        if run.interrupted is not None:  # a driver call of the stop was interrupted: now AO0 is at 0 V
            raise run.interrupted
        if kept == 0:  # nothing was read: the one sample known, where the link was
            return self._recording(np.array([run.last_ticks if run.last_ticks is not None else self._ticks]),
                                   np.zeros(1), np.zeros(1), mode, trip=run.trip, trip_sample=None,
                                   coast=run.coast, **extra)
        return self._recording(run.ticks[:kept], fsr, sent[:kept], mode, trip=run.trip, trip_sample=run.trip_sample,
                               coast=run.coast, **extra)

    def _read_counter(self, run: _Run, most: int) -> tuple[int, int]:
        """Read whatever the run's counter has (at least one sample, at most ``most``): (first, end)."""
        waiting = run.ci.in_stream.avail_samp_per_chan
        m = min(max(int(waiting), 1), most)
        raw = run.ci.read(number_of_samples_per_channel=m, timeout=m / self.config.sample_rate + _TIMEOUT_MARGIN)
        first = run.got
        run.ticks[first:first + m] = run.offset + np.rint(np.asarray(raw, dtype=float)).astype(np.int64)
        run.got += m
        run.last_ticks = int(run.ticks[run.got - 1])
        return first, run.got

    def _input_tasks(self, run: _Run, n: int) -> None:
        """The run's AI master (onboard clock) and counter (on its clock), continuous, with buffers for
        the ``n`` samples of the run and a coast after it (the loop keeps the counter's drained)."""
        c, cfg = self._constants(), self.config
        rate, continuous = cfg.sample_rate, c.AcquisitionType.CONTINUOUS
        buffer = n + int(2 * _COAST_SECONDS * rate)
        run.ai = self._ai_task(run.tasks)
        run.ai.timing.cfg_samp_clk_timing(rate, sample_mode=continuous, samps_per_chan=buffer)
        run.ci = self._counter_task(run.tasks, "encoder")
        run.ci.timing.cfg_samp_clk_timing(rate, source=cfg.clock_source, sample_mode=continuous,
                                          samps_per_chan=buffer)

    def _playback(self, guard, sent: np.ndarray, requested: np.ndarray, mode: str, monitor: bool) -> Recording:
        """Buffered, hardware-timed playback of ``sent`` (already limited) on the shared AI clock.

        The clock runs ``n + 1`` ticks: the extra last AO sample returns AO0 to 0 V on the clock,
        and the extra AI/CI sample is dropped, so the Recording has exactly ``n`` samples.
        """
        c, cfg = self._constants(), self.config
        n = len(sent)
        total = n + 1
        rate = cfg.sample_rate
        run, failure = _Run(total), None
        angle = np.zeros(total)
        try:
            self._input_tasks(run, total)
            ao = self._ao_task(run.tasks)
            ao.timing.cfg_samp_clk_timing(rate, source=cfg.clock_source, sample_mode=c.AcquisitionType.FINITE,
                                          samps_per_chan=total)
            ao.write(np.append(sent, 0.0), auto_start=False)
            run.next_idle = self._counter_task(run.tasks, "idle")
            self._poll(guard)
            self._hand_over_in(run, check_limits=monitor)
            if run.trip is None:
                run.ao, run.ao_buffered = ao, True  # from here on the stop zeroes AO0 through it
                run.peak_command = float(np.max(np.abs(sent)))
                ao.start()
                run.ai.start()  # last: its sample clock starts everything
                run.clocked = True  # (a refused start started no clock: nothing moved, nothing to follow)
                while run.got < total:
                    first, end = self._read_counter(run, total - run.got)
                    angle[first:end] = cfg.ticks_to_angle(run.ticks[first:end])
                    if monitor:
                        for k in range(first, min(end, n)):
                            run.trip = motion_trip(angle, k, rate, self.limits)
                            if run.trip is not None:
                                run.trip_sample = k
                                break
                        if run.trip is not None:
                            break
                    self._poll(guard)
                run.complete = run.got == total
        except Interrupted as exc:
            run.trip = f"stopped by {signal_name(exc.signum)}"
        except BaseException as exc:  # noqa: B036 - stopped by an error: AO0 to 0 V, then raise it
            failure = exc
        limited = int(np.count_nonzero(sent[:min(run.got, n)] != requested[:min(run.got, n)]))
        return self._finish(run, failure, n, sent, mode, guard, commands_limited=limited)

    def _closed_loop(self, guard, controller: Controller, n: int) -> Recording:
        """AI and CI on the hardware clock; each cycle reads what has arrived, then writes one command.

        AO is written on demand (USB boards such as the ELVIS II+ do not support hardware-timed
        single-point output). The controller is called for every sample read, in order; the command
        from the newest is limited and written. A cycle that read more than one sample is *late*.
        """
        cfg, limits = self.config, self.limits
        rate = cfg.sample_rate
        run, failure = _Run(n), None
        angle = np.zeros(n)
        sent = np.zeros(n)
        cycles = late = limited = 0
        previous = 0.0
        try:
            ao = self._ao_task(run.tasks)
            self._input_tasks(run, n)
            run.next_idle = self._counter_task(run.tasks, "idle")
            self._poll(guard)
            self._hand_over_in(run, check_limits=True)
            if run.trip is None:
                run.ao = ao  # from here on the stop zeroes AO0 through it
                ao.start()  # on demand: each write goes out at once
                run.ai.start()
                run.clocked = True
                while run.got < n:
                    first, end = self._read_counter(run, n - run.got)
                    angle[first:end] = cfg.ticks_to_angle(run.ticks[first:end])
                    sent[first:end] = previous
                    for k in range(first, end):
                        run.trip = motion_trip(angle, k, rate, limits)
                        if run.trip is not None:
                            run.trip_sample = k
                            break
                    if run.trip is not None:
                        break
                    self._poll(guard)
                    cycles += 1
                    late += end - first > 1
                    if end - first > limits.max_lag * rate:
                        run.trip = (f"closed loop fell {end - first} samples ({1000 * (end - first) / rate:.0f} ms) "
                                    f"behind the clock at sample {end - 1} (max_lag {1000 * limits.max_lag:.0f} ms): "
                                    f"its angles are stale")
                        break
                    for k in range(first, end):
                        requested = guard.call(controller_output, controller, k, k / rate, float(angle[k]))
                    u = limit_command(requested, previous, limits)
                    limited += u != requested
                    run.last_command = u  # before the write: an interrupted write may have gone out
                    ao.write(u, auto_start=False)
                    sent[end - 1] = previous = u
        except Interrupted as exc:
            run.trip = f"stopped by {signal_name(exc.signum)}"
        except BaseException as exc:  # noqa: B036 - stopped by an error: AO0 to 0 V, then raise it
            failure = exc
        if late:
            log.info("closed loop: %d samples in %d command updates, %d of them covering more than one sample",
                     min(run.got, n), cycles, late)
        return self._finish(run, failure, n, sent, "closed_loop", guard, commands_limited=int(limited),
                            late_cycles=late, cycles=cycles, command_timing="on demand, after the newest sample read")

    def _recording(self, ticks, fsr, sent, mode, **extra) -> Recording:
        cfg = self.config
        counts = cfg.encoder_sign * np.asarray(ticks, dtype=np.int64)
        params = {"daq": dataclasses.asdict(cfg), "limits": dataclasses.asdict(self.limits),
                  "counts_per_output_rev": cfg.counts_per_output_rev}
        meta = base_metadata("live_rig", cfg.sample_rate, params, live=True, command_unit="V", mode=mode,
                             reference=self._reference, driver=getattr(self._nx, "__name__", type(self._nx).__name__),
                             **extra)
        return Recording(t=np.arange(len(sent)) / cfg.sample_rate, angle=cfg.ticks_to_angle(ticks), command=sent,
                         counts=counts, fsr=fsr, metadata=meta)

# -- the first "does it move" check ---------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FirstMoveResult:
    """What :func:`first_move_check` saw: encoder counts moved by the + and - pulses (in the angle's
    sign), whether both pulses moved the link, whether the check passed (+V moved the angle
    positive and -V negative), the message to print, and the recording of the check."""

    counts_positive: int
    counts_negative: int
    moved: bool
    message: str
    recording: Recording
    passed: bool = False


def first_move_check(rig: LiveRig, volts: float = 0.5, ramp: float = 0.25, hold: float = 0.2,
                     rest: float = 0.5, min_counts: int = 4) -> FirstMoveResult:
    """Send a small, slow +volts then -volts pulse; pass only if +V moved the angle positive and -V
    negative, the package's target polarity (``spec.POLARITY``).

    The waveform (``rest`` s at 0 V, a ``ramp`` s ramp to ``+volts``, ``hold`` s, a ramp back,
    ``rest`` s, then the same with ``-volts``, 2.9 s with the defaults) is played open loop with
    the rig's safety limits armed. On the twin's numbers the defaults turn the link about +30 deg
    and then -47 deg at 2.4 rad/s at most (1 V for 0.5 s would run it to the speed trip); a rig
    whose friction holds it at 0.5 V says "no motion" and asks for more volts. A pulse "moved" the
    link if its counts changed by at least ``min_counts`` (4 = one encoder pulse with X4 decoding).
    A pass lets the rig run closed loop (:attr:`LiveRig.first_move_passed`); any other outcome
    refuses closed loop until a check passes. The message says what to fix: on a reversed sign,
    the drive's polarity (in the wiring: the link visibly turns counter-clockwise at +V) or the
    encoder's (``DaqConfig(encoder_sign=...)``: the link turns clockwise at +V but reads
    negative). The software cannot see which way the link turns, only what the encoder reads:
    watch the link during the + pulse (both reversed at once reads right and passes, but pushes
    then read positive). Nor can it see the angle's scale: the message gives the degrees each pulse
    turned by the encoder's count, for the operator to compare by eye with the link (a wrong
    ``pulses_per_rev``, ``encoder_on`` or ``gear_ratio`` scales every soft limit and the speed trip).
    """
    if not isinstance(rig, LiveRig):
        raise TypeError(f"rig must be a LiveRig, got {type(rig).__name__}")
    volts = positive("volts", volts)
    if volts > rig.limits.max_volts:
        raise ValueError(f"volts={volts} exceeds the rig's max_volts={rig.limits.max_volts}")
    ramp, hold, rest = positive("ramp", ramp), positive("hold", hold), positive("rest", rest)
    _positive_int("min_counts", min_counts)
    rate = rig.sample_rate
    knots_t = np.cumsum([0, rest, ramp, hold, ramp, rest, ramp, hold, ramp, rest])
    knots_v = np.array([0, 0, 1, 1, 0, 0, -1, -1, 0, 0]) * volts
    n = int(round(knots_t[-1] * rate)) + 1
    command = np.interp(np.arange(n) / rate, knots_t, knots_v)
    rig._sign_checked = False  # a check in progress (or one that trips) is no pass
    rec = rig.run(command)
    middle = int(round(knots_t[5] * rate))  # end of the rest after the + pulse
    counts = rec.counts
    up = int(counts[middle] - counts[0])
    down = int(counts[-1] - counts[middle])
    moved = abs(up) >= min_counts and abs(down) >= min_counts
    passed = moved and up > 0 > down
    deg = 360.0 / rig.config.counts_per_output_rev
    sign = rig.config.encoder_sign
    seen = (f"+{volts:g} V moved the angle {up:+d} counts ({up * deg:+.1f} deg), "
            f"-{volts:g} V {down:+d} counts ({down * deg:+.1f} deg)")
    fsr = f"FSR read {rec.fsr.min():.2f}..{rec.fsr.max():.2f} V (about 0 V when untouched)"
    cfg = rig.config
    scale = (f"Check by eye that the link really turned about {abs(up * deg):.0f} deg and then "
             f"{abs(down * deg):.0f} deg back: if it turned much more or less, the angle scale is wrong "
             f"(pulses_per_rev={cfg.pulses_per_rev}, encoder_on={cfg.encoder_on!r}"
             f"{f', gear_ratio={cfg.gear_ratio:g}' if cfg.encoder_on == 'motor' else ''}; the package's "
             f"gear_ratio is an estimate) and every soft limit and the speed trip are off by the same "
             f"factor: close the rig and fix DaqConfig.")
    if passed:
        message = (f"OK: {seen}: +V reads positive, closed loop allowed. Check by eye that the link turned "
                   f"clockwise (seen from the front) at +{volts:g} V: if it turned counter-clockwise, the drive "
                   f"AND the encoder are both reversed; reverse the drive's polarity in the wiring and set "
                   f"DaqConfig(encoder_sign={-sign}). {scale} {fsr}.")
    elif moved and up < 0 < down:
        message = (f"REVERSED: {seen}: +V reads negative, so feedback would push the link away from its target; "
                   f"closed loop stays refused. Run the check again and watch the link at +{volts:g} V. If it "
                   f"turns clockwise (seen from the front), the encoder reads backwards: close the rig and open it "
                   f"with DaqConfig(encoder_sign={-sign}) (in a notebook: plant_chooser(rig_config=...)). If it "
                   f"turns counter-clockwise, the drive's polarity is reversed: fix it in the wiring (the drive's "
                   f"command input + and -), keep encoder_sign={sign}. {scale} {fsr}.")
    elif moved:
        message = (f"moved, but the same way for both signs: {seen}. Check that AO0 drives the command input "
                   f"(not an enable or a speed-limit input) and that the link is not resting on a stop. {fsr}.")
    else:
        wiring = rig.wiring()
        message = (f"no motion detected: {seen}. Check that the servo drive is powered and enabled, that "
                   f"{rig.config.physical(rig.config.command_channel)} and AGND go to the drive's command input, "
                   f"that the encoder's A and B go to {wiring['encoder_a']} and {wiring['encoder_b']} "
                   f"with its 5 V and ground, and if all that is right, try a larger "
                   f"volts: gear friction may hold the link at {volts:g} V. {fsr}.")
    rig._sign_checked = passed
    rig._sign_failure = None if passed else message.split(":")[0]
    return FirstMoveResult(up, down, moved, message, rec, passed)


def require_start(rig: LiveRig, angle: float = 0.0, tolerance: float = math.radians(5.0)) -> str:
    """Check, before a run whose reference is absolute (a PD along a motion that starts at
    ``angle`` rad), that the link is within ``tolerance`` rad of ``angle``; return a line saying
    where it is, or raise :class:`RigNotAtStart` saying how far off it is and what to do.

    The live rig starts every run where the link is. A PD whose desired motion starts elsewhere
    sees that whole offset as error from the first sample: one turn off (a coast after a trip)
    is 6.3 rad of error, the clamp at once. Nothing is played; AO0 stays at 0 V.
    """
    if not isinstance(rig, LiveRig):
        raise TypeError(f"rig must be a LiveRig, got {type(rig).__name__}")
    angle, tolerance = finite("angle", angle), positive("tolerance", tolerance)
    now = rig.angle
    off = now - angle
    where = f"the link is at {math.degrees(now):+.1f} deg, {math.degrees(off):+.1f} deg from the run's start"
    if abs(off) > tolerance:
        turns = off / (2 * math.pi)
        hint = (f" (about {turns:+.0f} turn{'s' if abs(round(turns)) != 1 else ''}: it coasted or was turned "
                f"round)" if abs(turns) >= 0.75 else "")
        raise RigNotAtStart(f"not started: {where}{hint}, more than the {math.degrees(tolerance):.0f} deg allowed. "
                            f"Disable the drive, turn the link back by hand (the encoder counts it) until "
                            f"rig.angle reads {angle:+.3f} rad, re-enable, and run again. Only if it hangs at "
                            f"rest where you mean the start to be, call rig.home({angle:g}) (the soft limits "
                            f"move with it).")
    return f"{where}: OK to start."
