//! Shared helpers for the integration tests: a clip-space vertex source, render helpers that
//! go through [`StrictTarget`], a brute-force reference rasterizer and a small deterministic RNG.
//!
//! # The reference
//!
//! The reference is written from the conventions, not from the library's code:
//!
//! - clip only against near (`z >= -w`), eye (`w >= 2^-16`) and far (`z <= w`), in exact integer
//!   arithmetic: a new vertex is accepted only when it is *exactly* representable in Q16.16, so
//!   the library's rounding of clipped vertices cannot differ from it ([`NotExact`] otherwise);
//! - project: `screen_x = (x/w + 1)/2 · W`, `screen_y = (1 - y/w)/2 · H` (y down), snapped to
//!   `2^-s` pixel with round-half-up, computed exactly in `i128`;
//! - fan-triangulate the polygon from its first vertex, cull on the snapped signed area
//!   (front = counter-clockwise in NDC = negative area with y down);
//! - evaluate the three edge functions at *every* pixel centre `(i + 0.5, j + 0.5)` of the
//!   screen: inside when `E > 0`, or `E == 0` on a top (`dy == 0 && dx > 0`) or left (`dy < 0`)
//!   edge of the clockwise-on-screen orientation.
//!
//! The library does not clip inside the guard band (`|x|, |y| <= K·w`, `K = 16384 / size`);
//! the reference does not clip against it at all. For triangles that do cross the guard band,
//! [`reference`] checks the premise that makes both agree: every vertex the guard planes create
//! is exact and every vertex involved projects without rounding, so the guard-clipped polygon
//! projects onto exactly the same lines.
#![allow(dead_code)]

pub mod exact;
pub mod hard;

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::StrictTarget;
use fixel::math::Vec3;
use fixel::mesh::VertexAttributes;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::ClipVertex;
use fixel::pipeline::{
    CullMode, Depth16, DepthState, DepthTest, RenderState, Renderer, Stats, SubPixelBits, Viewport,
};
use fixel::prelude::*;
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};

/// One Q16.16 unit.
pub const ONE: i64 = 1 << 16;

/// A clip-space position as raw Q16.16 integers `[x, y, z, w]`.
pub type Clip = [i64; 4];

/// A test clip position (raw Q16.16 in `i64`, `|c| < 2^47`: clip coordinates below `2^31`) as
/// the library's Q32.32 [`ClipPosition`], exactly.
pub fn clip_position(p: Clip) -> fixel::math::ClipPosition {
    assert!(
        p.iter().all(|c| c.unsigned_abs() < 1 << 47),
        "clip coordinate {p:?} beyond 2^31"
    );
    fixel::math::ClipPosition::from_bits(p.map(|c| c << 16)).unwrap()
}

/// Screen size and snapping precision of a test.
#[derive(Debug, Clone, Copy)]
pub struct Screen {
    pub w: u32,
    pub h: u32,
    pub s: u8,
}

impl Screen {
    pub const fn new(w: u32, h: u32, s: u8) -> Screen {
        Screen { w, h, s }
    }
    pub fn viewport(&self) -> Viewport {
        Viewport::new(self.w, self.h, SubPixelBits::new(self.s).unwrap()).unwrap()
    }
    pub fn pixels(&self) -> usize {
        (self.w * self.h) as usize
    }
    /// Guard-band factors from the documented formula `K = floor(16384 / size)`.
    pub fn guard(&self) -> (i64, i64) {
        (16384 / self.w as i64, 16384 / self.h as i64)
    }
    /// The w = 1 clip position of the screen point `(x8, y8)` given in 1/256 pixel, scaled by
    /// `w` (raw) and rounded to the nearest raw unit.
    pub fn clip_at(&self, x8: i64, y8: i64, w: i64) -> Clip {
        let rd = |n: i128, d: i128| (2 * n + d).div_euclid(2 * d) as i64;
        // x/w = 2·x8/(256·W) - 1, y/w = 1 - 2·y8/(256·H)
        let x = rd(
            (2 * x8 as i128 - 256 * self.w as i128) * w as i128,
            256 * self.w as i128,
        );
        let y = rd(
            (256 * self.h as i128 - 2 * y8 as i128) * w as i128,
            256 * self.h as i128,
        );
        [x, y, 0, w]
    }
}

/// A list of clip-space vertices and triangles, fed straight into the post-transform stage.
#[derive(Debug, Clone, Default)]
pub struct ClipSource {
    pub verts: Vec<Clip>,
    pub tris: Vec<[u32; 3]>,
}

impl ClipSource {
    pub fn triangle(tri: [Clip; 3]) -> ClipSource {
        ClipSource {
            verts: tri.to_vec(),
            tris: vec![[0, 1, 2]],
        }
    }
    pub fn only(&self, t: usize) -> ClipSource {
        ClipSource::triangle(self.tris[t].map(|i| self.verts[i as usize]))
    }
    pub fn tri(&self, t: usize) -> [Clip; 3] {
        self.tris[t].map(|i| self.verts[i as usize])
    }
}

/// A vertex shader that looks its output up in a table: vertex `i` of the mesh has position
/// `(i, 0, 0)` (raw bits) and is shaded to the clip position `table[i]`. This feeds arbitrary
/// clip-space vertices through the public mesh / vertex-shader path.
pub struct ClipTable<'a>(pub &'a [Clip]);

impl VertexShader<0> for ClipTable<'_> {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<0>> {
        let p = self.0.get(v.position.x.to_bits() as usize)?;
        Some(ClipVertex {
            position: clip_position(*p),
            varyings: [],
        })
    }
}

/// Depth test off (always pass, no write), so coverage is all that is measured.
pub fn coverage_state(cull: CullMode) -> RenderState {
    RenderState::DEFAULT
        .with_cull(cull)
        .with_depth(DepthState::new(DepthTest::Always, false))
}

/// Renders `src` in white on black through a [`StrictTarget`] (which fails on overdraw,
/// out-of-bounds and per-pixel flushes) and returns the covered pixels and the stats.
pub fn render_coverage(
    scr: Screen,
    tile: (u32, u32),
    src: &ClipSource,
    cull: CullMode,
) -> (Vec<bool>, Stats) {
    let n = (tile.0 * tile.1) as usize;
    let mut color = vec![Rgb888::BLACK; n];
    let mut depth = vec![0u16; n];
    let mut r = Renderer::<Rgb888, Depth16>::new(
        scr.viewport(),
        Size::new(tile.0, tile.1),
        &mut color,
        &mut depth,
    )
    .unwrap();
    let mut target = StrictTarget::<Rgb888>::new(scr.w, scr.h);
    let state = coverage_state(cull);
    let fs = ConstantColor(Rgb888::WHITE);
    let ids: Vec<Vec3> = (0..src.verts.len() as i32)
        .map(|i| Vec3::from_bits(i, 0, 0))
        .collect();
    let mesh = Mesh::new(&ids, Indices::U32(&src.tris)).unwrap();
    let vs = ClipTable(&src.verts);
    r.render(&mut target, |t| t.draw(&mesh, &vs, &fs, &state))
        .unwrap();
    assert!(target.complete(), "some pixel was never flushed");
    let cov: Vec<bool> = target
        .frame
        .pixels()
        .iter()
        .map(|c| {
            assert!(*c == Rgb888::WHITE || *c == Rgb888::BLACK, "colour {c:?}");
            *c == Rgb888::WHITE
        })
        .collect();
    (cov, *r.stats())
}

/// Renders every triangle of `src` on its own and adds up the hits per pixel.
pub fn hits_per_triangle(scr: Screen, src: &ClipSource, cull: CullMode) -> Vec<Vec<bool>> {
    (0..src.tris.len())
        .map(|t| render_coverage(scr, (scr.w, scr.h), &src.only(t), cull).0)
        .collect()
}

pub fn sum_hits(covs: &[Vec<bool>]) -> Vec<u32> {
    let mut out = vec![0u32; covs[0].len()];
    for c in covs {
        for (o, &b) in out.iter_mut().zip(c) {
            *o += b as u32;
        }
    }
    out
}

/// Fails with the first few differing pixels.
pub fn assert_same_coverage(scr: Screen, got: &[bool], want: &[u32], what: &str) {
    let diff: Vec<(u32, u32, bool, u32)> = (0..scr.pixels())
        .filter(|&i| got[i] != (want[i] > 0))
        .map(|i| (i as u32 % scr.w, i as u32 / scr.w, got[i], want[i]))
        .collect();
    assert!(
        diff.is_empty(),
        "{what}: {} pixels differ from the reference, (x, y, drawn, reference hits): {:?}",
        diff.len(),
        &diff[..diff.len().min(12)]
    );
}

// ---------------------------------------------------------------------------------------------
// Reference rasterizer.

/// A clipped vertex (or a projection) would need rounding: the test case is not exact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotExact;

/// Sutherland–Hodgman against one plane given by its signed distance (inside when `>= 0`),
/// exact: the intersection from the inside end `a` is `a + (b - a)·d_a/(d_a - d_b)`.
pub fn clip_plane(poly: &[Clip], dist: impl Fn(&Clip) -> i64) -> Result<Vec<Clip>, NotExact> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (dist(&a), dist(&b));
        if da >= 0 {
            out.push(a);
        }
        if (da >= 0) != (db >= 0) {
            let (a, b, da, db) = if da >= 0 {
                (a, b, da, db)
            } else {
                (b, a, db, da)
            };
            let mut p = [0i64; 4];
            for k in 0..4 {
                let num = (b[k] - a[k]) as i128 * da as i128;
                let den = (da - db) as i128;
                if num % den != 0 {
                    return Err(NotExact);
                }
                p[k] = a[k] + (num / den) as i64;
            }
            out.push(p);
        }
    }
    if out.len() < 3 {
        out.clear();
    }
    Ok(out)
}

/// Clips against near, eye (`w >= 1` raw) and far, exactly.
pub fn clip_view_depth(tri: [Clip; 3]) -> Result<Vec<Clip>, NotExact> {
    let p = clip_plane(&tri, |v| v[2] + v[3])?;
    let p = clip_plane(&p, |v| v[3] - 1)?;
    clip_plane(&p, |v| v[3] - v[2])
}

/// Snapped screen position in half sub-pixel units (`2^-(s+1)` pixel), and whether the
/// snap was exact (no rounding).
pub fn snap(scr: Screen, v: &Clip) -> ([i128; 2], bool) {
    let (x, y, w) = (v[0] as i128, v[1] as i128, v[3] as i128);
    assert!(w > 0);
    let f = 1i128 << scr.s;
    // round_half_up(n / d) = floor((2n + d) / 2d)
    let nx = (x + w) * scr.w as i128 * f;
    let ny = (w - y) * scr.h as i128 * f;
    let d = 2 * w;
    let sx = (2 * nx + d).div_euclid(2 * d);
    let sy = (2 * ny + d).div_euclid(2 * d);
    ([2 * sx, 2 * sy], nx % d == 0 && ny % d == 0)
}

/// Adds to `hits` the pixel centres covered by the snapped triangle `v` (half sub-pixel units).
pub fn raster_ref(scr: Screen, v: [[i128; 2]; 3], cull: CullMode, hits: &mut [u32]) {
    let [a, mut b, mut c] = v;
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    if area == 0 {
        return;
    }
    let front = area < 0;
    if (cull == CullMode::Back && !front) || (cull == CullMode::Front && front) {
        return;
    }
    if front {
        std::mem::swap(&mut b, &mut c);
    }
    let edges = [(a, b), (b, c), (c, a)];
    let unit = 1i128 << scr.s;
    for j in 0..scr.h as i128 {
        for i in 0..scr.w as i128 {
            let (px, py) = ((2 * i + 1) * unit, (2 * j + 1) * unit);
            let inside = edges.iter().all(|&(p, q)| {
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let e = dx * (py - p[1]) - dy * (px - p[0]);
                e > 0 || (e == 0 && (dy < 0 || (dy == 0 && dx > 0)))
            });
            if inside {
                hits[(j * scr.w as i128 + i) as usize] += 1;
            }
        }
    }
}

/// Reference hit count per pixel for one clip-space triangle.
pub fn reference(scr: Screen, tri: [Clip; 3], cull: CullMode) -> Result<Vec<u32>, NotExact> {
    let poly = clip_view_depth(tri)?;
    guard_premise(scr, &poly)?;
    let mut hits = vec![0u32; scr.pixels()];
    if poly.len() >= 3 {
        let s: Vec<[i128; 2]> = poly.iter().map(|v| snap(scr, v).0).collect();
        for k in 2..s.len() {
            raster_ref(scr, [s[0], s[k - 1], s[k]], cull, &mut hits);
        }
    }
    Ok(hits)
}

/// When the guard planes would cut `poly`, every vertex they create must be exact and every
/// vertex before and after must project without rounding: then the library's guard-clipped
/// polygon has the same snapped edges as the unclipped one, and covers the same pixel centres.
pub fn guard_premise(scr: Screen, poly: &[Clip]) -> Result<(), NotExact> {
    let (kx, ky) = scr.guard();
    let mut p = poly.to_vec();
    p = clip_plane(&p, |v| kx * v[3] + v[0])?;
    p = clip_plane(&p, |v| kx * v[3] - v[0])?;
    p = clip_plane(&p, |v| ky * v[3] + v[1])?;
    p = clip_plane(&p, |v| ky * v[3] - v[1])?;
    let cut = p.len() != poly.len() || p.iter().zip(poly).any(|(a, b)| a != b);
    if cut && !poly.iter().chain(p.iter()).all(|v| snap(scr, v).1) {
        return Err(NotExact);
    }
    Ok(())
}

/// The pixel centres `p` for which `p + (ε, ε²)` lies inside the open convex polygon `poly`
/// (screen positions in half sub-pixel units, either orientation). This is the top-left rule
/// stated without triangles: any exact partition of `poly` into triangles must hit exactly
/// these pixels, each once.
pub fn convex_polygon_cover(scr: Screen, poly: &[[i128; 2]]) -> Vec<u32> {
    let n = poly.len();
    let mut area2 = 0i128;
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        area2 += p[0] * q[1] - q[0] * p[1];
    }
    assert!(area2 != 0);
    let sign = area2.signum(); // > 0: clockwise on screen (y down)
    let unit = 1i128 << scr.s;
    let mut out = vec![0u32; scr.pixels()];
    for j in 0..scr.h as i128 {
        for i in 0..scr.w as i128 {
            let (px, py) = ((2 * i + 1) * unit, (2 * j + 1) * unit);
            let inside = (0..n).all(|k| {
                let (p, q) = (poly[k], poly[(k + 1) % n]);
                let (dx, dy) = ((q[0] - p[0]) * sign, (q[1] - p[1]) * sign);
                let e = dx * (py - p[1]) - dy * (px - p[0]);
                // E(p + δ) = E(p) + dx·ε² - dy·ε for δ = (ε, ε²), ε → 0+.
                e > 0 || (e == 0 && (-dy > 0 || (dy == 0 && dx > 0)))
            });
            out[(j * scr.w as i128 + i) as usize] = inside as u32;
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Deterministic randomness (SplitMix64).

pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `lo..=hi`.
    pub fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as i64
    }
    pub fn coin(&mut self) -> bool {
        self.next_u64() & 1 == 1
    }
    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.range(0, xs.len() as i64 - 1) as usize]
    }
}

// ---------------------------------------------------------------------------------------------
// The S1 scene.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    Flat,
    Gouraud,
}

/// Renders S1 frame 0 at `w x h` (colour `C`, depth `D`, back-face culling, depth less +
/// write, cleared to black) with `tw x th` tiles into `target`.
pub fn render_s1<C, D, T>(
    target: &mut T,
    (w, h): (u32, u32),
    (tw, th): (u32, u32),
    shading: Shading,
) -> Result<Stats, T::Error>
where
    C: embedded_graphics_core::pixelcolor::PixelColor + Default + From<Rgb888>,
    D: fixel::pipeline::DepthFormat,
    T: embedded_graphics_core::draw_target::DrawTarget<Color = C>,
{
    use fixel::scenes::{s1_mvp, sphere_mesh, S1_FLAT_COLOR};
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let n = (tw * th) as usize;
    let mut color = vec![C::from(Rgb888::BLACK); n];
    let mut depth = vec![D::CLEAR; n];
    let mut r = Renderer::<C, D>::new(vp, Size::new(tw, th), &mut color, &mut depth).unwrap();
    let mesh = sphere_mesh().unwrap();
    let mvp = s1_mvp(0, w, h).unwrap();
    let state = RenderState::default();
    match shading {
        Shading::Flat => {
            let (vs, fs) = (TransformVs { mvp }, ConstantColor(C::from(S1_FLAT_COLOR)));
            r.render(target, |t| t.draw(&mesh, &vs, &fs, &state))?
        }
        Shading::Gouraud => {
            let vs = GouraudVs { mvp };
            r.render(target, |t| t.draw(&mesh, &vs, &GouraudFs, &state))?
        }
    }
    Ok(*r.stats())
}

/// S1 frame 0 at 320x240, Rgb888, Depth16, in one full-screen tile.
pub fn s1_full(shading: Shading) -> (fixel::host::FrameBuffer<Rgb888>, Stats) {
    let mut fb = fixel::host::FrameBuffer::new(320, 240);
    let stats = render_s1::<Rgb888, Depth16, _>(&mut fb, (320, 240), (320, 240), shading)
        .unwrap_or_else(|e| panic!("render: {e:?}"));
    (fb, stats)
}
