// A workgroup's exclusive prefix sum over its WG invocations, one u32 each, through workgroup
// memory (Hillis-Steele). Every invocation of the workgroup must call it (it has barriers).
// Integer sums: exact, whatever the order.
#import common

var<workgroup> tile: array<u32, WG>;

// Returns (the sum of x over the invocations before lid, the workgroup's total).
fn tile_exclusive_scan(lid: u32, x: u32) -> vec2<u32> {
    tile[lid] = x;
    workgroupBarrier();
    for (var d = 1u; d < WG; d = d << 1u) {
        var y = 0u;
        if lid >= d {
            y = tile[lid - d];
        }
        workgroupBarrier();
        tile[lid] += y;
        workgroupBarrier();
    }
    let inclusive = tile[lid];
    let total = tile[WG - 1u];
    // The tile may be reused by the caller right away.
    workgroupBarrier();
    return vec2<u32>(inclusive - x, total);
}
