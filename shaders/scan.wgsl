// Exclusive prefix sum of any length, in levels: `scan_blocks` scans each block of WG elements
// and writes the block's total to `block_sums`; the block sums are scanned the same way (the
// next level); `add_offsets` then adds each block's scanned offset to its elements, top level
// first. Integer sums, so the result is exact and independent of the block size.
#import common
#import tile_scan

struct ScanParams {
    len: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> scan: ScanParams;
@group(0) @binding(1) var<storage, read> input: array<u32>;
@group(0) @binding(2) var<storage, read_write> output: array<u32>;
@group(0) @binding(3) var<storage, read_write> block_sums: array<u32>;

@compute @workgroup_size(WG)
fn scan_blocks(inv: Invocation) {
    let block = workgroup_number(inv.wg, inv.nwg);
    let lid = inv.lid;
    let i = block * WG + lid;
    var x = 0u;
    if i < scan.len {
        x = input[i];
    }
    let s = tile_exclusive_scan(lid, x);
    if i < scan.len {
        output[i] = s.x;
    }
    if lid == WG - 1u && block * WG < scan.len {
        block_sums[block] = s.y;
    }
}

// Bound as `input` = the scanned block sums of the next level, `output` = this level's scan.
@compute @workgroup_size(WG)
fn add_offsets(inv: Invocation) {
    let block = workgroup_number(inv.wg, inv.nwg);
    let lid = inv.lid;
    let i = block * WG + lid;
    if i < scan.len {
        output[i] += input[block];
    }
}
