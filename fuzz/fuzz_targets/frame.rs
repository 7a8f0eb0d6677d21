//! A whole frame from arbitrary bytes: mesh (raw or `f32` positions, optional colours, any
//! indices), a matrix (raw `f32` entries or camera parameters), screen, tile size, depth format
//! and up to three draws with arbitrary render states and shaders.
//!
//! Invariants: no panic; invalid input is a typed error (index out of range, position out of
//! range, matrix not representable); the flush contract (`StrictTarget`: every pixel exactly
//! once, inside the screen, bulk writes); the frame identical for any tile shape and for the
//! per-frame vertex cache (`ShadedMesh`) and on-the-fly shading; consistent statistics.
#![no_main]

use arbitrary::Arbitrary;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::Rgb888;
use fixel::host::StrictTarget;
use fixel::math::{Mat4, MatrixError};
use fixel::math::{Mat4F, Vec3};
use fixel::mesh::MeshError;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{
    CullMode, Depth16, DepthState, DepthTest, PostVertex, RenderState, Renderer, ShadedMesh,
    SubPixelBits, Viewport,
};
use fixel::pipeline::{Depth32, DepthFormat, Stats};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
enum Matrix {
    Raw([[f32; 4]; 4]),
    Camera {
        fovy: f32,
        aspect: f32,
        near: f32,
        far: f32,
        eye: [f32; 3],
        target: [f32; 3],
        angle: f32,
    },
}

#[derive(Debug, Arbitrary)]
struct Draw {
    cull: u8,
    test: u8,
    write: bool,
    gouraud: bool,
    color: [u8; 3],
}

#[derive(Debug, Arbitrary)]
struct Input {
    w: u8,
    h: u8,
    s: u8,
    tw: u8,
    th: u8,
    depth32: bool,
    clamp: bool,
    float_positions: bool,
    positions: Vec<[i32; 3]>,
    floats: Vec<[f32; 3]>,
    colors: Option<Vec<[u8; 3]>>,
    indices: Vec<[u16; 3]>,
    matrix: Matrix,
    draws: Vec<Draw>,
}

fn matrix(m: &Matrix) -> Result<Mat4, MatrixError> {
    match m {
        Matrix::Raw(r) => Mat4F(*r).to_fixed(),
        Matrix::Camera {
            fovy,
            aspect,
            near,
            far,
            eye,
            target,
            angle,
        } => {
            let p = Mat4F::perspective(*fovy, *aspect, *near, *far)?;
            let v = Mat4F::look_at(*eye, *target, [0.0, 1.0, 0.0])?;
            let r = Mat4F::rotation_y(*angle)?;
            p.mul(&v).mul(&r).to_fixed()
        }
    }
}

fn state(d: &Draw) -> RenderState {
    let cull = [CullMode::None, CullMode::Back, CullMode::Front][d.cull as usize % 3];
    let test = [DepthTest::Less, DepthTest::LessEqual, DepthTest::Always][d.test as usize % 3];
    RenderState::DEFAULT
        .with_cull(cull)
        .with_depth(DepthState::new(test, d.write))
}

fn render<D: DepthFormat>(
    vp: Viewport,
    tile: (u32, u32),
    mesh: &Mesh,
    mvp: Mat4,
    draws: &[Draw],
    cached: bool,
) -> (Vec<Rgb888>, Stats) {
    let n = (tile.0 * tile.1) as usize;
    let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![D::CLEAR; n]);
    let mut r =
        Renderer::<Rgb888, D>::new(vp, Size::new(tile.0, tile.1), &mut color, &mut depth).unwrap();
    let mut target = StrictTarget::<Rgb888>::new(vp.width(), vp.height());
    let (flat, gouraud) = (TransformVs { mvp }, GouraudVs { mvp });
    let mut c0 = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let mut c3 = vec![PostVertex::<3>::EMPTY; mesh.vertex_count()];
    let s0 = ShadedMesh::shade(&vp, mesh, &flat, &mut c0).unwrap();
    let s3 = ShadedMesh::shade(&vp, mesh, &gouraud, &mut c3).unwrap();
    r.render(&mut target, |t| {
        for d in draws {
            let st = state(d);
            match (d.gouraud, cached) {
                (true, false) => t.draw(mesh, &gouraud, &GouraudFs, &st),
                (true, true) => t.draw_source(&s3, &GouraudFs, &st),
                (false, false) => t.draw(
                    mesh,
                    &flat,
                    &ConstantColor(Rgb888::new(d.color[0], d.color[1], d.color[2])),
                    &st,
                ),
                (false, true) => t.draw_source(
                    &s0,
                    &ConstantColor(Rgb888::new(d.color[0], d.color[1], d.color[2])),
                    &st,
                ),
            }
        }
    })
    .expect("flush contract");
    assert!(target.complete(), "a pixel was never flushed");
    (target.frame.pixels().to_vec(), *r.stats())
}

fn check<D: DepthFormat>(vp: Viewport, tile: (u32, u32), mesh: &Mesh, mvp: Mat4, draws: &[Draw]) {
    let full = (vp.width(), vp.height());
    let (a, sa) = render::<D>(vp, full, mesh, mvp, draws, false);
    let (b, sb) = render::<D>(vp, tile, mesh, mvp, draws, false);
    let (c, _) = render::<D>(vp, tile, mesh, mvp, draws, true);
    assert_eq!(a, b, "tile {tile:?} differs from one full-screen tile");
    assert_eq!(a, c, "the vertex cache changes the frame");
    let tiles = vp.width().div_ceil(tile.0) * vp.height().div_ceil(tile.1);
    let count = (draws.len() * mesh.triangle_count()) as u32;
    assert_eq!(sa.triangles_in, count);
    assert_eq!(sb.triangles_in, count * tiles);
    assert_eq!(sb.tiles_flushed, tiles);
    for s in [sa, sb] {
        assert!(s.fragments_passed <= s.fragments_tested);
    }
    assert_eq!(
        sa.fragments_tested, sb.fragments_tested,
        "fragments depend on the tile shape"
    );
    assert_eq!(sa.fragments_passed, sb.fragments_passed);
}

fuzz_target!(|inp: Input| {
    let sub = SubPixelBits::new(inp.s % 9).unwrap();
    let vp = Viewport::new(inp.w as u32 % 40 + 1, inp.h as u32 % 40 + 1, sub).unwrap();
    let tile = (
        inp.tw as u32 % vp.width() + 1,
        inp.th as u32 % vp.height() + 1,
    );
    let lim = 1i32 << 30;
    let positions: Vec<Vec3> = if inp.float_positions {
        let mut out = Vec::new();
        for f in inp.floats.iter().take(24) {
            match Vec3::from_f32(f[0], f[1], f[2]) {
                Ok(v) => out.push(v),
                Err(_) => {
                    assert!(
                        f.iter().any(|c| !c.is_finite() || c.abs() > 16384.0),
                        "{f:?} rejected"
                    );
                    return;
                }
            }
        }
        out
    } else {
        inp.positions
            .iter()
            .take(24)
            .map(|p| {
                let p = if inp.clamp {
                    p.map(|c| c.clamp(-lim, lim))
                } else {
                    *p
                };
                Vec3::from_bits(p[0], p[1], p[2])
            })
            .collect()
    };
    let indices: Vec<[u32; 3]> = inp
        .indices
        .iter()
        .take(48)
        .map(|t| t.map(|i| i as u32))
        .collect();
    let mesh = match Mesh::new(&positions, Indices::U32(&indices)) {
        Ok(m) => m,
        Err(MeshError::IndexOutOfRange { index, .. }) => {
            assert!(index as usize >= positions.len());
            return;
        }
        Err(MeshError::PositionOutOfRange { vertex }) => {
            assert!(!positions[vertex].within_position_limit());
            return;
        }
        Err(e) => panic!("unexpected {e:?}"),
    };
    let colors: Vec<Rgb888> = inp
        .colors
        .iter()
        .flatten()
        .map(|c| Rgb888::new(c[0], c[1], c[2]))
        .collect();
    let mesh = match mesh.with_colors(&colors) {
        Ok(m) => m,
        Err(MeshError::AttributeLength) => mesh,
        Err(e) => panic!("unexpected {e:?}"),
    };
    let Ok(mvp) = matrix(&inp.matrix) else { return };
    let draws: Vec<Draw> = inp.draws.into_iter().take(3).collect();
    if inp.depth32 {
        check::<Depth32>(vp, tile, &mesh, mvp, &draws);
    } else {
        check::<Depth16>(vp, tile, &mesh, mvp, &draws);
    }
});
