//! Clip-space input: a mesh's vertices run through a vertex shader by the caller and given as
//! a `ClipSpaceMesh` draw exactly the pixels the mesh draws with that shader; bad input is a
//! typed error.

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::FloatError;
use fixel::mesh::Indices;
use fixel::pipeline::{
    ClipSpaceError, ClipSpaceMesh, ClipVertex, CullMode, Depth16, RenderState, Renderer, Stats,
    SubPixelBits, VertexShader, Viewport,
};
use fixel::scenes::{s1_mvp, sphere_mesh, SPHERE_INDICES};
use fixel::shade::{GouraudFs, GouraudVs};

fn render(
    draw: impl Fn(&mut fixel::pipeline::Tile<'_, Rgb888, Depth16>),
) -> (FrameBuffer<Rgb888>, Stats) {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let n = 320 * 16;
    let (mut color, mut depth) = (vec![Rgb888::BLACK; n], vec![0u16; n]);
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(320, 16), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(320, 240);
    r.render(&mut fb, draw).unwrap();
    (fb, *r.stats())
}

#[test]
fn s1_given_in_clip_space_draws_the_pixels_of_the_mesh_path() {
    let state = RenderState::DEFAULT.with_cull(CullMode::Back);
    let mesh = sphere_mesh().unwrap();
    for k in [0, 37, 150] {
        let vs = GouraudVs {
            mvp: s1_mvp(k, 320, 240).unwrap(),
        };
        let clip: Vec<ClipVertex<3>> = (0..mesh.vertex_count() as u32)
            .map(|i| vs.shade(&mesh.vertex(i).unwrap()).unwrap())
            .collect();
        let given = ClipSpaceMesh::new(&clip, Indices::U16(&SPHERE_INDICES)).unwrap();
        let (want, want_stats) = render(|t| t.draw(&mesh, &vs, &GouraudFs, &state));
        let (got, got_stats) = render(|t| t.draw_source(&given, &GouraudFs, &state));
        assert!(got == want, "frame {k}: pixels differ");
        assert_eq!(got_stats, want_stats, "frame {k}");
        assert_eq!(
            got_stats.fragments_passed,
            if k == 0 {
                35_156
            } else {
                got_stats.fragments_passed
            }
        );
    }
}

#[test]
fn a_triangle_crossing_the_near_plane_is_clipped_like_any_other() {
    // The apex is in front of the near plane (z + w < 0): the clipper cuts it off.
    let v = [
        ClipVertex::from_f32([-0.5, -0.5, 0.0, 1.0], [255.0, 0.0, 0.0]).unwrap(),
        ClipVertex::from_f32([0.5, -0.5, 0.0, 1.0], [255.0, 0.0, 0.0]).unwrap(),
        ClipVertex::from_f32([0.0, 0.25, -1.5, 0.5], [255.0, 0.0, 0.0]).unwrap(),
    ];
    let tris = [[0u32, 1, 2]];
    let given = ClipSpaceMesh::new(&v, Indices::U32(&tris)).unwrap();
    let (fb, stats) = render(|t| t.draw_source(&given, &GouraudFs, &RenderState::default()));
    assert_eq!(stats.triangles_clipped, 15, "clipped once per band");
    // The near plane meets the two sides at t = 1/2: the visible part is the trapezoid
    // NDC y in [-1/2, -1/6], x half-widths 1/2 and 1/3, area (1 + 2/3)/2 · 1/3 = 5/18 of NDC,
    // i.e. 5/18 · 320·240/4 = 5,333.3 pixels; 5,334 pixel centres fall in it.
    assert_eq!(stats.fragments_passed, 5_334);
    assert_eq!((stats.triangles_rasterized, stats.tiles_solid), (8, 11));
    assert_eq!(
        fb.pixels().iter().filter(|c| **c != Rgb888::BLACK).count() as u32,
        stats.fragments_passed
    );
}

#[test]
fn bad_clip_space_input_is_a_typed_error() {
    let ok = ClipVertex::from_f32([0.0, 0.0, 0.0, 1.0], [0.0]).unwrap();
    let tris = [[0u16, 1, 3]];
    assert_eq!(
        ClipSpaceMesh::new(&[ok, ok, ok], Indices::U16(&tris)).unwrap_err(),
        ClipSpaceError::IndexOutOfRange {
            triangle: 0,
            index: 3,
            vertex_count: 3
        }
    );
    // Built from raw bits, a varying can be beyond the limit: refused, not interpolated.
    let mut far = ok;
    far.varyings[0] = fixel::math::Scalar::from_bits((1 << 30) + 1);
    assert_eq!(
        ClipSpaceMesh::new(&[ok, far], Indices::U16(&[])).unwrap_err(),
        ClipSpaceError::VaryingOutOfRange { vertex: 1, lane: 0 }
    );
    far.varyings[0] = fixel::math::Scalar::from_bits(1 << 30);
    assert!(ClipSpaceMesh::new(&[ok, far], Indices::U16(&[])).is_ok());
    for bad in [f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            ClipVertex::<0>::from_f32([0.0, bad, 0.0, 1.0], []),
            Err(FloatError::Infinite)
        );
    }
    // The clip range ends at 2^31, exclusive; just inside it every coordinate is exact.
    for bad in [2147483648.0, -2147483648.0, 1e300] {
        assert_eq!(
            ClipVertex::<0>::from_f64([0.0, 0.0, bad, 1.0], []),
            Err(FloatError::OutOfRange)
        );
    }
    let edge = 2147483647.0;
    assert_eq!(
        ClipVertex::<0>::from_f64([-edge, edge, 32767.5, 1.0], [])
            .unwrap()
            .position_bits(),
        [
            -2147483647 << 32,
            2147483647 << 32,
            32767 << 32 | 1 << 31,
            1 << 32
        ]
    );
    assert_eq!(
        ClipVertex::<0>::from_f32([-2147483600.0, 0.0, 0.0, 1.0], []),
        Err(FloatError::OutOfRange) // rounds to 2^31 as an f32
    );
    // Ties round away from zero, like the f32 path.
    assert_eq!(
        ClipVertex::<1>::from_f64([0.0; 4], [-1.5 / 65536.0])
            .unwrap()
            .varyings[0]
            .to_bits(),
        -2
    );
}
