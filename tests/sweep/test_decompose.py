"""Non-convex meshes labeled as convex parts: every surface cube labeled, cached, recorded."""

import builtins
import importlib.util
import json
import warnings

import coal
import numpy as np
import pinocchio as pin
import pytest

import sv_planning as sv
from sv_planning.robots.lshape import rigid_body
from sv_planning.sweep import Decomposition, DecompositionError
from sv_planning.sweep.decompose import cache_dir, cover_surface, mesh_arrays, mesh_key

#: tests that run CoACD (the dev extra installs it); the rest hold without it
needs_coacd = pytest.mark.skipif(
    importlib.util.find_spec("coacd") is None, reason="CoACD not installed (sv-planning[mesh])"
)

# small and fast: CoACD's coarsest settings still split an L and a U
FAST = Decomposition(preprocess_resolution=20, resolution=500, mcts_nodes=10,
                     mcts_iterations=30, mcts_max_depth=2)  # fmt: skip


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache"


def prism_mesh(outline, caps=None, half_height=0.05):
    """A closed triangle mesh: the prism over a counter-clockwise polygon.

    ``caps``: the polygon's triangles, counter-clockwise (default: a fan from vertex 0,
    for a polygon star-shaped from it).
    """
    verts = np.array([(x, y, z) for z in (-half_height, half_height) for x, y in outline])
    n = len(outline)
    caps = caps or [(0, i, i + 1) for i in range(1, n - 1)]
    tris = []
    for i in range(n):  # side walls, outward
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i)]
    for a, b, c in caps:  # bottom facing down, top facing up
        tris += [(a, c, b), (n + a, n + b, n + c)]
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(len(tris), len(verts))
    for a, b, c in tris:
        mesh.addTriangle(verts[a], verts[b], verts[c])
    mesh.endModel()
    return mesh


L_OUTLINE = [(0, 0), (0.4, 0), (0.4, 0.1), (0.1, 0.1), (0.1, 0.6), (0, 0.6)]
# a U, star-shaped from none of its vertices: its caps' triangles are listed
U_OUTLINE = [(0.15, 0), (0.3, 0), (0.3, 0.4), (0.2, 0.4), (0.2, 0.1), (0.1, 0.1), (0.1, 0.4),
             (0, 0.4), (0, 0)]  # fmt: skip
U_CAPS = [(1, 2, 3), (1, 3, 4), (0, 1, 4), (0, 4, 5), (0, 5, 8), (8, 5, 6), (8, 6, 7)]


def body(mesh, name="l"):
    return rigid_body(f"{name}mesh", [(name, mesh, pin.SE3.Identity())])


# ---- the reference: cubes the triangles touch, by an exact triangle-box overlap test ------


def _tri_box_overlap(tri, centres, h):
    """Separating-axis test (Akenine-Möller): triangle (3, 3) against cubes (n, 3) of half-side h."""
    v = tri[None, :, :] - centres[:, None, :]  # (n, 3, 3)
    e = [tri[1] - tri[0], tri[2] - tri[1], tri[0] - tri[2]]
    ok = np.ones(len(centres), dtype=bool)
    axes = [np.eye(3)[i] for i in range(3)] + [np.cross(e[0], e[1])]
    axes += [np.cross(np.eye(3)[i], ej) for i in range(3) for ej in e]
    for a in axes:
        if not np.any(a):
            continue
        p = v @ a  # (n, 3)
        r = h * np.abs(a).sum()
        ok &= ~((p.min(axis=1) > r) | (p.max(axis=1) < -r))
    return ok


def surface_cubes(labeler, q):
    """Cubes (i, j, k) that the posed mesh's triangles touch (the robot's only geometry)."""
    resolution = labeler.resolution
    vertices, triangles = mesh_arrays(labeler.robot.collision_model.geometryObjects[0].geometry)
    # every part sits on the mesh's geometry with the identity offset: its placement
    place = labeler.part_placements(q[None])[0, 0]
    rot, pos = place[:9].reshape(3, 3), place[9:]
    world = vertices @ np.asarray(rot).T + np.asarray(pos)
    out = set()
    for t in triangles:
        tri = world[t]
        lo = np.floor(tri.min(axis=0) / resolution).astype(int)
        hi = np.floor(tri.max(axis=0) / resolution).astype(int)
        idx = np.stack(np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi)],
                                   indexing="ij"), -1).reshape(-1, 3)  # fmt: skip
        hit = _tri_box_overlap(tri, (idx + 0.5) * resolution, resolution / 2)
        out.update(map(tuple, idx[hit]))
    return out


@needs_coacd
@pytest.mark.parametrize("outline, caps", [(L_OUTLINE, None), (U_OUTLINE, U_CAPS)], ids=["L", "U"])
def test_every_cube_the_surface_touches_is_labeled(outline, caps, rng):
    robot = body(prism_mesh(outline, caps))
    with pytest.warns(UserWarning, match="not convex"):
        hull = sv.SweptVolumeLabeler(robot, resolution=0.02, steps=2)
    lab = sv.SweptVolumeLabeler(robot, resolution=0.02, steps=2, decompose=FAST)
    assert lab.parts.decomposed["l"] == len(lab.parts) >= 2
    fewer = 0
    for _ in range(4):
        q = robot.sample_uniform(1, rng)[0]
        q[:3] = rng.uniform(-0.3, 0.3, 3)
        cells = set(map(tuple, lab.cells(q)))
        reference = surface_cubes(lab, q)
        assert reference and reference <= cells
        hull_cells = set(map(tuple, hull.cells(q)))
        assert cells <= hull_cells  # the parts are clipped to the hull
        fewer += len(hull_cells) - len(cells)
    assert fewer > 0


def test_triangles_outside_every_part_are_covered_by_construction():
    vertices, triangles = mesh_arrays(prism_mesh(L_OUTLINE))
    # a part set that misses most of the surface: a small box in the L's corner, and a
    # flat part (dropped)
    box = np.array([[x, y, z] for x in (0, 0.1) for y in (0, 0.1) for z in (-0.05, 0.05)])
    flat = np.array([[0, 0, 0], [0.4, 0, 0], [0, 0.6, 0], [0.4, 0.1, 0]], dtype=float)
    cover = cover_surface([box, flat], vertices, triangles)
    assert len(cover.parts) == 1 and cover.missed > 0 and cover.grown == 1
    from scipy.spatial import ConvexHull

    for part in cover.parts:
        eq = ConvexHull(part).equations
        assert (vertices @ eq[:, :3].T + eq[:, 3] <= 1e-12).all()  # every vertex inside


def test_convex_meshes_and_primitives_are_labeled_as_without_it(panda, rng):
    plain = sv.SweptVolumeLabeler(panda, resolution=0.05, steps=10)
    split = sv.SweptVolumeLabeler(panda, resolution=0.05, steps=10, decompose=True)
    assert split.parts.decomposed == {} and len(split.parts) == len(plain.parts)
    for a, b in zip(plain.parts.buffers, split.parts.buffers):
        assert np.array_equal(a, b)
    q1, q2 = panda.sample_uniform(8, rng), panda.sample_uniform(8, rng)
    assert np.array_equal(plain.counts(q1, q2), split.counts(q1, q2))
    lshape = sv.load_robot("lshape")
    assert np.array_equal(
        sv.SweptVolumeLabeler(lshape, decompose=True).counts(q1[:, :6] * 0, q2[:, :6] * 0 + 0.1),
        sv.SweptVolumeLabeler(lshape).counts(q1[:, :6] * 0, q2[:, :6] * 0 + 0.1),
    )
    assert not list(cache_dir().glob("*")) if cache_dir().exists() else True  # CoACD never ran


@needs_coacd
def test_the_decomposition_is_cached_by_content_and_settings(cache, monkeypatch):
    from sv_planning.sweep import decompose

    calls = []
    real = decompose.run_coacd
    monkeypatch.setattr(decompose, "run_coacd", lambda *a: calls.append(1) or real(*a))
    robot = body(prism_mesh(L_OUTLINE))
    first = sv.SweptVolumeLabeler(robot, resolution=0.05, decompose=FAST)
    entries = list(cache_dir().glob("*.npz"))
    assert len(calls) == 1 and len(entries) == 1
    vertices, triangles = mesh_arrays(robot.collision_model.geometryObjects[0].geometry)
    assert entries[0].stem == mesh_key(vertices, triangles, FAST)
    again = sv.SweptVolumeLabeler(robot, resolution=0.05, decompose=FAST)
    assert len(calls) == 1  # from the cache
    for a, b in zip(first.parts.buffers, again.parts.buffers):
        assert np.array_equal(a, b)
    # other settings, another entry
    sv.SweptVolumeLabeler(robot, resolution=0.05, decompose={**FAST.to_dict(), "seed": 1})
    assert len(calls) == 2 and len(list(cache_dir().glob("*.npz"))) == 2
    # no temporary files left behind
    assert not list(cache_dir().glob(".*"))


@needs_coacd
@pytest.mark.parametrize(
    "damage",
    [
        lambda p: p.write_bytes(p.read_bytes()[:40]),  # truncated
        lambda p: p.write_bytes(b"\x80\x04 not an npz"),  # a pickle-like foreign file
        lambda p: np.savez(p.open("wb"), key=np.array("other"), points=np.zeros((4, 3)),
                           offsets=np.array([0, 4])),  # fmt: skip
        lambda p: np.savez(p.open("wb"), key=np.array(p.stem), points=np.zeros((4, 3)),
                           offsets=np.array([0, 9])),  # fmt: skip
        lambda p: np.savez(p.open("wb"), key=np.array(p.stem),
                           points=np.array([[0, 0, 0]], dtype=object), offsets=np.array([0, 1])),
    ],
    ids=["truncated", "foreign", "other-key", "bad-offsets", "object-array"],
)
def test_a_corrupt_cache_entry_is_refused_and_recomputed(damage, monkeypatch):
    from sv_planning.sweep import decompose

    robot = body(prism_mesh(L_OUTLINE))
    first = sv.SweptVolumeLabeler(robot, resolution=0.05, decompose=FAST)
    (entry,) = cache_dir().glob("*.npz")
    damage(entry)
    calls = []
    real = decompose.run_coacd
    monkeypatch.setattr(decompose, "run_coacd", lambda *a: calls.append(1) or real(*a))
    with pytest.warns(UserWarning, match="refusing the corrupt decomposition cache entry"):
        again = sv.SweptVolumeLabeler(robot, resolution=0.05, decompose=FAST)
    assert calls == [1]
    for a, b in zip(first.parts.buffers, again.parts.buffers):
        assert np.array_equal(a, b)  # CoACD is deterministic for a seed
    with np.load(entry, allow_pickle=False) as z:
        assert str(z["key"][()]) == entry.stem  # rewritten


def test_without_coacd_a_clear_error_and_no_decomposition_needs_none(monkeypatch):
    real_import = builtins.__import__

    def no_coacd(name, *args, **kwargs):
        if name == "coacd":
            raise ImportError("No module named 'coacd'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_coacd)
    robot = body(prism_mesh(L_OUTLINE))
    with pytest.raises(DecompositionError, match=r"pip install 'sv-planning\[mesh\]'"):
        sv.SweptVolumeLabeler(robot, resolution=0.05, decompose=True)
    assert isinstance(DecompositionError("x"), sv.SVPlanningError)
    with pytest.warns(UserWarning, match="not convex"):
        sv.SweptVolumeLabeler(robot, resolution=0.05)  # the hull needs no CoACD


@pytest.mark.parametrize(
    "value, match",
    [
        ("yes", "decompose must be"),
        ({"threshold": 0}, "threshold"),
        ({"thresold": 0.1}, "unknown settings"),
        ({"max_convex_hull": 0}, "max_convex_hull"),
        ({"resolution": 2.5}, "resolution"),
        ({"library": "vhacd"}, "library"),
    ],
)
def test_bad_settings_are_refused(value, match, lshape):
    with pytest.raises(sv.LabelerSettingsError, match=match):
        sv.SweptVolumeLabeler(lshape, decompose=value)


@needs_coacd
def test_another_coacd_version_is_refused():
    robot = body(prism_mesh(L_OUTLINE))
    with pytest.raises(DecompositionError, match="coacd==0.0.1.*is installed"):
        sv.SweptVolumeLabeler(robot, decompose={"library": "coacd==0.0.1"})


def test_the_settings_are_recorded_and_round_trip():
    lab = sv.SweptVolumeLabeler(sv.load_robot("lshape"), decompose=FAST)
    assert lab.decomposition == FAST and "decompose=Decomposition(" in repr(lab)
    assert Decomposition(**json.loads(json.dumps(FAST.to_dict()))) == FAST
    assert sv.SweptVolumeLabeler(sv.load_robot("lshape")).decomposition is None


def test_the_test_meshes_are_closed_and_outward():
    for outline, caps, area in ((L_OUTLINE, None, 0.09), (U_OUTLINE, U_CAPS, 0.09)):
        v, t = mesh_arrays(prism_mesh(outline, caps))
        signed = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
        assert signed == pytest.approx(area * 0.1)
        _, weld = np.unique(v, axis=0, return_inverse=True)  # Coal stores a triangle soup
        t = weld.reshape(-1)[t]
        edges = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
        _, count = np.unique(edges, axis=0, return_counts=True)
        assert (count == 2).all()


# ---- a URDF link, datasets and the command line ---------------------------------------------


def write_stl(path, mesh):
    """A binary STL of a Coal mesh."""
    v, t = mesh_arrays(mesh)
    tri = v[t].astype("<f4")
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).astype("<f4")
    rec = np.zeros(len(t), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = normal, tri
    path.write_bytes(b"\0" * 80 + np.uint32(len(t)).tobytes() + rec.tobytes())


@pytest.fixture
def l_arm(tmp_path):
    """A one-joint URDF arm whose link is the L prism's STL."""
    write_stl(tmp_path / "l.stl", prism_mesh(L_OUTLINE))
    geometry = '<geometry><mesh filename="l.stl"/></geometry>'
    (tmp_path / "arm.urdf").write_text(f"""<?xml version="1.0"?>
<robot name="larm">
  <link name="base"/>
  <link name="l"><collision>{geometry}</collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="l"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
""")
    return tmp_path / "arm.urdf"


@needs_coacd
def test_a_urdf_link_is_split_and_its_surface_labeled(l_arm, rng):
    robot = sv.load_robot(str(l_arm), package_dirs=[str(l_arm.parent)])
    with pytest.warns(UserWarning, match="not convex"):
        hull = sv.SweptVolumeLabeler(robot, resolution=0.02, steps=4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # split, the mesh is no longer reported as a hull
        lab = sv.SweptVolumeLabeler(robot, resolution=0.02, steps=4, decompose=FAST)
    ((name, parts),) = lab.parts.decomposed.items()
    assert parts >= 2
    for q in rng.uniform(-3, 3, (3, 1)):
        cells = set(map(tuple, lab.cells(q)))
        assert surface_cubes(lab, q) <= cells
        assert len(cells) < len(hull.cells(q))


@needs_coacd
def test_datasets_record_the_decomposition_and_refuse_other_settings(l_arm, tmp_path):
    from sv_planning.learn.dataset import DatasetError, DatasetSpec, build_dataset, load_dataset

    urdf = str(l_arm)
    spec = DatasetSpec(robot=urdf, pairs=4, shard_size=2, resolution=0.05, steps=4,
                       decompose=FAST.to_dict())  # fmt: skip
    assert spec.decompose == FAST
    assert DatasetSpec(**json.loads(json.dumps(spec.to_dict()))) == spec
    build_dataset(spec, tmp_path / "split", workers=1, progress=False)
    data = load_dataset(tmp_path / "split")
    assert data.spec.decompose == FAST
    lab = sv.SweptVolumeLabeler(sv.load_robot(urdf), resolution=0.05, steps=4, decompose=FAST)
    assert np.array_equal(data.sv, lab.volumes(data.q1, data.q2))
    with pytest.raises(DatasetError, match="other settings \\(decompose: \\{"):
        build_dataset(DatasetSpec(robot=urdf, pairs=4, shard_size=2, resolution=0.05, steps=4),
                      tmp_path / "split", workers=1, progress=False)  # fmt: skip
    # a manifest from before the field: labeled as hulls, resumed as hulls, refused split
    with pytest.warns(UserWarning, match="not convex"):
        build_dataset(replace_decompose(spec, None), tmp_path / "hull", workers=1, progress=False)
    manifest = json.loads((tmp_path / "hull" / "manifest.json").read_text())
    del manifest["spec"]["decompose"]
    (tmp_path / "hull" / "manifest.json").write_text(json.dumps(manifest))
    assert load_dataset(tmp_path / "hull").spec.decompose is None
    with pytest.warns(UserWarning, match="not convex"):
        build_dataset(replace_decompose(spec, None), tmp_path / "hull", workers=1, progress=False)
    with pytest.raises(DatasetError, match="other settings \\(decompose: None there"):
        build_dataset(spec, tmp_path / "hull", workers=1, progress=False)


def replace_decompose(spec, value):
    from dataclasses import replace

    return replace(spec, decompose=value)


@needs_coacd
def test_the_command_line_takes_decompose(l_arm, capsys):
    from sv_planning.cli import main

    args = ["sweep", "--robot", str(l_arm), "--q1", "0", "--q2", "1", "--resolution", "0.05",
            "--steps", "4", "--json"]  # fmt: skip
    with pytest.warns(UserWarning, match="not convex"):
        assert main(args) == 0
    hull = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert hull["decompose"] is None
    assert main([*args, "--decompose", "0.05"]) == 0
    out = capsys.readouterr().out
    split = json.loads(out.strip().splitlines()[-1])
    assert split["decompose"] == Decomposition().to_dict()
    assert "as convex parts: l_0" in out and split["cells"] < hull["cells"]


@needs_coacd
def test_the_torch_backend_labels_the_parts_as_the_c_kernel(rng):
    pytest.importorskip("torch")
    robot = body(prism_mesh(U_OUTLINE, U_CAPS))
    c = sv.SweptVolumeLabeler(robot, resolution=0.03, steps=6, decompose=FAST)
    t = sv.SweptVolumeLabeler(robot, resolution=0.03, steps=6, decompose=FAST, device="cpu")
    q1, q2 = robot.sample_uniform(6, rng), robot.sample_uniform(6, rng)
    q1[:, :3] = q2[:, :3] = 0.1
    assert np.array_equal(c.counts(q1, q2), t.counts(q1, q2))
