//! The PLY reader (`ply-rs-bw`): ASCII and binary, either endianness.

use std::io::{self, Cursor};

use glam::DVec3;

use super::{MeshFile, ParseFault, fault_anywhere, push_fan};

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

fn ply_fault(e: ply_rs_bw::parser::ParseError, binary: bool, element: &str) -> ParseFault {
    // The crate's messages may span lines; keep one.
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
    ParseFault {
        line: if binary && !element.is_empty() {
            None
        } else {
            e.line()
        },
        message,
    }
}

pub(super) fn parse_ply(data: &[u8]) -> Result<MeshFile, ParseFault> {
    use ply_rs_bw::parser::{Parser, Reader};
    use ply_rs_bw::ply::Encoding;

    let mut reader = Reader::new(io::BufReader::new(Cursor::new(data)));
    let vertex_parser = Parser::<access::Vertex>::new();
    let header = vertex_parser
        .read_header(&mut reader)
        .map_err(|e| ply_fault(e, false, ""))?;
    let (binary, kind) = match header.encoding {
        Encoding::Ascii => (false, "PLY ASCII"),
        Encoding::BinaryLittleEndian => (true, "PLY binary little-endian"),
        Encoding::BinaryBigEndian => (true, "PLY binary big-endian"),
    };
    let mut vertices: Option<Vec<access::Vertex>> = None;
    let mut faces: Option<Vec<access::Face>> = None;
    for (_, element) in &header.elements {
        match element.name.as_str() {
            "vertex" => {
                for axis in ["x", "y", "z"] {
                    if !element.properties.contains_key(axis) {
                        return fault_anywhere(format!(
                            "PLY element \"vertex\" has no property {axis:?}"
                        ));
                    }
                }
                vertices = Some(
                    vertex_parser
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(|e| ply_fault(e, binary, "vertex"))?,
                );
            }
            "face" => {
                if !element.properties.contains_key("vertex_indices")
                    && !element.properties.contains_key("vertex_index")
                {
                    return fault_anywhere(
                        "PLY element \"face\" has no property \"vertex_indices\" (or \"vertex_index\")",
                    );
                }
                faces = Some(
                    Parser::<access::Face>::new()
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(|e| ply_fault(e, binary, "face"))?,
                );
            }
            other => {
                Parser::<access::Skip>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(|e| ply_fault(e, binary, other))?;
            }
        }
    }
    let Some(vertices) = vertices else {
        return fault_anywhere("the PLY file has no \"vertex\" element");
    };
    let Some(faces) = faces else {
        return fault_anywhere("the PLY file has no \"face\" element");
    };
    let positions: Vec<DVec3> = vertices.iter().map(|v| DVec3::from_array(v.0)).collect();
    let n = positions.len();
    let mut triangles = Vec::with_capacity(faces.len());
    let mut polygons = 0;
    let mut corners = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        if face.0.len() < 3 {
            return fault_anywhere(format!(
                "PLY face {f} has {} corners; a face needs at least 3",
                face.0.len()
            ));
        }
        corners.clear();
        for &i in &face.0 {
            if i < 0 || i as usize >= n {
                return fault_anywhere(format!(
                    "PLY face {f} uses vertex {i} but there are {n} vertices"
                ));
            }
            corners.push(i as u32);
        }
        if corners.len() > 3 {
            polygons += 1;
        }
        push_fan(&mut triangles, &corners);
    }
    Ok(MeshFile {
        positions,
        triangles,
        kind: kind.into(),
        welded: 0,
        polygons,
    })
}
