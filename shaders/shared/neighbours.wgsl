// The 27-cell search of density and forces (grid::for_each_candidate): the cells around a cell
// as 9 rows (x outer, y inner) of contiguous z-ranges of the sorted order, one range a row on a
// dense grid, one per slab the range crosses (its parts) on a hashed one, so that the sums run
// in the CPU's order. A (bucket block, part) that an earlier segment of the box visited is
// empty, so no candidate is summed twice. Binds the cell ranges at 2 and 3, as both passes do.
#import common

@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> cell_end: array<u32>;

// The 27 cells around a cell: the box of their (x, y) rows, the slab parts of its z-range,
// and, on a hashed grid, each segment's bucket block (segment = row · parts + part;
// EMPTY_SEGMENT for one whose (block, part) an earlier segment has), computed once for the box.
struct CellBox {
    lo: vec3<u32>,
    hi: vec3<u32>,
    parts: u32,
    blocks: array<u32, 18>,
}

const EMPTY_SEGMENT: u32 = 0xffffffffu;

fn cell_box(p: Params, c: vec3<u32>) -> CellBox {
    let lo = select(c - vec3<u32>(1u), vec3<u32>(0u), c == vec3<u32>(0u));
    let hi = min(c + vec3<u32>(1u), p.grid_dims - vec3<u32>(1u));
    let first_slab = lo.z / p.grid_slab;
    let parts = hi.z / p.grid_slab - first_slab + 1u;
    var b = CellBox(lo, hi, parts, array<u32, 18>());
    // A dense grid has no repeats: its segments' blocks are computed where they are read,
    // so the original grid's loop does no more work than before hashing existed.
    if !grid_is_hashed(p) {
        return b;
    }
    var keys = array<u32, 18>();
    let ny = hi.y - lo.y + 1u;
    let segments = (hi.x - lo.x + 1u) * ny * parts;
    for (var seg = 0u; seg < segments; seg++) {
        let row = seg / parts;
        let part = seg % parts;
        var block = grid_block(p, lo.x + row / ny, lo.y + row % ny, first_slab + part);
        keys[seg] = 2u * block + part;
        for (var earlier = 0u; earlier < seg; earlier++) {
            if keys[earlier] == keys[seg] {
                block = EMPTY_SEGMENT;
            }
        }
        b.blocks[seg] = block;
    }
    return b;
}

// The box around the cell of position x.
fn rows_around(p: Params, x: vec3<f32>) -> CellBox {
    return cell_box(p, cell_of(p, x));
}

fn segment_count(b: CellBox) -> u32 {
    return (b.hi.x - b.lo.x + 1u) * (b.hi.y - b.lo.y + 1u) * b.parts;
}

// The sorted slots [start, end) of segment `seg` of the box; empty for a repeated one.
fn segment_slots(p: Params, b: CellBox, seg: u32) -> vec2<u32> {
    let buckets = segment_buckets(p, b, seg);
    if buckets.z == 0u {
        return vec2<u32>(0u, 0u);
    }
    return vec2<u32>(cell_start[buckets.x], cell_end[buckets.y]);
}

// The first and last bucket of segment `seg` of the box, and 1 (0 for a repeated segment,
// which has none): what segment_slots reads the ranges of, and what another particle set
// sorted over the same grid (the obstacles' boundary particles) reads its own ranges by.
fn segment_buckets(p: Params, b: CellBox, seg: u32) -> vec3<u32> {
    var block = 0u;
    if grid_is_hashed(p) {
        block = b.blocks[seg];
        if block == EMPTY_SEGMENT {
            return vec3<u32>(0u, 0u, 0u);
        }
    } else {
        // One part a row: the row's column, as the original hash.
        let ny = b.hi.y - b.lo.y + 1u;
        block = grid_block(p, b.lo.x + seg / ny, b.lo.y + seg % ny, 0u);
    }
    let s = b.lo.z / p.grid_slab + seg % b.parts;
    let z0 = max(b.lo.z, s * p.grid_slab);
    let z1 = min(b.hi.z, (s + 1u) * p.grid_slab - 1u);
    let base = p.grid_slab * block;
    return vec3<u32>(base + z0 % p.grid_slab, base + z1 % p.grid_slab, 1u);
}
