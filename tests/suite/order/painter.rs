//! The painter's algorithm: [`NoDepth`] (zero bytes of depth RAM) with a [`SortedMesh`],
//! against the z-buffer ([`Depth16`]).
//!
//! - Where it is exact: the S1 sphere with back faces culled (for any order: front faces of a
//!   convex mesh never overlap on screen), and separated quads that overlap on screen but not in
//!   depth, submitted near-first so that the unsorted painter is wrong (an exact count).
//! - Where it is wrong, with exact counts of wrong pixels: intersecting triangles, a cyclic
//!   overlap, a long triangle whose key misorders it, and the S1 sphere with culling off
//!   (silhouette pixels).
//!
//! The synthetic scenes are drawn on a 64x64 screen with the identity matrix (clip = NDC,
//! `w = 1`), vertices on pixel corners, one colour per triangle. A small reference written
//! from the conventions (pixel centre strictly inside, depth interpolated in `f64`) gives the
//! z-buffer image and the painter image for a given order; the test geometry is chosen so that
//! no pixel centre lies on an edge (an edge whose `dx` and `dy` have different powers of two, or
//! an axis-aligned edge on a pixel boundary: the reference asserts it) and every depth decision
//! has a margin far above the 16-bit depth resolution (asserted too).

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::StrictTarget;
use fixel::math::{Mat4, Vec3};
use fixel::mesh::{Indices, Mesh};
use fixel::order::{DepthKey, SortEntry, SortedMesh};
use fixel::pipeline::DepthFormat;
use fixel::pipeline::NoDepth;
use fixel::pipeline::{
    CullMode, Depth16, PostVertex, RenderState, Renderer, ShadedMesh, Stats, SubPixelBits, Tile,
    Viewport,
};
use fixel::shade::{GouraudFs, GouraudVs};

type Frame = Vec<Rgb888>;

const KEYS: [DepthKey; 3] = [DepthKey::Centroid, DepthKey::Farthest, DepthKey::CentroidW];

/// Renders through a [`StrictTarget`] (fails on overdraw, out-of-bounds and per-pixel writes)
/// and returns the frame and the stats.
fn render<D: DepthFormat>(
    (w, h): (u32, u32),
    tile: (u32, u32),
    mut draw: impl FnMut(&mut Tile<'_, Rgb888, D>),
) -> (Vec<Rgb888>, Stats) {
    let n = (tile.0 * tile.1) as usize;
    let mut color = vec![Rgb888::BLACK; n];
    let mut depth = vec![D::CLEAR; n];
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mut r =
        Renderer::<Rgb888, D>::new(vp, Size::new(tile.0, tile.1), &mut color, &mut depth).unwrap();
    let mut target = StrictTarget::<Rgb888>::new(w, h);
    r.render(&mut target, |t| draw(t)).unwrap();
    assert!(target.complete(), "some pixel was never flushed");
    (target.frame.pixels().to_vec(), *r.stats())
}

/// Pixels that differ.
fn wrong(a: &[Rgb888], b: &[Rgb888]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

// ---- S1 ------------------------------------------------------------------------------------

const S1: (u32, u32) = (320, 240);

/// S1 frame 0 (Gouraud), z-buffer and painter (sorted with each key, and unsorted), with `cull`.
/// Returns (z-buffer frame, unsorted painter frame, sorted painter frames per key).
fn s1_frames(cull: CullMode) -> (Vec<Rgb888>, Vec<Rgb888>, Vec<Vec<Rgb888>>) {
    let vp = Viewport::new(S1.0, S1.1, SubPixelBits::DEFAULT).unwrap();
    let mesh = fixel::scenes::sphere_mesh().unwrap();
    let vs = GouraudVs {
        mvp: fixel::scenes::s1_mvp(0, S1.0, S1.1).unwrap(),
    };
    let mut cache = vec![PostVertex::<3>::EMPTY; mesh.vertex_count()];
    let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
    let state = RenderState::DEFAULT.with_cull(cull);
    let (zbuf, _) = render::<Depth16>(S1, S1, |t| t.draw_source(&shaded, &GouraudFs, &state));
    let (unsorted, _) = render::<NoDepth>(S1, S1, |t| t.draw_source(&shaded, &GouraudFs, &state));
    let sorted = KEYS
        .iter()
        .map(|&key| {
            let mut entries = vec![SortEntry::EMPTY; mesh.triangle_count()];
            let sorted = SortedMesh::sort(&vp, &shaded, cull, key, &mut entries).unwrap();
            // 320x16 bands: the painter's order holds in every band.
            render::<NoDepth>(S1, (S1.0, 16), |t| {
                t.draw_source(&sorted, &GouraudFs, &state)
            })
            .0
        })
        .collect();
    (zbuf, unsorted, sorted)
}

/// With back faces culled the painter's image is the z-buffer's, bit for bit, for every key:
/// the front faces of a convex mesh never overlap on screen (shared edges are drawn once by the
/// top-left rule), so here even the unsorted order is exact. The quads test below is the one
/// where the order matters.
#[test]
fn s1_back_culled_painter_equals_zbuffer() {
    let (zbuf, unsorted, sorted) = s1_frames(CullMode::Back);
    assert_eq!(zbuf.iter().filter(|c| **c != Rgb888::BLACK).count(), 35_156);
    assert_eq!(wrong(&zbuf, &unsorted), 0);
    for (key, frame) in KEYS.iter().zip(&sorted) {
        assert_eq!(wrong(&zbuf, frame), 0, "{key:?}");
    }
}

/// With culling off, back faces must be painted before the front faces that cover them. Sorted,
/// the painter is wrong at exactly 2 silhouette pixels (`Centroid`, `CentroidW`) or 1
/// (`Farthest`): there a back face and a front face meet at a grazing angle, the back face's
/// key is the nearer one, and it is painted last (the long-triangle failure). The z-buffer
/// decides these pixels the same way at 16 and 32 bits. Unsorted, 19,014 pixels show the
/// inside of the sphere.
#[test]
fn s1_culling_off_painter_is_wrong_at_silhouette_pixels() {
    let (zbuf, unsorted, sorted) = s1_frames(CullMode::None);
    assert_eq!(wrong(&zbuf, &unsorted), 19_014);
    let diff_at = |f: &[Rgb888]| -> Vec<(u32, u32)> {
        (0..f.len())
            .filter(|&i| f[i] != zbuf[i])
            .map(|i| (i as u32 % S1.0, i as u32 / S1.0))
            .collect()
    };
    assert_eq!(diff_at(&sorted[0]), [(223, 35), (96, 204)]);
    assert_eq!(diff_at(&sorted[1]), [(96, 204)]);
    assert_eq!(diff_at(&sorted[2]), [(223, 35), (96, 204)]);
}

// ---- Synthetic scenes and their reference ----------------------------------------------------

const SCREEN: (u32, u32) = (64, 64);

/// A vertex: pixel position (y down, on pixel corners) and NDC depth `z` in `1/256` units.
type V = (i32, i32, i32);

/// Triangles, each with its own three vertices and colour.
#[derive(Default)]
struct Scene {
    tris: Vec<([V; 3], Rgb888)>,
}

impl Scene {
    fn tri(&mut self, v: [V; 3], c: Rgb888) -> &mut Self {
        self.tris.push((v, c));
        self
    }
    /// Pixel rectangle `[x0, x1) x [y0, y1)` with depth given per corner by `z(x, y)`.
    fn quad(
        &mut self,
        x0: i32,
        y0: i32,
        x1: i32,
        y1: i32,
        z: impl Fn(i32, i32) -> i32,
        c: Rgb888,
    ) -> &mut Self {
        let p = |x, y| (x, y, z(x, y));
        self.tri([p(x0, y0), p(x1, y0), p(x1, y1)], c);
        self.tri([p(x0, y0), p(x1, y1), p(x0, y1)], c)
    }

    /// The mesh data: positions in NDC (Q16.16, exact: `x/32 - 1`, `1 - y/32`, `z/256`),
    /// colours per vertex, indices.
    fn data(&self) -> (Vec<Vec3>, Vec<Rgb888>, Vec<[u32; 3]>) {
        let (sw, sh) = (SCREEN.0 as i32 / 2, SCREEN.1 as i32 / 2);
        let mut pos = Vec::new();
        let mut col = Vec::new();
        let mut idx = Vec::new();
        for (t, (v, c)) in self.tris.iter().enumerate() {
            for &(x, y, z) in v {
                pos.push(Vec3::from_bits(
                    ((x - sw) << 16) / sw,
                    ((sh - y) << 16) / sh,
                    z << 8,
                ));
                col.push(*c);
            }
            let b = 3 * t as u32;
            idx.push([b, b + 1, b + 2]);
        }
        (pos, col, idx)
    }

    /// Renders the z-buffer image (Depth16, `Less`, writes on) and, for each key, the sorted
    /// painter's image (NoDepth) and its draw order; culling off.
    fn render(&self) -> (Frame, Vec<(Frame, Vec<usize>)>, Frame) {
        let (pos, col, idx) = self.data();
        let mesh = Mesh::new(&pos, Indices::U32(&idx))
            .unwrap()
            .with_colors(&col)
            .unwrap();
        let vp = Viewport::new(SCREEN.0, SCREEN.1, SubPixelBits::DEFAULT).unwrap();
        let vs = GouraudVs {
            mvp: Mat4::IDENTITY,
        };
        let mut cache = vec![PostVertex::<3>::EMPTY; mesh.vertex_count()];
        let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
        let state = RenderState::DEFAULT.with_cull(CullMode::None);
        let (zbuf, _) = render::<Depth16>(SCREEN, SCREEN, |t| {
            t.draw_source(&shaded, &GouraudFs, &state)
        });
        let (unsorted, _) = render::<NoDepth>(SCREEN, SCREEN, |t| {
            t.draw_source(&shaded, &GouraudFs, &state)
        });
        let painted = KEYS
            .iter()
            .map(|&key| {
                let mut entries = vec![SortEntry::EMPTY; self.tris.len()];
                let sorted =
                    SortedMesh::sort(&vp, &shaded, CullMode::None, key, &mut entries).unwrap();
                let order = sorted
                    .entries()
                    .iter()
                    .map(|e| e.triangle() as usize)
                    .collect();
                let (frame, _) = render::<NoDepth>(SCREEN, (SCREEN.0, 16), |t| {
                    t.draw_source(&sorted, &GouraudFs, &state)
                });
                (frame, order)
            })
            .collect();
        (zbuf, painted, unsorted)
    }

    /// For pixel `(i, j)`: the triangles covering its centre, with their depth there.
    fn covering(&self, i: i32, j: i32) -> Vec<(usize, f64)> {
        let (px, py) = (2 * i as i64 + 1, 2 * j as i64 + 1);
        let mut out = Vec::new();
        for (t, (v, _)) in self.tris.iter().enumerate() {
            let e = |a: V, b: V| {
                (2 * (b.0 - a.0) as i64) * (py - 2 * a.1 as i64)
                    - (2 * (b.1 - a.1) as i64) * (px - 2 * a.0 as i64)
            };
            let es = [e(v[0], v[1]), e(v[1], v[2]), e(v[2], v[0])];
            assert!(
                es.iter().all(|&e| e != 0),
                "centre ({i}, {j}) on an edge of {t}"
            );
            if es.iter().all(|&e| e > 0) || es.iter().all(|&e| e < 0) {
                // Barycentric interpolation of z at the centre.
                let (x, y) = (px as f64 / 2.0, py as f64 / 2.0);
                let [a, b, c] = v.map(|p| (p.0 as f64, p.1 as f64, p.2 as f64 / 256.0));
                let area = (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
                let wb = ((x - a.0) * (c.1 - a.1) - (c.0 - a.0) * (y - a.1)) / area;
                let wc = ((b.0 - a.0) * (y - a.1) - (x - a.0) * (b.1 - a.1)) / area;
                out.push((t, a.2 + wb * (b.2 - a.2) + wc * (c.2 - a.2)));
            }
        }
        out
    }

    /// The reference z-buffer image: the nearest covering triangle's colour (decisions closer
    /// than `2^-10` in `z` are rejected as ambiguous).
    fn reference_zbuffer(&self) -> Vec<Rgb888> {
        self.pixels(|cov| {
            let mut cov = cov.to_vec();
            cov.sort_by(|a, b| a.1.total_cmp(&b.1));
            if let [first, second, ..] = cov[..] {
                assert!(second.1 - first.1 > 1.0 / 1024.0, "ambiguous depth");
            }
            cov.first().map(|c| c.0)
        })
    }

    /// The reference painter's image for draw order `order`: the last covering triangle.
    fn reference_painter(&self, order: &[usize]) -> Vec<Rgb888> {
        self.pixels(|cov| {
            order
                .iter()
                .rev()
                .find(|t| cov.iter().any(|c| c.0 == **t))
                .copied()
        })
    }

    fn pixels(&self, pick: impl Fn(&[(usize, f64)]) -> Option<usize>) -> Vec<Rgb888> {
        let mut out = Vec::new();
        for j in 0..SCREEN.1 as i32 {
            for i in 0..SCREEN.0 as i32 {
                out.push(pick(&self.covering(i, j)).map_or(Rgb888::BLACK, |t| self.tris[t].1));
            }
        }
        out
    }

    /// Renders, checks both images against the reference, and returns the exact number of
    /// wrong pixels of the sorted painter per key, and of the unsorted (mesh order) painter.
    fn wrong_pixels(&self) -> ([usize; 3], usize) {
        let (zbuf, painted, unsorted) = self.render();
        let zref = self.reference_zbuffer();
        assert_eq!(wrong(&zbuf, &zref), 0, "z-buffer against the reference");
        let mesh_order: Vec<usize> = (0..self.tris.len()).collect();
        assert_eq!(wrong(&unsorted, &self.reference_painter(&mesh_order)), 0);
        let mut out = [0; 3];
        for (k, (frame, order)) in painted.iter().enumerate() {
            assert_eq!(
                wrong(frame, &self.reference_painter(order)),
                0,
                "{:?}",
                KEYS[k]
            );
            out[k] = wrong(frame, &zbuf);
        }
        (out, wrong(&unsorted, &zbuf))
    }
}

const RED: Rgb888 = Rgb888::RED;
const GREEN: Rgb888 = Rgb888::GREEN;
const BLUE: Rgb888 = Rgb888::BLUE;
const WHITE: Rgb888 = Rgb888::WHITE;

/// Three quads at constant depths, overlapping on screen, listed near first. Sorted, the
/// painter is exact with every key except `CentroidW` (orthographic: every key ties, so the
/// order stays the mesh order, near first). Unsorted it is wrong wherever a farther quad is
/// drawn over a nearer one: with A = [8,40)x[8,39) (near), B = [20,52)x[16,47), C =
/// [30,60)x[4,35) (far), that is C∩(A∪B) plus (A∩B) outside C:
/// `|C∩A| + |C∩B| - |C∩A∩B| + |A∩B| - |A∩B∩C|` = 10·27 + 22·19 - 10·19 + 20·23 - 10·19 = 768.
#[test]
fn separated_quads_painter_equals_zbuffer() {
    let mut s = Scene::default();
    s.quad(8, 8, 40, 39, |_, _| -128, RED)
        .quad(20, 16, 52, 47, |_, _| 0, GREEN)
        .quad(30, 4, 60, 35, |_, _| 128, BLUE);
    let (sorted, unsorted) = s.wrong_pixels();
    assert_eq!(sorted, [0, 0, 768]);
    assert_eq!(unsorted, 768);
}

/// Two intersecting triangles: no order is right. A covers `[4,60)x[4,59)` at `z = 0`; B has
/// corners (8,8), (56,8), (8,57) and `z = -0.5 + (x - 8)/48`, so it is in front of A at
/// pixel columns 8..=31 and behind it at 32..=55. Its centroid key (depth 5/12) is nearer than
/// A's (1/2), so it is painted last and wrongly covers A at columns 32..=55; its farthest
/// vertex (3/4) is farther, so with that key it is painted first and A wrongly covers it at
/// columns 8..=31. Column `i` of B holds `ceil(49·(55.5 - i)/48 - 0.5)` pixel centres:
/// 300 of them in columns 32..=55, 876 in 8..=31 (1,176 in all).
#[test]
fn intersecting_triangles_are_wrong_in_any_order() {
    let mut s = Scene::default();
    s.quad(4, 4, 60, 59, |_, _| 0, RED)
        .tri([(8, 8, -128), (56, 8, 128), (8, 57, -128)], GREEN);
    let (sorted, unsorted) = s.wrong_pixels();
    // CentroidW ties (w = 1): mesh order, B last, like Centroid.
    assert_eq!(sorted, [300, 876, 300]);
    assert_eq!(unsorted, 300);
    let per_column = |i: i32| (49.0 * (55.5 - i as f64) / 48.0 - 0.5).ceil() as usize;
    assert_eq!((32..=55).map(per_column).sum::<usize>(), 300);
    assert_eq!((8..=31).map(per_column).sum::<usize>(), 876);
}

/// A cyclic overlap of four tilted bars (a pinwheel: P over Q at the top right, Q over R at the
/// bottom right, R over S at the bottom left, S over P at the top left; no two intersect). Some
/// bar must be painted before one it covers, so every order is wrong somewhere. Each corner
/// square is 11x11 = 121 pixels. `Farthest` (every bar's far triangle first) and the mesh order
/// get three of the four squares wrong (363 pixels); `Centroid` splits each bar into its
/// triangles (keys `1/2 ± 1/12`) and gets 106 pixels wrong, parts of the squares on either side
/// of the bars' diagonals (counts from the reference, which the renderer matches pixel for
/// pixel).
#[test]
fn cyclic_overlap_is_wrong_in_any_order() {
    let mut s = Scene::default();
    // z in 1/256 units, linear along each bar from +128 (far end) to -128 (near end).
    s.quad(4, 8, 48, 19, |x, _| if x == 4 { 128 } else { -128 }, RED)
        .quad(37, 4, 48, 48, |_, y| if y == 4 { 128 } else { -128 }, GREEN)
        .quad(8, 37, 52, 48, |x, _| if x == 8 { -128 } else { 128 }, BLUE)
        .quad(8, 4, 19, 52, |_, y| if y == 4 { -128 } else { 128 }, WHITE);
    let (sorted, unsorted) = s.wrong_pixels();
    assert_eq!(sorted, [106, 363, 363]);
    assert_eq!(unsorted, 363);
}

/// A correct order exists, but a per-triangle key does not find it: the long triangle L reaches
/// from near (apex at the left, `z = -0.75`) to far (`z = 0.75` at the right); a small quad S
/// (6x7 = 42 pixels, `z = 0`) lies behind L's near part. L's centroid (`z = 0.25`) and its
/// farthest vertex are both farther than S, so L is painted first and S shows through: all 42
/// pixels of S are wrong. `CentroidW` ties and keeps the mesh order (S first): right by luck.
#[test]
fn long_triangle_is_misordered_by_its_key() {
    let mut s = Scene::default();
    s.quad(10, 22, 16, 29, |_, _| 0, GREEN)
        .tri([(2, 24, -192), (62, 2, 192), (62, 62, 192)], RED);
    let (sorted, unsorted) = s.wrong_pixels();
    assert_eq!(sorted, [42, 42, 0]);
    assert_eq!(unsorted, 0);
}

/// The painter's mode really uses no depth RAM: the renderer counts colour bytes only.
#[test]
fn no_depth_uses_zero_depth_bytes() {
    let (_, stats) = render::<NoDepth>(S1, (S1.0, 16), |_| {});
    assert_eq!(
        stats.buffer_bytes,
        320 * 16 * core::mem::size_of::<Rgb888>()
    );
    let (_, stats) = render::<Depth16>(S1, (S1.0, 16), |_| {});
    assert_eq!(
        stats.buffer_bytes,
        320 * 16 * (core::mem::size_of::<Rgb888>() + 2)
    );
}
