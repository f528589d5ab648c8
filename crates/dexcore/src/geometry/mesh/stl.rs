//! STL reader, ASCII and binary. STL shares no vertex between triangles: every facet brings
//! its own three corners, welded later by [`TriangleMesh::welded`](super::TriangleMesh::welded).

use std::path::Path;

use super::TriangleMesh;
use crate::math::{Point3, Real};
use crate::{Error, Result};

/// Binary STL: 80-byte header, u32 triangle count, then 50 bytes per triangle.
const HEADER: usize = 84;
const RECORD: usize = 50;

/// Parses an STL file, binary when its size matches its triangle count, ASCII otherwise.
pub(super) fn parse(bytes: &[u8], file: &Path) -> Result<TriangleMesh> {
    let sized_as_binary = binary_count(bytes).is_some_and(|n| bytes.len() == HEADER + RECORD * n);
    // Some binary files start with "solid" too: the size decides unless the text looks ASCII.
    if bytes.starts_with(b"solid") && (!sized_as_binary || looks_ascii(bytes)) {
        return parse_ascii(bytes, file);
    }
    parse_binary(bytes, file)
}

fn binary_count(bytes: &[u8]) -> Option<usize> {
    let raw: [u8; 4] = bytes.get(80..HEADER)?.try_into().ok()?;
    Some(u32::from_le_bytes(raw) as usize)
}

fn looks_ascii(bytes: &[u8]) -> bool {
    std::str::from_utf8(bytes).is_ok_and(|t| t.contains("facet") || t.contains("endsolid"))
}

fn parse_binary(bytes: &[u8], file: &Path) -> Result<TriangleMesh> {
    let Some(n) = binary_count(bytes) else {
        return Err(Error::mesh(file, format!("binary STL: {} bytes, shorter than the 84-byte header", bytes.len())));
    };
    let expected = HEADER as u64 + RECORD as u64 * n as u64;
    if bytes.len() as u64 != expected {
        return Err(Error::mesh(
            file,
            format!("binary STL: header says {n} triangles ({expected} bytes) but the file has {} bytes", bytes.len()),
        ));
    }
    let mut mesh = TriangleMesh::default();
    for record in bytes[HEADER..].chunks_exact(RECORD) {
        // Skip the 12-byte facet normal: normals are recomputed from the corners.
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend((0..3).map(|k| read_point(&record[12 + 12 * k..24 + 12 * k])));
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    Ok(mesh)
}

fn read_point(b: &[u8]) -> Point3 {
    let f = |i: usize| Real::from(f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]));
    Point3::new(f(0), f(4), f(8))
}

/// ASCII STL: `solid`, then `facet normal .. / outer loop / vertex x y z (x3) / endloop /
/// endfacet` blocks, then `endsolid`.
fn parse_ascii(bytes: &[u8], file: &Path) -> Result<TriangleMesh> {
    let text = String::from_utf8_lossy(bytes);
    let mut mesh = TriangleMesh::default();
    let mut corners: Vec<Point3> = Vec::with_capacity(3);
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let at = |reason: String| Error::mesh(file, format!("line {line}: {reason}"));
        let mut tokens = raw.split_whitespace();
        match tokens.next() {
            None | Some("solid" | "outer" | "endloop") => {}
            Some("facet") => corners.clear(),
            Some("vertex") => corners.push(ascii_vertex(tokens).map_err(at)?),
            Some("endfacet") => {
                if corners.len() != 3 {
                    return Err(at(format!("facet has {} vertices, expected 3", corners.len())));
                }
                let base = mesh.vertices.len() as u32;
                mesh.vertices.append(&mut corners);
                mesh.triangles.push([base, base + 1, base + 2]);
            }
            Some("endsolid") => break,
            Some(other) => return Err(at(format!("unexpected `{other}` in ASCII STL"))),
        }
    }
    Ok(mesh)
}

fn ascii_vertex<'a>(tokens: impl Iterator<Item = &'a str>) -> std::result::Result<Point3, String> {
    let v = tokens
        .map(|t| t.parse::<Real>().map_err(|_| format!("vertex coordinate `{t}` is not a number")))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    match v[..] {
        [x, y, z] => Ok(Point3::new(x, y, z)),
        _ => Err(format!("vertex has {} coordinates, expected 3", v.len())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{load_mesh, primitives};
    use crate::math::Vector3;
    use std::fmt::Write as _;

    fn write_binary(m: &TriangleMesh) -> Vec<u8> {
        let mut out = vec![0u8; 80];
        out[..5].copy_from_slice(b"solid"); // the ambiguous header some exporters write
        out.extend((m.triangles.len() as u32).to_le_bytes());
        for t in 0..m.triangles.len() {
            let n = super::super::scaled_normal(&m.triangle_points(t)).normalize();
            for x in n.iter().chain(m.triangle_points(t).iter().flat_map(|p| p.coords.iter())) {
                out.extend((*x as f32).to_le_bytes());
            }
            out.extend([0, 0]);
        }
        out
    }

    fn write_ascii(m: &TriangleMesh) -> String {
        let mut s = String::from("solid test\n");
        for t in 0..m.triangles.len() {
            let n = super::super::scaled_normal(&m.triangle_points(t)).normalize();
            writeln!(s, "  facet normal {} {} {}\n    outer loop", n.x, n.y, n.z).unwrap();
            for p in m.triangle_points(t) {
                writeln!(s, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z).unwrap();
            }
            s.push_str("    endloop\n  endfacet\n");
        }
        s + "endsolid test\n"
    }

    fn round_trip(bytes: &[u8], name: &str) -> TriangleMesh {
        let path = std::env::temp_dir().join(format!("dexcore_geometry_{}_{name}.stl", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let m = load_mesh(&path, 2.0);
        std::fs::remove_file(&path).unwrap();
        m.unwrap()
    }

    #[test]
    fn binary_and_ascii_round_trip() {
        let original = primitives::cuboid(&Vector3::new(0.01, 0.02, 0.03)).unwrap();
        let (area, volume) = (original.area() * 4.0, original.signed_volume() * 8.0);
        for (m, tol) in [
            (round_trip(&write_binary(&original), "bin"), 1e-6),
            (round_trip(write_ascii(&original).as_bytes(), "ascii"), 1e-12),
        ] {
            assert_eq!(m.triangles.len(), original.triangles.len());
            m.validate(Path::new("rt.stl")).unwrap();
            assert_eq!(m.welded().vertices.len(), original.vertices.len());
            assert!((m.area() / area - 1.0).abs() < tol, "{} vs {area}", m.area());
            assert!((m.signed_volume() / volume - 1.0).abs() < tol);
        }
    }

    #[test]
    fn garbage_is_reported() {
        let e = parse(b"solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 zz\n", Path::new("a.stl"));
        assert!(e.unwrap_err().to_string().contains("line 4: vertex coordinate `zz`"));
        let e = parse(
            b"solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n endloop\n endfacet\n",
            Path::new("a.stl"),
        );
        assert!(e.unwrap_err().to_string().contains("line 6: facet has 1 vertices, expected 3"));
        let e = parse(b"solid x\n bogus\n", Path::new("a.stl"));
        assert!(e.unwrap_err().to_string().contains("line 2: unexpected `bogus`"));
        let mut bin = vec![0u8; 80];
        bin.extend(3u32.to_le_bytes());
        bin.extend([0u8; 60]);
        let e = parse(&bin, Path::new("b.stl")).unwrap_err().to_string();
        assert!(e.contains("header says 3 triangles (234 bytes) but the file has 144 bytes"), "{e}");
        let e = parse(b"tiny", Path::new("c.stl")).unwrap_err().to_string();
        assert!(e.contains("shorter than the 84-byte header"), "{e}");
    }
}
