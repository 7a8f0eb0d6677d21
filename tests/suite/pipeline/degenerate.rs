//! Degenerate and invalid input: no panic (overflow checks are on in the test profile), and
//! either nothing drawn (the stats say why) or a typed error.

use crate::common::*;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::StrictTarget;
use fixel::math::{FloatError, MatrixError};
use fixel::math::{Mat4, Mat4F, Vec3, Vec4};
use fixel::mesh::MeshError;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer, Stats, SubPixelBits, Viewport};
use fixel::shade::{ConstantColor, TransformVs};

/// Renders `tris` (a clip source) with every cull mode and in two tile shapes: nothing may be
/// drawn; returns the full-screen, no-culling stats.
fn nothing_drawn(tris: &ClipSource, what: &str) -> Stats {
    let scr = Screen::new(64, 48, 8);
    let mut first = None;
    for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
        for tile in [(64, 48), (16, 8)] {
            let (cov, st) = render_coverage(scr, tile, tris, cull);
            assert!(cov.iter().all(|c| !c), "{what}: something was drawn");
            assert_eq!(st.fragments_tested, 0, "{what}");
            assert_eq!(st.triangles_rasterized, 0, "{what}");
            assert_eq!(
                st.tiles_solid, st.tiles_flushed,
                "{what}: all tiles are clear"
            );
            first.get_or_insert(st);
        }
    }
    first.unwrap()
}

fn at(x: i64, y: i64) -> Clip {
    Screen::new(64, 48, 8).clip_at(x * 256, y * 256, ONE)
}

#[test]
fn zero_area_triangles_draw_nothing() {
    let cases = [
        ("two equal vertices", [at(5, 5), at(5, 5), at(40, 30)]),
        ("all vertices equal", [at(20, 20); 3]),
        ("collinear", [at(2, 3), at(12, 13), at(42, 43)]),
        ("collinear, middle last", [at(2, 3), at(42, 43), at(12, 13)]),
        ("horizontal line", [at(1, 10), at(30, 10), at(60, 10)]),
    ];
    for (what, tri) in cases {
        let st = nothing_drawn(&ClipSource::triangle(tri), what);
        assert_eq!(st.triangles_degenerate, 1, "{what}: {st:?}");
        assert_eq!(st.triangles_in, 1, "{what}");
    }
}

#[test]
fn distinct_vertices_that_snap_together_are_degenerate() {
    // 1/2048 pixel apart at w = 1: one sub-pixel unit is 1/256 px, so all three snap to the
    // same point; in clip space they are distinct.
    let scr = Screen::new(64, 48, 8);
    let (a, b, c) = (
        scr.clip_at(2560, 2560, ONE),
        [at(10, 10)[0] + 1, at(10, 10)[1], 0, ONE],
        [at(10, 10)[0], at(10, 10)[1] - 1, 0, ONE],
    );
    assert!(a != b && b != c && a != c);
    let st = nothing_drawn(&ClipSource::triangle([a, b, c]), "snap together");
    assert_eq!(st.triangles_degenerate, 1);
}

#[test]
fn slivers_between_pixel_centres_draw_nothing() {
    let scr = Screen::new(64, 48, 8);
    let p = |x: f64, y: f64| scr.clip_at((x * 256.0) as i64, (y * 256.0) as i64, ONE);
    // Between the centre rows 10.5 and 11.5: the bounding box holds no centre (outside).
    let flat = [p(3.0, 11.0), p(50.0, 11.25), p(20.0, 11.4)];
    let st = nothing_drawn(&ClipSource::triangle(flat), "flat sliver");
    assert_eq!(
        (st.triangles_outside, st.triangles_degenerate),
        (1, 0),
        "{st:?}"
    );
    // Across three centre rows but never over a centre: set up, rasterized, no fragment.
    let thin = [p(3.0, 10.0), p(50.0, 13.0), p(3.0, 10.0 + 1.0 / 64.0)];
    assert_eq!(
        reference(scr, thin, CullMode::None)
            .unwrap()
            .iter()
            .sum::<u32>(),
        0
    );
    let (cov, st) = render_coverage(scr, (64, 48), &ClipSource::triangle(thin), CullMode::None);
    assert!(cov.iter().all(|c| !c));
    assert_eq!(
        (st.triangles_rasterized, st.fragments_tested),
        (1, 0),
        "{st:?}"
    );
}

#[test]
fn off_screen_and_behind_the_eye_draw_nothing() {
    let st = nothing_drawn(
        &ClipSource::triangle([at(-30, 5), at(-10, 5), at(-20, 30)]),
        "left of the screen",
    );
    assert_eq!(st.triangles_outside, 1);
    // Entirely behind the eye: w < 0 everywhere.
    let st = nothing_drawn(
        &ClipSource::triangle([[0, 0, 0, -ONE], [ONE, 0, 0, -ONE], [0, ONE, 0, -2 * ONE]]),
        "behind the eye",
    );
    assert_eq!((st.triangles_outside, st.triangles_clipped), (1, 0));
    // Exactly on the eye plane (w = 0): nothing is in front.
    let st = nothing_drawn(
        &ClipSource::triangle([[0, 0, 0, 0], [ONE, 0, 0, 0], [0, ONE, 0, 0]]),
        "w = 0",
    );
    assert_eq!(st.triangles_outside, 1);
}

#[test]
fn empty_mesh_draws_nothing() {
    let st = nothing_drawn(&ClipSource::default(), "empty source");
    assert_eq!(st.triangles_in, 0);
    static POS: [Vec3; 0] = [];
    static TRI: [[u16; 3]; 0] = [];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (0, 0));
    let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
    let (mut color, mut depth) = ([Rgb888::BLACK; 32 * 8], [0u16; 32 * 8]);
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(32, 8), &mut color, &mut depth).unwrap();
    let mut st = StrictTarget::<Rgb888>::new(32, 32);
    let vs = TransformVs {
        mvp: Mat4::IDENTITY,
    };
    let fs = ConstantColor(Rgb888::WHITE);
    r.render(&mut st, |t| {
        t.draw(&mesh, &vs, &fs, &RenderState::default())
    })
    .unwrap();
    assert!(st.complete());
    assert_eq!(r.stats().triangles_in, 0);
    assert_eq!((r.stats().tiles_flushed, r.stats().tiles_solid), (4, 4));
}

#[test]
fn bad_indices_are_a_typed_error() {
    static POS: [Vec3; 3] = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(1 << 16, 0, 0),
        Vec3::from_bits(0, 1 << 16, 0),
    ];
    static T16: [[u16; 3]; 2] = [[0, 1, 2], [2, 3, 0]];
    assert_eq!(
        Mesh::new(&POS, Indices::U16(&T16)).err(),
        Some(MeshError::IndexOutOfRange {
            triangle: 1,
            index: 3,
            vertex_count: 3
        })
    );
    static T32: [[u32; 3]; 1] = [[0, 1, u32::MAX]];
    assert_eq!(
        Mesh::new(&POS, Indices::U32(&T32)).err(),
        Some(MeshError::IndexOutOfRange {
            triangle: 0,
            index: u32::MAX,
            vertex_count: 3
        })
    );
    static NONE: [Vec3; 0] = [];
    static T0: [[u16; 3]; 1] = [[0, 0, 0]];
    assert!(matches!(
        Mesh::new(&NONE, Indices::U16(&T0)),
        Err(MeshError::IndexOutOfRange { index: 0, .. })
    ));
    // Attributes and positions are validated too.
    let mesh = Mesh::new(&POS, Indices::U16(&T16[..1])).unwrap();
    static COLORS: [Rgb888; 2] = [Rgb888::RED, Rgb888::GREEN];
    assert_eq!(
        mesh.with_colors(&COLORS).err(),
        Some(MeshError::AttributeLength)
    );
    static FAR: [Vec3; 3] = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(0, i32::MAX, 0),
        Vec3::from_bits(0, 0, 0),
    ];
    assert_eq!(
        Mesh::new(&FAR, Indices::U16(&T16[..1])).err(),
        Some(MeshError::PositionOutOfRange { vertex: 1 })
    );
}

#[test]
fn nan_and_infinite_floats_are_typed_errors() {
    use FloatError::*;
    assert_eq!(Vec3::from_f32(f32::NAN, 0.0, 0.0), Err(NotANumber));
    assert_eq!(Vec3::from_f32(0.0, f32::INFINITY, 0.0), Err(Infinite));
    assert_eq!(Vec3::from_f32(0.0, 0.0, f32::NEG_INFINITY), Err(Infinite));
    assert_eq!(Vec3::from_f32(16384.5, 0.0, 0.0), Err(OutOfRange));
    assert!(Vec3::from_f32(16384.0, -16384.0, 0.0).is_ok());
    assert_eq!(Vec4::from_f32(0.0, 0.0, 0.0, f32::NAN), Err(NotANumber));
    assert_eq!(Vec4::from_f32(40000.0, 0.0, 0.0, 1.0), Err(OutOfRange));
    for (bad, err) in [
        (f32::NAN, NotANumber),
        (f32::INFINITY, Infinite),
        (-1e9, OutOfRange),
    ] {
        for (i, j) in [(0, 0), (1, 3), (3, 2)] {
            let mut m = Mat4F::IDENTITY;
            m.0[i][j] = bad;
            assert_eq!(
                m.to_fixed(),
                Err(MatrixError::Float(err)),
                "{bad} at {i},{j}"
            );
        }
    }
    // NaN propagates through products and is still caught at the boundary.
    let mut m = Mat4F::IDENTITY;
    m.0[2][2] = f32::NAN;
    let p = Mat4F::perspective(1.0, 1.0, 0.1, 10.0).unwrap().mul(&m);
    assert_eq!(p.to_fixed(), Err(MatrixError::Float(NotANumber)));
    let f = MatrixError::Float;
    assert_eq!(
        Mat4F::perspective(f32::NAN, 1.0, 0.1, 1.0),
        Err(f(NotANumber))
    );
    assert_eq!(
        Mat4F::perspective(1.0, f32::INFINITY, 0.1, 1.0),
        Err(f(Infinite))
    );
    assert_eq!(
        Mat4F::perspective(0.0, 1.0, 0.1, 1.0),
        Err(MatrixError::Degenerate)
    );
    assert_eq!(
        Mat4F::perspective(1.0, 1.0, 1.0, 1.0),
        Err(MatrixError::Degenerate)
    );
    assert_eq!(Mat4F::rotation_y(f32::INFINITY), Err(f(Infinite)));
    assert_eq!(Mat4F::rotation_x(f32::NAN), Err(f(NotANumber)));
    assert_eq!(Mat4F::translation([0.0, f32::NAN, 0.0]), Err(f(NotANumber)));
    assert_eq!(
        Mat4F::scale([f32::NEG_INFINITY, 1.0, 1.0]),
        Err(f(Infinite))
    );
    assert_eq!(
        Mat4F::look_at([0.0, 0.0, f32::NAN], [0.0; 3], [0.0, 1.0, 0.0]),
        Err(f(NotANumber))
    );
    assert_eq!(
        Mat4F::look_at([1.0; 3], [1.0; 3], [0.0, 1.0, 0.0]),
        Err(MatrixError::Degenerate)
    );
}

#[test]
fn vertices_far_beyond_the_screen_draw_their_visible_part() {
    // Scale 20000 maps x = 2 to a clip coordinate of 40000, beyond any 16-bit integer part:
    // the clip format holds it, and the triangle is clipped to the guard band like any other.
    static POS: [Vec3; 4] = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(2 << 16, 0, 0),
        Vec3::from_bits(0, 1 << 12, 0),
        Vec3::from_bits(1 << 12, 1 << 12, 0),
    ];
    static TRI: [[u16; 3]; 2] = [[0, 1, 2], [0, 3, 2]];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let mvp = Mat4F::scale([20000.0, 20000.0, 1.0])
        .unwrap()
        .to_fixed()
        .unwrap();
    let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
    let (mut color, mut depth) = ([Rgb888::BLACK; 32 * 32], [0u16; 32 * 32]);
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(32, 32), &mut color, &mut depth).unwrap();
    let mut st = StrictTarget::<Rgb888>::new(32, 32);
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    let fs = ConstantColor(Rgb888::WHITE);
    r.render(&mut st, |t| {
        t.draw(&mesh, &TransformVs { mvp }, &fs, &state)
    })
    .unwrap();
    let s = *r.stats();
    assert_eq!(s.triangles_in, 2);
    assert_eq!(s.triangles_rejected, 0, "{s:?}");
    // Both cross the guard band (K = 512) and are clipped; the drawn pixels are the union of
    // the two exact reference coverages.
    assert_eq!(s.triangles_clipped, 2, "{s:?}");
    let scr = Screen::new(32, 32, 8);
    let big = 40000 * ONE;
    let k = 1250 * ONE;
    let mut want = vec![0u32; scr.pixels()];
    for tri in [
        [[0, 0, 0, ONE], [big, 0, 0, ONE], [0, k, 0, ONE]],
        [[0, 0, 0, ONE], [k, k, 0, ONE], [0, k, 0, ONE]],
    ] {
        let (wind, tie) = crate::common::exact::exact_cover(scr, tri);
        assert!(tie > 1.0 / 256.0);
        for (w, c) in want.iter_mut().zip(wind) {
            *w |= (c != 0) as u32;
        }
    }
    let got: Vec<bool> = st
        .frame
        .pixels()
        .iter()
        .map(|c| *c == Rgb888::WHITE)
        .collect();
    assert_same_coverage(scr, &got, &want, "two triangles reaching x = 40000");
    // More than the 120 centres of the second triangle alone.
    assert!(want.iter().filter(|&&c| c > 0).count() > 120);
    assert!(st.complete());
}
