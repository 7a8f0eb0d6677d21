//! Reading a scene file and everything it names into owned data: the parsed tables, the
//! meshes (generated or from OBJ), the textures and cube maps (from PNG or the built-in sky).

use crate::error::{relative_to, CliError, Exit, Source};
use crate::schema::{
    MaterialTable, MeshTable, ObjectTable, ReflectionName, SceneFile, TexelFormatName, TextureTable,
};
use embedded_graphics_core::pixelcolor::Rgb888;
use fixel::host::assets::{Image, MeshData, TexelEncoding, Texels, TextureData};
use fixel::host::primitives::PrimitiveMesh;
use fixel::mesh::generate::{normal_color, Cube, Plane, Quad, Shape, ShapeError, Sphere, Torus};

use fixel::mesh::{Mesh, MeshError};
use std::path::Path;

/// A scene file read and checked, with its assets loaded.
pub struct Loaded {
    /// The file's text (for positions in messages).
    pub source: Source,
    /// The tables.
    pub file: SceneFile,
    /// Per object (same order as `file.objects`): its assets.
    pub objects: Vec<ObjectAssets>,
}

/// What one object owns.
pub struct ObjectAssets {
    /// The name used in messages (`name`, else `objects[i]`).
    pub label: String,
    /// The mesh.
    pub mesh: OwnedMesh,
    /// The diffuse texture.
    pub texture: Option<TextureData>,
    /// The reflection cube map faces.
    pub cube: Option<CubeFaces>,
}

/// Six Rgb565 faces of one size.
pub enum CubeFaces {
    /// The benchmark sky of S3 ([`fixel::scenes::sky::fill_sky`]).
    Sky(Box<fixel::scenes::sky::SkyFaces>),
    /// Faces from PNG files: side and texels of each face.
    Files(u32, [Vec<u16>; 6]),
}

/// A mesh from a generator or an OBJ file, with optional generated vertex colours.
pub enum OwnedMesh {
    /// Built-in shape.
    Primitive(PrimitiveMesh),
    /// OBJ file, and its colours when the material asks for vertex colours.
    Obj(MeshData, Option<Vec<Rgb888>>),
}

impl OwnedMesh {
    /// The renderable mesh.
    pub fn mesh(&self) -> Result<Mesh<'_>, MeshError> {
        match self {
            OwnedMesh::Primitive(p) => p.mesh(),
            OwnedMesh::Obj(m, None) => m.mesh(),
            OwnedMesh::Obj(m, Some(c)) => m.mesh()?.with_colors(c),
        }
    }

    /// Bytes the arrays would take in flash (12 per position and normal, 8 per uv, 4 per
    /// colour, 6 or 12 per triangle).
    pub fn flash_bytes(&self) -> usize {
        match self {
            OwnedMesh::Obj(m, c) => m.flash_bytes() + c.as_ref().map_or(0, |c| 4 * c.len()),
            OwnedMesh::Primitive(p) => {
                let n = p.positions().len();
                let per_triangle = if n <= 1 << 16 { 6 } else { 12 };
                24 * n
                    + p.uvs().map_or(0, |_| 8 * n)
                    + p.colors().map_or(0, |_| 4 * n)
                    + per_triangle * p.indices().len()
            }
        }
    }
}

/// The name a scene read from standard input (`-`) goes by in messages.
pub const STDIN_NAME: &str = "<stdin>";

/// Reads and parses `path` (`-`: standard input, its relative asset paths then resolve
/// against the current directory), then loads what it names.
pub fn load(path: &Path) -> Result<Loaded, CliError> {
    let from_stdin = path == Path::new("-");
    let shown = if from_stdin {
        Path::new(STDIN_NAME)
    } else {
        path
    };
    let bytes = if from_stdin {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin(), &mut b).map(|_| b)
    } else {
        std::fs::read(path)
    }
    .map_err(|e| {
        CliError::new(
            Exit::Scene,
            format!("{}: cannot read the scene file: {e}", shown.display()),
        )
    })?;
    let text = utf8(shown, bytes)?;
    let source = Source {
        path: shown.to_path_buf(),
        text,
    };
    let file = parse(&source)?;
    let mut objects = Vec::with_capacity(file.objects.get_ref().len());
    for (i, o) in file.objects.get_ref().iter().enumerate() {
        objects.push(load_object(&source, i, o.get_ref())?);
    }
    Ok(Loaded {
        source,
        file,
        objects,
    })
}

/// The scene text, or a message naming the line, column and byte offset of the first byte
/// that is not UTF-8.
fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String, CliError> {
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let before = &bytes[..offset];
        let line = before.iter().filter(|b| **b == b'\n').count() + 1;
        let start = before
            .iter()
            .rposition(|b| *b == b'\n')
            .map_or(0, |i| i + 1);
        // Everything before `offset` is valid UTF-8: count its characters for the column.
        let column = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
        CliError::new(
            Exit::Scene,
            format!(
                "{}:{line}:{column}: the scene file is not UTF-8 text: byte {:#04x} at byte \
                 offset {offset} (line {line}, column {column}) does not start a UTF-8 \
                 character; save the file as UTF-8",
                path.display(),
                bytes[offset],
            ),
        )
    })
}

/// Parses the TOML into the tables, with the key path and position of any error.
pub fn parse(source: &Source) -> Result<SceneFile, CliError> {
    let fail = |span: Option<std::ops::Range<usize>>, key: String, message: &str| {
        let mut message = message.trim_end().to_string();
        if key.ends_with(".mesh") && message.starts_with("wanted exactly 1 element") {
            message = "an object has exactly one mesh: mesh.obj, mesh.cube, mesh.sphere, \
                       mesh.torus, mesh.plane or mesh.quad"
                .to_string();
        }
        let (key, message) = (
            if key == "." {
                "the file".to_string()
            } else {
                key
            },
            message.as_str(),
        );
        let text = match span {
            Some(span) => source.error_at(&span, &key, message),
            None if key.is_empty() || key == "." => {
                format!("{}: {message}", source.path.display())
            }
            None => format!("{}: {key}: {message}", source.path.display()),
        };
        CliError::new(Exit::Scene, text)
    };
    let de = toml::Deserializer::parse(&source.text)
        .map_err(|e| fail(e.span(), "TOML syntax".to_string(), e.message()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        // `toml::Spanned` reads its value through a private field; it is no key of the file.
        let key = e
            .path()
            .to_string()
            .replace(".$__serde_spanned_private_value", "");
        let inner = e.into_inner();
        fail(inner.span(), key, inner.message())
    })
}

/// An asset error with its causes, each after a `": "` (`floor.png: cannot read: No such file
/// or directory (os error 2)`).
fn asset(e: &dyn std::error::Error) -> CliError {
    let mut message = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        message = format!("{message}: {c}");
        cause = c.source();
    }
    CliError::new(Exit::Asset, message)
}

/// Names where in the scene file an asset was named: `(scene.toml:12:7, objects[0].mesh)`.
fn named_at(source: &Source, span: &std::ops::Range<usize>, key: &str) -> String {
    format!("(named by {key} at {})", source.at(span))
}

fn load_object(source: &Source, i: usize, o: &ObjectTable) -> Result<ObjectAssets, CliError> {
    let label = o
        .name
        .as_ref()
        .map_or_else(|| format!("objects[{i}]"), |n| format!("object {n:?}"));
    let mesh_key = format!("objects[{i}].mesh");
    let mesh_span = o.mesh.span();
    let m = &o.material;
    let settings_error = |what: &str, message: String| {
        CliError::new(
            Exit::Settings,
            source.error_at(&mesh_span, what, &format!("{label}: {message}")),
        )
    };
    let mesh = match shape_of(o.mesh.get_ref()) {
        Err(file) => {
            let path = relative_to(&source.path, file);
            let data = MeshData::load_obj(&path).map_err(|e| {
                let mut err = asset(&e);
                err.message = format!(
                    "{}\n  {}",
                    err.message,
                    named_at(source, &mesh_span, &mesh_key)
                );
                err
            })?;
            let colors = if m.vertex_colors {
                let Some(normals) = data.normals() else {
                    return Err(settings_error(
                        &format!("objects[{i}].material.vertex_colors"),
                        format!(
                            "vertex colours are made from normals, and {} has none (no `vn`)",
                            path.display()
                        ),
                    ));
                };
                Some(normals.iter().map(|n| normal_color(*n)).collect())
            } else {
                None
            };
            OwnedMesh::Obj(data, colors)
        }
        Ok(shape) => {
            let built = PrimitiveMesh::generate(shape).map_err(|e: ShapeError| {
                CliError::new(
                    Exit::Scene,
                    source.error_at(&mesh_span, &mesh_key, &e.to_string()),
                )
            })?;
            OwnedMesh::Primitive(if m.vertex_colors {
                built.with_normal_colors()
            } else {
                built
            })
        }
    };
    let texture = match &m.texture {
        Some(t) => Some(load_texture(source, i, t)?),
        None => None,
    };
    let cube = load_cube(source, i, m)?;
    Ok(ObjectAssets {
        label,
        mesh,
        texture,
        cube,
    })
}

/// The built-in shape a mesh table describes, or the OBJ file it names.
pub(crate) fn shape_of(table: &MeshTable) -> Result<Shape, &std::path::PathBuf> {
    Ok(match table {
        MeshTable::Cube(c) => Shape::Cube(Cube {
            size: c.size.0,
            center: c.center.0,
        }),
        MeshTable::Sphere(s) => Shape::Sphere(Sphere {
            radius: s.radius.0,
            stacks: s.stacks,
            slices: s.slices,
            center: s.center.0,
            seam: s.seam,
        }),
        MeshTable::Torus(t) => Shape::Torus(Torus {
            major: t.major.0,
            minor: t.minor.0,
            ring_segments: t.ring,
            tube_segments: t.tube,
            center: t.center.0,
            seam: t.seam,
        }),
        MeshTable::Plane(p) => Shape::Plane(Plane {
            size: p.size.0,
            subdivisions: p.subdivisions.0,
            uv_repeat: p.uv_repeat.0,
            center: p.center.0,
        }),
        MeshTable::Quad(q) => Shape::Quad(Quad {
            size: q.size.0,
            facing: q.facing.0,
            center: q.center.0,
        }),
        MeshTable::Obj(file) => return Err(file),
    })
}

fn texel_format(name: TexelFormatName) -> TexelEncoding {
    match name {
        TexelFormatName::Rgb565 => TexelEncoding::Rgb565,
        TexelFormatName::Rgb888 => TexelEncoding::Rgb888,
        TexelFormatName::Gray8 => TexelEncoding::Gray8,
        TexelFormatName::Rgba8888 => TexelEncoding::Rgba8888,
        TexelFormatName::Argb4444 => TexelEncoding::Argb4444,
        TexelFormatName::Palette8 => TexelEncoding::Palette8,
    }
}

fn load_texture(source: &Source, i: usize, t: &TextureTable) -> Result<TextureData, CliError> {
    let path = relative_to(&source.path, t.file.get_ref());
    let key = format!("objects[{i}].material.texture.file");
    let with_origin = |e: &dyn std::error::Error| {
        let mut err = asset(e);
        err.message = format!(
            "{}\n  {}",
            err.message,
            named_at(source, &t.file.span(), &key)
        );
        err
    };
    let image = Image::load_png(&path).map_err(|e| with_origin(&e))?;
    let format = match t.format {
        Some(f) => texel_format(f),
        None if image.pixels().iter().any(|p| p[3] != 255) => TexelEncoding::Rgba8888,
        None => TexelEncoding::Rgb565,
    };
    image.to_texture(format).map_err(|e| with_origin(&e))
}

fn load_cube(source: &Source, i: usize, m: &MaterialTable) -> Result<Option<CubeFaces>, CliError> {
    let key = format!("objects[{i}].material.cube_faces");
    match (m.reflection, &m.cube_faces) {
        (ReflectionName::Cube, None) => Err(CliError::new(
            Exit::Scene,
            format!(
                "{}: objects[{i}].material: reflection = \"cube\" needs cube_faces = [six PNG files: +x, -x, +y, -y, +z, -z]",
                source.path.display()
            ),
        )),
        (ReflectionName::Cube, Some(files)) => {
            let list = files.get_ref();
            if list.len() != 6 {
                return Err(CliError::new(
                    Exit::Scene,
                    source.error_at(
                        &files.span(),
                        &key,
                        &format!(
                            "{} given, a cube map has 6 faces (+x, -x, +y, -y, +z, -z)",
                            if list.len() == 1 { "1 file".to_string() } else { format!("{} files", list.len()) }
                        ),
                    ),
                ));
            }
            let mut side = None;
            let mut faces: [Vec<u16>; 6] = Default::default();
            for (k, file) in list.iter().enumerate() {
                let path = relative_to(&source.path, file.get_ref());
                let image = Image::load_png(&path).map_err(|e| {
                    let mut err = asset(&e);
                    err.message = format!("{}\n  {}", err.message, named_at(source, &file.span(), &key));
                    err
                })?;
                let (w, h) = (image.width(), image.height());
                if w != h || side.is_some_and(|s| s != w) {
                    return Err(CliError::new(
                        Exit::Asset,
                        format!(
                            "{}: cube face is {w}x{h}; faces must be square and all of one size{}\n  {}",
                            path.display(),
                            side.map_or(String::new(), |s| format!(" ({s}x{s} like the first)")),
                            named_at(source, &file.span(), &key)
                        ),
                    ));
                }
                side = Some(w);
                let tex = image.to_texture(TexelEncoding::Rgb565).map_err(|e| asset(&e))?;
                if let Texels::Rgb565(t) = tex.texels() {
                    faces[k] = t.clone();
                }
            }
            Ok(Some(CubeFaces::Files(side.unwrap_or(1), faces)))
        }
        (ReflectionName::Sky, _) => {
            let mut faces: Box<fixel::scenes::sky::SkyFaces> =
                Box::new([[0; (fixel::scenes::sky::SKY_SIZE * fixel::scenes::sky::SKY_SIZE) as usize]; 6]);
            fixel::scenes::sky::fill_sky(&mut faces, fixel::scenes::sky::SKY_SIZE).map_err(|e| {
                CliError::new(Exit::Render, format!("the built-in sky failed: {e}"))
            })?;
            Ok(Some(CubeFaces::Sky(faces)))
        }
        (_, Some(files)) => Err(CliError::new(
            Exit::Scene,
            source.error_at(&files.span(), &key, "cube_faces is only read with reflection = \"cube\""),
        )),
        _ => Ok(None),
    }
}
