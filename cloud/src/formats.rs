//! Point cloud files: PLY (ASCII and binary), PCD (ASCII and binary) and plain XYZ
//! text, read from bytes (the caller reads the file). Only x, y and z are taken;
//! other properties (normals, colour) are skipped. A bad file is refused naming the
//! line (text) or byte offset (binary) and what was expected there.

use std::fmt;

/// Why a cloud file cannot be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadError {
    /// Where: `"line 12"` or `"byte 4096"`.
    pub at: String,
    /// What was expected and what was found.
    pub what: String,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.what)
    }
}

impl std::error::Error for ReadError {}

fn at_line(line: usize, what: impl Into<String>) -> ReadError {
    ReadError {
        at: format!("line {line}"),
        what: what.into(),
    }
}

fn at_byte(byte: usize, what: impl Into<String>) -> ReadError {
    ReadError {
        at: format!("byte {byte}"),
        what: what.into(),
    }
}

/// The points of a PLY, PCD or XYZ file (told apart by their first line), scaled by
/// `scale` (1000 for a file in metres).
///
/// ```
/// let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n";
/// assert_eq!(inhand_cloud::read_points(ply, 1.0).unwrap(), [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
/// let xyz = b"# x y z\n0.001 0.002 0.003\n";
/// assert_eq!(inhand_cloud::read_points(xyz, 1000.0).unwrap(), [[1.0, 2.0, 3.0]]);
/// let bad = b"1 2 3\n4 five 6\n";
/// assert_eq!(inhand_cloud::read_points(bad, 1.0).unwrap_err().to_string(), "line 2: expected a number, found 'five'");
/// ```
pub fn read_points(bytes: &[u8], scale: f32) -> Result<Vec<[f32; 3]>, ReadError> {
    let first = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
    let first = String::from_utf8_lossy(first);
    let points = if first.trim() == "ply" {
        ply(bytes)?
    } else if first.starts_with("# .PCD") || first.starts_with("VERSION") {
        pcd(bytes)?
    } else {
        xyz(bytes)?
    };
    Ok(points.into_iter().map(|p| p.map(|c| c * scale)).collect())
}

fn number(token: &str, line: usize) -> Result<f32, ReadError> {
    token
        .parse::<f32>()
        .map_err(|_| at_line(line, format!("expected a number, found '{token}'")))
}

/// Plain text: one point per line, x y z (spaces, tabs or commas; more columns
/// ignored); `#` comments and blank lines skipped.
fn xyz(bytes: &[u8]) -> Result<Vec<[f32; 3]>, ReadError> {
    let text = std::str::from_utf8(bytes).map_err(|e| at_byte(e.valid_up_to(), "expected text (UTF-8)"))?;
    let mut points = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty());
        let mut p = [0.0f32; 3];
        for c in &mut p {
            let token = tokens
                .next()
                .ok_or_else(|| at_line(k + 1, format!("expected three numbers (x y z), found '{line}'")))?;
            *c = number(token, k + 1)?;
        }
        points.push(p);
    }
    Ok(points)
}

/// A scalar property's type: its size and how to read it.
#[derive(Debug, Clone, Copy)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn of_ply(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn of_pcd(kind: &str, size: &str) -> Option<Scalar> {
        Some(match (kind, size) {
            ("I", "1") => Scalar::I8,
            ("U", "1") => Scalar::U8,
            ("I", "2") => Scalar::I16,
            ("U", "2") => Scalar::U16,
            ("I", "4") => Scalar::I32,
            ("U", "4") => Scalar::U32,
            ("F", "4") => Scalar::F32,
            ("F", "8") => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn read(self, b: &[u8], little: bool) -> f32 {
        macro_rules! get {
            ($t:ty) => {{
                let a = b.try_into().unwrap_or_default();
                (if little {
                    <$t>::from_le_bytes(a)
                } else {
                    <$t>::from_be_bytes(a)
                }) as f32
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f32,
            Scalar::U8 => f32::from(b[0]),
            Scalar::I16 => get!(i16),
            Scalar::U16 => get!(u16),
            Scalar::I32 => get!(i32),
            Scalar::U32 => get!(u32),
            Scalar::F32 => get!(f32),
            Scalar::F64 => get!(f64),
        }
    }
}

/// A record layout: each field's name, type and count, in order.
struct Layout {
    fields: Vec<(String, Scalar, usize)>,
}

impl Layout {
    /// The byte offsets of x, y and z, and the record size.
    fn xyz(&self, at: impl Fn(&str) -> ReadError) -> Result<([(usize, Scalar); 3], usize), ReadError> {
        let mut offset = 0;
        let mut found: [Option<(usize, Scalar)>; 3] = [None; 3];
        for (name, scalar, count) in &self.fields {
            if let Some(k) = ["x", "y", "z"].iter().position(|n| n == name) {
                found[k] = Some((offset, *scalar));
            }
            offset += scalar.size() * count;
        }
        let [Some(x), Some(y), Some(z)] = found else {
            return Err(at("expected x, y and z among the point's fields"));
        };
        Ok(([x, y, z], offset))
    }
}

/// The header's lines (up to and including `end`), and the offset of the body.
fn header(bytes: &[u8], is_end: impl Fn(&str) -> bool) -> Result<(Vec<&str>, usize), ReadError> {
    let mut lines = Vec::new();
    let mut offset = 0;
    while offset < bytes.len() {
        let end = bytes[offset..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| offset + e);
        let line = std::str::from_utf8(&bytes[offset..end])
            .map_err(|_| at_line(lines.len() + 1, "expected a text header line"))?
            .trim_end_matches('\r');
        lines.push(line);
        offset = (end + 1).min(bytes.len());
        if is_end(line) {
            return Ok((lines, offset));
        }
    }
    Err(at_line(lines.len(), "the header does not end (no end line)"))
}

/// Reads `count` binary records of `size` bytes from `body` (at file offset `start`).
fn binary(
    body: &[u8],
    start: usize,
    count: usize,
    size: usize,
    xyz: [(usize, Scalar); 3],
    little: bool,
) -> Result<Vec<[f32; 3]>, ReadError> {
    if body.len() < count * size {
        return Err(at_byte(
            start + body.len(),
            format!(
                "expected {count} points of {size} bytes, the file ends after {} of them",
                body.len() / size.max(1)
            ),
        ));
    }
    Ok(body
        .chunks_exact(size.max(1))
        .take(count)
        .map(|r| xyz.map(|(o, s)| s.read(&r[o..o + s.size()], little)))
        .collect())
}

/// Reads `count` text records of `layout` (one per line from `first_line`).
fn text_records(
    text: &[u8],
    first_line: usize,
    count: usize,
    layout: &Layout,
    start: usize,
) -> Result<Vec<[f32; 3]>, ReadError> {
    let text =
        std::str::from_utf8(text).map_err(|e| at_byte(start + e.valid_up_to(), "expected text (UTF-8)"))?;
    let columns: usize = layout.fields.iter().map(|f| f.2).sum();
    let mut index = [0usize; 3];
    let mut column = 0;
    for (name, _, n) in &layout.fields {
        if let Some(k) = ["x", "y", "z"].iter().position(|c| c == name) {
            index[k] = column;
        }
        column += n;
    }
    let mut points = Vec::with_capacity(count);
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    for _ in 0..count {
        let Some((k, line)) = lines.next() else {
            return Err(at_line(
                first_line + text.lines().count(),
                format!("expected {count} points, the file ends after {}", points.len()),
            ));
        };
        let tokens: Vec<&str> = line.split_whitespace().collect();
        if tokens.len() < columns {
            return Err(at_line(
                first_line + k,
                format!("expected {columns} values, found {}", tokens.len()),
            ));
        }
        let mut p = [0.0f32; 3];
        for (c, &i) in p.iter_mut().zip(&index) {
            *c = number(tokens[i], first_line + k)?;
        }
        points.push(p);
    }
    Ok(points)
}

fn ply(bytes: &[u8]) -> Result<Vec<[f32; 3]>, ReadError> {
    let (lines, body) = header(bytes, |l| l.trim() == "end_header")?;
    let mut format = None;
    let mut vertices: Option<(usize, Layout)> = None;
    let mut before = 0usize; // elements before the vertices: binary bytes to skip
    let mut current: Option<&str> = None;
    for (k, line) in lines.iter().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", f, _] => format = Some(*f),
            ["element", name, n] => {
                let n: usize = n
                    .parse()
                    .map_err(|_| at_line(k + 1, format!("expected an element count, found '{n}'")))?;
                if vertices.is_some() || *name != "vertex" {
                    if vertices.is_none() && n > 0 {
                        before += 1;
                    }
                    current = Some(name);
                } else {
                    vertices = Some((n, Layout { fields: vec![] }));
                    current = Some("vertex");
                }
            }
            ["property", "list", ..] if current == Some("vertex") => {
                return Err(at_line(k + 1, "expected scalar vertex properties, found a list"));
            }
            ["property", ty, name] if current == Some("vertex") => {
                let scalar = Scalar::of_ply(ty)
                    .ok_or_else(|| at_line(k + 1, format!("expected a PLY scalar type, found '{ty}'")))?;
                if let Some((_, layout)) = vertices.as_mut() {
                    layout.fields.push((name.to_string(), scalar, 1));
                }
            }
            _ => {}
        }
    }
    let Some((count, layout)) = vertices else {
        return Err(at_line(lines.len(), "expected an 'element vertex' in the header"));
    };
    if before > 0 {
        return Err(at_line(lines.len(), "expected the vertex element first"));
    }
    let (xyz, size) = layout.xyz(|w| at_line(lines.len(), w))?;
    match format {
        Some("ascii") => text_records(&bytes[body..], lines.len() + 1, count, &layout, body),
        Some("binary_little_endian") => binary(&bytes[body..], body, count, size, xyz, true),
        Some("binary_big_endian") => binary(&bytes[body..], body, count, size, xyz, false),
        Some(other) => Err(at_line(
            2,
            format!("expected ascii or binary_little/big_endian, found '{other}'"),
        )),
        None => Err(at_line(2, "expected a 'format' line")),
    }
}

fn pcd(bytes: &[u8]) -> Result<Vec<[f32; 3]>, ReadError> {
    let (lines, body) = header(bytes, |l| l.starts_with("DATA"))?;
    let field = |key: &str| -> Option<(usize, Vec<&str>)> {
        lines.iter().enumerate().find_map(|(k, l)| {
            let mut w = l.split_whitespace();
            (w.next() == Some(key)).then(|| (k + 1, w.collect()))
        })
    };
    let need = |key: &str| field(key).ok_or_else(|| at_line(lines.len(), format!("expected a {key} line")));
    let (_, names) = need("FIELDS")?;
    let (size_line, sizes) = need("SIZE")?;
    let (_, types) = need("TYPE")?;
    let counts = field("COUNT").map_or_else(|| vec!["1"; names.len()], |(_, c)| c);
    let (points_line, points) = need("POINTS")?;
    let (data_line, data) = need("DATA")?;
    if sizes.len() != names.len() || types.len() != names.len() || counts.len() != names.len() {
        return Err(at_line(size_line, "expected one SIZE, TYPE and COUNT per field"));
    }
    let mut layout = Layout { fields: vec![] };
    for (i, name) in names.iter().enumerate() {
        let scalar = Scalar::of_pcd(types[i], sizes[i]).ok_or_else(|| {
            at_line(
                size_line,
                format!("expected a PCD type and size, found {} {}", types[i], sizes[i]),
            )
        })?;
        let count: usize = counts[i].parse().map_err(|_| {
            at_line(
                size_line,
                format!("expected a field count, found '{}'", counts[i]),
            )
        })?;
        layout.fields.push((name.to_string(), scalar, count));
    }
    let count: usize = points
        .first()
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| at_line(points_line, "expected the number of points"))?;
    let (xyz, size) = layout.xyz(|w| at_line(size_line, w))?;
    match data.first().copied() {
        Some("ascii") => text_records(&bytes[body..], lines.len() + 1, count, &layout, body),
        Some("binary") => binary(&bytes[body..], body, count, size, xyz, true),
        Some(other) => Err(at_line(
            data_line,
            format!(
                "expected DATA ascii or binary, found '{other}' (decompress it first, e.g. pcl_convert_pcd_ascii_binary)"
            ),
        )),
        None => Err(at_line(data_line, "expected DATA ascii or binary")),
    }
}
