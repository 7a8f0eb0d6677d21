//! OBJ parsing into an owned, validated [`MeshData`].
//!
//! **Input → output.** An OBJ file ([`MeshData::load_obj`]), text ([`MeshData::parse_obj`]) or
//! reader ([`MeshData::read_obj`]) → [`MeshData`]: owned Q16.16 vertices and `u32` triangles,
//! and from it a borrowed [`crate::mesh::Mesh`] ([`MeshData::mesh`]). Every failure is an
//! [`ObjError`] naming the file (or the label given for in-memory text) and, where known, the
//! line.
//!
//! # Rules
//!
//! Parsing uses `tobj` with `triangulate` (a polygon `1 2 3 4 …` becomes the fan `(1, 2, 3)`,
//! `(1, 3, 4)`, …) and `single_index` (one index names position, normal and uv together; a
//! vertex is one distinct `v/vt/vn` triple, numbered in order of first use). Further rules:
//! - Several objects or groups (`o`, `g`) in one file are **merged** into one mesh in file
//!   order, each one's indices offset by the vertices before it.
//! - Points, polylines (`l`) and faces of one or two corners are dropped; materials
//!   (`mtllib`, `usemtl`) are ignored and no `.mtl` file is opened.
//! - Normals are kept as written (not normalised); positions and normals must be within
//!   [`POSITION_LIMIT`] (checked with [`Vec3::from_f32`]); a `v x y z w` is divided by `w`
//!   as `tobj` does.
//! - Texture coordinates flip `v`: OBJ's `vt` has `v = 0` at the bottom of the image, fixel's
//!   `v = 0` is the first (top) row, so `v_fixel = 1 - v_obj`. Each coordinate is rounded to
//!   Q16.16 once (error ≤ 2^-17 of a period) and the flip is then exact fixed-point
//!   arithmetic. `u` and the flipped `v` must be within `±2^`[`VARYING_LIMIT_BITS`].
//! - Normals and uvs are present when every vertex has them, absent when none has them, and
//!   an error ([`ObjError::MissingAttribute`]) otherwise.
//!
//! Before `tobj` sees the text, one pass over the lines checks what `tobj` reports without a
//! line number or not at all: every face index (`0`, or beyond the elements defined so far,
//! relative indices included) and every coordinate (NaN, infinite, out of range). These errors
//! name the line and the element (the `n`-th `v`, `vt` or `vn` of the file, counting from 1,
//! as OBJ indices do). Errors that `tobj` raises on a line carry that line too.

use crate::math::VARYING_LIMIT_BITS;
use crate::math::{to_scalar, FloatError, Scalar, Vec3, POSITION_LIMIT};
use crate::mesh::{Indices, Mesh, MeshError};
use std::borrow::ToOwned;
use std::fmt;
use std::format;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;

/// Which kind of OBJ element an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjAttribute {
    /// A vertex position (`v`).
    Position,
    /// A texture coordinate (`vt`).
    TexCoord,
    /// A vertex normal (`vn`).
    Normal,
}

impl fmt::Display for ObjAttribute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ObjAttribute::Position => "position (`v`)",
            ObjAttribute::TexCoord => "texture coordinate (`vt`)",
            ObjAttribute::Normal => "normal (`vn`)",
        })
    }
}

/// Why an OBJ could not be read or parsed. Every variant names the file (`path`: the file, or
/// the label given for in-memory text).
#[derive(Debug)]
pub enum ObjError {
    /// The file (or reader) could not be read; the cause is the
    /// [`source`](std::error::Error::source).
    Io {
        /// The file.
        path: PathBuf,
        /// What the file system said.
        error: std::io::Error,
    },
    /// The OBJ text is not valid (`tobj`'s message, or not UTF-8).
    Parse {
        /// The file.
        path: PathBuf,
        /// The line (from 1), when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The OBJ has no triangle.
    EmptyMesh {
        /// The file.
        path: PathBuf,
    },
    /// A face names an element that does not exist (index `0`, or beyond the elements of
    /// that kind defined before the face, also for negative relative indices).
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// The face's line (from 1).
        line: usize,
        /// Which kind of element the index names.
        attribute: ObjAttribute,
        /// The index as written.
        index: i64,
        /// How many elements of that kind exist at that line.
        count: usize,
    },
    /// A coordinate is NaN, infinite or beyond the admitted range.
    BadCoordinate {
        /// The file.
        path: PathBuf,
        /// The element's line (from 1), when known.
        line: Option<usize>,
        /// Which kind of element.
        attribute: ObjAttribute,
        /// With a line: the element's OBJ number (the `n`-th `v`, `vt` or `vn`, from 1).
        /// Without: the mesh vertex (from 0).
        element: usize,
        /// What is wrong with the number.
        error: FloatError,
    },
    /// Some vertices have normals (or uvs) and others do not.
    MissingAttribute {
        /// The file.
        path: PathBuf,
        /// Normals or texture coordinates.
        attribute: ObjAttribute,
        /// Vertices that have it.
        present: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// The loaded data was rejected by [`Mesh`] (not expected after the checks above,
    /// reported rather than panicking).
    Mesh {
        /// The file.
        path: PathBuf,
        /// What [`Mesh`] said.
        error: MeshError,
    },
}

impl fmt::Display for ObjError {
    /// This error alone: a file-system cause is the [`source`](std::error::Error::source),
    /// which a message shows after a `": "`.
    ///
    /// ```
    /// use fixel::host::assets::{MeshData, ObjError};
    /// let err = MeshData::parse_obj("v 0 0 0\nf 1 2 3\n", "bad.obj").unwrap_err();
    /// assert!(matches!(err, ObjError::IndexOutOfRange { line: 2, index: 2, count: 1, .. }));
    /// assert_eq!(
    ///     err.to_string(),
    ///     "bad.obj: line 2: face index 2 names a position (`v`) that does not exist (1 defined so far)"
    /// );
    /// ```
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ObjError::Io { path, .. } => write!(f, "{}: cannot read", path.display()),
            ObjError::Parse {
                path,
                line: Some(line),
                message,
            } => write!(f, "{}: line {line}: {message}", path.display()),
            ObjError::Parse {
                path,
                line: None,
                message,
            } => write!(f, "{}: {message}", path.display()),
            ObjError::EmptyMesh { path } => {
                write!(f, "{}: the mesh has no triangle", path.display())
            }
            ObjError::IndexOutOfRange {
                path,
                line,
                attribute,
                index,
                count,
            } => write!(
                f,
                "{}: line {line}: face index {index} names a {attribute} that does not exist \
                 ({count} defined so far)",
                path.display()
            ),
            ObjError::BadCoordinate {
                path,
                line,
                attribute,
                element,
                error,
            } => {
                let what = match error {
                    FloatError::NotANumber => "is NaN".to_owned(),
                    FloatError::Infinite => "is infinite".to_owned(),
                    FloatError::OutOfRange => format!("is beyond ±{POSITION_LIMIT}"),
                };
                match line {
                    Some(line) => write!(
                        f,
                        "{}: line {line}: a coordinate of {attribute} {element} {what}",
                        path.display()
                    ),
                    None => write!(
                        f,
                        "{}: a coordinate of the {attribute} of mesh vertex {element} {what}",
                        path.display()
                    ),
                }
            }
            ObjError::MissingAttribute {
                path,
                attribute,
                present,
                vertices,
            } => write!(
                f,
                "{}: {present} of {vertices} vertices have a {attribute}; all or none must",
                path.display()
            ),
            ObjError::Mesh { path, error } => {
                write!(f, "{}: rejected by fixel::mesh: {error:?}", path.display())
            }
        }
    }
}

impl std::error::Error for ObjError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ObjError::Io { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// An owned, validated triangle mesh loaded from OBJ (see the module docs for the rules).
///
/// Invariants (checked at load): at least one triangle; every index `< positions.len()`;
/// positions and normals within [`POSITION_LIMIT`]; uvs within `±2^`[`VARYING_LIMIT_BITS`];
/// normals and uvs, when present, one per position. So [`MeshData::mesh`] does not fail.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshData {
    origin: PathBuf,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<[Scalar; 2]>>,
    indices: Vec<[u32; 3]>,
}

impl MeshData {
    /// Reads and parses an OBJ file.
    ///
    /// ```
    /// use fixel::host::assets::MeshData;
    /// let quad = MeshData::load_obj("tests/data/quad.obj").unwrap();
    /// assert_eq!(quad.indices(), &[[0, 1, 2], [0, 2, 3]]);
    /// assert_eq!(quad.mesh().unwrap().triangle_count(), 2);
    /// ```
    pub fn load_obj(path: impl AsRef<Path>) -> Result<MeshData, ObjError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|error| ObjError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        MeshData::parse_obj_bytes(&bytes, path)
    }

    /// Parses OBJ text; `origin` names it in errors.
    ///
    /// ```
    /// use fixel::host::assets::{ObjError, MeshData};
    /// let tri = MeshData::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "tri.obj").unwrap();
    /// assert_eq!(tri.positions()[1].x.to_num::<f32>(), 1.0);
    /// let bad = MeshData::parse_obj("v 0 0 0\nf 1 2 3\n", "bad.obj").unwrap_err();
    /// assert!(matches!(bad, ObjError::IndexOutOfRange { line: 2, index: 2, count: 1, .. }));
    /// ```
    pub fn parse_obj(text: &str, origin: impl AsRef<Path>) -> Result<MeshData, ObjError> {
        MeshData::parse_obj_text(text, origin.as_ref())
    }

    /// Reads OBJ text from a reader to its end; `origin` names it in errors.
    pub fn read_obj(mut reader: impl Read, origin: impl AsRef<Path>) -> Result<MeshData, ObjError> {
        let path = origin.as_ref();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|error| ObjError::Io {
                path: path.to_path_buf(),
                error,
            })?;
        MeshData::parse_obj_bytes(&bytes, path)
    }

    fn parse_obj_bytes(bytes: &[u8], path: &Path) -> Result<MeshData, ObjError> {
        match std::str::from_utf8(bytes) {
            Ok(text) => MeshData::parse_obj_text(text, path),
            Err(e) => {
                let valid = bytes.get(..e.valid_up_to()).unwrap_or_default();
                Err(ObjError::Parse {
                    path: path.to_path_buf(),
                    line: Some(valid.iter().filter(|b| **b == b'\n').count() + 1),
                    message: "not UTF-8 text".to_owned(),
                })
            }
        }
    }

    fn parse_obj_text(text: &str, path: &Path) -> Result<MeshData, ObjError> {
        let filtered = prescan_obj(text, path)?;
        // `..Default::default()` stays for tobj's feature-gated fields (`merging`,
        // `reordering`), which another crate in a build could switch on.
        #[allow(clippy::needless_update)]
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
            ..Default::default()
        };
        let mut reader = LineCounter {
            text: filtered.as_bytes(),
            consumed: 0,
        };
        let loaded = tobj::load_obj_buf(&mut reader, &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        });
        let models = match loaded {
            Ok((models, _materials)) => models,
            Err(e) => {
                return Err(ObjError::Parse {
                    path: path.to_path_buf(),
                    line: tobj_error_line(e, &reader),
                    message: e.to_string(),
                })
            }
        };
        MeshData::merge(&models, path)
    }

    /// Concatenates tobj's models into one mesh, validating every value.
    fn merge(models: &[tobj::Model], path: &Path) -> Result<MeshData, ObjError> {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        let mut indices = Vec::new();
        let bad = |attribute, element, error| ObjError::BadCoordinate {
            path: path.to_path_buf(),
            line: None,
            attribute,
            element,
            error,
        };
        let internal = |message: &str| ObjError::Parse {
            path: path.to_path_buf(),
            line: None,
            message: message.to_owned(),
        };
        for model in models {
            let m = &model.mesh;
            let base = positions.len();
            let count = m.positions.len() / 3;
            for p in m.positions.chunks_exact(3) {
                let vertex = positions.len();
                positions.push(
                    Vec3::from_f32(p[0], p[1], p[2])
                        .map_err(|e| bad(ObjAttribute::Position, vertex, e))?,
                );
            }
            for n in m.normals.chunks_exact(3) {
                let vertex = base + normals.len();
                normals.push(
                    Vec3::from_f32(n[0], n[1], n[2])
                        .map_err(|e| bad(ObjAttribute::Normal, vertex, e))?,
                );
            }
            for t in m.texcoords.chunks_exact(2) {
                let vertex = base + uvs.len();
                uvs.push(
                    uv_from_obj(t[0], t[1]).map_err(|e| bad(ObjAttribute::TexCoord, vertex, e))?,
                );
            }
            for t in m.indices.chunks_exact(3) {
                let mut tri = [0u32; 3];
                for (dst, &i) in tri.iter_mut().zip(t) {
                    if i as usize >= count {
                        return Err(internal("tobj produced an index beyond its vertices"));
                    }
                    *dst = u32::try_from(base + i as usize)
                        .map_err(|_| internal("more vertices than a u32 index can name"))?;
                }
                indices.push(tri);
            }
        }
        if indices.is_empty() {
            return Err(ObjError::EmptyMesh {
                path: path.to_path_buf(),
            });
        }
        let complete = |attribute, present: usize| match present {
            0 => Ok(false),
            n if n == positions.len() => Ok(true),
            present => Err(ObjError::MissingAttribute {
                path: path.to_path_buf(),
                attribute,
                present,
                vertices: positions.len(),
            }),
        };
        let has_normals = complete(ObjAttribute::Normal, normals.len())?;
        let has_uvs = complete(ObjAttribute::TexCoord, uvs.len())?;
        let data = MeshData {
            origin: path.to_path_buf(),
            positions,
            normals: has_normals.then_some(normals),
            uvs: has_uvs.then_some(uvs),
            indices,
        };
        data.mesh().map_err(|error| ObjError::Mesh {
            path: path.to_path_buf(),
            error,
        })?;
        Ok(data)
    }

    /// The borrowed, renderable mesh over this data.
    pub fn mesh(&self) -> Result<Mesh<'_>, MeshError> {
        let mut mesh = Mesh::new(&self.positions, Indices::U32(&self.indices))?;
        if let Some(normals) = &self.normals {
            mesh = mesh.with_normals(normals)?;
        }
        if let Some(uvs) = &self.uvs {
            mesh = mesh.with_uvs(uvs)?;
        }
        Ok(mesh)
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Per-vertex normals, if the OBJ has them for every vertex.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates `[u, v]` (`v = 0` is the top image row), if the OBJ has
    /// them for every vertex.
    pub fn uvs(&self) -> Option<&[[Scalar; 2]]> {
        self.uvs.as_deref()
    }

    /// Triangles.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The file (or label) the mesh came from.
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// True when the baked index buffer is `u16` (at most 65,536 vertices).
    pub fn fits_u16(&self) -> bool {
        self.positions.len() <= 1 << 16
    }

    /// Bytes of flash the baked arrays take: 12 per position and normal, 8 per uv, 6 (`u16`)
    /// or 12 (`u32`) per triangle.
    pub fn flash_bytes(&self) -> usize {
        let n = self.positions.len();
        let per_triangle = if self.fits_u16() { 6 } else { 12 };
        12 * n
            + self.normals.as_ref().map_or(0, |_| 12 * n)
            + self.uvs.as_ref().map_or(0, |_| 8 * n)
            + per_triangle * self.indices.len()
    }
}

/// OBJ `(u, v)` to fixel `[u, 1 - v]`: each rounded to Q16.16 once, the flip exact.
fn uv_from_obj(u: f32, v: f32) -> Result<[Scalar; 2], FloatError> {
    let limit = (1u32 << VARYING_LIMIT_BITS) as f32;
    let u = to_scalar(u, limit)?;
    // `|v| <= 2^14 + 1` keeps `1 - v` within `2^14 + 2 < 2^15`: no overflow; checked below.
    let v = Scalar::ONE - to_scalar(v, limit + 1.0)?;
    let bits = 1i32 << (16 + VARYING_LIMIT_BITS);
    if !(-bits..=bits).contains(&v.to_bits()) {
        return Err(FloatError::OutOfRange);
    }
    Ok([u, v])
}

/// A `BufRead` over the text that counts the bytes `tobj` has consumed, so that an error
/// can be placed on the line `tobj` was reading.
struct LineCounter<'a> {
    text: &'a [u8],
    consumed: usize,
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let rest = self.text.get(self.consumed..).unwrap_or_default();
        let n = rest.len().min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.consumed += n;
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.text.get(self.consumed..).unwrap_or_default())
    }

    fn consume(&mut self, amt: usize) {
        self.consumed = (self.consumed + amt).min(self.text.len());
    }
}

/// The line `tobj` was reading when it failed, for the errors it raises per line. Index and
/// polygon errors are raised when an object ends, not on the face's line: no line for them
/// (the pre-scan reports those with their line before `tobj` runs).
fn tobj_error_line(e: tobj::LoadError, reader: &LineCounter<'_>) -> Option<usize> {
    use tobj::LoadError as E;
    match e {
        E::FaceVertexOutOfBounds
        | E::FaceTexCoordOutOfBounds
        | E::FaceNormalOutOfBounds
        | E::FaceColorOutOfBounds
        | E::InvalidPolygon
        | E::InvalidLoadOptionConfig
        | E::GenericFailure => None,
        _ => {
            let read = reader.text.get(..reader.consumed).unwrap_or_default();
            let read = read.strip_suffix(b"\n").unwrap_or(read);
            Some(read.iter().filter(|b| **b == b'\n').count() + 1)
        }
    }
}

/// Checks every face index and every coordinate with its line, and returns the text `tobj`
/// should parse (polyline `l` lines blanked, so that line numbers stay the same).
///
/// Lines are split as `tobj` splits them (`BufRead::lines`: on `\n`, a trailing `\r`
/// removed), keywords are the first whitespace-separated word, numbers are parsed with the
/// same `FromStr` as `tobj`'s. A line this pass cannot parse is left to `tobj`, which
/// rejects it with its own message.
fn prescan_obj(text: &str, path: &Path) -> Result<String, ObjError> {
    let mut out = String::with_capacity(text.len());
    // Elements defined so far: positions, texture coordinates, normals (OBJ index order).
    let mut counts = [0usize; 3];
    const KINDS: [ObjAttribute; 3] = [
        ObjAttribute::Position,
        ObjAttribute::TexCoord,
        ObjAttribute::Normal,
    ];
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let mut words = line.split_whitespace();
        let bad = |attribute, element, error| ObjError::BadCoordinate {
            path: path.to_path_buf(),
            line: Some(line_no),
            attribute,
            element,
            error,
        };
        match words.next() {
            Some("v") => {
                counts[0] += 1;
                if let Some([x, y, z]) = parse_floats::<3>(&mut words) {
                    let (first, second) = (words.next(), words.next());
                    let w = match (first.map(str::parse::<f32>), second) {
                        (Some(Ok(w)), None) if w != 0.0 => w,
                        _ => 1.0,
                    };
                    // As tobj: a lone fourth number divides, three more are a colour.
                    Vec3::from_f32(x / w, y / w, z / w)
                        .map_err(|e| bad(ObjAttribute::Position, counts[0], e))?;
                }
            }
            Some("vt") => {
                counts[1] += 1;
                if let Some([u, v]) = parse_floats::<2>(&mut words) {
                    uv_from_obj(u, v).map_err(|e| bad(ObjAttribute::TexCoord, counts[1], e))?;
                }
            }
            Some("vn") => {
                counts[2] += 1;
                if let Some([x, y, z]) = parse_floats::<3>(&mut words) {
                    Vec3::from_f32(x, y, z).map_err(|e| bad(ObjAttribute::Normal, counts[2], e))?;
                }
            }
            Some("f") => {
                let mut corners = 0;
                for corner in words {
                    corners += 1;
                    for (k, part) in corner.split('/').enumerate().take(3) {
                        let Ok(index) = part.parse::<isize>() else {
                            continue; // empty (`v//vn`) or not a number: tobj decides
                        };
                        let count = counts[k];
                        let valid = if index > 0 {
                            index.unsigned_abs() <= count
                        } else {
                            index != 0 && index.unsigned_abs() <= count
                        };
                        if !valid {
                            return Err(ObjError::IndexOutOfRange {
                                path: path.to_path_buf(),
                                line: line_no,
                                attribute: KINDS[k],
                                index: index as i64,
                                count,
                            });
                        }
                    }
                }
                if corners == 0 {
                    return Err(ObjError::Parse {
                        path: path.to_path_buf(),
                        line: Some(line_no),
                        message: "face with no vertices".to_owned(),
                    });
                }
            }
            Some("l") => {
                out.push('\n');
                continue;
            }
            _ => {}
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// The next `N` words as `f32`, `None` when one is missing or not a number.
fn parse_floats<'a, const N: usize>(words: &mut impl Iterator<Item = &'a str>) -> Option<[f32; N]> {
    let mut out = [0.0f32; N];
    for v in out.iter_mut() {
        *v = words.next()?.parse().ok()?;
    }
    Some(out)
}
