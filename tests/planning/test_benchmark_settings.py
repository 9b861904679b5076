"""`BenchmarkSettings` is checked when made; the benchmarking package's layout and plot styles."""

import ast
import dataclasses
import inspect
from pathlib import Path

import pytest

import sv_planning
import sv_planning.benchmarking as bm
from sv_planning.errors import PlanningError, SVPlanningError
from sv_planning.planning.factories import METRICS

GOOD = dict(scenes=("window",), planners=("rrt",), metrics=("euclidean",), time_limit=1.0, runs=1)


def test_settings_keep_tuples_and_plain_numbers():
    s = bm.BenchmarkSettings(**(GOOD | dict(scenes=["window"], planners=["rrt", "prm"],
                                            time_limit=2, runs=3, seed=4)))  # fmt: skip
    assert s.scenes == ("window",) and s.planners == ("rrt", "prm")
    assert s.time_limit == 2.0 and isinstance(s.time_limit, float)
    assert (s.runs, s.seed, s.problems, s.model) == (3, 4, 1, "fast")
    assert s.references == ("prm", "rrtconnect")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.runs = 5


def test_settings_record_what_the_folder_compares():
    s = bm.BenchmarkSettings(**GOOD, workspace_resolution=0.07, planner_range="10%")
    assert list(s.record()) == ["scenes", "planners", "metrics", "time_limit", "runs", "seed",
                                "reference", "problems", "workspace_resolution", "tree_range",
                                "sv_model"]  # fmt: skip
    assert s.record()["tree_range"] == "10%" and s.record()["sv_model"] == "fast"


def test_references_are_recorded_as_folders_written_before_them_hold_them():
    assert bm.BenchmarkSettings(**GOOD).record()["reference"] is True
    none = bm.BenchmarkSettings(**GOOD, references=())
    assert none.record()["reference"] is False and "references" not in none.record()
    more = bm.BenchmarkSettings(**GOOD, references=["prm", "rrtconnect", "kpiece1"])
    assert more.references == ("prm", "rrtconnect", "kpiece1")
    assert more.record()["references"] == ["prm", "rrtconnect", "kpiece1"]
    assert "reference" not in more.record()
    with pytest.raises(PlanningError, match="unknown reference planner 'est': expected prm"):
        bm.BenchmarkSettings(**GOOD, references=("est",))


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(time_limit=-1.0), "time limit must be a positive number of seconds, got -1.0"),
        (dict(time_limit=0), "time limit must be a positive number"),
        (dict(time_limit=float("nan")), "time limit must be a positive number"),
        (dict(time_limit="1"), "time limit must be a positive number"),
        (dict(runs=0), "runs must be a positive integer, got 0"),
        (dict(runs=1.5), "runs must be a positive integer"),
        (dict(problems=0), "problems must be >= 1, got 0"),
        (dict(planners=("rrtx",)), "unknown planner 'rrtx': expected prm, "),
        (dict(metrics=("svv",)), "unknown metric 'svv': expected sv, euclidean"),
        (dict(planners="rrt"), "planners must be a sequence of names, got the string 'rrt'"),
        (dict(planner_range="wide"), "range must be a positive C-space length"),
        (dict(workspace_resolution=-0.1), "workspace resolution must be a positive number"),
    ],
)
def test_bad_settings_are_refused_naming_the_value(change, message):
    with pytest.raises(PlanningError, match=message.replace("(", r"\(")) as raised:
        bm.BenchmarkSettings(**(GOOD | change))
    assert isinstance(raised.value, SVPlanningError)


def test_replace_checks_again():
    s = bm.BenchmarkSettings(**GOOD)
    with pytest.raises(PlanningError, match="runs must be a positive integer"):
        dataclasses.replace(s, runs=0)


def test_run_benchmark_takes_settings_and_keyword_only_run_time_options(tmp_path):
    with pytest.raises(PlanningError, match="settings must be a BenchmarkSettings, got dict"):
        bm.run_benchmark("lshape", dict(GOOD), out=tmp_path / "b")
    params = inspect.signature(bm.run_benchmark).parameters
    assert [n for n, p in params.items() if p.kind is p.POSITIONAL_OR_KEYWORD] == [
        "robot", "settings",
    ]  # fmt: skip
    assert not (tmp_path / "b").exists()


def test_the_package_lists_its_public_names():
    names = bm.__all__
    assert len(names) == len(set(names))
    for name in names:
        value = getattr(bm, name)
        if inspect.isclass(value) or inspect.isfunction(value):
            assert inspect.getdoc(value), name
    # what the benchmark scripts and tests import from the package
    for name in ("run_benchmark", "summary", "plot", "plot_success", "machine", "pyplot",
                 "draw_success", "success_curve", "success_curves", "run_seed",
                 "PropertyRecorder", "check_workers"):  # fmt: skip
        assert name in names


def _imports(path: Path) -> set[str]:
    """The modules ``path`` imports from, relative names resolved against its package."""
    package = path.parent.relative_to(Path(sv_planning.__file__).parent.parent).parts
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = list(package[: len(package) - node.level + 1]) if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            found |= {module} | {f"{module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return found


def test_the_runners_share_the_task_and_not_each_other():
    folder = Path(bm.__file__).parent
    serial, cluster = _imports(folder / "serial.py"), _imports(folder / "cluster.py")
    assert "sv_planning.benchmarking.task" in serial & cluster
    assert "sv_planning.benchmarking.cluster" not in serial
    assert "sv_planning.benchmarking.serial" not in cluster


def test_labelings_cluster_module_does_not_import_the_dataset_module():
    learn = Path(sv_planning.__file__).parent / "learn"
    assert not any("dataset" in m for m in _imports(learn / "_dask.py"))


def test_every_metric_has_a_line_style_of_its_own():
    styles = [bm.METRIC_STYLES[m] for m in METRICS]
    assert len({str(s) for s in styles}) == len(METRICS)
    assert bm.REFERENCE_STYLE not in styles
    # the embedding's curves are not drawn as OMPL's reference planners' are
    assert bm.line_style("RRTConnect[embedding]") != bm.line_style("RRTConnect")
    assert bm.line_style("RRTConnect") == bm.REFERENCE_STYLE


def test_draw_success_draws_each_metric_in_its_style():
    import numpy as np

    plt = bm.pyplot()
    fig, ax = plt.subplots()
    t = np.linspace(0, 1, 5)
    curves = {name: (t, t) for name in ("RRT[embedding]", "RRT[sv]", "RRTConnect")}
    bm.draw_success(ax, curves, "test")
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"RRT[embedding]", "RRT[sv]", "RRTConnect (OMPL)"}
    assert lines["RRT[embedding]"].get_linestyle() != lines["RRTConnect (OMPL)"].get_linestyle()
    assert lines["RRT[sv]"].get_linestyle() == "-"
    plt.close(fig)
