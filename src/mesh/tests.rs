//! The readers against the writers for every generated kind, hand-written
//! files of each encoding, and each malformed input with its message.

use std::path::{Path, PathBuf};

use crate::geometry::Vec3;
use crate::scene::Scene;
use crate::Status;

use super::generate::{self, KINDS};
use super::{export, file, obj, ply, Mesh};

fn ply_bytes(m: &Mesh) -> Vec<u8> {
    let mut out = Vec::new();
    ply::write(m, &mut out).unwrap();
    out
}

fn obj_bytes(m: &Mesh) -> Vec<u8> {
    let mut out = Vec::new();
    obj::write(m, &mut out).unwrap();
    out
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rsa-mesh-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The message of reading `text` as the file `name`, which must fail.
#[track_caller]
fn refused(text: &[u8], name: &str) -> String {
    match file::parse(text, Path::new(name)) {
        Ok(m) => panic!("{name} read as {} triangles", m.triangles.len()),
        Err(e) => {
            assert_eq!(e.status, Status::ErrParse, "{}", e.message);
            e.message
        }
    }
}

#[track_caller]
fn assert_refused(text: &[u8], name: &str, words: &[&str]) {
    let m = refused(text, name);
    for w in words {
        assert!(m.contains(w), "{m:?} does not mention {w:?}");
    }
}

#[test]
fn every_kind_reads_back_through_both_writers() {
    for kind in KINDS {
        for target in [2_000, 30_000] {
            let m = generate::generate(kind, target, 7).unwrap();
            let n = m.triangles.len();
            let near = (n as f64 - target as f64).abs() / target as f64;
            assert!(near < 0.05, "{kind}: {n} triangles for {target}");
            let back = ply::parse(&ply_bytes(&m), "x.ply").unwrap();
            assert_eq!(back, m, "{kind} through PLY");
            let back = obj::parse(&obj_bytes(&m), "x.obj").unwrap();
            assert_eq!(back, m, "{kind} through OBJ");
            let mut scene = Scene::new();
            assert_eq!(m.add_to(&mut scene, kind).unwrap(), 0);
            assert_eq!(scene.len(), n, "{kind}");
        }
    }
}

#[test]
fn a_kind_and_seed_give_one_mesh() {
    for kind in KINDS {
        let a = generate::generate(kind, 3_000, 1).unwrap();
        assert_eq!(a, generate::generate(kind, 3_000, 1).unwrap(), "{kind}");
        assert_ne!(a, generate::generate(kind, 3_000, 2).unwrap(), "{kind}");
    }
}

#[test]
fn the_default_sizes_are_near_their_target() {
    for kind in KINDS {
        let m = generate::generate(kind, generate::DEFAULT_TRIANGLES, 1).unwrap();
        let n = m.triangles.len() as f64;
        assert!(
            (n / generate::DEFAULT_TRIANGLES as f64 - 1.0).abs() < 0.03,
            "{kind}: {n}"
        );
    }
}

#[test]
fn the_sphere_keeps_its_poles_zero_area_triangles() {
    let m = generate::generate("sphere", 10_000, 3).unwrap();
    let (_, segments) = generate::sphere::grid_for(10_000);
    assert_eq!(m.zero_area_count(), 2 * segments);
    let mut scene = Scene::new();
    m.add_to(&mut scene, "sphere").unwrap();
    assert_eq!(scene.degenerate_count(), 2 * segments as u64);
    // Closed: every edge of a triangle of some area, by its end points, is
    // shared by two of them.
    let mut edges = std::collections::HashMap::new();
    let key = |i: u32| m.vertices[i as usize].map(f32::to_bits);
    for t in &m.triangles {
        let p = t.map(key);
        if p[0] == p[1] || p[1] == p[2] || p[2] == p[0] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (p[k].min(p[(k + 1) % 3]), p[k].max(p[(k + 1) % 3]));
            *edges.entry((a, b)).or_insert(0) += 1;
        }
    }
    assert!(edges.values().all(|&c| c == 2));
}

#[test]
fn the_stadium_ground_dwarfs_the_object() {
    let m = generate::generate("stadium", 5_000, 1).unwrap();
    let big = m
        .vertices
        .iter()
        .filter(|v| v[0].abs() == generate::stadium::GROUND)
        .count();
    assert_eq!(big, 4);
    assert!(m.vertices.iter().filter(|v| v[0].abs() < 2.0).count() > 2_000);
}

#[test]
fn bad_counts_and_kinds_are_refused() {
    let e = generate::generate("teapot", 10, 1).unwrap_err();
    assert!(e.message.contains("sphere, soup"), "{}", e.message);
    assert!(generate::generate("soup", 0, 1).is_err());
    assert!(generate::generate("soup", generate::MAX_TRIANGLES + 1, 1).is_err());
    for kind in KINDS {
        let m = generate::generate(kind, 1, 1).unwrap();
        assert!(!m.triangles.is_empty(), "{kind}");
    }
}

#[test]
fn files_are_written_whole_and_read_by_content() {
    let d = dir("files");
    let m = generate::generate("hair", 1_000, 5).unwrap();
    for name in ["m.ply", "m.obj", "M.OBJ"] {
        let p = d.join(name);
        file::write(&m, &p).unwrap();
        assert_eq!(file::read(&p).unwrap(), m, "{name}");
    }
    // A PLY file under another name is still PLY.
    std::fs::copy(d.join("m.ply"), d.join("ply-as.obj")).unwrap();
    assert_eq!(file::read(&d.join("ply-as.obj")).unwrap(), m);
    let e = file::write(&m, &d.join("m.stl")).unwrap_err();
    assert!(e.message.contains(".ply or .obj"), "{}", e.message);
    std::fs::create_dir(d.join("adir.ply")).unwrap();
    let e = file::write(&m, &d.join("adir.ply")).unwrap_err();
    assert_eq!(e.status, Status::ErrIo);
    assert!(e.message.contains("a directory"), "{}", e.message);
    let e = file::read(&d.join("missing.obj")).unwrap_err();
    assert_eq!(e.status, Status::ErrIo);
    assert!(e.message.contains("missing.obj"), "{}", e.message);
    let mut names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["M.OBJ", "adir.ply", "m.obj", "m.ply", "ply-as.obj"]);
    assert_refused(b"v 0 0 0\n", "m.txt", &["m.txt", "not a PLY file", ".obj"]);
}

#[test]
fn obj_faces_of_every_form_and_relative_indices() {
    let text = b"# a quad and a triangle\r\nmtllib x.mtl\no quad\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nv 0 1 0 0.5 0.5 0.5\n\
        vt 0 0\nvn 0 0 1\ng one two\ns off\nusemtl red\nf 1/1/1 2/1/1 3//1 4/1 # fan\n\
        v 2 2 2\nf -1 -4 -3\nl 1 2\n";
    let m = obj::parse(text, "q.obj").unwrap();
    assert_eq!(m.vertices.len(), 5);
    assert_eq!(m.vertices[1], [1.0, 0.0, 0.0]);
    assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [4, 1, 2]]);
    // A vertex after the face that uses it.
    let m = obj::parse(b"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "late.obj").unwrap();
    assert_eq!(m.triangles, [[0, 1, 2]]);
    assert_eq!(obj::parse(b"", "empty.obj").unwrap(), Mesh::default());
}

#[test]
fn malformed_obj_names_the_file_and_line() {
    let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases: &[(&str, &[&str])] = &[
        ("v 0 zero 0\n", &["bad.obj:4:", "'zero' is not a number"]),
        ("v 0 0\n", &["bad.obj:4:", "2 coordinates"]),
        ("f 1 2\n", &["bad.obj:4:", "2 vertices"]),
        ("f 1 2 0\n", &["bad.obj:4:", "vertex index 0"]),
        (
            "f 1 2 3\nf 1 2 9\nf 1 2 3\n",
            &["bad.obj:5:", "vertex index 9 out of range", "3 vertices"],
        ),
        (
            "f -1 -2 -4\n",
            &["bad.obj:4:", "-4 out of range", "3 vertices so far"],
        ),
        ("f 1/1/1/1 2 3\n", &["bad.obj:4:", "'1/1/1/1'"]),
        ("f 1/x 2 3\n", &["bad.obj:4:", "'1/x'"]),
        ("f 1 2 99999999999\n", &["bad.obj:4:", "beyond 32-bit"]),
        ("fo 1 2 3\n", &["bad.obj:4:", "unknown OBJ statement 'fo'"]),
        ("cstype bspline\n", &["bad.obj:4:", "free-form"]),
        // Truncated in the middle of a line.
        ("f 1 2 3\nv 0.5 0.", &["bad.obj:5:", "2 coordinates"]),
    ];
    for (tail, words) in cases {
        let text = format!("{v}{tail}");
        assert_refused(text.as_bytes(), "bad.obj", words);
    }
}

#[test]
fn nan_and_infinite_coordinates_are_left_to_the_scene() {
    let m = obj::parse(b"v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n", "n.obj").unwrap();
    let mut scene = Scene::new();
    let e = m.add_to(&mut scene, "n.obj").unwrap_err();
    assert!(
        e.message.starts_with("n.obj: vertex 2 is NaN"),
        "{}",
        e.message
    );
    assert!(scene.is_empty());
}

const ASCII_PLY: &str = "ply\r\nformat ascii 1.0\ncomment made by hand\nobj_info none\n\
element vertex 5\nproperty float x\nproperty float nx\nproperty double y\nproperty float z\n\
property uchar red\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n\
element face 2\nproperty list uchar float texcoord\nproperty list int uint vertex_index\n\
property uchar flags\nend_header\n\
0 9 0 0 255\n1 9 0 0 0\n1 9 1 0 0\n0 9 1 0 0\n0.5 9 0.5 2.5 7\n\
0 1\n\
2 0.5 0.5 4 0 1 2 3 1\n0 3 4 1 2 0\n";

#[test]
fn ascii_ply_with_other_properties_and_elements() {
    let m = ply::parse(ASCII_PLY.as_bytes(), "a.ply").unwrap();
    assert_eq!(m.vertices.len(), 5);
    assert_eq!(m.vertices[4], [0.5, 0.5, 2.5]);
    assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3], [4, 1, 2]]);
}

/// A big-endian PLY of a square (one quad) with double positions, an extra
/// float per vertex and ushort indices after an int8 count.
fn big_endian_ply() -> Vec<u8> {
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float confidence\n\
property double x\nproperty double y\nproperty double z\nelement face 1\n\
property list char ushort vertex_indices\nend_header\n"
        .to_vec();
    for (x, y) in [(0.0f64, 0.0f64), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        b.extend(0.5f32.to_be_bytes());
        for c in [x, y, 3.0] {
            b.extend(c.to_be_bytes());
        }
    }
    b.push(4);
    for i in [0u16, 1, 2, 3] {
        b.extend(i.to_be_bytes());
    }
    b
}

#[test]
fn big_endian_ply_with_doubles_and_a_quad() {
    let m = ply::parse(&big_endian_ply(), "b.ply").unwrap();
    assert_eq!(
        m.vertices,
        [
            [0.0, 0.0, 3.0],
            [1.0, 0.0, 3.0],
            [1.0, 1.0, 3.0],
            [0.0, 1.0, 3.0]
        ]
    );
    assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3]]);
    // A trailing newline after the data is allowed.
    let mut b = big_endian_ply();
    b.push(b'\n');
    assert_eq!(ply::parse(&b, "b.ply").unwrap(), m);
}

#[test]
fn malformed_ply_is_refused_with_its_place() {
    let sphere = generate::generate("sphere", 100, 1).unwrap();
    let nv = sphere.vertices.len();
    let good = ply_bytes(&sphere);
    let header_end = good.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    // Truncated inside the body, and inside the header.
    assert_refused(
        &good[..good.len() - 3],
        "t.ply",
        &["t.ply", "face", "truncated"],
    );
    assert_refused(
        &good[..header_end - 4],
        "t.ply",
        &["t.ply", "truncated header"],
    );
    let mut extra = good.clone();
    extra.extend([1, 2, 3]);
    assert_refused(&extra, "x.ply", &["3 bytes after the last element"]);
    // An index out of range, in face 5.
    let mut bad = good.clone();
    let face5 = header_end + 12 * nv + 13 * 5 + 1;
    bad[face5..face5 + 4].copy_from_slice(&(nv as i32).to_le_bytes());
    let out_of_range = format!("vertex index {nv} out of range ({nv} vertices)");
    assert_refused(&bad, "i.ply", &["i.ply", "face 5 (of", &out_of_range]);
    bad[face5..face5 + 4].copy_from_slice(&(-1i32).to_le_bytes());
    assert_refused(&bad, "i.ply", &["face 5 (of", "vertex index -1"]);

    let a = ASCII_PLY;
    let cases: Vec<(String, &[&str])> = vec![
        (
            a.replace("ply\r\n", "plx\n"),
            &["x.ply:1:", "first line is not 'ply'"],
        ),
        (
            a.replace("ascii 1.0", "ascii 2.0"),
            &["x.ply:2:", "format 'ascii 2.0'"],
        ),
        (
            a.replace("property uchar red", "property color red"),
            &["x.ply:10:", "unknown property type 'color'"],
        ),
        (
            a.replace("element vertex 5", "element vertex five"),
            &["x.ply:5:", "'five' is not a whole number"],
        ),
        (
            a.replace("comment made", "remark made"),
            &["x.ply:3:", "unknown header line 'remark'"],
        ),
        (
            a.replace("property float z", "property float w"),
            &["element vertex: no property z"],
        ),
        (
            a.replace("uint vertex_index", "float vertex_index"),
            &["vertex_index has a float type"],
        ),
        (
            a.replace("list int uint vertex_index", "uint vertex_index"),
            &["vertex_index is not a list"],
        ),
        (
            a.replace("vertex_index", "corners"),
            &["no property vertex_indices"],
        ),
        (
            a.replace("list uchar float", "list float float"),
            &["x.ply:15:", "count has a float type"],
        ),
        (
            a.replace("element vertex 5", "element point 5"),
            &["no element vertex"],
        ),
        (
            a.replace("element face 2", "element faces 2"),
            &["no element face"],
        ),
        (
            a.replace("0.5 9 0.5 2.5 7", "0.5 9 0.5 2.5 x"),
            &[
                "x.ply:23:",
                "vertex 4 (of 5)",
                "'x' is not a value of type uchar",
            ],
        ),
        (
            a.replace("0 3 4 1 2 0", "0 3 4 1 9 0"),
            &["face 1 (of 2)", "vertex index 9 out of range"],
        ),
        (
            a.replace("0 3 4 1 2 0", "0 2 4 1 0"),
            &["face 1 (of 2)", "2 vertices"],
        ),
        (
            a.replace("0 3 4 1 2 0", "0 3 4 1 2"),
            &["face 1 (of 2)", "truncated"],
        ),
        (format!("{a}7\n"), &["text after the last element"]),
        (
            a.replace("element face 2", "element face 2000"),
            &["element face declares 2000 records"],
        ),
    ];
    for (text, words) in &cases {
        assert_refused(text.as_bytes(), "x.ply", words);
    }
    // A count that no file holds is refused before anything is allocated.
    let huge = a.replace("element face 2", "element face 18446744073709551615");
    assert_refused(
        huge.as_bytes(),
        "x.ply",
        &["declares 18446744073709551615 records"],
    );
    // An element without properties is read past, whatever its count.
    let empty = a.replace(
        "element edge 1",
        "element nothing 18446744073709551615\nelement edge 1",
    );
    assert_eq!(
        ply::parse(empty.as_bytes(), "e.ply")
            .unwrap()
            .triangles
            .len(),
        3
    );
}

#[test]
fn a_scene_hands_out_its_triangles_and_spheres_in_id_order() {
    let mut scene = Scene::new();
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    scene.add_triangles(&tri, &[[0, 1, 2], [0, 0, 1]]).unwrap(); // 0, 1 (zero area)
    scene.add_spheres(&[[1.0, 2.0, 3.0, 0.5]]).unwrap(); // 2
    let square = [
        [0.0, 0.0, 1.0],
        [2.0, 0.0, 1.0],
        [2.0, 2.0, 1.0],
        [0.0, 2.0, 1.0],
    ];
    scene.add_polygon(&square).unwrap(); // 3: two pieces
    scene
        .add_cones(&[[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0]])
        .unwrap(); // 4: left out
    let line = [
        [0.0, 0.0, 5.0],
        [1.0, 0.0, 5.0],
        [2.0, 0.0, 5.0],
        [3.0, 0.0, 5.0],
    ];
    scene.add_polygon(&line).unwrap(); // 5: zero area, a fan of two
    let mut got: Vec<(u32, [Vec3; 3])> = Vec::new();
    export::triangles(&scene, |id, t| got.push((id, t)));
    let ids: Vec<u32> = got.iter().map(|g| g.0).collect();
    assert_eq!(ids, [0, 1, 3, 3, 5, 5]);
    assert_eq!(got[0].1, tri.map(Vec3::from));
    assert_eq!(got[1].1, [tri[0], tri[0], tri[1]].map(Vec3::from));
    let area: f32 = got[2..4]
        .iter()
        .map(|(_, t)| (t[1] - t[0]).cross(t[2] - t[0]).length() / 2.0)
        .sum();
    assert_eq!(area, 4.0);
    let mut spheres = Vec::new();
    export::spheres(&scene, |id, s| spheres.push((id, s)));
    assert_eq!(spheres, [(2, [1.0, 2.0, 3.0, 0.5])]);
}
