//! Tile invariance: S1 frame 0 gives the same bytes for every tile shape, and every tile is
//! flushed exactly once, inside the screen, with one bulk call, in row-major tile order.

use crate::common::*;
use embedded_graphics_core::geometry::{Point, Size};
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
use embedded_graphics_core::primitives::Rectangle;
use fixel::host::{FrameBuffer, StrictTarget};
use fixel::pipeline::{
    CullMode, Depth16, Depth32, PostVertex, RenderState, Renderer, ShadedMesh, SubPixelBits,
    Viewport,
};
use fixel::shade::{GouraudFs, GouraudVs};

const SHAPES: [(u32, u32); 10] = [
    (320, 240),
    (320, 16),
    (240, 16),
    (32, 32),
    (7, 13),
    (1, 240),
    (100, 1),
    (320, 1),
    (13, 240),
    (64, 48),
];

/// The tiles of a `w x h` screen in `tw x th` tiles, row-major, cut at the right and bottom.
fn expected_tiles(w: u32, h: u32, tw: u32, th: u32) -> Vec<Rectangle> {
    let mut out = Vec::new();
    for ty in (0..h).step_by(th as usize) {
        for tx in (0..w).step_by(tw as usize) {
            out.push(Rectangle::new(
                Point::new(tx as i32, ty as i32),
                Size::new(tw.min(w - tx), th.min(h - ty)),
            ));
        }
    }
    assert_eq!(out.len() as u32, w.div_ceil(tw) * h.div_ceil(th));
    out
}

#[test]
fn s1_frame0_is_identical_for_every_tile_shape() {
    for shading in [Shading::Flat, Shading::Gouraud] {
        let (full, full_stats) = s1_full(shading);
        assert_eq!(full_stats.fragments_passed, 35_156, "{full_stats:?}");
        for (tw, th) in SHAPES {
            let mut st = StrictTarget::<Rgb888>::new(320, 240);
            let stats = render_s1::<Rgb888, Depth16, _>(&mut st, (320, 240), (tw, th), shading)
                .unwrap_or_else(|e| panic!("{shading:?} {tw}x{th}: {e:?}"));
            let what = format!("{shading:?} {tw}x{th}");
            assert!(
                st.frame == full,
                "{what}: frame differs from the full-frame render"
            );
            assert!(st.complete(), "{what}: a pixel was never flushed");
            let tiles = expected_tiles(320, 240, tw, th);
            assert_eq!(st.flushes, tiles, "{what}: flushes");
            assert_eq!(stats.tiles_flushed as usize, tiles.len(), "{what}");
            // Each pixel is shaded in exactly one tile, whatever the tile shape.
            assert_eq!(
                stats.fragments_tested, full_stats.fragments_tested,
                "{what}"
            );
            assert_eq!(
                stats.fragments_passed, full_stats.fragments_passed,
                "{what}"
            );
            assert_eq!(
                stats.triangles_in as usize,
                tiles.len() * fixel::scenes::SPHERE_TRIANGLES,
                "{what}"
            );
        }
    }
}

#[test]
fn s1_frame0_rgb565_and_depth32_are_tile_invariant_too() {
    for shading in [Shading::Flat, Shading::Gouraud] {
        let mut full = FrameBuffer::<Rgb565>::new(320, 240);
        render_s1::<Rgb565, Depth32, _>(&mut full, (320, 240), (320, 240), shading).unwrap();
        for (tw, th) in [(240, 16), (7, 13), (1, 240)] {
            let mut st = StrictTarget::<Rgb565>::new(320, 240);
            render_s1::<Rgb565, Depth32, _>(&mut st, (320, 240), (tw, th), shading).unwrap();
            assert!(st.frame == full, "{shading:?} {tw}x{th}");
            assert_eq!(st.flushes, expected_tiles(320, 240, tw, th));
        }
        // Depth32 and Depth16 resolve S1 identically (the sphere has no near-coincident
        // surfaces), so the Rgb565 frame is the Rgb888 frame converted.
        let mut d16 = FrameBuffer::<Rgb565>::new(320, 240);
        render_s1::<Rgb565, Depth16, _>(&mut d16, (320, 240), (32, 32), shading).unwrap();
        assert!(d16 == full, "{shading:?}: Depth16 vs Depth32");
        let (rgb888, _) = s1_full(shading);
        let conv: Vec<Rgb565> = rgb888.pixels().iter().map(|c| Rgb565::from(*c)).collect();
        assert!(
            conv == full.pixels(),
            "{shading:?}: Rgb565 is the converted Rgb888 frame"
        );
    }
}

#[test]
fn shaded_mesh_cache_renders_the_same_bytes_as_on_the_fly_shading() {
    use fixel::scenes::{s1_mvp, sphere_mesh, SPHERE_VERTICES};
    let (full, full_stats) = s1_full(Shading::Gouraud);
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let mesh = sphere_mesh().unwrap();
    let vs = GouraudVs {
        mvp: s1_mvp(0, 320, 240).unwrap(),
    };
    let mut cache = vec![PostVertex::<3>::EMPTY; SPHERE_VERTICES];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    for (tw, th) in [(320, 240), (240, 16), (7, 13)] {
        let n = (tw * th) as usize;
        let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
        let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(tw, th), &mut color, &mut depth)
            .unwrap();
        let mut st = StrictTarget::<Rgb888>::new(320, 240);
        let state = RenderState::default();
        r.render(&mut st, |t| t.draw_source(&shaded, &GouraudFs, &state))
            .unwrap();
        assert!(st.frame == full, "{tw}x{th}");
        assert_eq!(r.stats().fragments_passed, full_stats.fragments_passed);
    }
}

/// One-byte bins over a 64-vertex cache draw the same bytes as shading every vertex of every
/// triangle on the fly: for every tile shape, with the bins' cull mode and with the others
/// (which visit every triangle the bins did not rule out for all cull modes).
#[test]
fn compact_bins_over_a_vertex_cache_render_the_same_bytes_as_on_the_fly_shading() {
    use fixel::pipeline::{CachedOnTheFly, CompactBinnedMesh, VertexCache};
    use fixel::scenes::{s1_mvp, sphere_mesh, SPHERE_TRIANGLES};
    use fixel::shade::{ConstantColor, TransformVs};
    let (w, h) = (320, 240);
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mesh = sphere_mesh().unwrap();
    let vs = TransformVs {
        mvp: s1_mvp(0, w, h).unwrap(),
    };
    let fs = ConstantColor(Rgb888::new(255, 128, 0));
    let culls = [CullMode::Back, CullMode::None, CullMode::Front];
    for draw_cull in culls {
        let state = RenderState::default().with_cull(draw_cull);
        let mut fb = FrameBuffer::<Rgb888>::new(w, h);
        let (mut color, mut depth) = (
            vec![Rgb888::default(); (w * h) as usize],
            vec![0u16; (w * h) as usize],
        );
        let mut r =
            Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, h), &mut color, &mut depth).unwrap();
        r.render(&mut fb, |t| t.draw(&mesh, &vs, &fs, &state))
            .unwrap();
        let passed = r.stats().fragments_passed;
        assert!(passed > 0);
        for bin_cull in culls {
            for (tw, th) in [(320, 240), (240, 8), (320, 16), (7, 13), (320, 1)] {
                let mut cache = VertexCache::<0, 64>::new();
                let src = CachedOnTheFly::new(&mesh, &vs, &mut cache);
                let mut bins = vec![0u8; SPHERE_TRIANGLES];
                let binned = CompactBinnedMesh::bin(&vp, &src, bin_cull, &mut bins).unwrap();
                let n = (tw * th) as usize;
                let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
                let mut r =
                    Renderer::<Rgb888, Depth16>::new(vp, Size::new(tw, th), &mut color, &mut depth)
                        .unwrap();
                let mut st = StrictTarget::<Rgb888>::new(w, h);
                r.render(&mut st, |t| t.draw_source(&binned, &fs, &state))
                    .unwrap();
                let what = format!("draw {draw_cull:?}, bins {bin_cull:?}, {tw}x{th}");
                assert!(st.frame == fb, "{what}");
                assert!(st.complete(), "{what}");
                assert_eq!(r.stats().fragments_passed, passed, "{what}");
            }
        }
    }
}

/// The bins' storage must hold one byte per triangle.
#[test]
fn compact_bins_refuse_short_storage() {
    use fixel::pipeline::{CompactBinnedMesh, DrawError, OnTheFly};
    use fixel::scenes::{s1_mvp, sphere_mesh};
    use fixel::shade::TransformVs;
    let vp = Viewport::new(240, 240, SubPixelBits::DEFAULT).unwrap();
    let mesh = sphere_mesh().unwrap();
    let vs = TransformVs {
        mvp: s1_mvp(0, 240, 240).unwrap(),
    };
    let src = OnTheFly {
        mesh: &mesh,
        shader: &vs,
    };
    let mut bins = [0u8; 100];
    let e = CompactBinnedMesh::bin::<0>(&vp, &src, CullMode::Back, &mut bins).err();
    assert_eq!(
        e,
        Some(DrawError::CacheTooSmall {
            needed: 1984,
            capacity: 100
        })
    );
}

#[test]
fn tile_flush_uses_fill_solid_only_for_empty_tiles() {
    // A small triangle in the top-left corner: with 16x16 tiles only tile (0, 0) is drawn.
    let scr = Screen::new(64, 48, 8);
    let tri = [
        scr.clip_at(256, 256, ONE),
        scr.clip_at(10 * 256, 256, ONE),
        scr.clip_at(256, 10 * 256, ONE),
    ];
    let (cov, stats) = render_coverage(scr, (16, 16), &ClipSource::triangle(tri), CullMode::None);
    assert_eq!(stats.tiles_flushed, 4 * 3);
    assert_eq!(stats.tiles_solid, 4 * 3 - 1);
    // Centres (i + 0.5, j + 0.5) with 1 < i + 0.5, 1 < j + 0.5 and i + j + 1 < 11 (the hypotenuse
    // x + y = 11 is a right edge): i, j >= 1 and i + j <= 9: 8 + 7 + ... + 1 = 36.
    assert_eq!(cov.iter().filter(|c| **c).count(), 36);
    assert_eq!(stats.fragments_passed, 36);
}

/// A setup cache ([`fixel::pipeline::SetupCache`]) changes neither the bytes nor any counter,
/// for every tile shape and cache size, with a shader that has a per-triangle step
/// (perspective correction) and without; a cache used for a second frame starts over.
#[test]
fn setup_cache_renders_the_same_bytes_and_counters() {
    use fixel::pipeline::{BinnedMesh, SetupCache, TriangleBin};
    use fixel::scenes::{s1_mvp, sphere_mesh, SPHERE_TRIANGLES, SPHERE_VERTICES};
    use fixel::shade::perspective::{Exact, PerspectiveFs};
    use fixel::shade::GouraudPerspectiveVs;
    let (w, h) = (320, 240);
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mesh = sphere_mesh().unwrap();
    let fs = PerspectiveFs::<_, Exact>::new(GouraudFs);
    let state = RenderState::default();
    fn check<const K: usize>(
        vp: Viewport,
        frames: [&BinnedMesh<'_, '_, ShadedMesh<'_, '_, '_, GouraudPerspectiveVs, 4>>; 2],
        fs: &PerspectiveFs<GouraudFs, Exact>,
        state: &RenderState,
        (tw, th): (u32, u32),
    ) -> u32 {
        let n = (tw * th) as usize;
        let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
        let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(tw, th), &mut color, &mut depth)
            .unwrap();
        let mut cache = SetupCache::<Depth16, 4, K>::new();
        let mut hits = 0;
        for (i, src) in frames.into_iter().enumerate() {
            let mut want = StrictTarget::<Rgb888>::new(vp.width(), vp.height());
            r.render(&mut want, |t| t.draw_source(src, fs, state))
                .unwrap();
            let want_stats = *r.stats();
            let mut got = StrictTarget::<Rgb888>::new(vp.width(), vp.height());
            r.render(&mut got, |t| {
                t.draw_source_cached(src, fs, state, &mut cache)
            })
            .unwrap();
            let what = format!("frame {i}, {tw}x{th}, {K} entries");
            assert!(got.frame == want.frame, "{what}");
            assert_eq!(got.flushes, want.flushes, "{what}");
            assert_eq!(*r.stats(), want_stats, "{what}");
            hits = cache.hits();
        }
        hits
    }
    let mut vertices = [
        vec![PostVertex::<4>::EMPTY; SPHERE_VERTICES],
        vec![PostVertex::<4>::EMPTY; SPHERE_VERTICES],
    ];
    let mut bins = [
        vec![TriangleBin::EMPTY; SPHERE_TRIANGLES],
        vec![TriangleBin::EMPTY; SPHERE_TRIANGLES],
    ];
    let [v0, v1] = &mut vertices;
    let [b0, b1] = &mut bins;
    let vs = |f| GouraudPerspectiveVs {
        mvp: s1_mvp(f, w, h).unwrap(),
    };
    let (vs0, vs1) = (vs(0), vs(100));
    let s0 = ShadedMesh::shade(&vp, &mesh, &vs0, v0).unwrap();
    let s1 = ShadedMesh::shade(&vp, &mesh, &vs1, v1).unwrap();
    let f0 = BinnedMesh::bin(&vp, &s0, b0).unwrap();
    let f1 = BinnedMesh::bin(&vp, &s1, b1).unwrap();
    for shape in [
        (320, 240),
        (240, 16),
        (320, 16),
        (7, 13),
        (320, 1),
        (64, 48),
    ] {
        let hits = check::<32>(vp, [&f0, &f1], &fs, &state, shape);
        if shape.1 < 240 {
            assert!(hits > 0, "{shape:?}");
        }
        check::<1>(vp, [&f0, &f1], &fs, &state, shape);
        check::<0>(vp, [&f0, &f1], &fs, &state, shape);
    }
}
