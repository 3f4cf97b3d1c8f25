"""Sound run-time bounds for control systems with a neural network in the loop.

boundwatch designs an interval observer for a plant with a neural network in the loop and,
step by step on live measurements, reports lower and upper bounds of the true state that are
guaranteed (rounding included) whenever the system file's bounds hold::

    import boundwatch as bw
    system = bw.System.load("examples/acc.toml")
    gain = system.design()                       # Theorem 4, verified
    observer = bw.Observer(system, gain)
    run = observer.run(Y)                        # Y: T x p measurements -> T x n bounds
    run.x_lower, run.x_upper

Errors: ``InputError`` (a ``ValueError``) names the file and key or the argument,
``DesignError`` (a ``ValueError``) the design condition that failed, ``OSError`` a file that
cannot be read; numpy arrays of a dtype other than float64 raise ``TypeError``.
"""

from ._boundwatch import (
    DesignError,
    Gain,
    InputError,
    Monitor,
    Network,
    Observer,
    RECORD_FIELDS,
    Run,
    Runtime,
    Simulation,
    Step,
    System,
    __version__,
    _gain_from_parts,
    _network_from_json,
    _observer_from_state,
    _run_from_fields,
    _simulation_from_fields,
    _step_from_fields,
    _system_from_parts,
    bounds,
    campaign,
    load_network,
)

__all__ = [
    "DesignError",
    "Gain",
    "InputError",
    "Monitor",
    "Network",
    "Observer",
    "RECORD_FIELDS",
    "Run",
    "Runtime",
    "Simulation",
    "Step",
    "System",
    "__version__",
    "bounds",
    "campaign",
    "load_network",
]
