//! Back-face culling: both windings under all three cull modes, exact pixel counts and stats.
//!
//! Front faces are counter-clockwise in NDC (y up); on the screen (y down) that is a negative
//! snapped signed area, the same integer the rasterizer's edge functions are built from.

use crate::common::*;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4, Vec3};
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer, SubPixelBits, Viewport};
use fixel::shade::{ConstantColor, TransformVs};

const MODES: [CullMode; 3] = [CullMode::None, CullMode::Back, CullMode::Front];

/// Screen triangle (0, 0), (32, 0), (0, 32) px on 64x64: in NDC (-1, 1), (0, 1), (-1, 0),
/// clockwise, so a back face. Covered centres: i + j + 1 < 32 (the hypotenuse is a right
/// edge, the others contain no centre): 31 + 30 + ... + 1 = 496.
fn corner(front: bool) -> [Clip; 3] {
    let scr = Screen::new(64, 64, 8);
    let (a, b, c) = (
        scr.clip_at(0, 0, ONE),
        scr.clip_at(32 * 256, 0, ONE),
        scr.clip_at(0, 32 * 256, ONE),
    );
    if front {
        [a, c, b]
    } else {
        [a, b, c]
    }
}

fn drawn(front: bool, mode: CullMode) -> bool {
    match mode {
        CullMode::None => true,
        CullMode::Back => front,
        CullMode::Front => !front,
    }
}

#[test]
fn both_windings_under_all_three_modes() {
    let scr = Screen::new(64, 64, 8);
    for front in [false, true] {
        for mode in MODES {
            let tri = corner(front);
            let (cov, st) = render_coverage(scr, (64, 64), &ClipSource::triangle(tri), mode);
            let what = format!("front {front} {mode:?}");
            let on = drawn(front, mode);
            let n = if on { 496 } else { 0 };
            assert_eq!(cov.iter().filter(|c| **c).count(), n, "{what}");
            assert_eq!(
                reference(scr, tri, mode).unwrap().iter().sum::<u32>(),
                n as u32
            );
            assert_eq!(st.triangles_in, 1, "{what}");
            assert_eq!(st.triangles_culled, !on as u32, "{what}");
            assert_eq!(st.triangles_rasterized, on as u32, "{what}");
            assert_eq!(st.triangles_degenerate + st.triangles_outside, 0, "{what}");
            assert_eq!(st.fragments_tested, n as u32, "{what}");
            assert_eq!(st.fragments_passed, n as u32, "{what}");
            assert_eq!(
                (st.tiles_flushed, st.tiles_solid),
                (1, !on as u32),
                "{what}"
            );
            if on {
                // Same pixels either way: the winding only decides culling.
                let (other, _) = render_coverage(
                    scr,
                    (64, 64),
                    &ClipSource::triangle(corner(!front)),
                    CullMode::None,
                );
                assert_eq!(cov, other, "{what}");
            }
        }
    }
}

#[test]
fn cull_mode_through_the_mesh_path() {
    // The same pair of triangles as a mesh with an identity MVP: one front, one back face.
    static POS: [Vec3; 6] = [
        Vec3::from_bits(-1 << 16, 1 << 16, 0),
        Vec3::from_bits(-1 << 16, 0, 0),
        Vec3::from_bits(0, 1 << 16, 0), // front: (-1,1), (-1,0), (0,1) is counter-clockwise
        Vec3::from_bits(1 << 16, -1 << 16, 0),
        Vec3::from_bits(0, -1 << 16, 0),
        Vec3::from_bits(1 << 16, 0, 0), // (1,-1), (0,-1), (1,0): clockwise, back
    ];
    static TRI: [[u16; 3]; 2] = [[0, 1, 2], [3, 4, 5]];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
    for mode in MODES {
        let mut color = [Rgb888::BLACK; 64 * 64];
        let mut depth = [0u16; 64 * 64];
        let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 64), &mut color, &mut depth)
            .unwrap();
        let mut fb = FrameBuffer::<Rgb888>::new(64, 64);
        let state = RenderState::DEFAULT.with_cull(mode);
        let vs = TransformVs {
            mvp: Mat4::IDENTITY,
        };
        r.render(&mut fb, |t| {
            t.draw(&mesh, &vs, &ConstantColor(Rgb888::WHITE), &state)
        })
        .unwrap();
        let st = *r.stats();
        let top_left = (0..32 * 64)
            .filter(|&i| fb.pixels()[i] == Rgb888::WHITE)
            .count();
        let bottom_right = (32 * 64..64 * 64)
            .filter(|&i| fb.pixels()[i] == Rgb888::WHITE)
            .count();
        let (f, b) = (drawn(true, mode) as usize, drawn(false, mode) as usize);
        // Top-left: the corner triangle, 496 pixels (its hypotenuse is a right edge). Bottom-
        // right: centres with i + j >= 96 (496) plus the 32 on its hypotenuse x + y = 96,
        // which is a left edge of that triangle: 528.
        assert_eq!((top_left, bottom_right), (496 * f, 528 * b), "{mode:?}");
        assert_eq!(st.triangles_culled as usize, 2 - f - b, "{mode:?}");
        assert_eq!(st.triangles_rasterized as usize, f + b, "{mode:?}");
        assert_eq!(st.fragments_passed as usize, 496 * f + 528 * b, "{mode:?}");
    }
}

#[test]
fn clipped_pieces_are_culled_one_by_one() {
    // The near-plane quad of the clipping tests, split into two fan pieces.
    let scr = Screen::new(64, 48, 8);
    let a = [-ONE / 2, -ONE / 2, 0, ONE];
    let b = [ONE / 2, -ONE / 2, 0, ONE];
    let c = [0, ONE / 2, -2 * ONE, ONE];
    // a, b, c is counter-clockwise in NDC: front.
    for (tri, front) in [([a, b, c], true), ([a, c, b], false)] {
        for mode in MODES {
            let (cov, st) = render_coverage(scr, (64, 48), &ClipSource::triangle(tri), mode);
            let on = drawn(front, mode);
            let what = format!("front {front} {mode:?}");
            assert_eq!(st.triangles_clipped, 1, "{what}");
            assert_eq!(st.triangles_culled, 2 * !on as u32, "{what}");
            assert_eq!(st.triangles_rasterized, 2 * on as u32, "{what}");
            assert_eq!(
                cov.iter().filter(|c| **c).count(),
                288 * on as usize,
                "{what}"
            );
        }
    }
}

#[test]
fn s1_front_and_back_faces_split_the_sphere() {
    // Every S1 triangle that reaches setup is front or back (none is degenerate at 320x240),
    // so the three modes account for each other exactly.
    let mut s = Vec::new();
    for mode in MODES {
        let scr = Screen::new(320, 240, 8);
        let mesh = fixel::scenes::sphere_mesh().unwrap();
        let vs = TransformVs {
            mvp: fixel::scenes::s1_mvp(0, 320, 240).unwrap(),
        };
        let mut color = vec![Rgb888::BLACK; scr.pixels()];
        let mut depth = vec![0u16; scr.pixels()];
        let mut r = Renderer::<Rgb888, Depth16>::new(
            scr.viewport(),
            Size::new(320, 240),
            &mut color,
            &mut depth,
        )
        .unwrap();
        let mut fb = FrameBuffer::<Rgb888>::new(320, 240);
        let state = RenderState::DEFAULT.with_cull(mode);
        r.render(&mut fb, |t| {
            t.draw(&mesh, &vs, &ConstantColor(Rgb888::WHITE), &state)
        })
        .unwrap();
        s.push(*r.stats());
    }
    let (none, back, front) = (s[0], s[1], s[2]);
    // Setup order: degenerate?, culled?, covers no centre (outside)?, rasterized.
    assert_eq!(none.triangles_culled, 0);
    assert_eq!(none.triangles_degenerate, 0);
    assert_eq!(
        back.triangles_culled,
        front.triangles_rasterized + front.triangles_outside
    );
    assert_eq!(
        front.triangles_culled,
        back.triangles_rasterized + back.triangles_outside
    );
    assert_eq!(
        none.triangles_rasterized + none.triangles_outside,
        back.triangles_culled + front.triangles_culled
    );
    for st in s {
        assert_eq!(st.triangles_in, 1984);
        assert_eq!(st.triangles_clipped + st.triangles_rejected, 0);
    }
    // S1 frame 0 (`docs/scenes.md`: "covers about 35,150 pixels"): 432 visible front faces.
    assert_eq!(back.triangles_rasterized, 432);
    assert_eq!(back.fragments_passed, 35_156);
    // Back faces alone cover the same silhouette (the far side of a closed sphere).
    assert_eq!(front.fragments_passed, 35_156);
}
