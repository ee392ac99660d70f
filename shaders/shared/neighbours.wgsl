// The 27-cell search of density and forces (grid::for_each_candidate): the cells around a cell
// as 9 rows (x outer, y inner) of contiguous z-ranges of the sorted order, one range a row on a
// dense grid, one per slab the range crosses (its parts) on a hashed one, so that the sums run
// in the CPU's order. A (bucket block, part) that an earlier segment of the box visited is
// empty, so no candidate is summed twice. Binds the cell ranges at 2 and 3, as both passes do.
#import common

@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> cell_end: array<u32>;

// The 27 cells around a cell: the box of their (x, y) rows and the slab parts of its z-range
// (segment = row · parts + part). No table: a register-only box keeps the loop of the dense
// grid as light as the original program's (a local array here cost NVIDIA's compiler
// memory traffic in every search).
struct CellBox {
    lo: vec3<u32>,
    hi: vec3<u32>,
    parts: u32,
}

fn cell_box(p: Params, c: vec3<u32>) -> CellBox {
    let lo = select(c - vec3<u32>(1u), vec3<u32>(0u), c == vec3<u32>(0u));
    let hi = min(c + vec3<u32>(1u), p.grid_dims - vec3<u32>(1u));
    let parts = hi.z / p.grid_slab - lo.z / p.grid_slab + 1u;
    return CellBox(lo, hi, parts);
}

// The box around the cell of position x.
fn rows_around(p: Params, x: vec3<f32>) -> CellBox {
    return cell_box(p, cell_of(p, x));
}

fn segment_count(b: CellBox) -> u32 {
    return (b.hi.x - b.lo.x + 1u) * (b.hi.y - b.lo.y + 1u) * b.parts;
}

// Grid::may_repeat: two blocks of one box can share a bucket block only when the bucket
// blocks are no more than the span of a box's original block indices.
fn grid_may_repeat(p: Params) -> bool {
    let plane = p.grid_dims.x * p.grid_dims.y;
    return grid_is_hashed(p) && p.grid_columns <= plane + 2u * p.grid_dims.y + 2u;
}

// Segment `seg`'s bucket block, and its key 2 block + part (what a repeat shares).
fn segment_block(p: Params, b: CellBox, seg: u32) -> vec2<u32> {
    let ny = b.hi.y - b.lo.y + 1u;
    let row = seg / b.parts;
    let part = seg % b.parts;
    let block = grid_block(p, b.lo.x + row / ny, b.lo.y + row % ny, b.lo.z / p.grid_slab + part);
    return vec2<u32>(block, 2u * block + part);
}

// The sorted slots [start, end) of segment `seg` of the box; empty for a segment whose
// (bucket block, part) an earlier one of the box has (only possible where grid_may_repeat,
// a small table in a large box, so the earlier keys are recomputed there, not stored).
fn segment_slots(p: Params, b: CellBox, seg: u32) -> vec2<u32> {
    let bk = segment_block(p, b, seg);
    if grid_may_repeat(p) {
        for (var earlier = 0u; earlier < seg; earlier++) {
            if segment_block(p, b, earlier).y == bk.y {
                return vec2<u32>(0u, 0u);
            }
        }
    }
    let s = b.lo.z / p.grid_slab + seg % b.parts;
    let z0 = max(b.lo.z, s * p.grid_slab);
    let z1 = min(b.hi.z, (s + 1u) * p.grid_slab - 1u);
    let base = p.grid_slab * bk.x;
    return vec2<u32>(cell_start[base + z0 % p.grid_slab], cell_end[base + z1 % p.grid_slab]);
}
