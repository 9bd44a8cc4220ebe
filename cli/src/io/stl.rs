//! The STL reader: binary with `stl_io`, ASCII by hand (with line numbers).

use std::io::Cursor;

use glam::DVec3;

use super::{MeshFile, ParseFault, fault, fault_anywhere, parse_f64, push_fan};

pub(super) fn parse_stl(mut data: Vec<u8>) -> Result<MeshFile, ParseFault> {
    let looks_ascii = data
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .is_some_and(|i| data[i..].len() >= 5 && data[i..i + 5].eq_ignore_ascii_case(b"solid"));
    let binary_size = (data.len() >= 84).then(|| {
        let count = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64;
        (count, 84 + 50 * count)
    });
    match binary_size {
        Some((_, size)) if size == data.len() as u64 => {
            // stl_io takes a header starting with "solid " for ASCII; the
            // size says binary, and the header carries no data: blank it.
            data[..80].fill(0);
            let mut cursor = Cursor::new(data);
            let reader = stl_io::create_stl_reader(&mut cursor).map_err(|e| ParseFault {
                line: None,
                message: format!("byte 0: binary STL: {e}"),
            })?;
            let mut positions = Vec::new();
            let mut triangles = Vec::new();
            for (f, t) in reader.enumerate() {
                let t = t.map_err(|e| ParseFault {
                    line: None,
                    message: format!("byte {}: binary STL, triangle {f}: {e}", 84 + 50 * f),
                })?;
                let base = positions.len() as u32;
                for v in t.vertices {
                    positions.push(DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
                }
                triangles.push([base, base + 1, base + 2]);
            }
            Ok(MeshFile {
                positions,
                triangles,
                kind: "STL binary".into(),
                welded: 0,
                polygons: 0,
            })
        }
        // ASCII STL has no NUL byte; a binary file whose header starts with
        // "solid" nearly always has one (in the counts, normals or attributes).
        _ if looks_ascii && !(binary_size.is_some() && data.contains(&0)) => {
            parse_stl_ascii(&String::from_utf8_lossy(&data))
        }
        Some((count, size)) => fault_anywhere(format!(
            "byte 80: {}as binary STL, the triangle count (bytes 80-83) announces {count} triangles ({size} bytes) but the file has {} bytes",
            if looks_ascii {
                "the file starts with \"solid\" but has NUL bytes, so it is not ASCII STL; "
            } else {
                "not an ASCII STL (no \"solid\" at the start); "
            },
            data.len()
        )),
        None => fault_anywhere(format!(
            "not an STL file: {} bytes, no \"solid\" at the start and too short for binary STL",
            data.len()
        )),
    }
}

fn parse_stl_ascii(text: &str) -> Result<MeshFile, ParseFault> {
    #[derive(PartialEq)]
    enum State {
        Outside,
        Solid,
        Facet,
        Loop,
        LoopDone,
    }
    let mut state = State::Outside;
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles = Vec::new();
    let mut polygons = 0;
    let mut corners: Vec<u32> = Vec::new();
    let mut last_line = 0;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let mut tokens = line.split_ascii_whitespace();
        let Some(word) = tokens.next() else {
            continue;
        };
        last_line = line_no;
        let word = word.to_ascii_lowercase();
        let expected = match state {
            State::Outside => "\"solid\"",
            State::Solid => "\"facet normal\" or \"endsolid\"",
            State::Facet => "\"outer loop\"",
            State::Loop => "\"vertex\" or \"endloop\"",
            State::LoopDone => "\"endfacet\"",
        };
        let unexpected = || {
            fault(
                line_no,
                format!("unexpected {:?}, expected {expected}", line.trim()),
            )
        };
        match (word.as_str(), &state) {
            ("solid", State::Outside) => state = State::Solid,
            ("facet", State::Solid) => {
                if !tokens
                    .next()
                    .is_some_and(|t| t.eq_ignore_ascii_case("normal"))
                {
                    return unexpected();
                }
                state = State::Facet;
            }
            ("outer", State::Facet) => {
                if !tokens
                    .next()
                    .is_some_and(|t| t.eq_ignore_ascii_case("loop"))
                {
                    return unexpected();
                }
                corners.clear();
                state = State::Loop;
            }
            ("vertex", State::Loop) => {
                let mut c = [0.0; 3];
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    let Some(t) = tokens.next() else {
                        return fault(line_no, format!("the vertex has no {axis} coordinate"));
                    };
                    c[k] = parse_f64(t).ok_or_else(|| ParseFault {
                        line: Some(line_no),
                        message: format!("the {axis} coordinate {t:?} is not a number"),
                    })?;
                }
                corners.push(positions.len() as u32);
                positions.push(DVec3::from_array(c));
            }
            ("endloop", State::Loop) => {
                if corners.len() < 3 {
                    return fault(
                        line_no,
                        format!(
                            "the facet has {} vertices; a facet needs at least 3",
                            corners.len()
                        ),
                    );
                }
                if corners.len() > 3 {
                    polygons += 1;
                }
                push_fan(&mut triangles, &corners);
                state = State::LoopDone;
            }
            ("endfacet", State::LoopDone) => state = State::Solid,
            ("endsolid", State::Solid) => state = State::Outside,
            _ => return unexpected(),
        }
    }
    if state != State::Outside && state != State::Solid {
        return fault(last_line.max(1), "the file ends inside a facet");
    }
    Ok(MeshFile {
        positions,
        triangles,
        kind: "STL ASCII".into(),
        welded: 0,
        polygons,
    })
}
