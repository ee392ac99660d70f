"""Runs from Python: the GPU against the CPU reference, a free fall against the leapfrog's
exact answer, stepping to a time, the diagnostics."""

import numpy as np
import pytest

import sph

G = 9.81


def exact_on_this_adapter(sim):
    """lavapipe's Vulkan driver gives the CPU reference's results bit for bit (the Rust tests
    hold it to that); other adapters fuse or round differently and drift apart slowly."""
    return "llvmpipe" in sim.adapter and "Vulkan" in sim.adapter


def test_gpu_and_cpu_agree_particle_by_particle(gpu_backend, small_dam_break):
    cpu = sph.Simulation(small_dam_break, backend="cpu")
    gpu = sph.Simulation(small_dam_break, backend=gpu_backend)
    assert (cpu.backend, gpu.backend) == ("cpu", "gpu")
    assert len(cpu) == len(gpu) == small_dam_break.particle_count
    assert cpu.dt == gpu.dt and cpu.mass == gpu.mass
    exact = exact_on_this_adapter(gpu)
    start = cpu.particles().position.copy()
    for _ in range(3):
        cpu.step(40)
        gpu.step(40)
        c, g = cpu.particles(), gpu.particles()
        assert c.steps == g.steps and c.time == g.time
        for field in ("position", "velocity", "density", "pressure", "id"):
            a, b = getattr(c, field), getattr(g, field)
            if exact:
                assert np.array_equal(a, b), f"{field} after {c.steps} steps"
            else:
                assert np.allclose(a, b, rtol=1e-4, atol=1e-4 * small_dam_break.h), field
    # They moved (the column collapses), and in the same cell-sorted storage order.
    assert np.abs(c.position - start).max() > 0.05 * small_dam_break.h
    assert np.array_equal(cpu.particles(order="storage").id, gpu.particles(order="storage").id)
    dc, dg = cpu.diagnostics(), gpu.diagnostics()
    assert dc["steps"] == dg["steps"] == 120
    assert dg["kinetic_energy"] == pytest.approx(dc["kinetic_energy"], rel=1e-4)
    assert dg["density_max"] == pytest.approx(dc["density_max"], rel=1e-6)
    assert dc["outside_box"] == dg["outside_box"] == 0
    assert dc["non_finite"] == dg["non_finite"] == 0


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_a_released_ball_falls_as_the_leapfrog_says(backend, falling_ball, request):
    if backend == "gpu":
        backend = request.getfixturevalue("gpu_backend")
    sim = sph.Simulation(falling_ball, backend=backend)
    p0 = sim.particles()
    assert np.abs(p0.velocity).max() == 0.0, "released at rest"
    y0 = p0.position.astype(np.float64).mean(axis=0)
    for steps in (50, 200):
        sim.step(steps - sim.steps)
        t = sim.time
        p = sim.particles()
        # The pair forces cancel, so the centre of mass falls freely: with the half-step
        # start v^(-1/2) = v0 - a0 dt/2, leapfrog gives v = -g t and y = y0 - g t^2/2 exactly
        # (up to float32 rounding). A ball far from the walls never touches them.
        v = p.velocity.astype(np.float64).mean(axis=0)
        y = p.position.astype(np.float64).mean(axis=0)
        assert v[1] == pytest.approx(-G * t, rel=1e-5), (steps, v)
        assert abs(v[0]) < 1e-6 * G * t and abs(v[2]) < 1e-6 * G * t, v
        assert (y - y0)[1] == pytest.approx(-0.5 * G * t * t, rel=1e-4), (steps, y - y0)
        assert np.abs((y - y0)[[0, 2]]).max() < 1e-4 * 0.5 * G * t * t
    # The diagnostics see the same fall: momentum N m g t downward, kinetic energy at least
    # that of the centre of mass.
    d = sim.diagnostics()
    n_m = len(sim) * sim.mass
    assert d["momentum"][1] == pytest.approx(-n_m * G * t, rel=1e-4)
    assert d["kinetic_energy"] >= 0.5 * n_m * (G * t) ** 2 * (1 - 1e-4)
    assert d["outside_box"] == 0 and d["non_finite"] == 0


def test_advance_to_stops_at_the_first_step_past_the_time(small_dam_break):
    sim = sph.Simulation(small_dam_break, backend="cpu")
    dt = sim.dt
    taken = sim.advance_to(25.5 * dt)
    assert taken == 26 and sim.steps == 26
    assert sim.time >= 25.5 * dt and sim.time - dt < 25.5 * dt
    assert sim.advance_to(10 * dt) == 0, "already past"
    assert sim.advance_to(sim.time) == 0
    sim.step(4)
    assert sim.steps == 30
    with pytest.raises(ValueError, match="finite number of seconds"):
        sim.advance_to(float("nan"))
    with pytest.raises(ValueError, match="more than the limit"):
        sim.advance_to(1e30)


def test_bad_backends_and_missing_adapters_raise(small_dam_break, gpu_backend):
    with pytest.raises(ValueError, match='backend "quantum" is not one of'):
        sph.Simulation(small_dam_break, backend="quantum")
    with pytest.raises(RuntimeError, match='no adapter name contains "no such adapter"'):
        sph.Simulation(small_dam_break, backend="gpu", adapter="no such adapter")
    # `auto` falls back to the CPU when the named adapter does not exist.
    sim = sph.Simulation(small_dam_break, backend="auto", adapter="no such adapter")
    assert sim.backend == "cpu"
