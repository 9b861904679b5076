"""The compiled kernels, in the best build the CPU runs.

Each kernel (``sweep._voxel``: the labeler's voxel union; ``learn._mlp``: the networks'
forward passes and the embedding query; ``planning._collide``: the collision
checker's broad phase) is built for any CPU of its architecture and,
on x86-64, also for the x86-64-v3 level (AVX2, FMA, F16C) and the x86-64-v4 level (AVX-512)
(see setup.py). :func:`kernel` asks the baseline build which level the CPU runs and imports
the highest build at or below it, so one wheel runs everywhere and at full speed where the
instructions exist.

The environment variable ``SV_PLANNING_CPU`` picks a build by hand: ``baseline``,
``x86-64-v3`` or ``x86-64-v4`` (for measuring one against another, or to rule a build out);
a level the CPU does not run is refused.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

from .errors import SVPlanningError

#: The builds, lowest first: (name in SV_PLANNING_CPU, module suffix, x86-64 level).
LEVELS = (("baseline", "", 0), ("x86-64-v3", "_x86_64_v3", 3), ("x86-64-v4", "_x86_64_v4", 4))

_loaded: dict[str, tuple[ModuleType, str]] = {}


def kernel(module: str) -> ModuleType:
    """The best build of ``module`` (e.g. ``"sv_planning.learn._mlp"``) for this CPU.

    Raises:
        SVPlanningError: ``SV_PLANNING_CPU`` names an unknown level, one the CPU does not
            run, or one this installation was built without.
    """
    return _load(module)[0]


def variant(module: str) -> str:
    """Which build of ``module`` :func:`kernel` loads: ``baseline``, ``x86-64-v3``, ..."""
    return _load(module)[1]


def _load(module: str) -> tuple[ModuleType, str]:
    if module in _loaded:
        return _loaded[module]
    base = importlib.import_module(module)
    cpu = int(base.cpu_level())
    wanted = os.environ.get("SV_PLANNING_CPU", "").strip()
    names = [name for name, _, _ in LEVELS]
    if wanted and wanted not in names:
        raise SVPlanningError(f"SV_PLANNING_CPU={wanted!r} is not one of {', '.join(names)}")
    choice = (base, "baseline")
    for name, suffix, level in LEVELS[1:]:
        if level > cpu:
            if name == wanted:
                raise SVPlanningError(
                    f"SV_PLANNING_CPU={wanted!r}, but this CPU runs x86-64 level {cpu} at most"
                )
            continue
        if wanted and names.index(name) > names.index(wanted):
            break
        try:
            choice = (importlib.import_module(module + suffix), name)
        except ImportError as exc:  # built with SV_PLANNING_CPU_LEVELS=baseline
            if name == wanted:
                raise SVPlanningError(
                    f"SV_PLANNING_CPU={wanted!r}, but {module} was built without that level"
                ) from exc
    _loaded[module] = choice
    return choice
