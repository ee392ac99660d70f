// The anisotropic kernel's neighbour cells (Rust: sph-wgpu src/surface/anisotropy.rs; CPU
// twin: sph-core surface::anisotropy::NeighbourCells): the particles sorted into the cells
// of a NeighbourGrid, ascending within a cell, as the CPU's stable counting sort leaves them.
// `count` counts each cell's particles, the counts are scanned (scan.wgsl) into `start`,
// `scatter` places each particle in its cell (in arrival order, counting the cell down), and
// `sort` puts every cell's run in ascending order (a cell holds ~15 particles).
#import common
#import surface_particles
#import surface_aniso

// One count per cell, and a zero after the last (the scan's total lands in start[cells]).
@group(0) @binding(2) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read> start: array<u32>;
@group(0) @binding(4) var<storage, read_write> order: array<u32>;

@compute @workgroup_size(WG)
fn count(inv: Invocation) {
    let i = global_index(inv.wg, inv.nwg, inv.lid);
    if i >= surf.num_particles {
        return;
    }
    atomicAdd(&counts[neighbour_cell_index(particle_position(i))], 1u);
}

@compute @workgroup_size(WG)
fn scatter(inv: Invocation) {
    let i = global_index(inv.wg, inv.nwg, inv.lid);
    if i >= surf.num_particles {
        return;
    }
    let c = neighbour_cell_index(particle_position(i));
    let left = atomicSub(&counts[c], 1u);
    order[start[c] + left - 1u] = i;
}

@compute @workgroup_size(WG)
fn sort(inv: Invocation) {
    let c = global_index(inv.wg, inv.nwg, inv.lid);
    if c >= aniso.num_cells {
        return;
    }
    let a = start[c];
    let b = start[c + 1u];
    for (var k = a + 1u; k < b; k++) {
        let x = order[k];
        var j = k;
        while j > a && order[j - 1u] > x {
            order[j] = order[j - 1u];
            j--;
        }
        order[j] = x;
    }
}
