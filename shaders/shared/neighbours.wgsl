// The 27-cell search of density and forces (grid::for_each_candidate): the cells around a cell
// as 9 contiguous z-ranges of the sorted order, x outer and y inner as on the CPU, so that the
// sums run in the CPU's order. Binds the cell ranges at 2 and 3, as both passes do.
#import common

@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> cell_end: array<u32>;

// The 27 cells around a cell, as the box of their (x, y) rows.
struct CellBox {
    lo: vec3<u32>,
    hi: vec3<u32>,
}

fn cell_box(p: Params, c: vec3<u32>) -> CellBox {
    let lo = select(c - vec3<u32>(1u), vec3<u32>(0u), c == vec3<u32>(0u));
    let hi = min(c + vec3<u32>(1u), p.grid_dims - vec3<u32>(1u));
    return CellBox(lo, hi);
}

// The rows around the cell of position x (a row is one z-range).
fn rows_around(p: Params, x: vec3<f32>) -> CellBox {
    return cell_box(p, cell_of(p, x));
}

fn row_count(b: CellBox) -> u32 {
    return (b.hi.x - b.lo.x + 1u) * (b.hi.y - b.lo.y + 1u);
}

// The sorted slots [start, end) of row `row` of the box (rows y fastest, as the CPU loops).
fn row_slots(p: Params, b: CellBox, row: u32) -> vec2<u32> {
    let ny = b.hi.y - b.lo.y + 1u;
    let x = b.lo.x + row / ny;
    let y = b.lo.y + row % ny;
    let first = cell_hash(p, vec3<u32>(x, y, b.lo.z));
    let last = cell_hash(p, vec3<u32>(x, y, b.hi.z));
    return vec2<u32>(cell_start[first], cell_end[last]);
}
