//! The benchmark scenes of `docs/scenes.md`, as constant data and helpers.
//!
//! The meshes are generated at compile time by the `const fn` generators of
//! [`crate::mesh::generate`] (IEEE `f64` arithmetic in const evaluation, then rounded once to
//! Q16.16), so firmware keeps them in flash as `static`s and every build, on every target, has
//! the same bits; `fixel::host::primitives` makes the same bits into owned buffers.
//!
//! - **S1 `sphere`**: UV sphere, radius 1, 32 stacks x 32 slices, shared poles: 994 vertices,
//!   1984 counter-clockwise triangles. Eye `(0, 0, 2.2)` looking at the origin, up `+y`,
//!   vertical fov 60 degrees, near 0.1, far 100; frame `k` rotates the model about `+y` by
//!   `k·2π/200`. `flat` = constant colour (255, 128, 0); `gouraud` = per-vertex colour
//!   `normal·0.5 + 0.5` (the model-space normal, so the colours turn with the sphere), each
//!   channel `round(255·c)`.
//! - **S2 `sphere-240`**: S1 at 240x240, Rgb565, 16-bit depth, 240x16 bands ([`render_s2_frame`]).
//! - **S3 `effects`**: floor, torus, mirror ball, glass pane, one shadow-casting light ([`s3`]).
//! - **S4 `effects-240`**: S3 at 240x240 in 240x16 bands, its camera orbiting, in seven
//!   effect variants ([`s4`]).

use crate::math::{Mat4, Mat4F, MatrixError, Vec3};
use crate::mesh::generate::{normal_color, MeshArrays, Shape, Sphere};
use crate::mesh::{Indices, Mesh};
use crate::pipeline::{Depth16, Renderer};
use crate::pipeline::{FragmentShader, VertexShader};
use crate::pipeline::{PostVertex, RenderState, ShadedMesh};
use crate::pipeline::{SubPixelBits, Viewport};
use crate::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_graphics_core::pixelcolor::Rgb888;

pub mod s3;
pub mod s4;
pub mod sky;

/// S1 vertex count.
pub const SPHERE_VERTICES: usize = 2 + 31 * 32;
/// S1 triangle count.
pub const SPHERE_TRIANGLES: usize = 32 * 2 + 30 * 32 * 2;
/// The S1 sphere, generated at compile time ([`crate::mesh::generate`]).
const S1_SPHERE: MeshArrays<SPHERE_VERTICES, SPHERE_TRIANGLES> =
    match MeshArrays::generate(&Shape::Sphere(Sphere::DEFAULT)) {
        Ok(m) => m,
        Err(_) => panic!("the S1 sphere is a valid sphere of these counts"),
    };
/// S1 positions (in flash on a microcontroller); on the unit sphere they are also the normals.
pub static SPHERE_POSITIONS: [Vec3; SPHERE_VERTICES] = S1_SPHERE.positions;
/// S1 triangles.
pub static SPHERE_INDICES: [[u16; 3]; SPHERE_TRIANGLES] = S1_SPHERE.indices;
/// S1 Gouraud colours ([`normal_color`] of each normal).
pub static SPHERE_COLORS: [Rgb888; SPHERE_VERTICES] = {
    let mut out = [Rgb888::new(0, 0, 0); SPHERE_VERTICES];
    let mut i = 0;
    while i < SPHERE_VERTICES {
        out[i] = normal_color(S1_SPHERE.normals[i]);
        i += 1;
    }
    out
};

/// The S1 sphere with its Gouraud colours (positions, indices, colours all `'static`).
///
/// The static data always validates (tested); the `Result` is the mesh constructor's.
#[inline(never)]
pub fn sphere_mesh() -> Result<Mesh<'static>, crate::mesh::MeshError> {
    Mesh::new(&SPHERE_POSITIONS, Indices::U16(&SPHERE_INDICES))?.with_colors(&SPHERE_COLORS)
}

/// [`sphere_mesh`], validated when the crate is compiled.
static S1_MESH: Mesh<'static> = match Mesh::new(&SPHERE_POSITIONS, Indices::U16(&SPHERE_INDICES)) {
    Ok(m) => match m.with_colors(&SPHERE_COLORS) {
        Ok(m) => m,
        Err(_) => panic!("one S1 colour per vertex"),
    },
    Err(_) => panic!("the S1 indices name S1 vertices"),
};

/// S1 flat colour.
pub const S1_FLAT_COLOR: Rgb888 = Rgb888::new(255, 128, 0);
/// Frames in the S1 animation.
pub const S1_FRAMES: u32 = 200;

/// The S1 camera, projection and frame-`frame` model rotation for a `width x height` target.
///
/// Out of line, so that its `f32` temporaries never add to the stack frame of a caller that
/// goes on to render (on the Cortex-M0 that frame is live during the whole frame).
#[inline(never)]
pub fn s1_mvp(frame: u32, width: u32, height: u32) -> Result<Mat4, MatrixError> {
    let mut m = Mat4F::IDENTITY;
    s1_camera(frame, width, height, &mut m)?;
    m.to_fixed()
}

/// [`s1_mvp`] before conversion to fixed point (for reference renderers).
pub fn s1_mvp_f32(frame: u32, width: u32, height: u32) -> Result<Mat4F, MatrixError> {
    let mut m = Mat4F::IDENTITY;
    s1_camera(frame, width, height, &mut m)?;
    Ok(m)
}

/// `out = (proj · view) · model`, the same operations in the same order as
/// `proj.mul(&view).mul(&model)`. Each factor is built by its own out-of-line call into one of
/// two matrices and multiplied in place row by row: on the soft-float Cortex-M0 this needs a
/// fraction of the stack that the constructors' inlined `Result`s and products need.
#[inline(never)]
fn s1_camera(frame: u32, width: u32, height: u32, out: &mut Mat4F) -> Result<(), MatrixError> {
    let mut t = Mat4F::IDENTITY;
    s1_projection(width, height, out)?;
    s1_view(&mut t)?;
    mul_in_place(out, &t);
    let angle = (frame % S1_FRAMES) as f32 * (2.0 * core::f32::consts::PI / S1_FRAMES as f32);
    s1_model(angle, &mut t)?;
    mul_in_place(out, &t);
    Ok(())
}

/// `a = a · b`, bit for bit what [`Mat4F::mul`] computes (each row of the product depends only
/// on the same row of `a`).
#[inline(never)]
fn mul_in_place(a: &mut Mat4F, b: &Mat4F) {
    for row in a.0.iter_mut() {
        let mut out = [0.0f32; 4];
        for (j, cell) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, r) in row.iter().enumerate() {
                acc += r * b.0[k][j];
            }
            *cell = acc;
        }
        *row = out;
    }
}

#[inline(never)]
fn s1_view(out: &mut Mat4F) -> Result<(), MatrixError> {
    *out = Mat4F::look_at([0.0, 0.0, 2.2], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0])?;
    Ok(())
}

#[inline(never)]
fn s1_projection(width: u32, height: u32, out: &mut Mat4F) -> Result<(), MatrixError> {
    let aspect = width as f32 / height as f32;
    *out = Mat4F::perspective(core::f32::consts::PI / 3.0, aspect, 0.1, 100.0)?;
    Ok(())
}

#[inline(never)]
fn s1_model(angle: f32, out: &mut Mat4F) -> Result<(), MatrixError> {
    *out = Mat4F::rotation_y(angle)?;
    Ok(())
}

/// S1/S2 shading variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SphereShading {
    /// One constant colour.
    Flat,
    /// Interpolated per-vertex colours, linear in screen space.
    Gouraud,
    /// The same colours perspective-corrected at every pixel (the exact setting:
    /// [`GouraudPerspectiveVs`](crate::shade::GouraudPerspectiveVs) and
    /// `PerspectiveFs<_, Exact, 5>`).
    GouraudExact,
    /// Perspective-corrected every 16 pixels of a span, linear between (`Subdivided<4>`).
    GouraudEvery16,
    /// Corrected exactly where a triangle's screen-linear error may exceed half a colour
    /// step ([`S2_ADAPTIVE_TOLERANCE`]), linear elsewhere
    /// ([`PerspectiveFs::adaptive`](crate::shade::perspective::PerspectiveFs::adaptive)).
    GouraudAdaptive,
}

/// The tolerance of [`SphereShading::GouraudAdaptive`]: half a step of an 8-bit colour lane.
pub const S2_ADAPTIVE_TOLERANCE: crate::math::Scalar = crate::math::Scalar::from_bits(1 << 15);

/// S2 width.
pub const S2_WIDTH: u32 = 240;
/// S2 height.
pub const S2_HEIGHT: u32 = 240;
/// S2 band height (bands are the full width).
pub const S2_BAND_HEIGHT: u32 = 16;
/// The S2 frames measured on Cortex-M.
pub const S2_FRAMES: [u32; 4] = [0, 50, 100, 150];

/// Renders S2 frame `frame` into 240x16 bands in `color`/`depth` (at least 240·16 entries
/// each), flushing each band to `target` with one `fill_contiguous`. Vertices are shaded per
/// triangle and band (no per-vertex RAM), so this runs in the 16 KB of a Cortex-M0; see
/// [`render_s2_flat`] and [`render_s2_gouraud`] for the variants with a vertex cache.
pub fn render_s2_frame<T>(
    frame: u32,
    shading: SphereShading,
    color: &mut [Rgb565],
    depth: &mut [u16],
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
{
    match shading {
        SphereShading::Flat => render_s2_flat(frame, color, depth, None, target, stats),
        SphereShading::Gouraud => render_s2_gouraud(frame, color, depth, None, target, stats),
        SphereShading::GouraudExact => render_s2_gouraud_perspective::<
            _,
            crate::shade::perspective::Exact,
        >(frame, color, depth, None, target, stats),
        SphereShading::GouraudEvery16 => render_s2_gouraud_perspective::<
            _,
            crate::shade::perspective::Subdivided<4>,
        >(frame, color, depth, None, target, stats),
        SphereShading::GouraudAdaptive => {
            render_s2_gouraud_adaptive(frame, color, depth, None, target, stats)
        }
    }
}

// The vertex caches quoted below: 994 entries of 32 (4 varyings), 16 (none) and 28 bytes (3).
const _: () = {
    use core::mem::size_of;
    assert!(SPHERE_VERTICES == 994);
    assert!(size_of::<PostVertex<4>>() == 32);
    assert!(size_of::<PostVertex<0>>() == 16 && size_of::<PostVertex<3>>() == 28);
};

/// S2 Gouraud with perspective-correct colour in mode `M` (5 bits of headroom): with `cache`
/// (994 entries of 32 bytes), vertices are shaded once per frame, without it once per
/// triangle and band. The output is the same bits either way.
pub fn render_s2_gouraud_perspective<T, M>(
    frame: u32,
    color: &mut [Rgb565],
    depth: &mut [u16],
    cache: Option<&mut [PostVertex<4>]>,
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
    M: crate::shade::perspective::PerspectiveMode,
{
    let mvp = s1_mvp(frame, S2_WIDTH, S2_HEIGHT).map_err(S2Error::Matrix)?;
    let fs =
        crate::shade::perspective::PerspectiveFs::<_, M, 5>::new(crate::shade::GouraudRgb565Fs);
    render_s2(
        &crate::shade::GouraudPerspectiveVs { mvp },
        &fs,
        color,
        depth,
        cache,
        target,
        stats,
    )
}

/// S2 Gouraud corrected exactly where the screen-linear error may exceed
/// [`S2_ADAPTIVE_TOLERANCE`] ([`SphereShading::GouraudAdaptive`]); `cache` as in
/// [`render_s2_gouraud_perspective`].
pub fn render_s2_gouraud_adaptive<T>(
    frame: u32,
    color: &mut [Rgb565],
    depth: &mut [u16],
    cache: Option<&mut [PostVertex<4>]>,
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
{
    let mvp = s1_mvp(frame, S2_WIDTH, S2_HEIGHT).map_err(S2Error::Matrix)?;
    let fs = crate::shade::perspective::PerspectiveFs::<_, crate::shade::perspective::Exact, 5>::adaptive(
        crate::shade::GouraudRgb565Fs,
        S2_ADAPTIVE_TOLERANCE,
    );
    render_s2(
        &crate::shade::GouraudPerspectiveVs { mvp },
        &fs,
        color,
        depth,
        cache,
        target,
        stats,
    )
}

/// S2 flat: with `cache` (994 entries of 16 bytes), vertices are shaded once per frame,
/// without it once per triangle and band. The output is the same bits either way.
pub fn render_s2_flat<T>(
    frame: u32,
    color: &mut [Rgb565],
    depth: &mut [u16],
    cache: Option<&mut [PostVertex<0>]>,
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
{
    let mvp = s1_mvp(frame, S2_WIDTH, S2_HEIGHT).map_err(S2Error::Matrix)?;
    let fs = ConstantColor(Rgb565::from(S1_FLAT_COLOR));
    render_s2(
        &TransformVs { mvp },
        &fs,
        color,
        depth,
        cache,
        target,
        stats,
    )
}

/// S2 Gouraud: with `cache` (994 entries of 28 bytes), vertices are shaded once per frame,
/// without it once per triangle and band. The output is the same bits either way.
pub fn render_s2_gouraud<T>(
    frame: u32,
    color: &mut [Rgb565],
    depth: &mut [u16],
    cache: Option<&mut [PostVertex<3>]>,
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
{
    let mvp = s1_mvp(frame, S2_WIDTH, S2_HEIGHT).map_err(S2Error::Matrix)?;
    render_s2(
        &GouraudVs { mvp },
        &GouraudFs,
        color,
        depth,
        cache,
        target,
        stats,
    )
}

#[inline(never)]
fn render_s2<T, VS, FS, const N: usize>(
    vs: &VS,
    fs: &FS,
    color: &mut [Rgb565],
    depth: &mut [u16],
    cache: Option<&mut [PostVertex<N>]>,
    target: &mut T,
    stats: &mut crate::pipeline::Stats,
) -> Result<(), S2Error<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
    VS: VertexShader<N>,
    FS: FragmentShader<N, Rgb565>,
{
    let vp = S2_VIEWPORT;
    let mut r =
        Renderer::<Rgb565, Depth16>::new(vp, Size::new(S2_WIDTH, S2_BAND_HEIGHT), color, depth)
            .map_err(S2Error::Buffer)?;
    let mesh = S1_MESH;
    let state = RenderState::default();
    let result = match cache {
        Some(cache) => {
            let shaded = ShadedMesh::shade(&vp, &mesh, vs, cache).map_err(S2Error::Cache)?;
            r.render(target, |tile| tile.draw_source(&shaded, fs, &state))
        }
        None => r.render(target, |tile| tile.draw(&mesh, vs, fs, &state)),
    };
    *stats = *r.stats();
    result.map_err(S2Error::Target)
}

/// The S2 screen (a constant: checked when the crate is compiled).
const S2_VIEWPORT: Viewport = match Viewport::new(S2_WIDTH, S2_HEIGHT, SubPixelBits::DEFAULT) {
    Ok(vp) => vp,
    Err(_) => panic!("240x240 is a valid viewport"),
};

/// Why an S2 frame was not rendered.
///
/// ```
/// use fixel::pipeline::ConfigError;
/// use fixel::scenes::S2Error;
/// let e = S2Error::<core::convert::Infallible>::Buffer(ConfigError::BufferTooSmall { needed: 3840, given: 100 });
/// assert_eq!(e.to_string(), "the S2 band buffers are too small: a tile buffer holds 100 entries, the tile needs 3840");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum S2Error<E> {
    /// `color` or `depth` is shorter than one 240x16 band.
    Buffer(crate::pipeline::ConfigError),
    /// The vertex cache is shorter than the sphere's [`SPHERE_VERTICES`].
    Cache(crate::pipeline::DrawError),
    /// The display failed.
    Target(E),
    /// The S1 matrices were refused: not for any frame number with the shipped constants
    /// (the frame's angle is reduced to one turn first); the matrix constructors' error.
    Matrix(MatrixError),
}

impl<E: core::fmt::Display> core::fmt::Display for S2Error<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            S2Error::Buffer(e) => write!(f, "the S2 band buffers are too small: {e}"),
            S2Error::Cache(e) => write!(f, "the S2 vertex cache is too small: {e}"),
            S2Error::Target(e) => write!(f, "the display failed: {e}"),
            S2Error::Matrix(e) => write!(f, "the S1 matrices were refused: {e}"),
        }
    }
}

impl<E: core::error::Error + 'static> core::error::Error for S2Error<E> {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            S2Error::Buffer(e) => Some(e),
            S2Error::Cache(e) => Some(e),
            S2Error::Target(e) => Some(e),
            S2Error::Matrix(e) => Some(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_counts_and_validity() {
        let m = sphere_mesh().unwrap();
        assert_eq!(m.vertex_count(), 994);
        assert_eq!(m.triangle_count(), 1984);
        assert_eq!(SPHERE_POSITIONS[0], Vec3::from_bits(0, 1 << 16, 0));
        assert_eq!(SPHERE_POSITIONS[993], Vec3::from_bits(0, -(1 << 16), 0));
        // Ring 16 is the equator; vertex 8 of it is at azimuth pi/2: (0, 0, 1).
        let p = SPHERE_POSITIONS[1 + 15 * 32 + 8];
        assert_eq!(
            (p.x.to_bits(), p.y.to_bits(), p.z.to_bits()),
            (0, 0, 1 << 16)
        );
    }

    #[test]
    fn every_triangle_faces_outwards() {
        for t in SPHERE_INDICES.iter() {
            let p = t.map(|i| SPHERE_POSITIONS[i as usize]).map(|v| {
                [
                    v.x.to_num::<f64>(),
                    v.y.to_num::<f64>(),
                    v.z.to_num::<f64>(),
                ]
            });
            let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let v = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let c = [
                p[0][0] + p[1][0] + p[2][0],
                p[0][1] + p[1][1] + p[2][1],
                p[0][2] + p[1][2] + p[2][2],
            ];
            assert!(n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0, "{t:?}");
        }
    }
}
