"""benchmarks.embedding.metric: a quick run prints its tables and one JSON object."""

import json
import sys

import numpy as np

from benchmarks.embedding import metric as bench


def test_quick_run_reports_accuracy_cost_and_prefilter(monkeypatch, capsys):
    argv = ["embedding_metric.py", "--robots", "lshape", "--quick", "--sizes", "200,400",
            "--widths", "5,200", "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    bench.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])["lshape"]
    acc = report["accuracy"]
    assert acc["uniform"]["rows"] == 200 and 0 < acc["uniform"]["embed"]["mre"] < 0.3
    # the shipped embedding ranks short motions far better than Euclidean distance (0.92
    # against 0.18 on these seeded groups): a recall computed from the wrong score fails this
    short = acc["recall-short"]
    assert short["embed"]["recall@10"] >= 0.8 and short["euclidean"]["recall@10"] <= 0.4
    # the paired difference on the same groups: the two recalls' difference, inside its interval
    for name in ("recall-uniform", "recall-short-large"):
        d = acc[name]["embed - fast"]
        assert d["queries"] == 5 and d["low"] <= d["difference"] <= d["high"]
        recalls = acc[name]["embed"]["recall@10"] - acc[name]["fast"]["recall@10"]
        assert abs(d["difference"] - recalls) < 1e-9
    assert "embed - fast" not in acc["uniform"]
    pre = report["prefilter"]["recall-uniform"]
    assert pre["width 200"] == pre["fast"]  # every candidate kept: the network's own ranking
    assert pre["width 5"] <= 0.5 + 1e-9  # 5 kept can hold at most half of the true 10
    q = report["query_us"]
    assert set(q["200"]) >= {"euclidean", "embedding", "planner query", "ratio"}
    assert "growth embedding" in q
    assert any(line.startswith("| lshape | recall-short |") for line in out)
    assert any(line.startswith("| lshape | recall-uniform-large | 5 |") for line in out)


def test_kd_tree_gives_the_brute_force_answer():
    from benchmarks.embedding import roadmap

    row = roadmap.run("iiwa14", 3000, queries=5, k=10, scene_name=None, edges_up_to=0, out="")
    assert row["agree"] == 1.0 and row["kdtree_mean_k"] >= 40 and row["n"] == 3000


def test_scene_roadmap_is_built_saved_and_loaded(tmp_path):
    """With a scene: valid states only, the edges of every state, the index saved and read
    back before the queries; the kd-tree still gives the brute-force answer."""
    from benchmarks.embedding import roadmap
    from sv_planning import load_robot
    from sv_planning.planning.collision import CollisionChecker
    from sv_planning.planning.generators import generate_scene

    robot = load_robot("panda")
    scene, _ = generate_scene(robot, "bookshelf", seed=0)
    states, share = roadmap.valid_states(robot, scene, 300, np.random.default_rng(1))
    assert len(states) == 300 and 0 < share < 1
    assert CollisionChecker(robot, scene).valid(states).all()
    row = roadmap.run("panda", 400, queries=4, k=5, scene_name="bookshelf", edges_up_to=400,
                      out=str(tmp_path))  # fmt: skip
    assert row["agree"] == 1.0 and row["edges"] == 400 * 5 and row["file_mb"] > 0
    assert not list(tmp_path.iterdir())  # the saved index was read back, then removed
