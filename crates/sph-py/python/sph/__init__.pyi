"""Type stubs of the `sph` package (the native module `sph._sph`)."""

import os
from typing import Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "os.PathLike[str]"]
_Backend = Literal["cpu", "gpu", "auto"]
_ParamValue = Union[bool, int, float, str, list[float], tuple[float, float, float], None]

def builtin_scenes() -> list[str]:
    """Names of the built-in scenes, the default first."""

def builtin_scene_toml(name: str) -> str:
    """The TOML text of a built-in scene, comments included. ValueError for an unknown name."""

class Scene:
    """A scene: the box, the parameters and the fluid's initial shapes. Checked when made:
    a malformed scene raises ValueError with the message `sph run` prints for it."""

    @staticmethod
    def builtin(name: str, particles: Optional[int] = None) -> Scene:
        """A built-in scene, rescaled to about `particles` particles when given."""
    @staticmethod
    def load(name_or_path: _Path, particles: Optional[int] = None) -> Scene:
        """A built-in name, or else the path of a TOML scene file (at most 1 MiB)."""
    @staticmethod
    def from_toml(text: str, path: str = "<string>", particles: Optional[int] = None) -> Scene:
        """A scene from TOML text; `path` names it in error messages."""
    def with_particles(self, n: int) -> Scene:
        """The same scene rescaled (spacing, h, a given dt) to about `n` particles."""
    def with_params(self, **params: _ParamValue) -> Scene:
        """The same scene with `[params]` fields changed (`viscosity=0.1`,
        `formulation="classic"`, `gravity=[0, -9.81, 0]`, `dt=None`). ValueError names an
        unknown field or a bad value."""
    def to_toml(self) -> str:
        """The scene as TOML text."""
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def particle_count(self) -> int:
        """Number of particles the scene starts with."""
    @property
    def params(self) -> dict[str, object]:
        """Every parameter by its scene-file name."""
    @property
    def spacing(self) -> float:
        """Lattice spacing Δx [m]."""
    @property
    def h(self) -> float:
        """Smoothing length h [m]."""
    @property
    def dt(self) -> float:
        """Time step [s]: the scene's, or the one chosen from the stability limits."""
    @property
    def mass(self) -> float:
        """Particle mass [kg]."""
    @property
    def box_min(self) -> tuple[float, float, float]:
        """The box's lower corner [m]."""
    @property
    def box_max(self) -> tuple[float, float, float]:
        """The box's upper corner [m]."""

class Particles:
    """Particle arrays at one instant, read back once, one NumPy array per field."""

    @property
    def position(self) -> npt.NDArray[np.float32]:
        """Positions [m], shape (N, 3)."""
    @property
    def velocity(self) -> npt.NDArray[np.float32]:
        """Velocities v^n [m/s], shape (N, 3)."""
    @property
    def density(self) -> npt.NDArray[np.float32]:
        """Densities [kg/m³], shape (N,)."""
    @property
    def pressure(self) -> npt.NDArray[np.float32]:
        """Pressures [Pa], shape (N,)."""
    @property
    def id(self) -> npt.NDArray[np.uint32]:
        """Particle ids, shape (N,): 0..N-1 in id order."""
    @property
    def time(self) -> float:
        """Simulated time [s]."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def spacing(self) -> float:
        """Lattice spacing Δx [m]."""
    def write(self, path: _Path, format: Optional[Literal["ply", "vtk", "vtu", "xyz"]] = None) -> None:
        """Writes binary PLY, binary legacy VTK, VTK XML (.vtu, every field, as `sph run
        --format vtu`) or raw XYZ (by `format` or the extension), atomically. OSError when
        the file cannot be written."""
    def __len__(self) -> int: ...

class Mesh:
    """A surface mesh: vertices, outward unit normals, counter-clockwise triangles."""

    @property
    def vertices(self) -> npt.NDArray[np.float32]:
        """Vertex positions [m], shape (V, 3)."""
    @property
    def normals(self) -> npt.NDArray[np.float32]:
        """Outward unit normals, shape (V, 3)."""
    @property
    def triangles(self) -> npt.NDArray[np.uint32]:
        """Vertex indices, shape (T, 3)."""
    @property
    def vertex_count(self) -> int: ...
    @property
    def triangle_count(self) -> int: ...
    def volume(self) -> float:
        """Signed enclosed volume [m³]."""
    def area(self) -> float:
        """Surface area [m²]."""
    def euler_characteristic(self) -> int:
        """V − E + F (2 per closed body without holes)."""
    def is_closed(self) -> bool:
        """Whether the mesh is a closed, consistently oriented 2-manifold."""
    def check(self) -> None:
        """As is_closed, but raises ValueError naming the first defect."""
    def write(self, path: _Path) -> None:
        """Writes OBJ (.obj) or binary PLY with normals (.ply), atomically."""

class Mesher:
    """A surface mesher that keeps its device and buffers between meshes."""

    def __init__(self, backend: _Backend = "auto", adapter: Optional[str] = None) -> None: ...
    @property
    def backend(self) -> Literal["cpu", "gpu"]: ...
    @property
    def adapter(self) -> str: ...
    def reconstruct(
        self,
        positions: npt.ArrayLike,
        spacing: float,
        radius: float = 2.5,
        cell: float = 0.5,
        iso: float = 0.5,
        kernel: Literal["isotropic", "anisotropic"] = "isotropic",
    ) -> Mesh:
        """The surface of particles at `positions` (N, 3) [m] of lattice spacing `spacing` [m]
        (settings as `sph.reconstruct`; both kernels on either backend)."""

def reconstruct(
    positions: npt.ArrayLike,
    spacing: float,
    radius: float = 2.5,
    cell: float = 0.5,
    iso: float = 0.5,
    kernel: Literal["isotropic", "anisotropic"] = "isotropic",
) -> Mesh:
    """The surface of particles at `positions` (N, 3) [m] on the CPU (`Mesher` for the GPU). `radius` and `cell` in
    spacings, `iso` the level of the normalised field (0.5 encloses the fluid's volume);
    `kernel` "anisotropic" stretches each particle's metaball along its neighbours (keeps
    spray and thin sheets), "isotropic" is one sphere per particle. ValueError for another."""

def write_pvd(path: _Path, frames: Sequence[tuple[float, str]]) -> None:
    """Writes a ParaView collection (.pvd) listing VTU frames as (time [s], file name
    relative to the collection's folder) pairs, as `sph run --format vtu` writes
    particles.pvd; atomically. ValueError for a non-finite time."""

class Simulation:
    """A running simulation on the CPU reference solver or the GPU."""

    def __init__(self, scene: Scene, backend: _Backend = "auto", adapter: Optional[str] = None) -> None:
        """`backend`: "cpu", "gpu" (the adapter named by `adapter` or WGPU_ADAPTER_NAME, else
        the best GPU, else lavapipe) or "auto" (a hardware GPU, else the CPU). ValueError for
        a bad scene or backend name, RuntimeError when no device can be had. A scene with
        solver="dfsph" (`Scene.with_params(solver="dfsph")`) runs DFSPH on either backend (the
        GPU's matches the CPU's bit for bit on lavapipe)."""
    def step(self, n: int = 1) -> None:
        """Advances `n` time steps (GIL released; Ctrl-C raises KeyboardInterrupt)."""
    def advance_to(self, time: float) -> int:
        """Steps until the simulated time reaches `time` [s]; returns the steps taken."""
    def particles(self, order: Literal["id", "storage"] = "id") -> Particles:
        """The particles now, read back once."""
    def positions(self) -> npt.NDArray[np.float32]:
        """Positions now [m], shape (N, 3), by id."""
    def diagnostics(self) -> dict[str, object]:
        """time, steps, energies [J], momentum, v_max [m/s], density range, outside_box,
        on_wall, non_finite."""
    def mesh(
        self,
        radius: float = 2.5,
        cell: float = 0.5,
        iso: float = 0.5,
        kernel: Literal["isotropic", "anisotropic"] = "isotropic",
    ) -> Mesh:
        """The fluid's surface now (on the GPU from the simulation's own buffer), with either
        kernel (see `sph.reconstruct`)."""
    def write_frame(self, path: _Path, format: Optional[Literal["ply", "vtk", "vtu", "xyz"]] = None) -> None:
        """Writes the particles now (see Particles.write)."""
    @property
    def backend(self) -> Literal["cpu", "gpu"]: ...
    @property
    def adapter(self) -> str: ...
    @property
    def scene(self) -> str: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def solver(self) -> Literal["wcsph", "dfsph"]: ...
    @property
    def dt(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def sound_speed(self) -> float: ...
    @property
    def spacing(self) -> float: ...
    @property
    def h(self) -> float: ...
    @property
    def rest_density(self) -> float: ...
    def __len__(self) -> int: ...
