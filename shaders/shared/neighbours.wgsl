// The 27-cell search of density and forces (grid::for_each_candidate): the cells around a cell
// as 9 contiguous z-ranges of the sorted order, x outer and y inner as on the CPU, so that the
// sums run in the CPU's order. On a hashed grid a row whose column bucket an earlier row of the
// box already visited is empty, so no candidate is summed twice. Binds the cell ranges at 2
// and 3, as both passes do.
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

// The column bucket of row `row` of the box (rows y fastest, as the CPU loops).
fn row_column(p: Params, b: CellBox, row: u32) -> u32 {
    let ny = b.hi.y - b.lo.y + 1u;
    return grid_column(p, b.lo.x + row / ny, b.lo.y + row % ny);
}

// The sorted slots [start, end) of row `row` of the box; empty when an earlier row shares its
// bucket (hashed grids only).
fn row_slots(p: Params, b: CellBox, row: u32) -> vec2<u32> {
    let column = row_column(p, b, row);
    if grid_is_hashed(p) {
        for (var earlier = 0u; earlier < row; earlier++) {
            if row_column(p, b, earlier) == column {
                return vec2<u32>(0u, 0u);
            }
        }
    }
    let base = p.grid_dims.z * column;
    return vec2<u32>(cell_start[base + b.lo.z], cell_end[base + b.hi.z]);
}
