"""Small problems for the planning tests: a 2-D toy setup and hand-made SV models."""

import numpy as np
import torch
from ompl import base as ob
from ompl import geometric as og

from sv_planning.learn.checkpoint import SVModel
from sv_planning.learn.model import Architecture, Normalization, SVNet
from sv_planning.planning import StateConverter


class CountingChecker(ob.StateValidityChecker):
    """Free except a wall |x| < 0.2, |y| < 0.8 in [-1, 1]²; counts its calls."""

    def __init__(self, si):
        super().__init__(si)
        self.checks = 0

    def isValid(self, state):
        self.checks += 1
        return not (abs(state[0]) < 0.2 and abs(state[1]) < 0.8)


def toy_setup(start=(-0.5, 0.0), goal=(0.5, 0.0)):
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(CountingChecker(ss.getSpaceInformation()))
    convert = StateConverter(space)
    ss.setStartAndGoalStates(convert.to_state(start), convert.to_state(goal))
    return ss


def robot_meta(name, lower, upper):
    return {"robot": {"name": name, "dof": len(lower), "lower": list(lower), "upper": list(upper)}}


def random_model(dof, lower, upper, name="toy", seed=0):
    """A small untrained SVNet (smooth, positive outputs)."""
    torch.manual_seed(seed)
    net = SVNet(
        Architecture(dof, (16, 16), "midpoint", True, "log"), Normalization(lower, upper, -1.5, 0.5)
    )
    return SVModel(net, robot_meta(name, lower, upper))


def anisotropic_model(coefficients, lower=None, upper=None, name="toy", floor=0.01, log=False):
    """SV′(a, b) = floor + Σ_i c_i |b_i - a_i| / r_i exactly (r: half the range).

    With ``log``: SV′ = floor · exp(Σ_i c_i |b_i - a_i| / r_i), which grows faster than the
    motion's length, so that a path of many short motions has less SV′ than a straight one.
    """
    c = np.asarray(coefficients, dtype=np.float64)
    dof = len(c)
    lower = [-1.0] * dof if lower is None else list(lower)
    upper = [1.0] * dof if upper is None else list(upper)
    arch = Architecture(dof, (dof,), "midpoint", False, "log" if log else "linear")
    net = SVNet(arch, Normalization(lower, upper, 0.0, 1.0))
    first, last = net.mlp[0], net.mlp[2]
    with torch.no_grad():
        first.weight.zero_()
        first.bias.zero_()
        for i in range(dof):
            first.weight[i, 2 * dof + i] = 1.0  # the |d| features
        last.weight[0] = torch.as_tensor(c, dtype=torch.float32)
        last.bias.fill_(float(np.log(floor)) if log else floor)
    return SVModel(net, robot_meta(name, lower, upper))


def toy_wall_hits(path, step: float = 0.005) -> int:
    """States inside the toy setup's wall along ``path``'s straight motions, sampled every
    ``step`` (well under the validator's 1 % of the extent): the wall's own inequality,
    independent of the checker and validator the planner used."""
    path = np.asarray(path, dtype=np.float64)
    hits = 0
    for a, b in zip(path[:-1], path[1:]):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        s = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        hits += int(((np.abs(s[:, 0]) < 0.2) & (np.abs(s[:, 1]) < 0.8)).sum())
    return hits


def exact_path_collisions(robot, scene, path, spacing: float) -> int:
    """States of ``path`` colliding under the exact check (Coal on every pair), its straight
    motions sampled so that consecutive states are at most ``spacing`` apart in C-space."""
    from sv_planning.planning import CollisionChecker

    checker = CollisionChecker(robot, scene, exact=True)
    path = np.asarray(path, dtype=np.float64)
    states = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        states.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return int((~checker.valid(np.concatenate(states))).sum())
