//! Mesh files in and out: OBJ, OFF, PLY and STL readers; OBJ and PLY writers.
//!
//! Readers return positions as `f64` and triangles indexing them in the
//! file's own vertex order, so that a written result lines up with the input
//! vertex for vertex. Parse errors name the line where they are found.
//!
//! | format | reader | notes |
//! |---|---|---|
//! | OBJ | by hand | only `v` and `f` lines matter; `f 739/1 735/2 736/3` refers to position 739; negative (relative) indices; `\` continuations. `tobj` renumbers vertices by first use and per group, and reports no line numbers, so it cannot keep the file's vertex order. |
//! | OFF | by hand | `OFF`, `COFF`, `NOFF`, `STOFF`, `4OFF`, `nOFF` (dimension 3) and their combinations; colours, normals and texture coordinates are skipped; `#` comments. No maintained crate reads OFF. |
//! | PLY | `ply-rs-bw` | ASCII and binary (both endians); `x`, `y`, `z` of any numeric type; `vertex_indices` or `vertex_index` lists of any integer type; other elements are skipped. |
//! | STL | `stl_io` for binary, by hand for ASCII | binary is recognised by its size (84 + 50 n bytes), also when its header starts with `solid`; ASCII coordinates are parsed as `f64` (stl_io reads them as `f32`) with line numbers. STL has no shared vertices: identical positions are welded exactly. |
//!
//! Faces with more than three corners are split into a fan of triangles from
//! their first corner, and [`MeshFile::polygons`] counts them.
//!
//! One file per format (`obj.rs`, `off.rs`, `ply.rs`, `stl.rs`) and one for
//! the writers (`write.rs`); this file holds the format dispatch and the
//! types every reader shares.

mod obj;
mod off;
mod ply;
mod stl;
mod write;

pub use write::{Corners, Exact, WriteError, write_mesh};

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use glam::DVec3;

/// A mesh file format, told by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Obj,
    Off,
    Ply,
    Stl,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "off" => Some(Format::Off),
            "ply" => Some(Format::Ply),
            "stl" => Some(Format::Stl),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Off => "OFF",
            Format::Ply => "PLY",
            Format::Stl => "STL",
        }
    }

    /// Whether [`write_mesh`] can write this format.
    pub fn writable(self) -> bool {
        matches!(self, Format::Obj | Format::Ply)
    }
}

/// A mesh read from a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshFile {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// What was read, for messages: "OBJ", "COFF", "PLY binary little-endian", "STL ASCII", ...
    pub kind: String,
    /// Vertices merged into an earlier vertex with the identical position
    /// (always for STL, for the other formats with [`ReadOptions::weld`]).
    pub welded: usize,
    /// Faces with more than three corners, split into fans of triangles.
    pub polygons: usize,
}

/// Options of [`read_mesh`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ReadOptions {
    /// Merge vertices with identical positions (exact comparison; -0 equals +0)
    /// in every format, not only STL. Vertex ids then follow first occurrence.
    pub weld: bool,
}

/// Why a file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The file could not be opened or read.
    Io { path: PathBuf, error: io::Error },
    /// The contents are not a mesh of the format; `line` is 1-based.
    Parse {
        path: PathBuf,
        line: Option<usize>,
        message: String,
    },
    /// The extension names no format that can be read.
    UnknownFormat { path: PathBuf },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io { path, error } => {
                write!(f, "{}: cannot read: {error}", path.display())
            }
            ReadError::Parse {
                path,
                line: Some(line),
                message,
            } => write!(f, "{}:{line}: {message}", path.display()),
            ReadError::Parse {
                path,
                line: None,
                message,
            } => write!(f, "{}: {message}", path.display()),
            ReadError::UnknownFormat { path } => write!(
                f,
                "{}: unknown mesh format (the extension must be .obj, .off, .ply or .stl)",
                path.display()
            ),
        }
    }
}

impl std::error::Error for ReadError {}

/// A parse error before the path is attached.
#[derive(Debug)]
pub(crate) struct ParseFault {
    pub(crate) line: Option<usize>,
    pub(crate) message: String,
}

pub(crate) fn fault<T>(line: usize, message: impl Into<String>) -> Result<T, ParseFault> {
    Err(ParseFault {
        line: Some(line),
        message: message.into(),
    })
}

pub(crate) fn fault_anywhere<T>(message: impl Into<String>) -> Result<T, ParseFault> {
    Err(ParseFault {
        line: None,
        message: message.into(),
    })
}

/// Reads the mesh file at `path`; its extension tells the format.
pub fn read_mesh(path: &Path, opts: &ReadOptions) -> Result<MeshFile, ReadError> {
    let format = Format::from_path(path).ok_or_else(|| ReadError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let data = fs::read(path).map_err(|error| ReadError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse_mesh(format, data, opts).map_err(|f| ReadError::Parse {
        path: path.to_path_buf(),
        line: f.line,
        message: f.message,
    })
}

/// Parses the contents of a mesh file of the given format.
pub fn parse_mesh_bytes(
    format: Format,
    data: Vec<u8>,
    opts: &ReadOptions,
) -> Result<MeshFile, (Option<usize>, String)> {
    parse_mesh(format, data, opts).map_err(|f| (f.line, f.message))
}

fn parse_mesh(format: Format, data: Vec<u8>, opts: &ReadOptions) -> Result<MeshFile, ParseFault> {
    // A UTF-8 byte order mark would otherwise glue itself to the first keyword.
    let text = |d: &[u8]| {
        String::from_utf8_lossy(d.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(d)).into_owned()
    };
    let mut mesh = match format {
        Format::Obj => obj::parse_obj(&text(&data))?,
        Format::Off => off::parse_off(&text(&data))?,
        Format::Ply => ply::parse_ply(&data)?,
        Format::Stl => stl::parse_stl(data)?,
    };
    if opts.weld || format == Format::Stl {
        weld(&mut mesh);
    }
    Ok(mesh)
}

/// Merges vertices whose positions are identical (bit for bit, with -0 = +0)
/// into their first occurrence; faces are renumbered, their order kept.
pub fn weld(mesh: &mut MeshFile) {
    let key = |p: DVec3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
    let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(mesh.positions.len());
    let mut positions = Vec::with_capacity(mesh.positions.len());
    let remap: Vec<u32> = mesh
        .positions
        .iter()
        .map(|&p| {
            *first.entry(key(p)).or_insert_with(|| {
                positions.push(p);
                (positions.len() - 1) as u32
            })
        })
        .collect();
    mesh.welded += mesh.positions.len() - positions.len();
    mesh.positions = positions;
    for t in &mut mesh.triangles {
        *t = t.map(|v| remap[v as usize]);
    }
}

/// Splits a polygon into a fan of triangles from its first corner.
pub(crate) fn push_fan(triangles: &mut Vec<[u32; 3]>, corners: &[u32]) {
    for i in 1..corners.len() - 1 {
        triangles.push([corners[0], corners[i], corners[i + 1]]);
    }
}

pub(crate) fn parse_f64(token: &str) -> Option<f64> {
    token.parse::<f64>().ok()
}
