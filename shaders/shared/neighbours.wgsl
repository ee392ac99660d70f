// The 27-cell search of density and forces (grid::for_each_candidate): the cells around a cell
// as 9 rows (x outer, y inner) of contiguous z-ranges of the sorted order, one range a row on a
// dense grid, one per slab the range crosses (its parts) on a hashed one, so that the sums run
// in the CPU's order. A (bucket block, part) that an earlier segment of the box visited is
// empty, so no candidate is summed twice. Binds the cells' first slots at 2; a bucket's end
// is the next bucket's start (bucket_end), so the searches need no cell_end binding and keep
// to 4 storage buffers with the split sorted copy.
#import common

@group(0) @binding(2) var<storage, read> cell_start: array<u32>;

// One past the last sorted slot of bucket c: the counting sort lays the buckets out in bucket
// order, so it is where bucket c + 1 starts (the last one ends at the last particle), which
// is what the ranges stage writes as cell_end.
fn bucket_end(p: Params, c: u32) -> u32 {
    if c + 1u < p.num_cells {
        return cell_start[c + 1u];
    }
    return p.num_particles;
}

// The 27 cells around a cell: the box of their (x, y) rows and the slab parts of its z-range
// (segment = row · parts + part). No table: a register-only box keeps the loop of the dense
// grid as light as the original program's (a local array here cost NVIDIA's compiler
// memory traffic in every search).
struct CellBox {
    lo: vec3<u32>,
    hi: vec3<u32>,
    parts: u32,
    // The slab of lo.z (0 on a dense grid).
    first_slab: u32,
}

fn cell_box(p: Params, c: vec3<u32>) -> CellBox {
    let lo = select(c - vec3<u32>(1u), vec3<u32>(0u), c == vec3<u32>(0u));
    let hi = min(c + vec3<u32>(1u), p.grid_dims - vec3<u32>(1u));
    let first_slab = lo.z / p.grid_slab;
    return CellBox(lo, hi, hi.z / p.grid_slab - first_slab + 1u, first_slab);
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

// seg / d for the small divisors of a box (d = 1, 2, 3, seg < 18): a multiply and a shift,
// exact there, where an integer division costs a GPU tens of instructions per segment.
fn div_small(seg: u32, d: u32) -> u32 {
    return (seg * (65536u / d + 1u)) >> 16u;
}

// Segment `seg`'s row (x, y), its slab and its key 2 block + part (what a repeat shares),
// and its bucket block.
struct Segment {
    x: u32,
    y: u32,
    slab: u32,
    block: u32,
    key: u32,
}

fn segment_of(p: Params, b: CellBox, seg: u32) -> Segment {
    let ny = b.hi.y - b.lo.y + 1u;
    let row = div_small(seg, b.parts);
    let part = seg - row * b.parts;
    let dx = div_small(row, ny);
    let x = b.lo.x + dx;
    let y = b.lo.y + row - dx * ny;
    let slab = b.first_slab + part;
    let block = grid_block(p, x, y, slab);
    return Segment(x, y, slab, block, 2u * block + part);
}

// The first and last bucket of segment `seg` of the box, and 1 (0 for a segment whose
// (bucket block, part) an earlier one of the box has, which has none): what segment_slots
// reads the ranges of, and what another particle set sorted over the same grid reads its own
// ranges by. A repeat is only possible where grid_may_repeat (a small table in a large box),
// so the earlier keys are recomputed there, not stored.
fn segment_buckets(p: Params, b: CellBox, seg: u32) -> vec3<u32> {
    if !grid_is_hashed(p) {
        // The original grid: one part a row, the cells z lo..hi of column y + x dimY.
        let ny = b.hi.y - b.lo.y + 1u;
        let dx = div_small(seg, ny);
        let column = b.lo.y + seg - dx * ny + (b.lo.x + dx) * p.grid_dims.y;
        let base = column * p.grid_dims.z;
        return vec3<u32>(base + b.lo.z, base + b.hi.z, 1u);
    }
    let sg = segment_of(p, b, seg);
    if grid_may_repeat(p) {
        for (var earlier = 0u; earlier < seg; earlier++) {
            if segment_of(p, b, earlier).key == sg.key {
                return vec3<u32>(0u, 0u, 0u);
            }
        }
    }
    let z0 = max(b.lo.z, sg.slab * p.grid_slab);
    let z1 = min(b.hi.z, (sg.slab + 1u) * p.grid_slab - 1u);
    let base = p.grid_slab * sg.block;
    return vec3<u32>(base + z0 - sg.slab * p.grid_slab, base + z1 - sg.slab * p.grid_slab, 1u);
}

// The sorted slots [start, end) of segment `seg` of the box; empty for a repeated one.
fn segment_slots(p: Params, b: CellBox, seg: u32) -> vec2<u32> {
    let buckets = segment_buckets(p, b, seg);
    if buckets.z == 0u {
        return vec2<u32>(0u, 0u);
    }
    return vec2<u32>(cell_start[buckets.x], bucket_end(p, buckets.y));
}
