"""Surface meshes from Python: closed, of the fluid's volume, the same on the GPU and the
CPU, written as OBJ and PLY."""

import numpy as np
import pytest

import sph


def edge_use(triangles):
    """How many triangles use each undirected edge, and how many run each directed edge."""
    t = triangles.astype(np.int64)
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    undirected = np.sort(directed, axis=1)
    _, per_edge = np.unique(undirected, axis=0, return_counts=True)
    _, per_directed = np.unique(directed, axis=0, return_counts=True)
    return per_edge, per_directed


def signed_volume(vertices, triangles):
    v = vertices.astype(np.float64)
    a, b, c = v[triangles[:, 0]], v[triangles[:, 1]], v[triangles[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def assert_closed(mesh):
    assert mesh.triangle_count > 1000
    per_edge, per_directed = edge_use(mesh.triangles)
    # Every edge shared by exactly two triangles, which run it in opposite directions.
    assert (per_edge == 2).all(), np.bincount(per_edge)
    assert (per_directed == 1).all()
    assert mesh.is_closed()
    mesh.check()


@pytest.fixture(scope="module")
def settled():
    """A dam break 60 steps in (the column slumping), on the CPU."""
    scene = sph.Scene.builtin("dam_break", particles=1500)
    sim = sph.Simulation(scene, backend="cpu")
    sim.step(60)
    return sim


def test_the_mesh_is_closed_and_holds_the_fluids_volume(settled):
    mesh = settled.mesh()
    assert_closed(mesh)
    fluid = len(settled) * settled.mass / settled.rest_density
    vol = signed_volume(mesh.vertices, mesh.triangles)
    assert vol == pytest.approx(mesh.volume(), rel=1e-9)
    assert abs(vol / fluid - 1) < 0.05, vol / fluid
    # Normals are unit length and point outward: away from the fluid's centre on average.
    n = mesh.normals.astype(np.float64)
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-4)
    out = mesh.vertices - mesh.vertices.mean(axis=0)
    assert (np.einsum("ij,ij->i", n, out) > 0).mean() > 0.9
    # A higher iso value shrinks the mesh.
    assert settled.mesh(iso=0.7).volume() < 0.97 * vol


def test_gpu_and_cpu_meshes_agree(gpu_backend):
    scene = sph.Scene.builtin("dam_break", particles=1500)
    gpu = sph.Simulation(scene, backend=gpu_backend)
    gpu.step(60)
    g = gpu.mesh()
    assert_closed(g)
    # The CPU reference of the same particles (read back from the GPU): the same vertices
    # and triangles in another order, so the same counts and volume.
    c = sph.reconstruct(gpu.positions(), gpu.spacing)
    assert (g.vertex_count, g.triangle_count) == (c.vertex_count, c.triangle_count)
    assert g.volume() == pytest.approx(c.volume(), rel=1e-5)
    assert np.allclose(np.sort(g.vertices, axis=0), np.sort(c.vertices, axis=0), atol=1e-6)
    mesher = sph.Mesher(backend=gpu_backend)
    assert mesher.backend == "gpu"
    m = mesher.reconstruct(gpu.positions().astype(np.float64), gpu.spacing)
    assert m.triangle_count == g.triangle_count
    assert m.volume() == pytest.approx(g.volume(), rel=1e-5)


def test_meshes_are_written_as_obj_and_ply(settled, tmp_path):
    mesh = settled.mesh()
    obj = tmp_path / "surface.obj"
    mesh.write(obj)
    lines = obj.read_text().splitlines()
    v = np.array([[float(x) for x in l.split()[1:]] for l in lines if l.startswith("v ")])
    f = [l.split()[1:] for l in lines if l.startswith("f ")]
    assert v.shape == (mesh.vertex_count, 3)
    assert np.allclose(v, mesh.vertices, atol=1e-6)
    assert len(f) == mesh.triangle_count
    first = [int(x.split("//")[0]) - 1 for x in f[0]]
    assert first == mesh.triangles[0].tolist()
    ply = tmp_path / "surface.ply"
    mesh.write(ply)
    head = ply.read_bytes().split(b"end_header\n")[0].decode()
    assert f"element vertex {mesh.vertex_count}" in head
    assert f"element face {mesh.triangle_count}" in head
    with pytest.raises(ValueError, match="name it .obj or .ply"):
        mesh.write(tmp_path / "surface.stl")


def test_bad_mesh_input_raises_value_error():
    with pytest.raises(ValueError, match=r"surface parameter `radius` = 100 is outside"):
        sph.reconstruct(np.zeros((4, 3)), 0.01, radius=100)
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        sph.reconstruct(np.zeros((4, 2)), 0.01)
    with pytest.raises(ValueError, match="particle spacing must be"):
        sph.reconstruct(np.zeros((4, 3)), -1.0)
    with pytest.raises(ValueError, match="non-finite position"):
        sph.reconstruct(np.array([[0, 0, 0], [np.nan, 0, 0]]), 0.01)
    assert sph.reconstruct(np.zeros((0, 3)), 0.01).triangle_count == 0


def test_the_anisotropic_kernel_keeps_a_lone_droplet():
    # A jittered 6 x 5 x 4 block and one droplet 6 spacings above it.
    dx = 0.01
    rng = np.random.default_rng(4)
    grid = np.stack(np.meshgrid(np.arange(6), np.arange(5), np.arange(4), indexing="ij"), -1)
    block = grid.reshape(-1, 3) * dx + rng.uniform(-0.05, 0.05, (120, 3)) * dx
    pos = np.vstack([block, [[0.023, 0.021, 0.091]]]).astype(np.float32)
    iso = sph.reconstruct(pos, dx)
    aniso = sph.reconstruct(pos, dx, kernel="anisotropic")
    assert iso.is_closed() and aniso.is_closed()
    # The droplet adds a body (χ = 2 each) with the anisotropic kernel only.
    assert iso.euler_characteristic() == 2
    assert aniso.euler_characteristic() == 4
    with pytest.raises(ValueError, match="'anisotropic'"):
        sph.reconstruct(pos, dx, kernel="round")


def test_the_anisotropic_kernel_on_the_gpu_keeps_the_droplet_as_the_cpu_does(gpu_backend):
    # A jittered 8 x 6 x 5 block and one droplet 5 spacings beside it.
    dx = 0.01
    rng = np.random.default_rng(9)
    grid = np.stack(np.meshgrid(np.arange(8), np.arange(6), np.arange(5), indexing="ij"), -1)
    block = grid.reshape(-1, 3) * dx + rng.uniform(-0.1, 0.1, (240, 3)) * dx
    pos = np.vstack([block, [[0.121, 0.027, 0.021]]]).astype(np.float32)
    mesher = sph.Mesher(backend=gpu_backend)
    g = mesher.reconstruct(pos, dx, kernel="anisotropic")
    c = sph.reconstruct(pos, dx, kernel="anisotropic")
    assert_closed(g)
    assert g.euler_characteristic() == c.euler_characteristic() == 4
    assert abs(g.triangle_count - c.triangle_count) <= 0.005 * c.triangle_count
    assert g.volume() == pytest.approx(c.volume(), rel=5e-3)
    # The isotropic kernel loses the droplet on the GPU too.
    assert mesher.reconstruct(pos, dx).euler_characteristic() == 2
    with pytest.raises(ValueError, match="'anisotropic'"):
        mesher.reconstruct(pos, dx, kernel="round")
    # A simulation's own buffer, meshed on the GPU with either kernel.
    sim = sph.Simulation(sph.Scene.builtin("dam_break", particles=1500), backend=gpu_backend)
    sim.step(40)
    a = sim.mesh(kernel="anisotropic")
    assert_closed(a)
    ref = sph.reconstruct(sim.positions(), sim.spacing, kernel="anisotropic")
    assert a.volume() == pytest.approx(ref.volume(), rel=5e-3)
