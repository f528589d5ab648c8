//! Wavefront OBJ reader: `v` and `f` statements only (geometry, no materials).

use std::path::Path;

use super::TriangleMesh;
use crate::math::{Point3, Real};
use crate::{Error, Result};

/// Standard OBJ statements that carry nothing the planner needs: accepted and skipped.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "o",
    "g",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "maplib",
    "usemap",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
];

/// A face corner whose positive index is checked once every vertex is known.
struct PendingIndex {
    line: usize,
    /// 1-based index as written.
    written: i64,
}

/// Parses OBJ text. Reasons name the 1-based line.
pub(super) fn parse(bytes: &[u8], file: &Path) -> Result<TriangleMesh> {
    let text = String::from_utf8_lossy(bytes);
    let mut mesh = TriangleMesh::default();
    let mut pending = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut tokens = content.split_whitespace();
        let Some(keyword) = tokens.next() else { continue };
        let at = |reason: String| Error::mesh(file, format!("line {line}: {reason}"));
        match keyword {
            "v" => mesh.vertices.push(vertex(tokens).map_err(at)?),
            "f" => face(tokens, line, &mut mesh, &mut pending).map_err(at)?,
            kw if IGNORED.contains(&kw) => {}
            kw => return Err(at(format!("unknown statement `{kw}`"))),
        }
    }
    check_pending(&mesh, &pending, file)?;
    Ok(mesh)
}

/// `v x y z [w | r g b]`: the first three numbers.
fn vertex<'a>(tokens: impl Iterator<Item = &'a str>) -> std::result::Result<Point3, String> {
    let values = tokens
        .map(|t| t.parse::<Real>().map_err(|_| format!("vertex coordinate `{t}` is not a number")))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    if !(3..=7).contains(&values.len()) {
        return Err(format!("vertex has {} coordinates, expected 3", values.len()));
    }
    Ok(Point3::new(values[0], values[1], values[2]))
}

/// `f a b c ...`: a polygon, fan-triangulated from its first corner.
fn face<'a>(
    tokens: impl Iterator<Item = &'a str>,
    line: usize,
    mesh: &mut TriangleMesh,
    pending: &mut Vec<PendingIndex>,
) -> std::result::Result<(), String> {
    let corners =
        tokens.map(|t| corner(t, mesh.vertices.len(), line, pending)).collect::<std::result::Result<Vec<_>, _>>()?;
    if corners.len() < 3 {
        return Err(format!("face has {} corners, expected at least 3", corners.len()));
    }
    mesh.triangles.extend(corners.windows(2).skip(1).map(|w| [corners[0], w[0], w[1]]));
    Ok(())
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`, as a 0-based vertex index.
fn corner(
    token: &str,
    defined: usize,
    line: usize,
    pending: &mut Vec<PendingIndex>,
) -> std::result::Result<u32, String> {
    let head = token.split('/').next().unwrap_or("");
    let written: i64 = head.parse().map_err(|_| format!("face corner `{token}` is not a vertex index"))?;
    let index = match written {
        0 => return Err("vertex index 0 (OBJ indices start at 1)".to_string()),
        w if w < 0 => {
            // Relative to the vertices defined so far: -1 is the last one.
            let i = defined as i64 + w;
            if i < 0 {
                return Err(format!("vertex index {w} reaches before the first vertex ({defined} defined so far)"));
            }
            i
        }
        w => {
            pending.push(PendingIndex { line, written: w });
            w - 1
        }
    };
    u32::try_from(index).map_err(|_| format!("vertex index {written} is too large"))
}

/// Positive indices may refer to vertices defined later in the file; check them at the end.
fn check_pending(mesh: &TriangleMesh, pending: &[PendingIndex], file: &Path) -> Result<()> {
    let n = mesh.vertices.len() as i64;
    match pending.iter().find(|p| p.written > n) {
        Some(p) => Err(Error::mesh(
            file,
            format!("line {}: vertex index {} is out of range (the file has {n} vertices)", p.line, p.written),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube of side 2 with quad faces, mixing the index forms and negative indices.
    const CUBE: &str = "# cube\nmtllib cube.mtl\no cube\n\
        v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
        vt 0 0\nvn 0 0 1\ns off\n\
        f 1 4 3 2\n\
        f 5/1 6/1 7/1 8/1\n\
        f 1//1 2//1 6//1 5//1\n\
        f 2/1/1 3/1/1 7/1/1 6/1/1\n\
        f -5 -1 -2 -6\n\
        f 4 1 5 8 # -x face\n";

    fn err(text: &str) -> String {
        parse(text.as_bytes(), Path::new("m.obj")).unwrap_err().to_string()
    }

    #[test]
    fn cube_parses_and_validates() {
        let m = parse(CUBE.as_bytes(), Path::new("cube.obj")).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        m.validate(Path::new("cube.obj")).unwrap();
        assert!((m.signed_volume() - 8.0).abs() < 1e-12);
        assert!((m.area() - 24.0).abs() < 1e-12);
    }

    #[test]
    fn garbage_names_the_line() {
        let e = err("v 0 0 0\nv 1 0 0\nthis is not obj\n");
        assert!(e.contains("m.obj: mesh: line 3: unknown statement `this`"), "{e}");
        let e = err("v 0 0 0\nv 1 abc 0\n");
        assert!(e.contains("line 2: vertex coordinate `abc` is not a number"), "{e}");
        let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n");
        assert!(e.contains("line 4: face has 2 corners"), "{e}");
        let e = err("v 0 0 0\nf 1 0 1\n");
        assert!(e.contains("line 2: vertex index 0"), "{e}");
        let e = err("v 0 0 0\nv 1 0 0\nf 1 2 -3\n");
        assert!(e.contains("line 3: vertex index -3 reaches before"), "{e}");
        let e = err("v 0 0 0\nv 1 0 0\nf 1 2 7\nv 0 1 0\n");
        assert!(e.contains("line 3: vertex index 7 is out of range (the file has 3 vertices)"), "{e}");
        let e = err("v 0 0 0\nf 1 x/2 1\n");
        assert!(e.contains("line 2: face corner `x/2`"), "{e}");
    }

    #[test]
    fn loads_from_a_file_with_scale() {
        let path = std::env::temp_dir().join(format!("dexcore_geometry_cube_{}.obj", std::process::id()));
        std::fs::write(&path, CUBE).unwrap();
        let m = super::super::load_mesh(&path, 0.5).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
    }
}
