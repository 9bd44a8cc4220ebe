//! The OBJ and PLY writers: every coordinate with 17 significant digits.

use std::fmt;
use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::Format;

/// Texture coordinates per face corner, for [`write_mesh`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corners {
    /// (u, v) pairs.
    pub coords: Vec<[f64; 2]>,
    /// For each face, the index into `coords` of each corner.
    pub faces: Vec<[u32; 3]>,
}

/// Why a file could not be written.
#[derive(Debug)]
pub struct WriteError {
    pub path: PathBuf,
    pub error: io::Error,
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: cannot write: {}", self.path.display(), self.error)
    }
}

impl std::error::Error for WriteError {}

/// A coordinate with 17 significant digits: enough for every `f64` to read
/// back bit for bit.
pub struct Exact(pub f64);

impl fmt::Display for Exact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.16e}", self.0)
    }
}

/// Writes `positions` and `triangles` (and texture coordinates per corner
/// when `uv` is given) as OBJ or PLY, by `path`'s extension. Every
/// coordinate has 17 significant digits.
pub fn write_mesh(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    uv: Option<&Corners>,
    comment: &str,
) -> Result<(), WriteError> {
    let wrap = |error| WriteError {
        path: path.to_path_buf(),
        error,
    };
    let format = match Format::from_path(path) {
        Some(f) if f.writable() => f,
        _ => {
            return Err(wrap(io::Error::new(
                io::ErrorKind::InvalidInput,
                "the output's extension must be .obj or .ply",
            )));
        }
    };
    let file = fs::File::create(path).map_err(wrap)?;
    let mut w = BufWriter::new(file);
    match format {
        Format::Obj => write_obj(&mut w, positions, triangles, uv, comment),
        _ => write_ply(&mut w, positions, triangles, uv, comment),
    }
    .and_then(|_| w.flush())
    .map_err(wrap)
}

fn write_obj(
    w: &mut impl Write,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    uv: Option<&Corners>,
    comment: &str,
) -> io::Result<()> {
    for line in comment.lines() {
        writeln!(w, "# {line}")?;
    }
    for p in positions {
        writeln!(w, "v {} {} {}", Exact(p.x), Exact(p.y), Exact(p.z))?;
    }
    match uv {
        None => {
            for t in triangles {
                writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
            }
        }
        Some(uv) => {
            for c in &uv.coords {
                writeln!(w, "vt {} {}", Exact(c[0]), Exact(c[1]))?;
            }
            for (t, c) in triangles.iter().zip(&uv.faces) {
                writeln!(
                    w,
                    "f {}/{} {}/{} {}/{}",
                    t[0] + 1,
                    c[0] + 1,
                    t[1] + 1,
                    c[1] + 1,
                    t[2] + 1,
                    c[2] + 1
                )?;
            }
        }
    }
    Ok(())
}

fn write_ply(
    w: &mut impl Write,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    uv: Option<&Corners>,
    comment: &str,
) -> io::Result<()> {
    writeln!(w, "ply\nformat ascii 1.0")?;
    for line in comment.lines() {
        writeln!(w, "comment {line}")?;
    }
    writeln!(w, "element vertex {}", positions.len())?;
    writeln!(w, "property double x\nproperty double y\nproperty double z")?;
    writeln!(w, "element face {}", triangles.len())?;
    writeln!(w, "property list uchar int vertex_indices")?;
    if uv.is_some() {
        // The per-corner convention that MeshLab reads.
        writeln!(w, "property list uchar double texcoord")?;
    }
    writeln!(w, "end_header")?;
    for p in positions {
        writeln!(w, "{} {} {}", Exact(p.x), Exact(p.y), Exact(p.z))?;
    }
    for (f, t) in triangles.iter().enumerate() {
        write!(w, "3 {} {} {}", t[0], t[1], t[2])?;
        if let Some(uv) = uv {
            write!(w, " 6")?;
            for &c in &uv.faces[f] {
                let [u, v] = uv.coords[c as usize];
                write!(w, " {} {}", Exact(u), Exact(v))?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}
