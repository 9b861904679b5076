"""Build script for what pyproject.toml cannot say: the kernels' CPU builds and models/.

The C kernels are built once for any CPU of the target architecture and, on x86-64,
once more for each of the x86-64-v3 (AVX2, FMA, F16C) and x86-64-v4 (AVX-512) levels;
``sv_planning/_native.py`` imports the best one the CPU runs. So a wheel built on one
machine runs on any other of its architecture, at the speed of a ``-march=native`` build
where the CPU has those instructions. ``SV_PLANNING_CPU_LEVELS=baseline`` builds the
baseline alone (a quicker build; the package then runs at baseline speed).

The pretrained checkpoints stay in the repository's top-level ``models/`` folder and are
copied into the package as ``sv_planning/models`` when a wheel (or a plain install) is
built; an editable install reads them from the checkout.
"""

from __future__ import annotations

import os
import platform
import shutil
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).parent
#: (module suffix, compiler flags) per x86-64 level beyond the baseline.
X86_LEVELS = {"x86_64_v3": ["-march=x86-64-v3"], "x86_64_v4": ["-march=x86-64-v4"]}
KERNELS = {
    "sv_planning.sweep._voxel": ("sv_planning/sweep/_voxel.c", ["-O3", "-std=c11"]),
    "sv_planning.planning._collide": ("sv_planning/planning/_collide.c", ["-O3", "-std=c11"]),
    # one fused multiply-add where the CPU has FMA (see the file's header)
    "sv_planning.learn._mlp": (
        "sv_planning/learn/_mlp.c",
        ["-O3", "-std=c11", "-ffp-contract=fast"],
    ),
}


def _levels() -> dict[str, list[str]]:
    machine = platform.machine().lower()
    base = ["-march=x86-64", "-mtune=generic"] if machine in ("x86_64", "amd64") else []
    levels = {"": base}
    if machine in ("x86_64", "amd64") and os.environ.get("SV_PLANNING_CPU_LEVELS") != "baseline":
        levels.update({"_" + k: v for k, v in X86_LEVELS.items()})
    return levels


def extensions() -> list[Extension]:
    """Every kernel, once per CPU level of this architecture."""
    out = []
    for name, (source, flags) in KERNELS.items():
        for suffix, march in _levels().items():
            module = name + suffix
            out.append(
                Extension(
                    module,
                    sources=[source],
                    include_dirs=["sv_planning"],
                    depends=["sv_planning/_native.h"],
                    define_macros=[("SV_MODULE", module.rsplit(".", 1)[1])],
                    extra_compile_args=flags + march,
                )
            )
    return out


class BuildWithModels(build_py):
    """build_py that also copies the checkpoints of ``models/`` into ``sv_planning/models``."""

    def run(self):
        """Build the package, then copy the checkpoints beside it."""
        super().run()
        if self.editable_mode:  # an editable install reads the checkout's models/
            return
        source, target = HERE / "models", Path(self.build_lib) / "sv_planning" / "models"
        if target.exists():
            shutil.rmtree(target)
        for path in sorted(source.glob("*/*/*")):
            if path.is_file():  # a checkpoint's files; its figures/ folder is documentation
                dest = target / path.relative_to(source)
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, dest)


setup(ext_modules=extensions(), cmdclass={"build_py": BuildWithModels})
