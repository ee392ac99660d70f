//! Windows: how the field, cell and emission stages keep to the device's largest storage
//! binding. Planned on the CPU from what earlier stages read back.
//!
//! The per-point arrays (three u32 per point of the active bricks) may pass the device's
//! `max_storage_buffer_binding_size` (128 MiB on lavapipe and in WebGPU's defaults: 10.9M
//! active points) while the buffers themselves fit `max_buffer_size`. The field and cell
//! passes then run over [`Window`]s, runs of slots planned by [`plan_windows`] from the active
//! list, each binding the arrays' range of its own slots and their neighbours'; every
//! window's splat precedes every classification, every window's vertices every triangle, so
//! the mesh is the same bit for bit (tested). The mesh's own arrays (positions, normals,
//! indices: 11M vertices or triangles in 128 MiB) likewise: when they pass the limit,
//! emission cuts each window's slots into [`MeshWindow`]s ([`plan_mesh_windows`], from each
//! slot's first vertex and triangle, read back), each binding the arrays from its own first
//! vertex and triangle. The shaders' side of it is in `shaders/shared/surface.wgsl`
//! (`bound_index`, `own_index`).

use super::bricks::ActiveList;
use super::buffers::groups;
use super::cells::CellPass;
use super::{u32_count, GpuSurface, GpuSurfaceParams, BRICK_POINTS};
use crate::error::GpuError;
use crate::pipelines::WORKGROUP;
use glam::UVec3;

/// A run of active-brick slots that the field and cell passes handle in one go, when the
/// per-point arrays of all slots would pass the device's `max_storage_buffer_binding_size`.
/// The window binds those arrays from `bound_first` for `bound_slots` slots: its own and
/// every active brick next to them, so that its passes read their neighbours' values (corners,
/// gradients, the first vertex of an edge) while writing only their own. Slots are in brick
/// index order, so the neighbours of a run of slots (brick index within ±halo, halo =
/// 1 + bx + bx·by) are a run of slots too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// The first slot this window writes.
    pub own_first: u32,
    /// Slots it writes.
    pub own_slots: u32,
    /// The first slot its per-point bindings start at (own slots and their halo).
    pub bound_first: u32,
    /// Slots its per-point bindings hold.
    pub bound_slots: u32,
    /// Brick z-layers of the own slots (first and last).
    pub own_bz: [u32; 2],
}

impl Window {
    /// The one window of all `slots` slots, when their arrays fit one binding.
    pub fn all(slots: u32) -> Self {
        Self {
            own_first: 0,
            own_slots: slots,
            bound_first: 0,
            bound_slots: slots,
            own_bz: [0, u32::MAX],
        }
    }

    /// The (offset, size) in bytes of its bound slots in a per-point array of
    /// `slot_bytes` a slot.
    pub fn bound_range(&self, slot_bytes: u64) -> (u64, u64) {
        (
            self.bound_first as u64 * slot_bytes,
            self.bound_slots as u64 * slot_bytes,
        )
    }
}

/// The largest `end` in `ok..bad` for which `fits(end)` holds, given that it holds at `ok`
/// and fails at `bad`, and that a longer run fits only if a shorter one does.
fn longest_run(mut ok: usize, mut bad: usize, fits: impl Fn(usize) -> bool) -> usize {
    while bad - ok > 1 {
        let mid = (ok + bad) / 2;
        if fits(mid) {
            ok = mid;
        } else {
            bad = mid;
        }
    }
    ok
}

/// Cuts the active bricks (`active`: brick indices, ascending, of `bricks` bricks per axis)
/// into windows whose bound slots are at most `max_slots`, each as long as that allows.
/// `None` when even one slot's neighbours pass `max_slots`.
pub fn plan_windows(active: &[u32], bricks: UVec3, max_slots: u32) -> Option<Vec<Window>> {
    let layer = bricks.x as u64 * bricks.y as u64;
    let halo = 1 + bricks.x as u64 + layer;
    let n = active.len();
    // First slot whose brick index is at least b, and first slot past brick index b.
    let from = |b: u64| active.partition_point(|&a| (a as u64) < b);
    let past = |b: u64| active.partition_point(|&a| (a as u64) <= b);
    let mut windows = Vec::new();
    let mut s0 = 0;
    while s0 < n {
        let lo = from((active[s0] as u64).saturating_sub(halo));
        let fits = |s1: usize| past(active[s1 - 1] as u64 + halo) - lo <= max_slots as usize;
        if !fits(s0 + 1) {
            return None;
        }
        // The bound end grows with the own end: the longest run that fits.
        let s1 = longest_run(s0 + 1, n + 1, fits);
        let hi = past(active[s1 - 1] as u64 + halo);
        windows.push(Window {
            own_first: s0 as u32,
            own_slots: (s1 - s0) as u32,
            bound_first: lo as u32,
            bound_slots: (hi - lo) as u32,
            own_bz: [
                (active[s0] as u64 / layer) as u32,
                (active[s1 - 1] as u64 / layer) as u32,
            ],
        });
        s0 = s1;
    }
    Some(windows)
}

/// A run of slots whose vertices and triangles emission writes in one go. Unless the mesh's
/// own arrays (12 bytes a vertex in positions and in normals, 12 a triangle in indices) pass
/// the binding size limit, it is a whole [`Window`]; else each window's own slots are cut
/// into runs whose vertices and triangles fit, bound from `vertex_offset` and
/// `triangle_offset` (multiples of the entries that keep binding offsets aligned) for
/// `vertices` and `triangles` entries. Vertex numbers stay global, so the mesh is the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshWindow {
    /// The [`Window`] it lies in (its per-point bindings are that window's).
    pub window: usize,
    /// The first slot whose vertices and triangles it emits.
    pub own_first: u32,
    /// Slots it emits.
    pub own_slots: u32,
    /// The first vertex of its vertex bindings.
    pub vertex_offset: u32,
    /// Vertices its bindings hold.
    pub vertices: u32,
    /// The first triangle of its index binding.
    pub triangle_offset: u32,
    /// Triangles its binding holds.
    pub triangles: u32,
}

/// One mesh window per window, binding all `vertices` and `triangles` of the mesh: what
/// emission runs in while the mesh's arrays fit one binding.
pub fn whole_mesh_windows(windows: &[Window], vertices: u32, triangles: u32) -> Vec<MeshWindow> {
    windows
        .iter()
        .enumerate()
        .map(|(i, w)| MeshWindow {
            window: i,
            own_first: w.own_first,
            own_slots: w.own_slots,
            vertex_offset: 0,
            vertices,
            triangle_offset: 0,
            triangles,
        })
        .collect()
}

/// Cuts every window's own slots into [`MeshWindow`]s binding at most `max_entries` vertices
/// and as many triangles, offsets multiples of `step`; `vertex_base[s]` and
/// `triangle_base[s]` are slot s's first vertex and triangle, with one entry more (the
/// totals). `None` when one slot alone, with the rounding of its offsets, does not fit.
pub fn plan_mesh_windows(
    windows: &[Window],
    vertex_base: &[u32],
    triangle_base: &[u32],
    max_entries: u32,
    step: u32,
) -> Option<Vec<MeshWindow>> {
    let mut out = Vec::new();
    for (i, w) in windows.iter().enumerate() {
        let end = (w.own_first + w.own_slots) as usize;
        let mut a = w.own_first as usize;
        while a < end {
            let v0 = vertex_base[a] / step * step;
            let t0 = triangle_base[a] / step * step;
            let fits = |b: usize| {
                vertex_base[b] - v0 <= max_entries && triangle_base[b] - t0 <= max_entries
            };
            if !fits(a + 1) {
                return None;
            }
            let b = longest_run(a + 1, end + 1, fits);
            out.push(MeshWindow {
                window: i,
                own_first: a as u32,
                own_slots: (b - a) as u32,
                vertex_offset: v0,
                vertices: vertex_base[b] - v0,
                triangle_offset: t0,
                triangles: triangle_base[b] - t0,
            });
            a = b;
        }
    }
    Some(out)
}

/// The step of vertex or triangle offsets (12 bytes an entry) that keeps a binding's offset
/// a multiple of `alignment` bytes.
pub fn entry_step(alignment: u32) -> u32 {
    alignment / gcd(12, alignment)
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// A [`Window`] as its passes bind it.
pub(super) struct BoundWindow {
    /// The parameters with its slots ([`super::GpuSurfaceParams::for_window`]).
    pub(super) uniform: wgpu::Buffer,
    /// The (offset, size) in bytes of its bound slots in a per-point array.
    pub(super) range: (u64, u64),
    /// The workgroups over its own points (one invocation a point).
    pub(super) groups: [u32; 3],
}

/// A [`MeshWindow`] as emission binds it.
pub(super) struct BoundMeshWindow {
    /// The parameters with its slots and offsets
    /// ([`super::GpuSurfaceParams::for_mesh_window`]).
    pub(super) uniform: wgpu::Buffer,
    /// The per-point bindings of its [`Window`].
    pub(super) range: (u64, u64),
    /// The (offset, size) in bytes of its vertices and of its triangles in the mesh's arrays;
    /// `None` when it has none.
    pub(super) vertices: Option<(u64, u64)>,
    pub(super) triangles: Option<(u64, u64)>,
    pub(super) groups: [u32; 3],
}

/// The sequencer's window steps ([`GpuSurface::mesh`]): each plan, from what it needs read
/// back, and each window's uniform block, bound ranges and workgroups.
impl GpuSurface {
    /// One window of all slots when their per-point arrays fit one binding; else the
    /// windows planned from the active list, read back.
    pub(super) fn find_windows(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        list: &ActiveList,
        bricks: UVec3,
    ) -> Result<Vec<Window>, GpuError> {
        let num_active = list.num_active;
        let points = num_active as u64 * BRICK_POINTS as u64;
        u32_count(|| format!("the surface's active points ({points})"), points)?;
        let point_bytes = 4 * points;
        let binding_limit = self.binding_limit(device);
        if point_bytes <= binding_limit {
            return Ok(vec![Window::all(num_active)]);
        }
        let active_list = self.common.staging.read_now(
            device,
            queue,
            &[(&list.active, 4 * num_active as u64)],
            "surface active list",
        )?;
        let max_slots = (binding_limit / slot_bytes()).min(u32::MAX as u64) as u32;
        plan_windows(&active_list[0], bricks, max_slots).ok_or_else(|| GpuError::TooLarge {
            what: format!(
                "one window of the surface's active bricks with its neighbours ({bricks} bricks, {num_active} active)"
            ),
            needed: point_bytes,
            limit: binding_limit,
            limit_name: "max_storage_buffer_binding_size",
        })
    }

    /// Each window's uniform block, bound range and workgroups.
    pub(super) fn bind_windows(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        gp: &GpuSurfaceParams,
        windows: &[Window],
    ) -> Result<Vec<BoundWindow>, GpuError> {
        let uniforms =
            self.window_uniforms
                .write(device, queue, windows.iter().map(|w| gp.for_window(w)));
        windows
            .iter()
            .zip(uniforms)
            .map(|(w, uniform)| {
                Ok(BoundWindow {
                    uniform,
                    range: w.bound_range(slot_bytes()),
                    groups: own_point_groups(device, "classify", w.own_slots)?,
                })
            })
            .collect()
    }

    /// One mesh window per window while the mesh's arrays fit one binding; else each
    /// window's slots cut by their first vertices and triangles, read back.
    pub(super) fn find_mesh_windows(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        windows: &[Window],
        cells: &CellPass,
        nv: u32,
        nt: u32,
    ) -> Result<Vec<MeshWindow>, GpuError> {
        let (vbytes, tbytes) = (12 * nv as u64, 12 * nt as u64);
        let binding_limit = self.binding_limit(device);
        if vbytes.max(tbytes) <= binding_limit {
            return Ok(whole_mesh_windows(windows, nv, nt));
        }
        // Each slot's first vertex and triangle, from the group scans.
        let bases = self.common.staging.read_now(
            device,
            queue,
            &[
                (&cells.group_vertex_base, cells.group_bytes),
                (&cells.group_triangle_base, cells.group_bytes),
            ],
            "surface group bases",
        )?;
        let per_slot = (BRICK_POINTS / WORKGROUP) as usize;
        let slots = (cells.points / BRICK_POINTS) as usize;
        let by_slot = |g: &[u32]| -> Vec<u32> { (0..=slots).map(|s| g[s * per_slot]).collect() };
        let step = entry_step(device.limits().min_storage_buffer_offset_alignment);
        let max_entries = (binding_limit / 12).min(u32::MAX as u64) as u32;
        plan_mesh_windows(windows, &by_slot(&bases[0]), &by_slot(&bases[1]), max_entries, step)
            .ok_or_else(|| GpuError::TooLarge {
                what: format!(
                    "one brick's share of the surface mesh's vertices or triangles ({nv} vertices, {nt} triangles in all)"
                ),
                needed: vbytes.max(tbytes),
                limit: binding_limit,
                limit_name: "max_storage_buffer_binding_size",
            })
    }

    /// Each mesh window's uniform block, bound ranges and workgroups.
    pub(super) fn bind_mesh_windows(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        gp: &GpuSurfaceParams,
        windows: &[Window],
        mesh_windows: &[MeshWindow],
    ) -> Result<Vec<BoundMeshWindow>, GpuError> {
        let params = mesh_windows
            .iter()
            .map(|mw| gp.for_mesh_window(&windows[mw.window], mw));
        let uniforms = self.mesh_uniforms.write(device, queue, params);
        let out = |first: u32, n: u32| (n > 0).then(|| (12 * first as u64, 12 * n as u64));
        mesh_windows
            .iter()
            .zip(uniforms)
            .map(|(mw, uniform)| {
                Ok(BoundMeshWindow {
                    uniform,
                    range: windows[mw.window].bound_range(slot_bytes()),
                    vertices: out(mw.vertex_offset, mw.vertices),
                    triangles: out(mw.triangle_offset, mw.triangles),
                    groups: own_point_groups(device, "emission", mw.own_slots)?,
                })
            })
            .collect()
    }
}

/// Bytes of one slot in a per-point array (one u32 a point).
fn slot_bytes() -> u64 {
    4 * BRICK_POINTS as u64
}

/// The workgroups over the points of `slots` slots.
fn own_point_groups(device: &wgpu::Device, what: &str, slots: u32) -> Result<[u32; 3], GpuError> {
    groups(device, what, slots as u64 * BRICK_POINTS as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded LCG: uneven but repeatable inputs.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) as u32
        }
    }

    /// Windows cover the slots once, in order, each bound run holding its own slots and every
    /// active brick within the halo of them, within the limit; too small a limit is `None`.
    #[test]
    fn windows_partition_the_slots_and_bind_every_neighbour() {
        let bricks = UVec3::new(7, 5, 40);
        let total = bricks.x * bricks.y * bricks.z;
        let halo = 1 + bricks.x + bricks.x * bricks.y;
        // A deterministic, uneven set of active bricks: dense layers, sparse layers, gaps.
        let mut rng = Lcg(12345);
        let active: Vec<u32> = (0..total)
            .filter(|&b| {
                let r = rng.next();
                let layer = b / (bricks.x * bricks.y);
                let keep = if layer % 9 < 4 { 90 } else { 25 };
                (r % 100) < keep && layer % 13 != 5
            })
            .collect();
        for max_slots in [40u32, 77, 150, 1000, u32::MAX] {
            let Some(windows) = plan_windows(&active, bricks, max_slots) else {
                assert!(max_slots < 150, "{max_slots} slots refused");
                continue;
            };
            let mut next = 0;
            for w in &windows {
                assert_eq!(w.own_first, next);
                assert!(w.own_slots > 0 && w.bound_slots <= max_slots);
                let own = w.own_first..w.own_first + w.own_slots;
                let bound = w.bound_first..w.bound_first + w.bound_slots;
                assert!(bound.start <= own.start && own.end <= bound.end);
                for s in own.clone() {
                    for (t, &b) in active.iter().enumerate() {
                        if b.abs_diff(active[s as usize]) <= halo {
                            assert!(bound.contains(&(t as u32)), "slot {t} unbound");
                        }
                    }
                }
                let layer = bricks.x * bricks.y;
                assert_eq!(w.own_bz[0], active[own.start as usize] / layer);
                assert_eq!(w.own_bz[1], active[own.end as usize - 1] / layer);
                next = own.end;
            }
            assert_eq!(next as usize, active.len());
            if max_slots == u32::MAX {
                assert_eq!(windows.len(), 1);
            }
        }
        assert!(plan_windows(&active, bricks, 10).is_none());
    }

    /// Mesh windows cover each window's own slots in order, bind every vertex and triangle of
    /// their slots from aligned offsets, within the limit, each as long as the limit allows.
    #[test]
    fn mesh_windows_cover_every_vertex_and_triangle_within_the_limit() {
        // Uneven counts per slot: empty runs (inside or outside the fluid), dense surfaces.
        let slots = 300usize;
        let mut rng = Lcg(99);
        let mut next = || rng.next();
        let (mut vb, mut tb) = (vec![0u32], vec![0u32]);
        for s in 0..slots {
            let (v, t) = if s % 37 < 9 {
                (0, 0)
            } else {
                let v = next() % 700;
                (v, 2 * v + next() % 50)
            };
            vb.push(vb[s] + v);
            tb.push(tb[s] + t);
        }
        let windows: Vec<Window> = [(0u32, 120u32), (120, 1), (121, 179)]
            .iter()
            .map(|&(f, n)| Window {
                own_first: f,
                own_slots: n,
                bound_first: f.saturating_sub(3),
                bound_slots: n + 6,
                own_bz: [0, 0],
            })
            .collect();
        for (max, step) in [(3000u32, 64u32), (5000, 64), (20_000, 1), (u32::MAX, 64)] {
            let mws = plan_mesh_windows(&windows, &vb, &tb, max, step).unwrap();
            let mut slot = 0;
            for (i, mw) in mws.iter().enumerate() {
                assert_eq!(mw.own_first, slot, "{max}: in order");
                let w = &windows[mw.window];
                let (a, b) = (
                    mw.own_first as usize,
                    (mw.own_first + mw.own_slots) as usize,
                );
                assert!(w.own_first as usize <= a && b <= (w.own_first + w.own_slots) as usize);
                assert_eq!(mw.vertex_offset % step, 0);
                assert_eq!(mw.triangle_offset % step, 0);
                assert!(mw.vertex_offset <= vb[a] && vb[b] == mw.vertex_offset + mw.vertices);
                assert!(mw.triangle_offset <= tb[a] && tb[b] == mw.triangle_offset + mw.triangles);
                assert!(mw.vertices <= max && mw.triangles <= max);
                // As long as it can be: one slot more would pass the limit or the window.
                let last_of_window = mws.get(i + 1).is_none_or(|n| n.window != mw.window);
                if !last_of_window {
                    assert!(
                        vb[b + 1] - mw.vertex_offset > max || tb[b + 1] - mw.triangle_offset > max,
                        "{max}: mesh window {i} could hold one slot more"
                    );
                }
                slot = b as u32;
            }
            assert_eq!(slot as usize, slots);
            if max == u32::MAX {
                assert_eq!(mws.len(), windows.len());
            } else {
                assert!(
                    mws.len() > windows.len(),
                    "{max}: {} mesh windows",
                    mws.len()
                );
            }
        }
        // A slot of 1 400 triangles does not fit 1 000.
        assert!(plan_mesh_windows(&windows, &vb, &tb, 1000, 64).is_none());
    }
}
