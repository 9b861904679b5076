"""What one collision check costs, the exact check against the broad-phase one; do they agree.

    python -m benchmarks.planning.collision_speed [--robots panda,iiwa14,panda_spheres]
        [--scenes bookshelf,box_pick,table_under_pick,cage,table,moveit,clutter] [--states 2000]
        [--near 300] [--motions 300] [--seed 0] [--quick] [--quiet] [--json]

Per robot and scene (the generated scenes of seed ``--seed``; ``moveit``: the MoveIt
PlanningScene file ``panda_table_scene.yaml`` shipped with the package; ``clutter``, not
run by default: the bookshelf and the cage of the seed together, 18 obstacles):

- µs per state of ``CollisionChecker(robot, scene, exact=True).is_valid`` (one
  ``computeCollisions`` over every pair) and of ``CollisionChecker(robot, scene).is_valid``
  (broad phase, then Coal on the pairs it keeps): median and mean over ``--states``
  uniform states, each call timed alone;
- the share of those states valid, and the pairs handed to Coal per state (every pair of
  the model for the exact check; the broad phase's survivors, up to the first collision);
- the answers compared: states the new check calls valid that the exact one calls
  colliding (must be none), and the other way round (conservative answers: a pair closer
  than the new check's 3 µm margin), on the uniform states and on states near obstacles:
  for ``--near`` motions from a valid uniform state halfway to another uniform state,
  checked at OMPL's default resolution, the last free state and the first colliding one;
- each state the new check calls colliding and the exact one free is checked again by a
  fresh exact checker (no cached GJK guess): if that one calls it colliding, the exact
  check missed a collision ("exact missed"), else the new check was conservative;
- at contact: the same two states bisected to 1e-6 of the motion apart, where the exact
  check itself answers differently when the states are checked in another order;
- µs per motion check under OMPL's C-space resolution (0.005 of the extent), for
  ``--motions`` motions a fifth of the way between uniform states: OMPL's own validator
  calling the exact check once per state (before), the same over the new check, and the
  one-call :class:`~sv_planning.planning.CSpaceMotionValidator` of ``make_setup``;
- ``panda_spheres`` (``load_robot("panda", collision="spheres")``) is a different geometry:
  it is compared with the exact check on its own geometry, and its times stand beside the
  Panda's.

``--json`` prints one JSON object as the last line, with every disagreeing state listed.
The exact check is the slow part: 100 000 states a scene take about 10-20 s on a 2-core VM.
"""

from __future__ import annotations

import time
from dataclasses import replace
from importlib import resources

import numpy as np
from ompl import geometric as og
from ompl import util as ou
from tqdm import tqdm

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.planning import (
    CollisionChecker,
    RobotValidityChecker,
    Scene,
    StateConverter,
    generate_scene,
    make_setup,
    read_scene,
)
from sv_planning.planning.setup import robot_space

SCENES = ("bookshelf", "box_pick", "table_under_pick", "cage", "table", "moveit")


def _robot(name: str):
    if name == "panda_spheres":
        return load_robot("panda", collision="spheres")
    return load_robot(name)


def _scene(robot, name: str, seed: int):
    if name == "clutter":  # the shelf and the cage of the seed together: 18 obstacles
        parts = [generate_scene(robot, part, seed)[0] for part in ("bookshelf", "cage")]
        obstacles = [replace(ob, name=f"{scene.name}/{ob.name}") for scene in parts for ob in scene]
        return Scene(tuple(obstacles), name=f"clutter-{seed}")
    if name == "moveit":
        path = resources.files("sv_planning.planning") / "data" / "panda_table_scene.yaml"
        with resources.as_file(path) as p:
            return read_scene(p)
    return generate_scene(robot, name, seed)[0]


def _time(checker: CollisionChecker, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-state seconds and answers of ``checker.is_valid``."""
    clock, check = time.perf_counter_ns, checker.is_valid
    times = np.empty(len(states))
    answers = np.empty(len(states), dtype=bool)
    for i, q in enumerate(states):
        t = clock()
        answers[i] = check(q)
        times[i] = clock() - t
    return times * 1e-9, answers


def near_states(exact: CollisionChecker, robot, motions: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """States at the end of colliding motions, and states bisected to contact.

    Motions run from a valid uniform state halfway to another uniform state, checked at
    OMPL's default resolution (0.005 of the space's extent). Returns the last free and the
    first colliding state of each colliding motion (the states a motion validator sees
    nearest an obstacle), and the same pair bisected until 1e-6 of the motion apart.
    """
    step = 0.005 * float(np.linalg.norm(robot.upper - robot.lower))
    ends, contact = [], []
    tries = 0
    while len(ends) < 2 * motions and tries < 50 * motions:
        tries += 1
        a = robot.sample_uniform(1, rng)[0]
        if not exact.is_valid(a):
            continue
        b = a + 0.5 * (robot.sample_uniform(1, rng)[0] - a)
        steps = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        ts = np.arange(steps + 1) / steps
        hit = next((k for k, t in enumerate(ts) if not exact.is_valid(a + t * (b - a))), None)
        if hit is None:
            continue
        lo, hi = ts[hit - 1], ts[hit]
        ends += [a + lo * (b - a), a + hi * (b - a)]
        while hi - lo > 1e-6:
            mid = 0.5 * (lo + hi)
            if exact.is_valid(a + mid * (b - a)):
                lo = mid
            else:
                hi = mid
        contact += [a + lo * (b - a), a + hi * (b - a)]
    shape = (-1, robot.dof)
    return np.array(ends).reshape(shape), np.array(contact).reshape(shape)


def _compare(new: np.ndarray, ref: np.ndarray, states: np.ndarray, robot, scene) -> dict:
    """Disagreements of the new check with the exact one, each rechecked by a fresh exact check.

    A fresh exact checker has no cached GJK guess: where the new check calls a state
    colliding that the exact check (run in sequence) called free and the fresh one calls
    colliding, the exact check missed a collision (``exact_missed``); the rest are the new
    check's conservative answers (``false_colliding``).
    """
    false_valid = np.flatnonzero(new & ~ref)
    other = np.flatnonzero(~new & ref)
    fresh = {int(i): CollisionChecker(robot, scene, exact=True).is_valid(states[i]) for i in other}
    missed = [i for i in other if not fresh[int(i)]]
    false_colliding = [i for i in other if fresh[int(i)]]
    return {
        "states": len(states),
        "false_valid": len(false_valid),
        "false_colliding": len(false_colliding),
        "false_colliding_rate": len(false_colliding) / max(1, len(states)),
        "exact_missed": len(missed),
        "disagreements": [
            {
                "state": states[i].tolist(),
                "new": bool(new[i]),
                "exact": bool(ref[i]),
                "fresh_exact": fresh.get(int(i), bool(ref[i])),
            }
            for i in np.r_[false_valid, other].astype(int)
        ],
    }


def time_motions(robot, scene, motions: int, rng) -> dict:
    """µs per motion of OMPL's C-space validator, state by state, and of the one-call one.

    Motions from a valid uniform state a fifth of the way to another uniform state (about
    a tree planner's step), at OMPL's default resolution: ``before`` is OMPL's own
    ``DiscreteMotionValidator`` calling the exact check once per state (as planning did),
    ``per_state`` the same over the new check, ``one_call`` the
    :class:`~sv_planning.planning.CSpaceMotionValidator` that ``make_setup`` installs.
    """
    exact = CollisionChecker(robot, scene, exact=True)
    setups = {}
    for kind, checker in (("before", exact), ("per_state", CollisionChecker(robot, scene))):
        ss = og.SimpleSetup(robot_space(robot))
        ss.setStateValidityChecker(RobotValidityChecker(ss.getSpaceInformation(), checker))
        setups[kind] = ss
    setups["one_call"] = make_setup(robot, scene)
    for ss in setups.values():
        ss.getSpaceInformation().setStateValidityCheckingResolution(0.005)
        ss.getSpaceInformation().setup()
    convert = StateConverter(setups["one_call"].getSpaceInformation().getStateSpace())
    starts = robot.sample_uniform(4 * motions, rng)
    starts = starts[exact.valid(starts)][:motions]
    ends = starts + 0.2 * (robot.sample_uniform(len(starts), rng) - starts)
    pairs = [(convert.to_state(a), convert.to_state(b)) for a, b in zip(starts, ends)]
    out, answers = {}, {}
    for kind, ss in setups.items():
        check, clock = ss.getSpaceInformation().checkMotion, time.perf_counter_ns
        times, got = [], []
        for s1, s2 in pairs:
            t = clock()
            got.append(check(s1, s2))
            times.append(clock() - t)
        out[f"{kind}_us_median"] = float(np.median(times) * 1e-3)
        out[f"{kind}_us_mean"] = float(np.mean(times) * 1e-3)
        answers[kind] = np.array(got)
    out["motions"] = len(pairs)
    out["share_valid"] = float(answers["before"].mean())
    out["answers_differ"] = int(
        (answers["before"] != answers["one_call"]).sum()
        + (answers["before"] != answers["per_state"]).sum()
    )
    return out


def measure(robot, scene, states: int, near: int, seed: int, motions: int = 0) -> dict:
    exact = CollisionChecker(robot, scene, exact=True)
    fast = CollisionChecker(robot, scene)
    rng = np.random.default_rng([seed, 1])
    q = np.ascontiguousarray(robot.sample_uniform(states, rng))
    t_exact, a_exact = _time(exact, q)
    t_fast, a_fast = _time(fast, q)
    ends, contact = near_states(exact, robot, near, rng)
    # within a micrometre of contact the exact check depends on the states checked before
    # (Coal's GJK starts from its last guess for the pair): a second exact check, on the
    # states in reverse order, measures how often
    contact_exact = exact.valid(contact)
    contact_again = CollisionChecker(robot, scene, exact=True).valid(contact[::-1])[::-1]
    motion = time_motions(robot, scene, motions, rng) if motions else None
    return {
        "obstacles": len(scene),
        "pairs": len(exact.geometry_model.collisionPairs),
        "exact_us_median": float(np.median(t_exact) * 1e6),
        "exact_us_mean": float(np.mean(t_exact) * 1e6),
        "new_us_median": float(np.median(t_fast) * 1e6),
        "new_us_mean": float(np.mean(t_fast) * 1e6),
        "speedup_median": float(np.median(t_exact) / np.median(t_fast)),
        "share_valid": float(a_exact.mean()),
        "exact_pairs_per_state": float(len(exact.geometry_model.collisionPairs)),
        "new_pairs_per_state": fast.narrow_pairs / states,
        "uniform": _compare(a_fast, a_exact, q, robot, scene),
        "near": _compare(fast.valid(ends), exact.valid(ends), ends, robot, scene),
        "contact": {
            **_compare(fast.valid(contact), contact_exact, contact, robot, scene),
            "exact_against_itself": int((contact_exact != contact_again).sum()),
        },
        "motion_checks": motion,
    }


def main() -> None:
    p = argument_parser(__doc__, quick="200 states, 20 motions of each kind")
    p.add_argument("--robots", default="panda,iiwa14,panda_spheres")
    p.add_argument("--scenes", default=",".join(SCENES))
    p.add_argument("--states", type=int, default=2000, help="uniform states per robot and scene")
    p.add_argument("--near", type=int, default=300, help="colliding motions per robot and scene")
    p.add_argument(
        "--motions", type=int, default=300, help="motions timed per robot and scene (0: none)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args()
    if args.quick:
        args.states, args.near, args.motions = 200, 20, 20
    ou.setLogLevel(ou.LOG_WARN)
    cells = [(r, s) for r in args.robots.split(",") for s in args.scenes.split(",")]
    robots = {name: _robot(name) for name in args.robots.split(",")}
    results: dict = {name: {} for name in robots}
    for rname, sname in tqdm(cells, disable=args.quiet, desc="robot x scene"):
        robot = robots[rname]
        results[rname][sname] = measure(
            robot, _scene(robot, sname, args.seed), args.states, args.near, args.seed, args.motions
        )
    print(
        f"{'robot':14s} {'scene':17s} {'obst':>4s} {'pairs':>5s} {'exact µs':>9s} "
        f"{'new µs':>7s} {'×':>5s} {'mean ex/new':>12s} {'valid':>6s} {'Coal pairs':>10s} "
        f"{'false valid':>11s} {'false coll.':>11s} {'ex. missed':>10s} "
        f"{'at contact: new valid/ex. flips':>31s}"
    )
    for rname, scenes in results.items():
        for sname, r in scenes.items():
            near = r["near"]
            print(
                f"{rname:14s} {sname:17s} {r['obstacles']:4d} {r['pairs']:5d} "
                f"{r['exact_us_median']:9.1f} {r['new_us_median']:7.1f} "
                f"{r['speedup_median']:5.1f} "
                f"{r['exact_us_mean']:6.0f}/{r['new_us_mean']:<5.0f} "
                f"{r['share_valid']:6.3f} {r['new_pairs_per_state']:10.2f} "
                f"{r['uniform']['false_valid'] + near['false_valid']:11d} "
                f"{r['uniform']['false_colliding'] + near['false_colliding']:11d} "
                f"{r['uniform']['exact_missed'] + near['exact_missed']:10d} "
                f"{r['contact']['false_valid']:>19d}/{r['contact']['exact_against_itself']:<11d}"
            )
    print(
        f"(µs: median over {args.states} uniform states, each call timed alone; 'mean ex/new' "
        f"the means; false valid / false colliding: the new check against the exact one over "
        f"those states and the last free and first colliding states of {args.near} colliding "
        "motions; ex. missed: states the exact check called free that a fresh exact check and "
        "the new one call colliding; at contact: the same motions bisected to 1e-6, the new "
        "check's false valid and the exact check's flips when run in another order)"
    )
    if args.motions:
        print()
        print(
            f"{'robot':14s} {'scene':17s} {'motions':>7s} {'valid':>6s} "
            f"{'OMPL, exact, per state µs':>26s} {'OMPL, new, per state':>21s} "
            f"{'one call':>9s} {'×':>5s} {'answers differ':>14s}"
        )
        for rname, scenes in results.items():
            for sname, r in scenes.items():
                m = r["motion_checks"]
                print(
                    f"{rname:14s} {sname:17s} {m['motions']:7d} {m['share_valid']:6.3f} "
                    f"{m['before_us_median']:10.1f} ({m['before_us_mean']:6.0f} mean)    "
                    f"{m['per_state_us_median']:8.1f} ({m['per_state_us_mean']:4.0f})    "
                    f"{m['one_call_us_median']:5.1f} ({m['one_call_us_mean']:3.0f}) "
                    f"{m['before_us_median'] / m['one_call_us_median']:5.1f} "
                    f"{m['answers_differ']:14d}"
                )
        print("(µs per motion check, median (mean); × the median before over the one call's)")
    print_json(args, {"settings": vars(args), "robots": results})


if __name__ == "__main__":
    main()
