//! The VTU and PVD files as ParaView, pyvista and meshio need them, checked with an XML parser
//! other than our reader's (roxmltree): an UnstructuredGrid piece of n points and n vertex
//! cells, every DataArray appended with an offset that points at a block whose UInt64 header
//! gives its bytes, the blocks tiling the appended data, and a collection of the frames.

use glam::Vec3;
use sph_core::io::vtu::VTK_VERTEX;
use sph_core::io::{write_pvd, write_vtu_particles, ParticleFields};

/// Positions, velocities, densities, pressures and ids.
type Fields = (Vec<Vec3>, Vec<Vec3>, Vec<f32>, Vec<f32>, Vec<u32>);

/// `n` particles with values that differ per field and per particle.
fn fields(n: usize) -> Fields {
    (
        (0..n)
            .map(|i| Vec3::new(0.01 * i as f32, 0.2 - 0.003 * i as f32, 0.05))
            .collect(),
        (0..n)
            .map(|i| Vec3::new(-1.0, 0.5 * i as f32, 1.0 / (i as f32 + 3.0)))
            .collect(),
        (0..n).map(|i| 990.0 + 1.5 * i as f32).collect(),
        (0..n).map(|i| 12.5 * i as f32).collect(),
        (0..n as u32).map(|i| 1000 - 3 * i).collect(),
    )
}

/// The file's XML (the appended data cut out, as meshio does before it parses) and the
/// appended data: the bytes after the `_`, up to `</AppendedData>`.
fn split(file: &[u8]) -> (String, &[u8]) {
    let marker = b"<AppendedData encoding=\"raw\">";
    let tag = file
        .windows(marker.len())
        .position(|w| w == marker)
        .unwrap();
    let underscore = tag + file[tag..].iter().position(|&b| b == b'_').unwrap();
    let end = b"</AppendedData>";
    let close = file.windows(end.len()).rposition(|w| w == end).unwrap();
    let xml = format!(
        "{}</AppendedData></VTKFile>",
        std::str::from_utf8(&file[..tag + marker.len()]).unwrap()
    );
    // The blocks end where the white space before the closing tag starts.
    let data = &file[underscore + 1..close];
    let trimmed = data.len()
        - data
            .iter()
            .rev()
            .take_while(|b| b.is_ascii_whitespace())
            .count();
    (xml, &data[..trimmed])
}

/// The block at `offset`: its UInt64 byte count, then that many bytes.
fn block(data: &[u8], offset: usize) -> &[u8] {
    let len = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
    &data[offset + 8..offset + 8 + len]
}

fn f32s(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn i64s(b: &[u8]) -> Vec<i64> {
    b.chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn a_vtu_file_has_the_structure_paraview_and_meshio_read() {
    let n = 7;
    let (pos, vel, rho, p, id) = fields(n);
    let f = ParticleFields::new(&pos, &vel, &rho, &p, Some(&id))
        .unwrap()
        .with_spacing(0.005);
    let mut file = Vec::new();
    write_vtu_particles(&mut file, &f, &["scene dam_break", "frame 3"]).unwrap();
    let (xml, data) = split(&file);
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("UnstructuredGrid"));
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    assert_eq!(root.attribute("header_type"), Some("UInt64"));
    let piece = doc.descendants().find(|e| e.has_tag_name("Piece")).unwrap();
    assert_eq!(piece.attribute("NumberOfPoints"), Some("7"));
    assert_eq!(piece.attribute("NumberOfCells"), Some("7"));
    let array = |parent: &str, name: &str| {
        let a = doc
            .descendants()
            .filter(|e| e.has_tag_name("DataArray"))
            .find(|e| {
                e.parent_element().unwrap().tag_name().name() == parent
                    && (name.is_empty() || e.attribute("Name") == Some(name))
            })
            .unwrap_or_else(|| panic!("no {parent}/{name}"));
        assert_eq!(a.attribute("format"), Some("appended"), "{name}");
        let offset: usize = a.attribute("offset").unwrap().parse().unwrap();
        (a, block(data, offset))
    };
    let (points, b) = array("Points", "");
    assert_eq!(points.attribute("type"), Some("Float32"));
    assert_eq!(points.attribute("NumberOfComponents"), Some("3"));
    let flat: Vec<f32> = pos.iter().flat_map(|v| v.to_array()).collect();
    assert_eq!(f32s(b), flat);
    let (_, b) = array("PointData", "velocity");
    assert_eq!(
        f32s(b),
        vel.iter().flat_map(|v| v.to_array()).collect::<Vec<_>>()
    );
    assert_eq!(f32s(array("PointData", "density").1), rho);
    assert_eq!(f32s(array("PointData", "pressure").1), p);
    let (ids, b) = array("PointData", "id");
    assert_eq!(ids.attribute("type"), Some("UInt32"));
    let back: Vec<u32> = b
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(back, id);
    // One vertex cell per particle.
    assert_eq!(
        i64s(array("Cells", "connectivity").1),
        (0..7).collect::<Vec<_>>()
    );
    assert_eq!(
        i64s(array("Cells", "offsets").1),
        (1..=7).collect::<Vec<_>>()
    );
    let (types, b) = array("Cells", "types");
    assert_eq!(types.attribute("type"), Some("UInt8"));
    assert_eq!(b, [VTK_VERTEX; 7]);
    let (spacing, b) = array("FieldData", "spacing");
    assert_eq!(spacing.attribute("NumberOfTuples"), Some("1"));
    assert_eq!(f32s(b), [0.005]);
    // The blocks tile the appended data: each starts where the one before ends.
    let mut offsets: Vec<usize> = doc
        .descendants()
        .filter(|e| e.has_tag_name("DataArray"))
        .map(|e| e.attribute("offset").unwrap().parse().unwrap())
        .collect();
    offsets.sort();
    let mut at = 0;
    for o in offsets {
        assert_eq!(o, at);
        at = o + 8 + block(data, o).len();
    }
    assert_eq!(at, data.len());
    // The notes are comments before the VTKFile element.
    let comments: Vec<&str> = doc
        .root()
        .children()
        .filter(|c| c.is_comment())
        .map(|c| c.text().unwrap().trim())
        .collect();
    assert_eq!(comments, ["scene dam_break", "frame 3"]);
}

#[test]
fn a_pvd_collection_lists_its_frames_in_order_with_their_times() {
    let frames: Vec<(f64, String)> = (0..4)
        .map(|k| (k as f64 / 60.0, format!("particles_{k:04}.vtu")))
        .collect();
    let mut buf = Vec::new();
    write_pvd(&mut buf, &frames).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<(f64, &str)> = doc
        .descendants()
        .filter(|e| e.has_tag_name("DataSet"))
        .map(|e| {
            (
                e.attribute("timestep").unwrap().parse().unwrap(),
                e.attribute("file").unwrap(),
            )
        })
        .collect();
    let expected: Vec<(f64, &str)> = frames.iter().map(|(t, f)| (*t, f.as_str())).collect();
    assert_eq!(sets, expected);
}
