//! The OBJ reader (by hand): `v` and `f` lines, negative indices, `\\` continuations.

use glam::DVec3;

use super::{MeshFile, ParseFault, fault, parse_f64, push_fan};

pub(super) fn parse_obj(text: &str) -> Result<MeshFile, ParseFault> {
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut triangle_lines: Vec<u32> = Vec::new();
    let mut polygons = 0;
    let mut corners: Vec<u32> = Vec::new();
    let mut joined = String::new();
    let mut lines = text.lines().enumerate();
    while let Some((i, first)) = lines.next() {
        let line_no = i + 1;
        // A line ending in a backslash continues on the next one.
        let line: &str = if first.ends_with('\\') {
            joined.clear();
            let mut part = first;
            while let Some(stripped) = part.strip_suffix('\\') {
                joined.push_str(stripped);
                joined.push(' ');
                match lines.next() {
                    Some((_, next)) => part = next,
                    None => {
                        part = "";
                        break;
                    }
                }
            }
            joined.push_str(part);
            &joined
        } else {
            first
        };
        let content = line.split('#').next().unwrap_or("");
        let mut tokens = content.split_ascii_whitespace();
        match tokens.next() {
            Some("v") => {
                let n = positions.len() + 1;
                let mut c = [0.0; 3];
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    let Some(t) = tokens.next() else {
                        return fault(line_no, format!("vertex {n} has no {axis} coordinate"));
                    };
                    c[k] = match parse_f64(t) {
                        Some(x) => x,
                        None => {
                            return fault(
                                line_no,
                                format!("vertex {n}: the {axis} coordinate {t:?} is not a number"),
                            );
                        }
                    };
                }
                positions.push(DVec3::from_array(c));
            }
            Some("f") => {
                corners.clear();
                for t in tokens {
                    let first = t.split('/').next().unwrap_or("");
                    let Ok(i) = first.parse::<i64>() else {
                        return fault(
                            line_no,
                            format!("face corner {t:?} does not start with a vertex index"),
                        );
                    };
                    let index = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        let r = positions.len() as i64 + i;
                        if r < 0 {
                            return fault(
                                line_no,
                                format!(
                                    "relative vertex index {i} reaches before the first vertex ({} vertices so far)",
                                    positions.len()
                                ),
                            );
                        }
                        r
                    } else {
                        return fault(line_no, "vertex index 0 (OBJ indices start at 1)");
                    };
                    if index >= u32::MAX as i64 {
                        return fault(line_no, format!("vertex index {i} is too large"));
                    }
                    corners.push(index as u32);
                }
                if corners.len() < 3 {
                    return fault(
                        line_no,
                        format!(
                            "a face needs at least 3 corners, this one has {}",
                            corners.len()
                        ),
                    );
                }
                if corners.len() > 3 {
                    polygons += 1;
                }
                push_fan(&mut triangles, &corners);
                triangle_lines.resize(triangles.len(), line_no as u32);
            }
            // vt, vn, g, o, s, usemtl, mtllib, l, p, curves: not needed.
            _ => {}
        }
    }
    // Indices may refer forward (to vertices defined later): check at the end.
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            if v as usize >= positions.len() {
                return fault(
                    triangle_lines[f] as usize,
                    format!(
                        "the face uses vertex {} but the file has {} vertices",
                        v + 1,
                        positions.len()
                    ),
                );
            }
        }
    }
    Ok(MeshFile {
        positions,
        triangles,
        kind: "OBJ".into(),
        welded: 0,
        polygons,
    })
}
