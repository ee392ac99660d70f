//! The readers against files whose header numbers lie (issue 12, item 3): each example of
//! the issue, as a file on disk read through the file readers, gives a typed error that names
//! the file, the element or section and the numbers, without allocating what the header
//! claims and without a loop as long as its count.

use sph_core::io::{
    read_particles, read_particles_file, read_vtk_particles, read_vtk_particles_file, PlyError,
    VtkError,
};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The 90-byte-ish VTK of the issue: a header, then `POINTS <count> float` and 4 bytes.
fn vtk_with_points(count: &str) -> Vec<u8> {
    let mut v = format!(
        "# vtk DataFile Version 3.0\nhostile\nBINARY\nDATASET POLYDATA\nPOINTS {count} float\n"
    )
    .into_bytes();
    v.extend_from_slice(&1f32.to_be_bytes());
    v
}

#[test]
fn a_vtk_point_count_larger_than_the_file_is_truncation_not_an_allocation() {
    let dir = scratch("vtk-points");
    let path = dir.join("big.vtk");
    std::fs::write(&path, vtk_with_points("4294967295")).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() < 100);
    let e = read_vtk_particles_file(&path).unwrap_err();
    let VtkError::InFile { error, .. } = &e else {
        panic!("{e}")
    };
    assert!(
        matches!(
            **error,
            VtkError::Truncated { ref section, expected: 51_539_607_540, found: 4 } if section == "POINTS"
        ),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.starts_with(&path.display().to_string())
            && text.contains("POINTS data: 51539607540 bytes expected, 4 there"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_vtk_point_count_whose_bytes_overflow_is_refused_before_reading() {
    let e = read_vtk_particles(&vtk_with_points("18446744073709551615")[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 5: POINTS: [3, 18446744073709551615] values are more than any file holds"
    );
    // A count that is not a number at all (one past u64) is named as such.
    let e = read_vtk_particles(&vtk_with_points("18446744073709551616")[..]).unwrap_err();
    assert_eq!(e.to_string(), "line 5: expected the point count");
}

#[test]
fn vtk_point_data_must_give_the_points_count_and_data_past_a_count_is_refused() {
    let mut v = vtk_with_points("1");
    v.extend_from_slice(&[0; 8]);
    v.extend_from_slice(b"\nPOINT_DATA 2\n");
    let e = read_vtk_particles(&v[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 7: POINT_DATA 2 disagrees with POINTS 1"
    );
    // POINTS 1 with the data of two points: the second point's bytes stand where the next
    // section line should.
    let mut v = vtk_with_points("1");
    v.extend_from_slice(&[0; 8]);
    v.extend_from_slice(&[0xff; 12]);
    v.extend_from_slice(b"\nPOINT_DATA 1\n");
    let e = read_vtk_particles(&v[..]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("line 6: binary data where a section line should be"),
        "{e}"
    );
}

fn ply(format: &str, header: &str, body: &[u8]) -> Vec<u8> {
    let mut v = format!("ply\nformat {format} 1.0\n{header}end_header\n").into_bytes();
    v.extend_from_slice(body);
    v
}

const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";

fn floats(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn a_ply_element_of_no_size_and_huge_count_is_passed_over_at_once() {
    let header = format!("element nothing 18446744073709551615\nelement vertex 1\n{XYZ}");
    let bytes = ply("binary_little_endian", &header, &floats(&[1.0, 2.0, 3.0]));
    let start = Instant::now();
    let p = read_particles(&bytes[..]).unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(p.pos, [glam::Vec3::new(1.0, 2.0, 3.0)]);
    // Elements of some size and a huge count end with the file, whatever their position.
    let header =
        format!("element pad 18446744073709551615\nproperty uchar a\nelement vertex 1\n{XYZ}");
    let e = read_particles(&ply("binary_little_endian", &header, &[0; 12])[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the file ends in pad 12 of 18446744073709551615 (truncated?)"
    );
    // In ascii an instance is a line: the vertex line is not an instance of `nothing`.
    let header = format!("element nothing 18446744073709551615\nelement vertex 1\n{XYZ}");
    let e = read_particles(&ply("ascii", &header, b"1 2 3\n")[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "nothing 0: 3 values on the line, the header declares 0"
    );
}

#[test]
fn a_ply_body_longer_or_shorter_than_its_header_is_refused() {
    let dir = scratch("ply-body");
    let header = format!("element vertex 2\n{XYZ}");
    let two = floats(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let cases: [(&str, Vec<u8>, &str); 6] = [
        (
            "long.ply",
            ply(
                "binary_little_endian",
                "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n",
                &two,
            ),
            "12 bytes follow the end of the last element, vertex (the header declares 1)",
        ),
        (
            "trailing.ply",
            ply("binary_little_endian", &header, &[&two[..], b"\n"].concat()),
            "1 bytes follow the end of the last element, vertex (the header declares 2)",
        ),
        (
            "short.ply",
            ply("binary_little_endian", &header, &two[..20]),
            "the file ends in vertex 1 of 2 (truncated?)",
        ),
        (
            "long_ascii.ply",
            ply("ascii", &header, b"1 2 3\n4 5 6\n7 8 9\n"),
            "6 bytes follow the end of the last element, vertex (the header declares 2)",
        ),
        (
            "short_ascii.ply",
            ply("ascii", &header, b"1 2 3\n"),
            "the file ends in vertex 1 of 2 (truncated?)",
        ),
        (
            "trailing_run.ply",
            ply(
                "binary_little_endian",
                &format!("{header}element sph 1\nproperty float spacing\n"),
                &[&two[..], &floats(&[0.01, 0.02])].concat(),
            ),
            "4 bytes follow the end of the last element, sph (the header declares 1)",
        ),
    ];
    for (name, bytes, message) in cases {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).unwrap();
        let e = read_particles_file(&path).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: {message}{}",
                path.display(),
                if message.contains("follow") {
                    ": a count smaller than the body, or trailing data"
                } else {
                    ""
                }
            )
        );
        assert!(matches!(e, PlyError::InFile { .. }));
    }
    // White space after an ascii body is no data: still read.
    let p = read_particles(&ply("ascii", &header, b"1 2 3\n4 5 6\n\n  \r\n")[..]).unwrap();
    assert_eq!(p.len(), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_obj_line_that_is_not_text_is_named_by_its_number() {
    let dir = scratch("obj");
    let path = dir.join("binary.obj");
    std::fs::write(&path, b"v 0 0 0\nv 1 0 0\n\xff\xfe\x00\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = sph_core::io::read_obj_file(&path).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{}: line 3: not UTF-8 text", path.display())
    );
    // CRLF line ends are still read as line ends.
    let m = sph_core::io::read_obj(&b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n"[..]).unwrap();
    assert_eq!(m.indices, [[0, 1, 2]]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A regular XYZ file's length is checked before it is read: a sparse file of 12 GB and one
/// byte is refused at once, not read into memory first.
#[test]
fn an_xyz_file_of_a_bad_length_is_refused_before_it_is_read() {
    let dir = scratch("xyz");
    let path = dir.join("sparse.xyz");
    let len = 12_000_000_001u64;
    std::fs::File::create(&path).unwrap().set_len(len).unwrap();
    let start = Instant::now();
    let e = sph_core::io::read_xyz_file(&path).unwrap_err();
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: {len} bytes is not a whole number of 12-byte particles (x y z as f32); truncated, or not a raw XYZ file?",
            path.display()
        )
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A header of very many elements and properties is read in time proportional to its length
/// (the names are checked for repeats in a set, not against every earlier one).
#[test]
fn a_ply_header_of_many_elements_and_properties_is_read_in_linear_time() {
    let mut header = String::new();
    for i in 0..60_000 {
        header.push_str(&format!("element e{i} 0\n"));
    }
    header.push_str(&format!("element vertex 1\n{XYZ}"));
    for i in 0..60_000 {
        header.push_str(&format!("property uchar p{i}\n"));
    }
    let mut body = floats(&[1.0, 2.0, 3.0]);
    body.resize(12 + 60_000, 7);
    let bytes = ply("binary_little_endian", &header, &body);
    let start = Instant::now();
    let p = read_particles(&bytes[..]).unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(p.pos, [glam::Vec3::new(1.0, 2.0, 3.0)]);
    let repeated = ply(
        "ascii",
        &format!("element vertex 0\n{XYZ}element a 0\nproperty float x\nelement a 0\n"),
        b"",
    );
    let e = read_particles(&repeated[..]).unwrap_err();
    assert_eq!(e.to_string(), "header line 9: a second element named `a`");
}

#[test]
fn binary_data_in_an_ascii_ply_body_is_named_by_its_instance() {
    let header = format!("element vertex 2\n{XYZ}");
    let e = read_particles(&ply("ascii", &header, b"1 2 3\n\xff\xfe 1 2\n")[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "vertex 1: the line is not UTF-8 text (binary data in an ascii file?)"
    );
}

/// A VTU of one point whose head claims 2^32 − 1: the block's byte count disagrees with the
/// count, refused before the block is read, the file and the array named.
#[test]
fn a_vtu_point_count_larger_than_its_blocks_is_refused_before_reading() {
    let dir = scratch("vtu-points");
    let mut v = b"<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" byte_order=\"LittleEndian\" header_type=\"UInt64\"><UnstructuredGrid>\
        <Piece NumberOfPoints=\"4294967295\" NumberOfCells=\"0\"><Points><DataArray type=\"Float32\" Name=\"Points\" \
        NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/></Points></Piece></UnstructuredGrid>\
        <AppendedData encoding=\"raw\">_"
        .to_vec();
    v.extend_from_slice(&12u64.to_le_bytes());
    v.extend_from_slice(&[0; 12]);
    v.extend_from_slice(b"</AppendedData></VTKFile>");
    let path = dir.join("big.vtu");
    std::fs::write(&path, &v).unwrap();
    let e = sph_core::io::read_vtu_particles_file(&path).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: array `Points`: its block holds 12 bytes; 4294967295 tuples of 3 × 4 bytes are 51539607540",
            path.display()
        )
    );
    // A block whose own count passes the file: truncation, not an allocation.
    let at = v.len() - 12 - 8 - 25;
    v[at..at + 8].copy_from_slice(&51_539_607_540u64.to_le_bytes());
    let e = sph_core::io::read_vtu_particles(&v[..]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the file ends inside the block of `Points`: 51539607540 bytes expected, 37 there (truncated, or a count larger than the data?)"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file with no appended data is refused once its head passes the bound, not read to its
/// end into memory.
#[test]
fn a_vtu_head_past_its_bound_is_refused() {
    let mut v = b"<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\">".to_vec();
    v.resize(3 << 20, b' ');
    let e = sph_core::io::read_vtu_particles(&v[..]).unwrap_err();
    assert!(
        e.to_string()
            .contains("no `<AppendedData encoding=\"raw\">` and `_` in the first 1048576 bytes"),
        "{e}"
    );
}
