"""The plant protocol: one way to drive the simulated pendulum, the rig's twin and the live rig.

Every plant samples at a fixed ``sample_rate`` (Hz) and is driven one of two ways:

- **open loop**: ``plant.run(command)`` plays a precomputed command sequence, one value per
  sample under a zero-order hold;
- **closed loop**: ``plant.run(controller=c, n_samples=n)`` calls ``c(k, t, angle)`` once per
  sample with the sample index ``k``, time ``t`` (s) and the angle just measured (rad), and
  applies the returned command during that sample.

Timing convention, the same for all plants: ``recording.angle[k]`` is measured at ``t[k]``, before
``command[k]`` is applied over ``[t[k], t[k] + 1/sample_rate)``. A plant with actuation delay (the
rig's DAQ) applies it inside that convention, so the Recording always pairs the command that was
*sent* at sample k with the angle *measured* at sample k.

A plant keeps its physical state between runs, like real hardware. A plant declares
``can_set_state``: True when ``reset()`` can put it at rest (or moving) at a given angle (the
simulated pendulum, the twin), False when it cannot (the live rig: nothing but a hand moves the link,
and its soft limits count from a fixed reference). Library code that wants a run to start from an
angle calls :func:`start_at`, which asks the plant instead of calling ``reset`` and hoping.

A plant that cannot set its state may also have a polarity check that must pass before library
code drives it along a plan that assumes +V raises the angle (the live rig's
:func:`~gprpend.plants.daq.first_move_check`): it has ``first_move_passed`` and
``require_first_move(what)``, and library code calls :func:`require_first_move` first.
"""

from __future__ import annotations

from typing import Callable, Protocol, runtime_checkable

import numpy as np

from gprpend.checks import as_float_array, finite, integer
from gprpend.recording import Recording

Controller = Callable[[int, float, float], float]
"""A closed-loop controller: ``controller(k, t, angle) -> command`` (units of the plant's command)."""


@runtime_checkable
class Plant(Protocol):
    """What every plant provides (see the module docstring)."""

    sample_rate: float
    command_unit: str
    can_set_state: bool

    def reset(self, angle: float = 0.0, velocity: float = 0.0) -> None:
        """Put the plant at rest (or at ``velocity`` rad/s) at ``angle`` rad (only if ``can_set_state``)."""

    def run(self, command=None, *, controller: Controller | None = None,
            n_samples: int | None = None) -> Recording:
        """Drive the plant open loop (``command``) or closed loop (``controller``, ``n_samples``)."""


def start_at(plant, angle: float, velocity: float = 0.0) -> float:
    """Get ``plant`` ready for a run that should start at ``angle`` rad (moving at ``velocity`` rad/s).

    A plant whose state can be set (``plant.can_set_state``: the pendulum, the twin) is put there
    with ``plant.reset``. One whose state cannot (the live rig) is left alone: the run starts where
    the link is, at rest, and the rig's soft limits stay where they were. Returns the angle the run
    starts from, rad: ``angle``, or the plant's own ``plant.angle``.

    A plant that does not declare ``can_set_state`` is treated as settable unless it says it is
    ``live`` (older stand-ins for the rig did).
    """
    angle, velocity = finite("angle", angle), finite("velocity", velocity)
    settable = getattr(plant, "can_set_state", None)
    if settable is None:
        settable = hasattr(plant, "reset") and not getattr(plant, "live", False)
    if settable:
        plant.reset(angle=angle, velocity=velocity)
        return angle
    return float(getattr(plant, "angle", angle))


def require_first_move(plant, what: str) -> None:
    """Before library code drives ``plant`` in a way that assumes +V raises the angle (``what``,
    e.g. ``"record_bounded"``), make a plant with a polarity check (the live rig) refuse unless
    that check passed: calls ``plant.require_first_move(what)`` (the live rig raises
    :class:`~gprpend.plants.daq.LoopSignUnchecked`). Plants whose state can be set (the twin, the
    simulated pendulum) and plants without such a check do nothing."""
    if getattr(plant, "can_set_state", True):
        return
    check = getattr(plant, "require_first_move", None)
    if check is not None:
        check(what)


def drive_plan(command, controller, n_samples) -> tuple[np.ndarray | None, int]:
    """Check a ``run`` call's arguments; return (command array or None, number of samples).

    Exactly one of ``command`` (1-D, finite) and ``controller`` (callable, with ``n_samples`` >= 1)
    must be given.
    """
    if (command is None) == (controller is None):
        raise ValueError("give exactly one of command (open loop) or controller (closed loop)")
    if command is not None:
        cmd = as_float_array("command", command, ndim=1, min_len=1)
        if n_samples is not None and integer("n_samples", n_samples, minimum=1) != len(cmd):
            raise ValueError(f"n_samples={n_samples} disagrees with len(command)={len(cmd)}")
        return cmd, len(cmd)
    if not callable(controller):
        raise TypeError(f"controller must be callable as controller(k, t, angle), got {type(controller).__name__}")
    if n_samples is None:
        raise ValueError("closed loop needs n_samples, a positive integer, got None")
    return None, integer("n_samples", n_samples, minimum=1)


def controller_output(controller: Controller, k: int, t: float, angle: float) -> float:
    """Call ``controller`` and check that it returned one finite number."""
    u = controller(k, t, angle)
    try:
        u = float(u)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"controller returned {u!r} at sample {k}; it must return one number") from exc
    if not np.isfinite(u):
        raise ValueError(f"controller returned {u} at sample {k} (t={t:.4f} s)")
    return u
