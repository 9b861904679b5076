"""The package as a user installs it: a wheel with the checkpoints and portable kernels."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sv_planning._native import LEVELS

ROOT = Path(__file__).resolve().parents[1]
KERNELS = ("sv_planning/sweep/_voxel", "sv_planning/learn/_mlp", "sv_planning/planning/_collide")
CHECKPOINTS = sorted(p.parent.relative_to(ROOT / "models") for p in ROOT.glob("models/*/*/*.json"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(out), str(ROOT)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    (path,) = out.glob("sv_planning-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
         "--target", str(target), str(wheel)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    return target


def _python(code: str, site: Path, cwd: Path, **env) -> subprocess.CompletedProcess:
    """Run ``code`` with ``site`` first on the path, from ``cwd`` (outside the repository)."""
    full = dict(os.environ, PYTHONPATH=str(site), **env)
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, env=full, capture_output=True, text=True
    )


def test_the_wheel_lists_every_checkpoint_and_every_kernel_build(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert CHECKPOINTS, "the repository ships checkpoints under models/"
    for ckpt in CHECKPOINTS:
        for f in (ROOT / "models" / ckpt).iterdir():
            if f.is_file():
                assert f"sv_planning/models/{ckpt.as_posix()}/{f.name}" in names
    assert not [n for n in names if "/figures/" in n]  # documentation stays in the repository
    for kernel in KERNELS:
        builds = {n for n in names if n.startswith(kernel) and n.endswith(".so")}
        expect = 3 if os.uname().machine == "x86_64" else 1
        assert len(builds) == expect, builds


def test_an_installed_wheel_loads_every_checkpoint_from_anywhere(installed, tmp_path):
    code = """
import json, sys
import numpy as np
import sv_planning as sv
from sv_planning.learn.checkpoint import MODELS_DIR
out = {"package": sv.__file__, "models": str(MODELS_DIR), "predictions": {}}
for ckpt in sys.argv[1:] or json.loads(input()):
    robot, variant = ckpt.split("/")
    model = sv.load_pretrained(robot, variant)
    rng = np.random.default_rng(0)
    lo, hi = model.lower, model.upper
    q = lo + (hi - lo) * rng.random((2, len(lo)))
    out["predictions"][ckpt] = float(model.predict(q[0], q[1])[0])
print(json.dumps(out))
"""
    ckpts = [c.as_posix() for c in CHECKPOINTS]
    proc = subprocess.run(
        [sys.executable, "-c", code],
        input=json.dumps(ckpts), cwd=tmp_path, capture_output=True, text=True,
        env=dict(os.environ, PYTHONPATH=str(installed)),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert Path(res["package"]).is_relative_to(installed)
    assert Path(res["models"]) == installed / "sv_planning" / "models"
    assert sorted(res["predictions"]) == sorted(ckpts)
    assert all(np.isfinite(v) and v > 0 for v in res["predictions"].values())
    # and the same as the checkout's checkpoints give
    import sv_planning as sv

    for ckpt, value in res["predictions"].items():
        model = sv.load_pretrained(*ckpt.split("/"))
        rng = np.random.default_rng(0)
        q = model.lower + (model.upper - model.lower) * rng.random((2, len(model.lower)))
        assert model.predict(q[0], q[1])[0] == pytest.approx(value, rel=1e-6)


def test_an_installed_wheel_without_models_says_where_it_looked(installed, tmp_path):
    site = tmp_path / "site"
    shutil.copytree(installed, site)
    shutil.rmtree(site / "sv_planning" / "models")
    proc = _python(
        "import sv_planning as sv\ntry:\n    sv.load_pretrained('panda', 'fast')\n"
        "except sv.SVPlanningError as e:\n    print('refused:', e)\n",
        site, tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "refused: no pretrained 'fast' model for 'panda'" in proc.stdout


@pytest.mark.skipif(shutil.which("objdump") is None, reason="objdump (binutils) is not installed")
@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 builds only")
def test_the_baseline_builds_use_no_avx(installed):
    """What a CPU without AVX runs: no ymm/zmm register anywhere in the baseline kernels."""
    for kernel in KERNELS:
        (so,) = [p for p in installed.glob(kernel + ".*.so") if "x86_64_v" not in p.name]
        asm = subprocess.run(
            ["objdump", "-d", "--no-show-raw-insn", str(so)],
            check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        assert "%xmm" in asm  # the disassembly is there (SSE2 is the baseline)
        assert "%ymm" not in asm and "%zmm" not in asm, so.name
        (v3,) = installed.glob(kernel + "_x86_64_v3.*.so")
        v3_asm = subprocess.run(
            ["objdump", "-d", str(v3)], check=True, capture_output=True, text=True
        ).stdout
        assert "%ymm" in v3_asm  # the AVX2 build does use the wide registers


LABEL_AND_PREDICT = """
import json, numpy as np, sv_planning as sv
from sv_planning._native import variant
from sv_planning.planning import EmbeddingDistance, Tree
rng = np.random.default_rng(3)
out = {"builds": [variant("sv_planning.sweep._voxel"), variant("sv_planning.learn._mlp")]}
for name in ("lshape", "panda"):
    robot = sv.load_robot(name)
    q1 = robot.lower + (robot.upper - robot.lower) * rng.random((6, robot.dof))
    q2 = robot.lower + (robot.upper - robot.lower) * rng.random((6, robot.dof))
    lab = sv.SweptVolumeLabeler(robot, resolution=0.05, steps=20)
    out[name + "_cells"] = lab.counts(q1, q2).tolist()
    for v in ("fast", "default"):
        model = sv.load_pretrained(name, v)
        single = [float(model.predict(a, b)[0]) for a, b in zip(q1, q2)]
        out[name + "_" + v] = single + model.predict(q1, q2).tolist()
    # the embedding's one-call query (C loop and pass) from other states as a tree grows
    metric = EmbeddingDistance(sv.load_pretrained(name, "embed"))
    near = EmbeddingDistance(metric.model)  # the tree planners' query: its argmin in C
    tree, query, agree = Tree(robot.dof), [], []
    for q, x in (robot.lower + (robot.upper - robot.lower) * rng.random((37, 2, robot.dof))):
        tree.add(q)
        d = metric.node_distances(x, tree)
        query += d.tolist()
        agree.append(near.nearest_node(x, tree) == int(np.argmin(d)))
    out[name + "_embed"] = query
    out[name + "_nearest"] = agree
print(json.dumps(out))
"""


def test_every_build_the_cpu_runs_gives_the_same_answers(tmp_path):
    from sv_planning._native import kernel

    cpu = int(kernel("sv_planning.learn._mlp").cpu_level())
    runnable = [name for name, _, level in LEVELS if level <= max(cpu, 0)]
    results = {}
    for name in runnable:
        proc = _python(LABEL_AND_PREDICT, ROOT, tmp_path, SV_PLANNING_CPU=name)
        assert proc.returncode == 0, proc.stderr[-3000:]
        results[name] = json.loads(proc.stdout.strip().splitlines()[-1])
        assert results[name]["builds"] == [name, name]
    base = results["baseline"]
    for name, res in results.items():
        for key, value in res.items():
            if key.endswith("_cells"):
                assert value == base[key], (name, key)  # the labels are exact in every build
            elif key.endswith("_nearest"):
                assert all(value), (name, key)
            elif key != "builds":  # float16 weights and fused multiply-adds: last bits only
                np.testing.assert_allclose(value, base[key], rtol=2e-3, err_msg=f"{name} {key}")


def test_a_build_the_cpu_cannot_run_or_an_unknown_one_is_refused(tmp_path):
    from sv_planning._native import kernel

    cpu = int(kernel("sv_planning.learn._mlp").cpu_level())
    code = "import sv_planning"
    proc = _python(code, ROOT, tmp_path, SV_PLANNING_CPU="pentium")
    assert proc.returncode != 0
    assert "SV_PLANNING_CPU='pentium' is not one of baseline, x86-64-v3, x86-64-v4" in proc.stderr
    if cpu < 4:
        proc = _python(code, ROOT, tmp_path, SV_PLANNING_CPU="x86-64-v4")
        assert proc.returncode != 0
        assert "SVPlanningError" in proc.stderr and "this CPU runs x86-64 level" in proc.stderr


def test_an_installed_wheel_plans_from_the_shell_in_the_default_configuration(installed, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "sv_planning", "plan", "--robot", "lshape", "--scene", "window",
         "--time", "5", "--quiet", "--json"],
        cwd=tmp_path, capture_output=True, text=True,
        env=dict(os.environ, PYTHONPATH=str(installed)),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["model"] == "fast1" and result["metric"] == "embedding"
    assert result["planner"] == "RRTConnectBackoff[embedding]"
