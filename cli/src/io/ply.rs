//! The PLY reader (`ply-rs-bw`): ASCII and binary, either endianness.

use std::io::Cursor;

use glam::DVec3;

use super::{MeshFile, ParseFault, fault, push_fan};

mod access {
    use ply_rs_bw::ply::{Property, PropertyAccess, PropertyAccessResult};

    /// The three coordinates of a PLY vertex, of any numeric type.
    pub struct Vertex(pub [f64; 3]);

    fn scalar(p: &Property) -> Option<f64> {
        Some(match *p {
            Property::Char(x) => x as f64,
            Property::UChar(x) => x as f64,
            Property::Short(x) => x as f64,
            Property::UShort(x) => x as f64,
            Property::Int(x) => x as f64,
            Property::UInt(x) => x as f64,
            Property::Float(x) => x as f64,
            Property::Double(x) => x,
            _ => return None,
        })
    }

    impl PropertyAccess for Vertex {
        fn new() -> Self {
            Vertex([0.0; 3])
        }
        fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
            let axis = match key {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => return PropertyAccessResult::Ignored,
            };
            match scalar(&property) {
                Some(v) => {
                    self.0[axis] = v;
                    PropertyAccessResult::Set
                }
                None => PropertyAccessResult::UnsupportedType,
            }
        }
    }

    /// The corner list of a PLY face, of any integer type.
    pub struct Face(pub Vec<i64>);

    impl PropertyAccess for Face {
        fn new() -> Self {
            Face(Vec::new())
        }
        fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
            if key != "vertex_indices" && key != "vertex_index" {
                return PropertyAccessResult::Ignored;
            }
            self.0 = match property {
                Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
                Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
                Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
                Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
                Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
                Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
                _ => return PropertyAccessResult::UnsupportedType,
            };
            PropertyAccessResult::Set
        }
    }

    /// Any other element: read and dropped.
    pub struct Skip;

    impl PropertyAccess for Skip {
        fn new() -> Self {
            Skip
        }
    }
}

/// Turns an error of the crate into one line; `position` is where it was
/// found: the line (ASCII, and the header of any file) or the byte offset
/// reached in the payload (binary).
fn ply_fault(e: ply_rs_bw::parser::ParseError, element: &str, position: Position) -> ParseFault {
    let text = e.to_string();
    let text = text
        .strip_prefix(&format!("Line {}: ", e.line().unwrap_or(0)))
        .unwrap_or(&text);
    // The crate's messages span lines ("Couldn't read element line.\n\tString:
    // '1 x 0'\n\tError: ..."): keep the first line and the offending text.
    let mut parts = text.split('\n').map(str::trim).filter(|s| !s.is_empty());
    let first = parts.next().unwrap_or("").trim_end_matches('.').to_string();
    let quoted = parts
        .find_map(|p| p.strip_prefix("String:"))
        .map(|q| q.trim().trim_matches('\'').trim().to_string());
    let message = match quoted {
        Some(q) => format!("{first}: '{q}'"),
        None => first,
    };
    let message = if element.is_empty() {
        format!("PLY header: {message}")
    } else {
        format!("PLY element {element:?}: {message}")
    };
    match position {
        Position::Line(reached) => ParseFault {
            // The crate names no line for some errors ("No format line
            // found"): then the line it had reached.
            line: e.line().or(Some(reached.max(1))),
            message,
        },
        Position::Byte(offset) => ParseFault {
            line: None,
            message: format!("byte {offset}: {message}"),
        },
    }
}

/// Where [`ply_fault`] says an error is.
#[derive(Clone, Copy)]
enum Position {
    /// A line; the one the reader had reached, for errors that name none.
    Line(usize),
    Byte(u64),
}

/// The size in bytes of one binary scalar.
fn scalar_size(t: &ply_rs_bw::ply::ScalarType) -> u64 {
    use ply_rs_bw::ply::ScalarType::*;
    match t {
        Char | UChar => 1,
        Short | UShort => 2,
        Int | UInt | Float => 4,
        Double => 8,
    }
}

/// The smallest size in bytes of one binary entry of `element` (every list
/// empty).
fn min_entry_size(element: &ply_rs_bw::ply::ElementDef) -> u64 {
    use ply_rs_bw::ply::PropertyType;
    element
        .properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(t) => scalar_size(t),
            PropertyType::List(count, _) => scalar_size(count),
        })
        .sum()
}

/// The 1-based line of each `element NAME COUNT` line of the header, by
/// element name (the header is ASCII in every PLY encoding).
fn element_lines(data: &[u8]) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (i, line) in data.split(|&b| b == b'\n').enumerate() {
        let line = String::from_utf8_lossy(line);
        let mut tokens = line.split_ascii_whitespace();
        match tokens.next() {
            Some("element") => {
                if let Some(name) = tokens.next() {
                    out.push((name.to_string(), i + 1));
                }
            }
            Some("end_header") => break,
            _ => {}
        }
        if i > 100_000 {
            break;
        }
    }
    out
}

pub(super) fn parse_ply(data: &[u8]) -> Result<MeshFile, ParseFault> {
    use ply_rs_bw::parser::{Parser, Reader};
    use ply_rs_bw::ply::{Encoding, PropertyType};

    // The header (and the whole of an ASCII file) is text: name the line of
    // the first byte that is not UTF-8 (the crate's error names none).
    let header_end = data
        .windows(10)
        .position(|w| w == b"end_header")
        .map_or(data.len(), |i| {
            // to the end of its line
            data[i..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(data.len(), |j| i + j + 1)
        });
    let ascii = data[..header_end]
        .split(|&b| b == b'\n')
        .nth(1)
        .is_some_and(|l| String::from_utf8_lossy(l).contains("ascii"));
    let text = if ascii { data } else { &data[..header_end] };
    if let Err(e) = std::str::from_utf8(text) {
        let at = e.valid_up_to();
        let line = 1 + data[..at].iter().filter(|&&b| b == b'\n').count();
        return fault(
            line,
            format!(
                "byte {at} is not text (not UTF-8), in the {}",
                if at < header_end {
                    "PLY header"
                } else {
                    "data of an ASCII PLY file"
                }
            ),
        );
    }
    // A Cursor is a BufRead itself: its position is the exact byte offset
    // the crate has reached, for the messages of binary files.
    let mut reader = Reader::new(Cursor::new(data));
    let vertex_parser = Parser::<access::Vertex>::new();
    let header = vertex_parser
        .read_header(&mut reader)
        .map_err(|e| ply_fault(e, "", Position::Line(reader.line())))?;
    let (binary, kind) = match header.encoding {
        Encoding::Ascii => (false, "PLY ASCII"),
        Encoding::BinaryLittleEndian => (true, "PLY binary little-endian"),
        Encoding::BinaryBigEndian => (true, "PLY binary big-endian"),
    };
    let header_lines = data[..reader.get_ref().position() as usize]
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    let element_line = {
        let lines = element_lines(data);
        move |name: &str| lines.iter().find(|(n, _)| n == name).map_or(1, |&(_, l)| l)
    };

    // Refuse at once a header announcing more entries than the file can
    // hold, before the crate reads (and allocates for) any of them: a binary
    // entry takes at least its scalars and list counts, an ASCII one a line.
    let rest = &data[reader.get_ref().position() as usize..];
    let available = if binary {
        rest.len() as u128
    } else {
        (rest.iter().filter(|&&b| b == b'\n').count() + usize::from(!rest.ends_with(b"\n"))) as u128
    };
    let mut needed: u128 = 0;
    for (name, element) in &header.elements {
        let each = if binary {
            min_entry_size(element) as u128
        } else {
            1
        };
        needed += each * element.count as u128;
        if needed > available {
            let what = if binary {
                format!("at least {needed} bytes, but {available} follow the header")
            } else {
                format!("at least {needed} lines, but {available} follow the header")
            };
            return fault(
                element_line(name),
                format!(
                    "the header announces {} {name:?} entries (with the elements before: {what})",
                    element.count
                ),
            );
        }
    }

    let mut vertices: Option<Vec<access::Vertex>> = None;
    // The face entries, the byte offset of the first (binary) or its line
    // (ASCII), and whether every entry's size follows from its corner count.
    let mut faces: Option<(Vec<access::Face>, u64, bool)> = None;
    let mut line = header_lines as u64 + 1;
    for (_, element) in &header.elements {
        let start = reader.get_ref().position();
        let here = |r: &Reader<Cursor<&[u8]>>| {
            if binary {
                Position::Byte(r.get_ref().position())
            } else {
                Position::Line(r.line())
            }
        };
        match element.name.as_str() {
            "vertex" => {
                for axis in ["x", "y", "z"] {
                    if !element.properties.contains_key(axis) {
                        return fault(
                            element_line("vertex"),
                            format!("PLY element \"vertex\" has no property {axis:?}"),
                        );
                    }
                }
                vertices = Some(
                    vertex_parser
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(|e| ply_fault(e, "vertex", here(&reader)))?,
                );
            }
            "face" => {
                if !element.properties.contains_key("vertex_indices")
                    && !element.properties.contains_key("vertex_index")
                {
                    return fault(
                        element_line("face"),
                        "PLY element \"face\" has no property \"vertex_indices\" (or \"vertex_index\")",
                    );
                }
                let lists = element
                    .properties
                    .values()
                    .filter(|p| matches!(p.data_type, PropertyType::List(..)))
                    .count();
                let read = Parser::<access::Face>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| ply_fault(e, "face", here(&reader)))?;
                faces = Some((read, if binary { start } else { line }, lists == 1));
            }
            other => {
                Parser::<access::Skip>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| ply_fault(e, other, here(&reader)))?;
            }
        }
        line += element.count as u64;
    }
    let Some(vertices) = vertices else {
        return fault(
            header_lines.max(1),
            "the PLY header declares no \"vertex\" element",
        );
    };
    let Some((faces, face_start, sized)) = faces else {
        return fault(
            header_lines.max(1),
            "the PLY header declares no \"face\" element",
        );
    };
    // Where face f is: its line (ASCII) or its byte offset (binary, when the
    // corner list is the only list of the element), for messages.
    let face_def = &header.elements["face"];
    let (fixed, index_size) = {
        let mut fixed = 0;
        let mut index_size = 0;
        for p in face_def.properties.values() {
            match &p.data_type {
                PropertyType::Scalar(t) => fixed += scalar_size(t),
                PropertyType::List(count, item) => {
                    fixed += scalar_size(count);
                    index_size = scalar_size(item);
                }
            }
        }
        (fixed, index_size)
    };
    let mut offset = face_start;
    let face_fault = |f: usize, offset: u64, message: String| -> ParseFault {
        if !binary {
            ParseFault {
                line: Some((face_start + f as u64) as usize),
                message,
            }
        } else if sized {
            ParseFault {
                line: None,
                message: format!("byte {offset}: {message}"),
            }
        } else {
            ParseFault {
                line: None,
                message: format!("{message} (the face element starts at byte {face_start})"),
            }
        }
    };
    let positions: Vec<DVec3> = vertices.iter().map(|v| DVec3::from_array(v.0)).collect();
    let n = positions.len();
    let mut triangles = Vec::with_capacity(faces.len());
    let mut polygons = 0;
    let mut corners = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        if face.0.len() < 3 {
            return Err(face_fault(
                f,
                offset,
                format!(
                    "PLY face {f} has {} corners; a face needs at least 3",
                    face.0.len()
                ),
            ));
        }
        corners.clear();
        for &i in &face.0 {
            if i < 0 || i as u64 >= n as u64 {
                return Err(face_fault(
                    f,
                    offset,
                    format!("PLY face {f} uses vertex {i} but there are {n} vertices"),
                ));
            }
            corners.push(i as u32);
        }
        if corners.len() > 3 {
            polygons += 1;
        }
        push_fan(&mut triangles, &corners);
        offset += fixed + index_size * face.0.len() as u64;
    }
    Ok(MeshFile {
        positions,
        triangles,
        kind: kind.into(),
        welded: 0,
        polygons,
    })
}
