"""pantocli: pantograph-catenary interaction studies from the command line and from Python.

The public Python API (:mod:`pantocli.api`)::

    import pantocli
    run = pantocli.simulate("configs/s50-1-305.yaml")
    run.statistics

``load_config``, ``simulate``, ``run_study``, ``Simulation`` and ``StepResult`` are loaded on first
use (PEP 562): ``panto``'s start-up imports this package and should not pay for the API's pandas
and model imports when it does not use them.
"""

from __future__ import annotations

from pantocli.version import __version__

__all__ = ["Simulation", "StepResult", "__version__", "load_config", "run_study", "simulate"]

_API = {"Simulation", "StepResult", "load_config", "run_study", "simulate"}


def __getattr__(name: str):
    if name in _API:
        # deferred: `panto` imports this package for its version alone (PEP 562, see above)
        from pantocli import api

        return getattr(api, name)
    raise AttributeError(f"module 'pantocli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
