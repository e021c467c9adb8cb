//! Cloud files: PLY (ASCII, binary little and big endian), PCD (ASCII, binary) and
//! XYZ text give the same points; bad files are refused naming where and what.

use inhand_cloud::read_points;

const POINTS: [[f32; 3]; 3] = [[1.5, -2.0, 3.25], [0.0, 10.0, -7.5], [100.0, 0.125, 42.0]];

fn ply_binary(little: bool) -> Vec<u8> {
    let format = if little {
        "binary_little_endian"
    } else {
        "binary_big_endian"
    };
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment made by a test\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty double confidence\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for p in POINTS {
        for c in p {
            out.extend(if little { c.to_le_bytes() } else { c.to_be_bytes() });
        }
        out.push(200);
        out.extend(if little {
            0.5f64.to_le_bytes()
        } else {
            0.5f64.to_be_bytes()
        });
    }
    out
}

#[test]
fn every_format_gives_the_same_points() {
    let ascii_ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nend_header\n1.5 -2 3.25 7\n0 10 -7.5 7\n100 0.125 42 7\n";
    let ascii_pcd = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1.5 -2 3.25 0\n0 10 -7.5 0\n100 0.125 42 0\n";
    let mut binary_pcd = b"VERSION 0.7\nFIELDS normal_x x y z\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n".to_vec();
    for p in POINTS {
        binary_pcd.extend(9.0f32.to_le_bytes());
        for c in p {
            binary_pcd.extend(c.to_le_bytes());
        }
    }
    let xyz = "# a scan\n1.5 -2 3.25\n\n0,10,-7.5\n100\t0.125 42 255 255 255\n";
    for (name, bytes) in [
        ("ascii ply", ascii_ply.as_bytes().to_vec()),
        ("binary little-endian ply", ply_binary(true)),
        ("binary big-endian ply", ply_binary(false)),
        ("ascii pcd", ascii_pcd.as_bytes().to_vec()),
        ("binary pcd", binary_pcd),
        ("xyz", xyz.as_bytes().to_vec()),
    ] {
        assert_eq!(read_points(&bytes, 1.0).unwrap(), POINTS, "{name}");
    }
    // Metres to millimetres.
    assert_eq!(
        read_points(b"0.001 0.5 2\n", 1000.0).unwrap(),
        [[1.0, 500.0, 2000.0]]
    );
}

#[test]
fn bad_files_are_refused_naming_the_line_or_byte_and_what_was_expected() {
    let cases: [(&[u8], &str); 7] = [
        (b"1 2 3\n4 5\n", "line 2: expected three numbers (x y z), found '4 5'"),
        (b"1 2 3\n4 5 nan?\n", "line 2: expected a number, found 'nan?'"),
        (
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n",
            "line 9: expected 2 points, the file ends after 1",
        ),
        (
            b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00\x00\x00",
            "byte 119: expected 2 points of 12 bytes, the file ends after 0 of them",
        ),
        (
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nend_header\n",
            "line 6: expected x, y and z among the point's fields",
        ),
        (b"ply\nformat ascii 1.0\nelement vertex 2\n", "line 3: the header does not end (no end line)"),
        (
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1\nDATA binary_compressed\n",
            "line 7: expected DATA ascii or binary, found 'binary_compressed' (decompress it first, e.g. pcl_convert_pcd_ascii_binary)",
        ),
    ];
    for (bytes, words) in cases {
        assert_eq!(read_points(bytes, 1.0).unwrap_err().to_string(), words);
    }
}
