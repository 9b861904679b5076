"""benchmarks.research.embedding_forms: each variant trains, is evaluated, and is what it says."""

import json
import sys

import numpy as np
import pytest
import torch

import sv_planning.learn.embed_net as embed_net
import sv_planning.learn.embed_train as embed
from benchmarks.research import embedding_forms as forms
from sv_planning import load_robot


def _net(variant, robot):
    config = forms.config_for(variant, 1)
    arch = embed.EmbedArchitecture(robot.dof, config.hidden, config.dim,
                                   robot.revolute_coordinates, robot.shift_invariant,
                                   config.quad)  # fmt: skip
    torch.manual_seed(0)
    return forms.variant_net(variant, robot)(arch, robot.lower, robot.upper, 0.1)


def test_quick_run_trains_every_variant_and_restores_the_recipe(monkeypatch, capsys):
    variants = ["base", "waves0", "waves-low", "quad8-nearest", "quad8-pow", "metric", "pow",
                "rational", "mixture", "l1", "dim64", "uniform80", "multiscale", "rank",
                "turn-coupling-all-bf", "waves-both"]  # fmt: skip
    argv = ["embedding_forms.py", "--robot", "lshape", "--quick", "--variants",
            ",".join(variants), "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    forms.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    assert embed.EmbedNet is forms.embed.EmbedNet and embed.EmbedNet.__name__ == "EmbedNet"
    assert embed.distil is forms.RECIPE_DISTIL and embed_net.FREQUENCIES == (1.0, 30.0)
    assert list(report["variants"]) == variants and report["rows"] == 5000
    for r in [report["fast"], *report["variants"].values()]:
        assert np.isfinite(r["uniform"]) and r["uniform"] > 0 and r["short"] > 0
        assert 0 <= r["recall-uniform"] <= 1 and 0 <= r["recall-short"] <= 1
    v = report["variants"]
    assert v["pow"]["p"] > 0 and v["rational"]["c"] > 0 and len(v["mixture"]["w"]) == 7
    assert v["quad8-pow"]["p"] > 0
    assert v["dim64"]["phi_macs"] - v["metric"]["phi_macs"] == 256 * 32
    assert v["waves0"]["phi_macs"] == v["metric"]["phi_macs"]  # e and u: 32 outputs as e alone
    assert v["base"]["phi_macs"] - v["waves0"]["phi_macs"] == 256 * 32  # the L-shape's waves
    # header, fast and, for a free body, the shipped network on the translation probe too;
    # then the recall differences to fast, the shipped network's and each variant's
    assert sum(line.startswith("| ") for line in out) == 3 + len(variants) + 1 + len(variants)
    for r in [report["shipped"], *report["variants"].values()]:
        difference, low, high = r["recall-uniform vs fast"]
        assert low <= difference <= high
    for r in [report["fast"], report["shipped"], *report["variants"].values()]:
        assert all(-1 < r[f"translation {n} m R2"] <= 1 for n in forms.TRANSLATION_LENGTHS)
        assert all(r[f"turn {n} m R2"] <= 1 for n in forms.TURN_LENGTHS)


def test_the_saturating_forms_keep_the_triangle_inequality():
    robot = load_robot("lshape")
    rng = np.random.default_rng(0)
    q = torch.as_tensor(rng.uniform(robot.lower, robot.upper, (3, 300, robot.dof)),
                        dtype=torch.float32)  # fmt: skip
    for variant in ("rational", "mixture"):
        net = _net(variant, robot)
        with torch.no_grad():
            if variant == "rational":
                net.log_c.fill_(np.log(0.05))  # saturating well inside the data's distances
            else:
                net.w.copy_(torch.linspace(-3, 2, 7))
            e = [net.embed(q[i])[0] for i in range(3)]
            a = [net.embed(q[i])[1] for i in range(3)]
            # SV′ - s (a1 + a2) is the metric part f(‖e1 - e2‖)
            d12, d23, d13 = (net(q[i], q[j]) / net.scale - a[i] - a[j]
                             for i, j in ((0, 1), (1, 2), (0, 2)))  # fmt: skip
            raw = torch.linalg.norm(e[0] - e[2], dim=1)
            # concave from 0: below its tangent there, slope 1 or w0 + Σ w_k
            slope = 1.0 if variant == "rational" else torch.nn.functional.softplus(net.w).sum()
        assert torch.all(d13 <= d12 + d23 + 1e-5)
        assert torch.all(d13 < slope * raw)


def test_fk_inputs_are_the_joint_frames_and_move_with_the_configuration():
    robot = load_robot("iiwa14")
    base, fk = _net("metric", robot), _net("fk", robot)
    q = torch.zeros(2, robot.dof)
    q[1, 0] = 1.0
    f_base, _ = base.features(q)
    f_fk, _ = fk.features(q)
    moving = robot.model.njoints - 2  # the world frame and the first joint's do not move
    assert f_fk.shape[1] - f_base.shape[1] == 9 * moving
    assert fk.body[0].in_features == f_fk.shape[1]
    assert not torch.allclose(f_fk[0, f_base.shape[1] :], f_fk[1, f_base.shape[1] :])
    assert fk(q, q.flip(0)).shape == (2,)


def test_multiscale_motions_span_short_to_half_range_steps():
    class Teacher:  # labels every motion by its length, as the distillation would
        lower, upper = np.zeros(3), np.full(3, 2.0)

        def predict(self, q1, q2):
            return np.linalg.norm(q1 - q2, axis=1)

    q1, q2, sv = forms._multiscale_distil(Teacher(), 20_000, np.random.default_rng(0), 1.0)
    step = np.abs(q2 - q1).max(axis=1) / 2.0  # the largest step, as a share of the range
    assert np.allclose(sv, np.linalg.norm(q1 - q2, axis=1))
    assert step.max() <= forms.MULTISCALE[1] + 1e-12
    assert (step < 0.05).mean() > 0.1 and (step > 0.25).mean() > 0.1  # not ±10 % alone
    assert embed.distil is forms.RECIPE_DISTIL  # a run leaves the recipe's draw in place


def test_evaluate_gives_the_signed_error_of_the_smallest_and_largest_tenth():
    class Set:
        manifest = {"spec": {"group_size": 1}}
        sv = np.linspace(1.0, 2.0, 101)
        q1 = q2 = np.zeros((101, 2))

    def predict(q1, q2):  # 10 % high below 1.5, 20 % low above it
        return np.where(Set.sv < 1.5, 1.1, 0.8) * Set.sv

    out = forms.evaluate(predict, {"uniform": Set()})
    assert out["uniform bias low"] == pytest.approx(0.1)
    assert out["uniform bias high"] == pytest.approx(-0.2)
    assert out["uniform"] == pytest.approx((50 * 0.1 + 51 * 0.2) / 101)


@pytest.mark.parametrize(
    "variant", ["body-frame", "body-frame-sum", "body-frame-quad", "body-frame-l1"]
)
def test_body_frame_measures_the_translation_in_each_ends_frame(variant):
    robot = load_robot("lshape")
    net = _net(variant, robot).eval()
    rng = np.random.default_rng(1)
    q1, q2 = (torch.as_tensor(rng.uniform(robot.lower, robot.upper, (64, robot.dof)) / 2,
                              dtype=torch.float32) for _ in range(2))  # fmt: skip
    with torch.no_grad():
        sv = net(q1, q2)
        assert torch.allclose(sv, net(q2, q1), rtol=1e-5)  # symmetric in the pair
        shift = torch.zeros(robot.dof)
        shift[list(robot.shift_invariant)] = torch.tensor([0.3, -0.2, 0.1])
        assert torch.allclose(sv, net(q1 + shift, q2 + shift), rtol=1e-4)  # shift invariant
        # the same turn without the translation: the L terms vanish, the shipped form is left
        turn = q2.clone()
        turn[:, list(robot.shift_invariant)] = q1[:, list(robot.shift_invariant)]
        plain = embed.EmbedNet.forward(net, q1, turn)
        assert torch.allclose(net(q1, turn), plain, rtol=1e-4)
        # a translation alone: L(q) Δp with L the 3 × 3 output of each end
        move = q1.clone()
        move[:, list(robot.shift_invariant)] = q2[:, list(robot.shift_invariant)]
        eu1, a1 = net.embed(q1)
        rows = net.lhead.out_features // 3  # L(q), and N(q) below it for body-frame-quad
        m1 = net.lhead(net._h).reshape(-1, rows, 3)
        eu2, a2 = net.embed(move)
        m2 = net.lhead(net._h).reshape(-1, rows, 3)
        dp = (q1 - move)[:, list(robot.shift_invariant), None]
        t = [torch.linalg.norm(m[:, :3] @ dp, dim=(1, 2)) for m in (m1, m2)]
        diff = eu1 - eu2
        e = torch.linalg.norm(diff[:, : net.arch.metric_dim], dim=1)
        quad = (diff[:, net.arch.metric_dim :] ** 2).sum(1)
        assert (rows == 6) == (variant in ("body-frame-quad", "body-frame-l1"))
        if variant == "body-frame-quad":
            quad = quad + sum(((m[:, 3:] @ dp) ** 2).sum((1, 2)) for m in (m1, m2)) / 2
        if variant == "body-frame-l1":  # Σ_j |l_j(q) · Δp| over the 6 rows, at each end
            metric = e + sum((m @ dp).abs().sum((1, 2)) for m in (m1, m2)) / 2
        elif variant != "body-frame-sum":
            metric = torch.sqrt(e**2 + (t[0] ** 2 + t[1] ** 2) / 2)
        else:
            metric = e + (t[0] + t[1]) / 2
        assert torch.allclose(net(q1, move), net.scale * (a1 + a2 + metric + quad), rtol=1e-3)
        assert not torch.allclose(net(q1, move), embed.EmbedNet.forward(net, q1, move))


@pytest.mark.parametrize(("robot", "variant"), [("panda", "body-frame"), ("iiwa14", "waves-long")])
def test_a_free_bodys_variants_are_refused_for_a_robot_without_a_position(
    robot, variant, monkeypatch, capsys
):
    argv = ["embedding_forms.py", "--robot", robot, "--quick", "--variants", variant]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as exc:
        forms.main()
    assert exc.value.code == 2 and f"{variant}: for a free body" in capsys.readouterr().err


def test_the_translation_probe_scores_how_a_model_follows_the_orientation(monkeypatch):
    monkeypatch.setattr(forms, "TRANSLATION_GRID", (2, 12))
    probe = forms.Translations("lshape", turn_pairs=30)
    robot = load_robot("lshape")
    inv = list(robot.shift_invariant)
    for length, (q1, q2, _) in probe.sets.items():
        assert np.allclose(np.linalg.norm(q2[:, inv] - q1[:, inv], axis=1), length)
        assert np.allclose(q1[:, 3:], q2[:, 3:])  # a translation alone
        assert np.allclose(q1[:, inv] + q2[:, inv], 0)  # centred in the workspace
    for length, (q1, q2, _) in probe.turns.items():  # turns between uniform orientations
        assert len(q1) == 30 and np.allclose(q1[:, inv] + q2[:, inv], 0)
        assert np.allclose(np.linalg.norm(q2[:, inv] - q1[:, inv], axis=1), length)
        assert np.all(np.abs(q1[:, 3:] - q2[:, 3:]).max(axis=1) > 0.1)
    labels = {id(s[0]): s[2] for s in [*probe.sets.values(), *probe.turns.values()]}
    exact = probe.response(lambda q1, q2: labels[id(q1)])
    # the label times a per-direction factor follows the orientations as well
    scaled = probe.response(lambda q1, q2: labels[id(q1)] * (1 + (q1[:, 0] > 0)))
    blind = probe.response(lambda q1, q2: np.linalg.norm(q1 - q2, axis=1))  # length alone
    for n in forms.TRANSLATION_LENGTHS:
        assert exact[f"translation {n} m R2"] == pytest.approx(1.0)
        assert scaled[f"translation {n} m R2"] == pytest.approx(1.0)
        assert exact[f"translation {n} m spread"] > 0.02  # the orientation matters
        assert blind[f"translation {n} m R2"] == pytest.approx(0.0, abs=1e-9)
        assert blind[f"translation {n} m spread model"] == pytest.approx(0.0, abs=1e-9)
    for n in forms.TURN_LENGTHS:
        assert exact[f"turn {n} m R2"] == pytest.approx(1.0)
        assert blind[f"turn {n} m R2"] < 0.9


def test_long_waves_join_the_metric_and_answer_a_translation_at_every_length():
    robot = load_robot("lshape")
    net = _net("waves-long", robot).eval()
    inv = list(robot.shift_invariant)
    rng = np.random.default_rng(2)
    q = [torch.as_tensor(rng.uniform(robot.lower, robot.upper, (64, robot.dof)) / 2,
                         dtype=torch.float32) for _ in range(3)]  # fmt: skip
    with torch.no_grad():
        sv = net(q[0], q[1])
        assert torch.allclose(sv, net(q[1], q[0]), rtol=1e-5)
        shift = torch.zeros(robot.dof)
        shift[inv] = torch.tensor([0.3, -0.2, 0.1])
        assert torch.allclose(sv, net(q[0] + shift, q[1] + shift), rtol=1e-4)
        # its metric part is one norm over [e, waves, long waves]: the triangle inequality
        (eu, a) = zip(*(net._long(x) for x in q))
        d = net.arch.metric_dim + 2 * len(net.lomega)
        assert eu[0].shape[1] == d + net.arch.quad
        m = lambda i, j: torch.linalg.norm(eu[i][:, :d] - eu[j][:, :d], dim=1)  # noqa: E731
        assert torch.all(m(0, 2) <= m(0, 1) + m(1, 2) + 1e-5)
        quad = ((eu[0][:, d:] - eu[1][:, d:]) ** 2).sum(1)
        assert torch.allclose(sv, net.scale * (a[0] + a[1] + m(0, 1) + quad), rtol=1e-4)
        # one orientation: a long wave's difference is 2 |h| |sin(ω·Δp / 2)| / |ω|, nearly
        # |h| |ω̂·Δp| at 2 m
        move = q[0].clone()
        move[:, inv] = q[0][:, inv] + torch.tensor([2.0, 0.0, 0.0])
        lw = slice(net.arch.metric_dim, d)
        diff = (net._long(q[0])[0][:, lw] - net._long(move)[0][:, lw]).reshape(64, -1, 2)
        net.embed(q[0])
        h = net.lwhead(net._h).reshape(64, -1, 2).norm(dim=2)
        w = net.lomega
        expect = 2 * h * torch.sin(w[:, 0] * 2.0 / 2).abs() / w.norm(dim=1)
        assert torch.allclose(diff.norm(dim=2), expect, rtol=1e-4, atol=1e-6)
        ratio = expect / (h * (w[:, 0] / w.norm(dim=1) * 2.0).abs())
        assert torch.all(ratio > 0.9)  # |ω| · 2 m ≤ 0.6 rad: still nearly linear


@pytest.mark.parametrize("blocks", [2, 4])
def test_quad_blocks_square_a_sum_of_norms(blocks):
    robot = load_robot("lshape")
    net = _net(f"quad-blocks{blocks}", robot).eval()
    rng = np.random.default_rng(3)
    q1, q2 = (torch.as_tensor(rng.uniform(robot.lower, robot.upper, (64, robot.dof)),
                              dtype=torch.float32) for _ in range(2))  # fmt: skip
    with torch.no_grad():
        (eu1, a1), (eu2, a2) = net.embed(q1), net.embed(q2)
        d = net.arch.metric_dim
        diff = eu1 - eu2
        u = diff[:, d:].reshape(64, blocks, -1)
        quad = torch.linalg.norm(u, dim=2).sum(1) ** 2
        metric = torch.linalg.norm(diff[:, :d], dim=1)
        sv = net(q1, q2)
        assert torch.allclose(sv, net.scale * (a1 + a2 + metric + quad), rtol=1e-4)
        # at least the shipped form's ‖Δu‖², so the kd-tree's lower bound still holds
        assert torch.all(sv >= embed.EmbedNet.forward(net, q1, q2) * (1 - 1e-5))
        assert torch.allclose(sv, net(q2, q1), rtol=1e-5)


@pytest.mark.parametrize(
    ("robot_name", "variant"),
    [("lshape", "turn-coupling"), ("lshape", "turn-coupling-bf"), ("lshape", "turn-coupling-all"),
     ("lshape", "turn-coupling-all-bf"), ("lshape", "turn-coupling-all4"),
     ("panda", "turn-coupling"), ("panda", "turn-coupling4")],
)  # fmt: skip
def test_turn_coupling_measures_how_the_turn_lies_to_the_motion(robot_name, variant):
    robot = load_robot(robot_name)
    net = _net(variant, robot).eval()
    inv = list(robot.shift_invariant)
    every = not inv or "-all" in variant  # Δx: every normalised coordinate, or the position
    rows = 4 if variant.endswith("4") else 8
    assert net._coupled == (list(range(robot.dof)) if every else inv)
    rng = np.random.default_rng(4)
    q1, q2 = (torch.as_tensor(rng.uniform(robot.lower, robot.upper, (64, robot.dof)) / 2,
                              dtype=torch.float32) for _ in range(2))  # fmt: skip
    n = len(net._coupled)
    with torch.no_grad():
        sv = net(q1, q2)
        assert torch.allclose(sv, net(q2, q1), rtol=1e-5)
        if inv:  # exactly shift invariant still
            shift = torch.zeros(robot.dof)
            shift[inv] = torch.tensor([0.3, -0.2, 0.1])
            assert torch.allclose(sv, net(q1 + shift, q2 + shift), rtol=1e-4)
        (eu1, a1), g1 = net.embed(q1), net.ghead(net._h).reshape(64, rows, n)
        l1 = net.lhead(net._h).reshape(64, 3, 3) if hasattr(net, "lhead") else None
        (eu2, a2), g2 = net.embed(q2), net.ghead(net._h).reshape(64, rows, n)
        l2 = net.lhead(net._h).reshape(64, 3, 3) if hasattr(net, "lhead") else None
        assert (l1 is not None) == variant.endswith("-bf")
        dx = ((q1 - q2) / net.half_range)[:, :, None] if every else (q1 - q2)[:, inv, None]
        diff, d = eu1 - eu2, net.arch.metric_dim
        sq = (diff[:, :d] ** 2).sum(1) + (((g1 - g2) @ dx) ** 2).sum((1, 2))
        if l1 is not None:  # and body-frame's L(q) Δp at each end
            dp = (q1 - q2)[:, inv, None]
            sq = sq + sum(((m @ dp) ** 2).sum((1, 2)) for m in (l1, l2)) / 2
        quad = (diff[:, d:] ** 2).sum(1)
        assert torch.allclose(sv, net.scale * (a1 + a2 + torch.sqrt(sq) + quad), rtol=1e-4)
        assert torch.all(sv >= embed.EmbedNet.forward(net, q1, q2) * (1 - 1e-5))
        if inv and not every and l1 is None:  # a translation at one orientation: silent
            move = q1.clone()
            move[:, inv] = q2[:, inv]
            assert torch.allclose(net(q1, move), embed.EmbedNet.forward(net, q1, move), rtol=1e-4)


def test_evaluate_pairs_each_group_sets_recall_with_fasts():
    class Groups:
        manifest = {"spec": {"group_size": 20}}
        sv = np.random.default_rng(5).uniform(1, 2, 200)
        q1 = q2 = np.zeros((200, 2))

    perfect = {"recall-uniform": Groups.sv}  # fast's predictions: the labels themselves
    same = forms.evaluate(lambda q1, q2: Groups.sv, {"recall-uniform": Groups()}, None, perfect)
    assert same["recall-uniform"] == 1.0 and same["recall-uniform vs fast"] == [0.0, 0.0, 0.0]
    worse = forms.evaluate(lambda q1, q2: -Groups.sv, {"recall-uniform": Groups()}, None, perfect)
    difference, low, high = worse["recall-uniform vs fast"]
    assert difference == pytest.approx(worse["recall-uniform"] - 1.0)
    assert low <= difference <= high <= 0
