#!/usr/bin/env python3
"""NVIDIA Warp's SPH example, timed per step and per kernel: the CUDA peer of `sph bench`.

Runs the kernels of `warp/examples/core/example_sph.py` (the package `warp-lang`; written
against 1.0.2, whose wheel is 55 MB) unchanged: the hash-grid build, `compute_density`,
`get_acceleration`, `apply_bounds`, `kick` and `drift`, on a cube of particles at spacing h/2
with the example's small jitter (about 28 neighbours within h, as `sph bench`'s default
scene at 1M particles has). The peer is not a dependency of the project; run it by hand
where the package is installed, on the card that runs `sph bench`, in the same session:

    pip install warp-lang==1.0.2          # or: unzip the wheel into a folder on PYTHONPATH
    python3 benches/warp_sph.py --particles 1048576 4194304 --steps 200 --json warp.json
    sph bench --backend gpu --particles 1048576 --steps 256

The step time is the wall time of `--steps` whole steps between two device synchronisations
(launches are asynchronous, so this is the GPU's time once it is the bottleneck); each
kernel's time is that of `--repeat` launches of it alone on the same state, between two
synchronisations. Neighbours are counted by a kernel of this script over the same hash grid.
"""

import argparse
import json
import math
import sys
import time

import numpy as np
import warp as wp
from warp.examples.core import example_sph as ex


@wp.kernel
def count_neighbours(
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec3),
    h: float,
    out: wp.array(dtype=wp.int32),
):
    tid = wp.tid()
    i = wp.hash_grid_point_id(grid, tid)
    p = x[i]
    n = int(0)
    for j in wp.hash_grid_query(grid, p, h):
        if j != i:
            d = p - x[j]
            if wp.dot(d, d) < h * h:
                n += 1
    out[i] = n


def cube_positions(n, spacing, seed=123):
    side = max(1, round(n ** (1.0 / 3.0)))
    ijk = np.stack(np.meshgrid(*(np.arange(side),) * 3, indexing="ij"), -1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pos = (ijk + 0.5) * spacing + 0.001 * 2.0 * spacing * rng.standard_normal(ijk.shape)
    return pos.astype(np.float32), side


class Run:
    """The example's state and constants at `n` particles (h = 0.8 as in the example)."""

    def __init__(self, n):
        self.h = 0.8
        pos, side = cube_positions(n, self.h / 2.0)
        self.n = len(pos)
        self.side = side
        extent = side * self.h / 2.0
        self.width = self.height = self.length = 2.0 * extent
        self.isotropic_exp = 20.0
        self.base_density = 1.0
        mass = 0.01 * self.h**3
        self.dt = 0.01 * self.h
        self.damping = -0.95
        self.gravity = -0.1
        self.density_norm = (315.0 * mass) / (64.0 * math.pi * self.h**9)
        self.pressure_norm = -(45.0 * mass) / (math.pi * self.h**6)
        self.viscous_norm = (45.0 * 0.025 * mass) / (math.pi * self.h**6)
        self.x = wp.array(pos, dtype=wp.vec3)
        self.v = wp.zeros(self.n, dtype=wp.vec3)
        self.rho = wp.zeros(self.n, dtype=float)
        self.a = wp.zeros(self.n, dtype=wp.vec3)
        self.grid = wp.HashGrid(128, 128, 128)

    def build(self):
        self.grid.build(self.x, self.h)

    def density(self):
        wp.launch(ex.compute_density, dim=self.n,
                  inputs=[self.grid.id, self.x, self.rho, self.density_norm, self.h])

    def acceleration(self):
        wp.launch(ex.get_acceleration, dim=self.n,
                  inputs=[self.grid.id, self.x, self.v, self.rho, self.a, self.isotropic_exp,
                          self.base_density, self.gravity, self.pressure_norm,
                          self.viscous_norm, self.h])

    def bounds(self):
        wp.launch(ex.apply_bounds, dim=self.n,
                  inputs=[self.x, self.v, self.damping, self.width, self.height, self.length])

    def kick(self):
        wp.launch(ex.kick, dim=self.n, inputs=[self.v, self.a, self.dt])

    def drift(self):
        wp.launch(ex.drift, dim=self.n, inputs=[self.x, self.v, self.dt])

    def step(self):
        self.build()
        self.density()
        self.acceleration()
        self.bounds()
        self.kick()
        self.drift()

    def neighbours(self):
        self.build()
        out = wp.zeros(self.n, dtype=wp.int32)
        wp.launch(count_neighbours, dim=self.n, inputs=[self.grid.id, self.x, self.h, out])
        return float(out.numpy().mean())


def timed(f, times):
    wp.synchronize_device()
    t0 = time.perf_counter()
    for _ in range(times):
        f()
    wp.synchronize_device()
    return (time.perf_counter() - t0) * 1e3 / times


def measure(n, steps, repeat, warmup):
    r = Run(n)
    neighbours = r.neighbours()
    timed(r.step, warmup)
    step_ms = timed(r.step, steps)
    stages = {}
    for name in ("build", "density", "acceleration", "bounds", "kick", "drift"):
        stages[name] = timed(getattr(r, name), repeat)
    return {
        "particles": r.n,
        "cube_side": r.side,
        "neighbours": neighbours,
        "steps": steps,
        "ms_per_step": step_ms,
        "particle_steps_per_s": r.n / (step_ms * 1e-3),
        "stage_ms": stages,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, nargs="+", default=[1048576, 4194304])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--json", help="write the results here too")
    args = ap.parse_args()
    device = wp.get_device()
    rows = [measure(n, args.steps, args.repeat, args.warmup) for n in args.particles]
    print(f"Warp {wp.config.version} on {device.name}")
    print(f"{'particles':>10} {'nbrs':>6} {'ms/step':>8} {'p*steps/s':>10}  "
          "build density accel bounds kick drift (ms)")
    for r in rows:
        s = r["stage_ms"]
        print(f"{r['particles']:>10} {r['neighbours']:>6.1f} {r['ms_per_step']:>8.3f} "
              f"{r['particle_steps_per_s']:>10.3e}  "
              + " ".join(f"{s[k]:.3f}" for k in ("build", "density", "acceleration",
                                                  "bounds", "kick", "drift")))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"warp": wp.config.version, "device": device.name, "runs": rows}, f,
                      indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
