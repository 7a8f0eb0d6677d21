//! `fixel::order`: the order of a [`SortedMesh`] (back to front, deterministic, the documented
//! keys), its bounded storage, its counters, and transparency with [`AlphaBlend`].

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::StrictTarget;
use fixel::math::{Mat4, Vec3};
use fixel::mesh::{Indices, Mesh};
use fixel::order::{DepthKey, SortEntry, SortStats, SortedMesh};
use fixel::pipeline::ClipVertex;
use fixel::pipeline::{BinnedMesh, TriangleBin};
use fixel::pipeline::{
    CullMode, Depth16, DepthState, DepthTest, PostVertex, RenderState, Renderer, ShadedMesh, Stats,
    SubPixelBits, Tile, Viewport,
};
use fixel::pipeline::{DrawError, NoDepth};
use fixel::prelude::*;
use fixel::shade::blend::{AlphaBlend, GouraudBlend};
use fixel::shade::{ConstantColor, GouraudVs, TransformVs};

const S1: (u32, u32) = (320, 240);
/// Front faces of S1 frame 0 at 320x240 that reach a pixel row: the entries a back-culled sort
/// needs (1,550 back faces are culled and 2 pole triangles have no area after snapping).
const S1_FRONT: usize = 432;

fn s1_viewport() -> Viewport {
    Viewport::new(S1.0, S1.1, SubPixelBits::DEFAULT).unwrap()
}

fn s1_vs() -> TransformVs {
    TransformVs {
        mvp: fixel::scenes::s1_mvp(0, S1.0, S1.1).unwrap(),
    }
}

/// Renders into a full-frame tile (so the depth buffer holds the whole frame afterwards) or
/// into bands of `band` rows, through a [`StrictTarget`]. Returns colour, depth and stats.
fn render(
    (w, h): (u32, u32),
    band: u32,
    mut draw: impl FnMut(&mut Tile<'_, Rgb888, Depth16>),
) -> (Vec<Rgb888>, Vec<u16>, Stats) {
    let n = (w * band) as usize;
    let mut color = vec![Rgb888::BLACK; n];
    let mut depth = vec![0u16; n];
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mut target = StrictTarget::<Rgb888>::new(w, h);
    let stats = {
        let mut r =
            Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, band), &mut color, &mut depth)
                .unwrap();
        r.render(&mut target, |t| draw(t)).unwrap();
        *r.stats()
    };
    assert!(target.complete(), "some pixel was never flushed");
    (target.frame.pixels().to_vec(), depth, stats)
}

// ---- Order ---------------------------------------------------------------------------------

/// A sort pass's counters `(triangles, sorted, culled, outside)`.
fn counts(s: SortStats) -> (u32, u32, u32, u32) {
    (s.triangles, s.sorted, s.culled, s.outside)
}

/// Checks the draw order: keys never increase, equal keys keep mesh order, every triangle at
/// most once.
fn assert_back_to_front(entries: &[SortEntry]) {
    for w in entries.windows(2) {
        assert!(
            w[0].key() > w[1].key()
                || (w[0].key() == w[1].key() && w[0].triangle() < w[1].triangle()),
            "{:?} before {:?}",
            w[0],
            w[1]
        );
    }
}

/// Every key is what the docs say, recomputed here from the public post-transform stage
/// (`Viewport::project` of each clip vertex: S1 needs no clipping); the order is back to front
/// and does not depend on what the entries held before.
#[test]
fn s1_sort_is_back_to_front_by_the_documented_key() {
    let vp = s1_viewport();
    let mesh = fixel::scenes::sphere_mesh().unwrap();
    let vs = s1_vs();
    let mut cache = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    for key in [DepthKey::Centroid, DepthKey::Farthest, DepthKey::CentroidW] {
        let mut a = vec![SortEntry::EMPTY; 1984];
        let mut b: Vec<SortEntry> = (0..3000u32).map(|i| SortEntry::new(i * 7, i)).collect();
        let sa = SortedMesh::sort(&vp, &shaded, CullMode::None, key, &mut a).unwrap();
        let sb = SortedMesh::sort(&vp, &shaded, CullMode::None, key, &mut b).unwrap();
        assert_eq!(sa.entries(), sb.entries(), "{key:?}: deterministic");
        assert_eq!(sa.entries().len(), 1982, "{key:?}");
        assert_back_to_front(sa.entries());
        for e in sa.entries() {
            let idx = mesh.triangle(e.triangle() as usize).unwrap();
            let clip: Vec<ClipVertex<0>> = idx
                .iter()
                .map(|&i| vs.shade(&mesh.vertex(i).unwrap()).unwrap())
                .collect();
            let d: Vec<u64> = clip.iter().map(|c| vp.project(c).depth as u64).collect();
            let w: Vec<i128> = clip.iter().map(|c| c.position_bits()[3] as i128).collect();
            let want = match key {
                DepthKey::Centroid => ((d[0] + d[1] + d[2]) / 3) as u32,
                DepthKey::Farthest => d[0].max(d[1]).max(d[2]) as u32,
                DepthKey::CentroidW => {
                    // The mean w in Q16.16, floored.
                    (((w[0] + w[1] + w[2]).div_euclid(3) >> 16) as i32 as u32) ^ (1 << 31)
                }
                k => panic!("no reference key for {k:?}"),
            };
            assert_eq!(e.key(), want, "{key:?} triangle {}", e.triangle());
        }
    }
}

/// A pixel rectangle `[x0, x1) x [y0, y1)` at NDC depth `z/256`: `(x0, y0, x1, y1, z)`.
type Rect = (i32, i32, i32, i32, i32);

/// Quads in NDC (identity matrix, `w = 1`) on a 64x64 screen, two triangles each, in list
/// order.
fn quads(list: &[Rect]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut pos = Vec::new();
    let mut idx = Vec::new();
    for &(x0, y0, x1, y1, z) in list {
        let b = pos.len() as u32;
        for (x, y) in [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] {
            pos.push(Vec3::from_bits((x - 32) << 11, (32 - y) << 11, z << 8));
        }
        idx.push([b, b + 1, b + 2]);
        idx.push([b, b + 2, b + 3]);
    }
    (pos, idx)
}

const SCREEN: (u32, u32) = (64, 64);

fn screen() -> Viewport {
    Viewport::new(SCREEN.0, SCREEN.1, SubPixelBits::DEFAULT).unwrap()
}

/// Three quads listed near first come out far first, each quad's two triangles in mesh order
/// (equal keys), with keys that are the exact Q0.32 window depths `(z + 1)/2 · 2^32`.
/// With `CentroidW` every key is `w = 1` (orthographic): all tie, and the order is the mesh's.
#[test]
fn quads_sort_far_first_with_exact_keys() {
    let (pos, idx) = quads(&[
        (8, 8, 40, 39, -128),
        (20, 16, 52, 47, 0),
        (30, 4, 60, 35, 128),
    ]);
    let mesh = Mesh::new(&pos, Indices::U32(&idx)).unwrap();
    let vs = TransformVs {
        mvp: Mat4::IDENTITY,
    };
    let vp = screen();
    let mut cache = vec![PostVertex::<0>::EMPTY; 12];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    let mut entries = [SortEntry::EMPTY; 6];
    let pairs = |s: &SortedMesh<'_, '_, _>| -> Vec<(u32, u32)> {
        s.entries()
            .iter()
            .map(|e| (e.triangle(), e.key()))
            .collect()
    };
    let (far, mid, near) = (3 << 30, 1 << 31, 1 << 30);
    for key in [DepthKey::Centroid, DepthKey::Farthest] {
        let s = SortedMesh::sort(&vp, &shaded, CullMode::None, key, &mut entries).unwrap();
        assert_eq!(
            pairs(&s),
            [(4, far), (5, far), (2, mid), (3, mid), (0, near), (1, near)]
        );
    }
    let s = SortedMesh::sort(
        &vp,
        &shaded,
        CullMode::None,
        DepthKey::CentroidW,
        &mut entries,
    )
    .unwrap();
    let w1 = (1u32 << 16) ^ (1 << 31);
    assert_eq!(pairs(&s), (0..6).map(|t| (t, w1)).collect::<Vec<_>>());
}

/// A triangle crossing the near plane needs clipping: it is kept (both facings; here it is
/// sorted with back faces culled), its vertex in front of the near plane counts as depth 0, and
/// the painter draws exactly the z-buffer's image of it.
#[test]
fn clipped_triangles_are_kept_with_clamped_depth() {
    /// Vertex `i` (position `x` = `i` raw) is shaded to the clip position `CLIP[i]`.
    struct Table;
    const ONE: i32 = 1 << 16;
    // Two vertices at z = 0, w = 1 (window depth 1/2); one with w = 1/4, z = -1/2 < -w.
    static CLIP: [[i32; 4]; 3] = [
        [-ONE / 2, -ONE / 2, 0, ONE],
        [ONE / 2, -ONE / 2, 0, ONE],
        [0, ONE / 4, -ONE / 2, ONE / 4],
    ];
    impl VertexShader<0> for Table {
        fn shade(&self, v: &fixel::mesh::VertexAttributes) -> Option<ClipVertex<0>> {
            let [x, y, z, w] = *CLIP.get(v.position.x.to_bits() as usize)?;
            Some(ClipVertex {
                position: fixel::math::ClipPosition::from_vec4(fixel::math::Vec4::from_bits(
                    x, y, z, w,
                )),
                varyings: [],
            })
        }
    }
    static POS: [Vec3; 3] = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(1, 0, 0),
        Vec3::from_bits(2, 0, 0),
    ];
    static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let vp = screen();
    let src = fixel::pipeline::OnTheFly {
        mesh: &mesh,
        shader: &Table,
    };
    let mut entries = [SortEntry::EMPTY; 1];
    for (key, want) in [
        (DepthKey::Farthest, 1u32 << 31),
        // (2^31 + 2^31 + 0) / 3
        (DepthKey::Centroid, ((1u64 << 32) / 3) as u32),
        // (1 + 1 + 1/4) / 3 in raw w units: 147456 / 3 = 49152
        (DepthKey::CentroidW, 49152 ^ (1 << 31)),
    ] {
        let s = SortedMesh::sort(&vp, &src, CullMode::Back, key, &mut entries).unwrap();
        assert_eq!(s.stats().sorted, 1);
        assert_eq!(s.entries()[0].key(), want, "{key:?}");
    }
    let s = SortedMesh::sort(&vp, &src, CullMode::Back, DepthKey::Centroid, &mut entries).unwrap();
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    let fs = ConstantColor(Rgb888::WHITE);
    let (zbuf, _, zs) = render(SCREEN, 64, |t| t.draw_source(&src, &fs, &state));
    let n = SCREEN.0 as usize * 16;
    let (mut color, mut depth) = (vec![Rgb888::BLACK; n], vec![(); n]);
    let mut r =
        Renderer::<Rgb888, NoDepth>::new(vp, Size::new(64, 16), &mut color, &mut depth).unwrap();
    let mut target = StrictTarget::<Rgb888>::new(64, 64);
    r.render(&mut target, |t| t.draw_source(&s, &fs, &state))
        .unwrap();
    assert!(
        zs.triangles_clipped == 1 && zs.fragments_passed > 0,
        "{zs:?}"
    );
    assert_eq!(target.frame.pixels(), &zbuf[..]);
}

// ---- Bounded storage and counters ------------------------------------------------------------

/// Too few entries: a typed error with the exact count this frame needs; exactly that many
/// succeed. Nothing is drawn unsorted.
#[test]
fn too_few_entries_is_an_error_with_the_exact_need() {
    let vp = s1_viewport();
    let mesh = fixel::scenes::sphere_mesh().unwrap();
    let vs = s1_vs();
    let src = fixel::pipeline::OnTheFly {
        mesh: &mesh,
        shader: &vs,
    };
    let mut entries = vec![SortEntry::EMPTY; S1_FRONT];
    for cap in [0, 1, S1_FRONT - 1] {
        let got = SortedMesh::sort(
            &vp,
            &src,
            CullMode::Back,
            DepthKey::Centroid,
            &mut entries[..cap],
        );
        assert_eq!(
            got.err(),
            Some(DrawError::CacheTooSmall {
                needed: S1_FRONT,
                capacity: cap
            })
        );
    }
    let s = SortedMesh::sort(&vp, &src, CullMode::Back, DepthKey::Centroid, &mut entries).unwrap();
    assert_eq!(counts(s.stats()), (1984, S1_FRONT as u32, 1550, 2));
    // Without culling every triangle with area needs an entry.
    let got = SortedMesh::sort(&vp, &src, CullMode::None, DepthKey::Centroid, &mut entries);
    assert_eq!(
        got.err(),
        Some(DrawError::CacheTooSmall {
            needed: 1982,
            capacity: S1_FRONT
        })
    );
}

/// The sort pass drops exactly what primitive assembly would cull or find empty, and keeps
/// exactly what it rasterizes (for a full-frame tile); the sorted source then rasterizes every
/// entry and culls nothing. The split between the two dropped counters differs for 2 pole
/// triangles: they have area but no pixel row, which setup counts as culled (it culls before
/// it bounds) and the sort pass as outside (it bounds first).
#[test]
fn sort_counters_match_the_renderer() {
    let vp = s1_viewport();
    let mesh = fixel::scenes::sphere_mesh().unwrap();
    let vs = s1_vs();
    let mut cache = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    let fs = ConstantColor(Rgb888::WHITE);
    let state = RenderState::default();
    let (plain, _, ps) = render(S1, S1.1, |t| t.draw_source(&shaded, &fs, &state));
    let mut entries = vec![SortEntry::EMPTY; 1984];
    let sorted = SortedMesh::sort(
        &vp,
        &shaded,
        CullMode::Back,
        DepthKey::Centroid,
        &mut entries,
    )
    .unwrap();
    let st = sorted.stats();
    assert_eq!((st.culled, st.outside), (1550, 2));
    assert_eq!(
        (
            ps.triangles_culled,
            ps.triangles_degenerate + ps.triangles_outside
        ),
        (1552, 0)
    );
    assert_eq!(st.sorted, ps.triangles_rasterized);
    let (img, _, ss) = render(S1, S1.1, |t| t.draw_source(&sorted, &fs, &state));
    assert_eq!(img, plain);
    assert_eq!(
        (
            ss.triangles_in,
            ss.triangles_rasterized,
            ss.triangles_culled
        ),
        (S1_FRONT as u32, S1_FRONT as u32, 0)
    );
}

/// Zero entries when there is nothing to sort: an empty mesh, and a transparent object that is
/// entirely off screen, both sort into an empty slice and draw nothing (every tile is flushed
/// with `fill_solid`).
#[test]
fn nothing_to_sort_takes_zero_entries() {
    let vp = screen();
    let vs = TransformVs {
        mvp: Mat4::IDENTITY,
    };
    let empty = Mesh::new(&[], Indices::U16(&[])).unwrap();
    let src = fixel::pipeline::OnTheFly {
        mesh: &empty,
        shader: &vs,
    };
    let s = SortedMesh::sort(&vp, &src, CullMode::Back, DepthKey::Centroid, &mut []).unwrap();
    assert_eq!(s.stats(), SortStats::default());
    // A quad left of the screen: x in NDC [-3, -2).
    let (pos, idx) = quads(&[(-64, 8, -32, 40, 0)]);
    let off = Mesh::new(&pos, Indices::U32(&idx)).unwrap();
    let src_off = fixel::pipeline::OnTheFly {
        mesh: &off,
        shader: &vs,
    };
    let t = SortedMesh::sort(&vp, &src_off, CullMode::None, DepthKey::Centroid, &mut []).unwrap();
    assert_eq!(counts(t.stats()), (2, 0, 0, 2));
    let glass = AlphaBlend {
        color: Rgb888::WHITE,
        alpha: 128,
    };
    let (_, _, stats) = render(SCREEN, 16, |tile| {
        tile.draw_source(&s, &glass, &RenderState::default());
        tile.draw_source(&t, &glass, &RenderState::default());
    });
    assert_eq!((stats.triangles_in, stats.fragments_tested), (0, 0));
    assert_eq!((stats.tiles_flushed, stats.tiles_solid), (4, 4));
}

/// Over a `BinnedMesh`, each band skips the sorted triangles that cannot reach it: the same
/// image, and each front face is visited only in the bands its rows reach, against every band
/// (15 x 432) for the plain sorted source.
#[test]
fn sorted_binned_mesh_draws_the_same_image_with_fewer_visits() {
    let vp = s1_viewport();
    let mesh = fixel::scenes::sphere_mesh().unwrap();
    let vs = s1_vs();
    let mut cache = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    let mut bins = vec![TriangleBin::EMPTY; 1984];
    let binned = BinnedMesh::bin(&vp, &shaded, &mut bins).unwrap();
    let (mut e1, mut e2) = (vec![SortEntry::EMPTY; 1984], vec![SortEntry::EMPTY; 1984]);
    let plain =
        SortedMesh::sort(&vp, &shaded, CullMode::Back, DepthKey::Centroid, &mut e1).unwrap();
    let over_bins =
        SortedMesh::sort(&vp, &binned, CullMode::Back, DepthKey::Centroid, &mut e2).unwrap();
    assert_eq!(plain.entries(), over_bins.entries());
    let fs = ConstantColor(Rgb888::WHITE);
    let state = RenderState::default();
    let (a, _, sa) = render(S1, 16, |t| t.draw_source(&plain, &fs, &state));
    let (b, _, sb) = render(S1, 16, |t| t.draw_source(&over_bins, &fs, &state));
    assert_eq!(a, b);
    assert_eq!(sa.triangles_in, 15 * S1_FRONT as u32);
    // 694: the sum over the 432 front faces of the bands their pixel rows reach. The same as
    // the README's 694 band setups of S2 (240x240): the vertical projection is the same.
    assert_eq!(sb.triangles_in, 694);
    assert_eq!(sa.fragments_passed, sb.fragments_passed);
}

// ---- Transparency ------------------------------------------------------------------------------

/// Depth test on, depth writes off: the state for transparent draws.
const GLASS: RenderState = RenderState::DEFAULT
    .with_cull(CullMode::None)
    .with_depth(DepthState::new(DepthTest::Less, false));

const BACKGROUND: Rgb888 = Rgb888::new(200, 40, 10);

/// A full-screen opaque quad at NDC depth 0.5 (window depth 3/4).
fn background() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    quads(&[(0, 0, 64, 64, 128)])
}

/// Draws the opaque background (depth writes on), then each list of panes `panes[k]` sorted back
/// to front and blended with `fs[k]` (one draw call per list), in a full-frame tile. Returns the
/// image and the depth buffer.
fn glass_frame(panes: &[&[Rect]], fs: &[AlphaBlend<Rgb888>]) -> (Vec<Rgb888>, Vec<u16>) {
    let vp = screen();
    let vs = TransformVs {
        mvp: Mat4::IDENTITY,
    };
    let (bp, bi) = background();
    let bg = Mesh::new(&bp, Indices::U32(&bi)).unwrap();
    let data: Vec<_> = panes.iter().map(|p| quads(p)).collect();
    let meshes: Vec<Mesh<'_>> = data
        .iter()
        .map(|(p, i)| Mesh::new(p, Indices::U32(i)).unwrap())
        .collect();
    let srcs: Vec<_> = meshes
        .iter()
        .map(|m| fixel::pipeline::OnTheFly {
            mesh: m,
            shader: &vs,
        })
        .collect();
    let mut storage: Vec<Vec<SortEntry>> = meshes
        .iter()
        .map(|m| vec![SortEntry::EMPTY; m.triangle_count()])
        .collect();
    let sorted: Vec<_> = srcs
        .iter()
        .zip(storage.iter_mut())
        .map(|(s, e)| SortedMesh::sort(&vp, s, CullMode::None, DepthKey::Centroid, e).unwrap())
        .collect();
    let (img, depth, _) = render(SCREEN, 64, |t| {
        t.draw(&bg, &vs, &ConstantColor(BACKGROUND), &OPAQUE);
        for (s, f) in sorted.iter().zip(fs) {
            t.draw_source(s, f, &GLASS);
        }
    });
    (img, depth)
}

fn count(img: &[Rgb888], c: Rgb888) -> usize {
    img.iter().filter(|p| **p == c).count()
}

/// A pane of (10, 100, 250) at alpha 100 over the background (200, 40, 10): every pane pixel is
/// `(src·100 + dst·155 + 127) / 255` per channel, worked by hand:
/// red `(1000 + 31000 + 127)/255 = 125`, green `(10000 + 6200 + 127)/255 = 64`,
/// blue `(25000 + 1550 + 127)/255 = 104`. The pane is 32x31 = 992 pixels. Its depth is never
/// written: the depth buffer holds the background's everywhere.
#[test]
fn transparent_pane_over_background_gives_the_exact_blend() {
    let pane = AlphaBlend {
        color: Rgb888::new(10, 100, 250),
        alpha: 100,
    };
    let (img, depth) = glass_frame(&[&[(16, 16, 48, 47, 0)]], &[pane]);
    assert_eq!(count(&img, Rgb888::new(125, 64, 104)), 992);
    assert_eq!(count(&img, BACKGROUND), 64 * 64 - 992);
    // Everywhere the background's depth 3/4 in the 16-bit format:
    // `(2^16 + 0.75·(2^32 - 3·2^16)) >> 16` = 49150.
    assert!(depth.iter().all(|&d| d == 49150), "the pane wrote depth");
}

/// Non-overlapping transparent quads blend independently: the same image whichever is
/// submitted first, as two draw calls or as one sorted mesh in either order.
#[test]
fn non_overlapping_panes_are_order_independent() {
    let a = (4, 4, 28, 27, 0);
    let b = (34, 30, 60, 61, -64);
    let fa = AlphaBlend {
        color: Rgb888::new(255, 0, 0),
        alpha: 77,
    };
    let fb = AlphaBlend {
        color: Rgb888::new(0, 0, 255),
        alpha: 200,
    };
    let (ab, _) = glass_frame(&[&[a], &[b]], &[fa, fb]);
    let (ba, _) = glass_frame(&[&[b], &[a]], &[fb, fa]);
    assert_eq!(ab, ba);
    // One mesh, one shader, both index orders.
    let (one, _) = glass_frame(&[&[a, b]], &[fb]);
    let (other, _) = glass_frame(&[&[b, a]], &[fb]);
    assert_eq!(one, other);
    // (0·200 + 200·55 + 127)/255 = 43, (0 + 40·55 + 127)/255 = 9, (255·200 + 10·55 + 127)/255 = 202.
    assert_eq!(count(&one, Rgb888::new(43, 9, 202)), 24 * 23 + 26 * 31);
}

/// Overlapping panes of different colours in one mesh (far green, near blue, alpha 128, per
/// vertex colours with [`GouraudBlend`]): sorted, the far pane is blended first whatever the
/// mesh order, so both orders give the same image, with the exact colours worked by hand:
/// far over the background `(200·127 + 127)/255 = 100`, `(255·128 + 40·127 + 127)/255 = 148`,
/// `(10·127 + 127)/255 = 5`; near over the background (100, 20, 133); near over far over the
/// background (50, 74, 130). Each pane is 32x31 = 992 pixels, the overlap [24, 40) x [20, 39)
/// is 16·19 = 304. Unsorted, the near-first mesh order blends the far pane last: (50, 138, 66)
/// at exactly the 304 overlap pixels.
#[test]
fn overlapping_panes_blend_far_first_in_either_mesh_order() {
    let far = ((8, 8, 40, 39, 64), Rgb888::new(0, 255, 0));
    let near = ((24, 20, 56, 51, -64), Rgb888::new(0, 0, 255));
    let frame = |list: [(Rect, Rgb888); 2], sort: bool| {
        let vp = screen();
        let (bp, bi) = background();
        let bg = Mesh::new(&bp, Indices::U32(&bi)).unwrap();
        let (p, i) = quads(&[list[0].0, list[1].0]);
        let colors: Vec<Rgb888> = [list[0].1; 4].into_iter().chain([list[1].1; 4]).collect();
        let panes = Mesh::new(&p, Indices::U32(&i))
            .unwrap()
            .with_colors(&colors)
            .unwrap();
        let vs = TransformVs {
            mvp: Mat4::IDENTITY,
        };
        let gvs = GouraudVs {
            mvp: Mat4::IDENTITY,
        };
        let src = fixel::pipeline::OnTheFly {
            mesh: &panes,
            shader: &gvs,
        };
        let mut e = [SortEntry::EMPTY; 4];
        let sorted =
            SortedMesh::sort(&vp, &src, CullMode::None, DepthKey::Centroid, &mut e).unwrap();
        let fs = GouraudBlend { alpha: 128 };
        render(SCREEN, 16, |t| {
            t.draw(&bg, &vs, &ConstantColor(BACKGROUND), &OPAQUE);
            if sort {
                t.draw_source(&sorted, &fs, &GLASS)
            } else {
                t.draw_source(&src, &fs, &GLASS)
            }
        })
        .0
    };
    let far_first = frame([far, near], true);
    assert_eq!(frame([near, far], true), far_first);
    assert_eq!(count(&far_first, Rgb888::new(100, 148, 5)), 992 - 304);
    assert_eq!(count(&far_first, Rgb888::new(100, 20, 133)), 992 - 304);
    assert_eq!(count(&far_first, Rgb888::new(50, 74, 130)), 304);
    assert_eq!(count(&far_first, BACKGROUND), 64 * 64 - 2 * 992 + 304);
    let unsorted = frame([near, far], false);
    assert_eq!(count(&unsorted, Rgb888::new(50, 138, 66)), 304);
    let differ = far_first
        .iter()
        .zip(&unsorted)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 304);
    assert_eq!(frame([far, near], false), far_first);
}

const OPAQUE: RenderState = RenderState::DEFAULT
    .with_cull(CullMode::None)
    .with_depth(DepthState::new(DepthTest::Less, true));

/// Depth test on for transparent draws: a pane behind an opaque quad is hidden there, and
/// blends elsewhere.
#[test]
fn opaque_in_front_hides_a_pane() {
    let vp = screen();
    let vs = TransformVs {
        mvp: Mat4::IDENTITY,
    };
    let (bp, bi) = background();
    let bg = Mesh::new(&bp, Indices::U32(&bi)).unwrap();
    // Opaque white quad in front (z = -0.5) over the left half of the pane (z = 0).
    let (op, oi) = quads(&[(8, 8, 32, 57, -128)]);
    let opaque = Mesh::new(&op, Indices::U32(&oi)).unwrap();
    let (pp, pi) = quads(&[(16, 16, 48, 47, 0)]);
    let pane = Mesh::new(&pp, Indices::U32(&pi)).unwrap();
    let src = fixel::pipeline::OnTheFly {
        mesh: &pane,
        shader: &vs,
    };
    let mut e = [SortEntry::EMPTY; 2];
    let sorted = SortedMesh::sort(&vp, &src, CullMode::None, DepthKey::Centroid, &mut e).unwrap();
    let glass = AlphaBlend {
        color: Rgb888::new(10, 100, 250),
        alpha: 100,
    };
    let (img, _, stats) = render(SCREEN, 16, |t| {
        t.draw(&bg, &vs, &ConstantColor(BACKGROUND), &OPAQUE);
        t.draw(&opaque, &vs, &ConstantColor(Rgb888::WHITE), &OPAQUE);
        t.draw_source(&sorted, &glass, &GLASS);
    });
    // Opaque: [8, 32) x [8, 57) = 24·49; pane [16, 48) x [16, 47), of which [32, 48) shows.
    assert_eq!(count(&img, Rgb888::WHITE), 24 * 49);
    assert_eq!(count(&img, Rgb888::new(125, 64, 104)), 16 * 31);
    // The pane's hidden half was depth-tested and failed: 64·64 + 24·49 opaque fragments
    // passed, plus 16·31 pane fragments.
    assert_eq!(stats.fragments_passed as usize, 64 * 64 + 24 * 49 + 16 * 31);
}
