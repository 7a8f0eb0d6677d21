//! Shadow mapping: a floor quad and an occluder above it, lit by a directional light.
//!
//! The scene: a floor at `y = 0` over `x, z ∈ [-2.5, 2.5]` (facing up), an occluder (a unit
//! quad at `y = 1`, or a closed box `[-0.5, 0.5] x [1, 1.5] x [-0.5, 0.5]`), bounds a sphere of
//! radius 4 at the origin, so that a 128² map has texels of exactly `1/16` world unit when
//! the light is vertical (the matrix is then exact: entries 0, ±1/4).
//!
//! The references are analytic (`f64`): a floor point is *clearly lit* when the ray from it
//! toward the light misses the occluder grown by a margin `m`, *clearly shadowed* when the ray
//! hits the occluder shrunk by `m`; `m = √2 (k + 1)` texels, `k` the filter's reach (0.5
//! nearest, 1 for 2x2, 1.5 for 3x3), so that every tap of a clearly lit point sees no occluder
//! texel and every tap of a clearly shadowed one does. Points between are the penumbra.

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4, Mat4F, Scalar, Vec3};
use fixel::mesh::{Indices, Mesh, VertexAttributes};
use fixel::pipeline::{
    ClipVertex, CullMode, Depth16, RenderState, Renderer, SubPixelBits, Viewport,
};
use fixel::prelude::*;
use fixel::shade::perspective::{with_clip_w, Exact, PerspectiveFs};
use fixel::shade::shadow::{
    LightSpace, Pcf2x2, Pcf3x3, ShadowBias, ShadowError, ShadowFilter, ShadowMap, ShadowStats,
    ShadowView, SingleTap, CLEAR,
};

const SIZE: u32 = 128;

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn v3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::from_f32(x as f32, y as f32, z as f32).unwrap()
}

/// A quad `a b c d` (counter-clockwise seen from where it faces) as two triangles.
fn quad_mesh(corners: [[f64; 3]; 4]) -> Mesh<'static> {
    let pos = leak(corners.iter().map(|c| v3(c[0], c[1], c[2])).collect());
    let tri: &'static [[u16; 3]] = leak(vec![[0, 1, 2], [0, 2, 3]]);
    Mesh::new(pos, Indices::U16(tri)).unwrap()
}

/// The floor: `y = 0`, `|x|, |z| <= 2.5`, facing `+y`.
fn floor() -> Mesh<'static> {
    quad_mesh([
        [-2.5, 0.0, 2.5],
        [2.5, 0.0, 2.5],
        [2.5, 0.0, -2.5],
        [-2.5, 0.0, -2.5],
    ])
}

/// A unit quad at `y = 1` facing `+y`.
fn occluder_quad() -> Mesh<'static> {
    quad_mesh([
        [-0.5, 1.0, 0.5],
        [0.5, 1.0, 0.5],
        [0.5, 1.0, -0.5],
        [-0.5, 1.0, -0.5],
    ])
}

const BOX_MIN: [f64; 3] = [-0.5, 1.0, -0.5];
const BOX_MAX: [f64; 3] = [0.5, 1.5, 0.5];

/// A closed box, every face counter-clockwise seen from outside (checked).
fn box_mesh(min: [f64; 3], max: [f64; 3]) -> Mesh<'static> {
    let corner = |k: usize| [0, 1, 2].map(|a| if k >> a & 1 == 0 { min[a] } else { max[a] });
    let pos = leak(
        (0..8)
            .map(|k| {
                let c = corner(k);
                v3(c[0], c[1], c[2])
            })
            .collect(),
    );
    let mut tris = Vec::new();
    for axis in 0..3 {
        let (p, q) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2usize {
            let mut quad: Vec<usize> = [(0, 0), (1, 0), (1, 1), (0, 1)]
                .iter()
                .map(|&(bp, bq)| side << axis | bp << p | bq << q)
                .collect();
            let c: Vec<[f64; 3]> = quad.iter().map(|&k| corner(k)).collect();
            let e1 = [0, 1, 2].map(|i| c[1][i] - c[0][i]);
            let e2 = [0, 1, 2].map(|i| c[2][i] - c[0][i]);
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let outward = if side == 1 { 1.0 } else { -1.0 };
            if n[axis] * outward < 0.0 {
                quad.reverse();
            }
            tris.push([quad[0] as u16, quad[1] as u16, quad[2] as u16]);
            tris.push([quad[0] as u16, quad[2] as u16, quad[3] as u16]);
        }
    }
    Mesh::new(pos, Indices::U16(leak(tris))).unwrap()
}

/// Light travelling along `(sin a cos b, -cos a, sin a sin b)`.
fn direction(a: f64, b: f64) -> [f64; 3] {
    [a.sin() * b.cos(), -a.cos(), a.sin() * b.sin()]
}

fn light(a: f64, b: f64) -> LightSpace {
    let d = direction(a, b).map(|c| c as f32);
    LightSpace::directional_sphere(d, [0.0; 3], 4.0).unwrap()
}

/// `n·l` of the floor (`n = +y`) as the lead's shaders would compute it: Q16.16.
fn floor_cos(l: &LightSpace) -> Scalar {
    l.toward_light().y
}

/// The filter's reach `k` in texels (see the module docs of `fixel::shade::shadow`).
fn reach<F: ShadowFilter>() -> f64 {
    match F::REACH_Q8 {
        193 => 0.5,
        374 => 1.0,
        _ => 1.5,
    }
}

/// Does the ray `p + t·l` (`t > 0`) meet the box `min - g ..= max + g`?
fn ray_hits_box(p: [f64; 3], l: [f64; 3], min: [f64; 3], max: [f64; 3], g: f64) -> bool {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for i in 0..3 {
        let (lo, hi) = (min[i] - g, max[i] + g);
        if l[i].abs() < 1e-12 {
            if p[i] < lo || p[i] > hi {
                return false;
            }
        } else {
            let (a, b) = ((lo - p[i]) / l[i], (hi - p[i]) / l[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    t0 <= t1
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Truth {
    Lit,
    Shadowed,
    Penumbra,
}

fn truth(p: [f64; 3], toward: [f64; 3], margin: f64) -> Truth {
    if !ray_hits_box(p, toward, BOX_MIN, BOX_MAX, margin) {
        Truth::Lit
    } else if ray_hits_box(p, toward, BOX_MIN, BOX_MAX, -margin) {
        Truth::Shadowed
    } else {
        Truth::Penumbra
    }
}

/// Texel side in world units for the radius-4 sphere at 128².
const TEXEL: f64 = 8.0 / SIZE as f64;

fn margin<F: ShadowFilter>() -> f64 {
    2f64.sqrt() * (reach::<F>() + 1.0) * TEXEL
}

#[test]
fn occluder_shadows_the_floor_below_and_not_beside() {
    let sun = light(0.0, 0.0);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    for cull in [CullMode::None, CullMode::Front] {
        let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
        let caster = sun.caster(Mat4::IDENTITY);
        map.draw(&floor(), &caster, cull);
        map.draw(&box_mesh(BOX_MIN, BOX_MAX), &caster, cull);
        let c = floor_cos(&sun);
        let under = sun.lanes(v3(0.1, 0.0, -0.2));
        let beside = sun.lanes(v3(1.5, 0.0, 1.5));
        assert_eq!(map.visibility::<SingleTap>(&under, c), 0, "{cull:?}");
        assert_eq!(map.visibility::<Pcf2x2>(&under, c), 0, "{cull:?}");
        assert_eq!(map.visibility::<Pcf3x3>(&under, c), 0, "{cull:?}");
        assert_eq!(map.visibility::<SingleTap>(&beside, c), 255, "{cull:?}");
        assert_eq!(map.visibility::<Pcf2x2>(&beside, c), 255, "{cull:?}");
        assert_eq!(map.visibility::<Pcf3x3>(&beside, c), 255, "{cull:?}");
        // The box's top face is lit.
        let top = sun.lanes(v3(0.1, 1.5, -0.2));
        assert_eq!(map.visibility::<Pcf3x3>(&top, c), 255, "{cull:?}");
        // Facing away from the light: no light whatever the map says.
        assert_eq!(map.visibility::<SingleTap>(&beside, Scalar::ZERO), 0);
        assert_eq!(map.visibility::<SingleTap>(&beside, -Scalar::ONE), 0);
        // After the pass the map becomes a shared, copyable view with the same answers.
        let view = map.into_view();
        let copy = view;
        assert_eq!(view.visibility::<Pcf2x2>(&under, c), 0);
        assert_eq!(copy.visibility::<Pcf2x2>(&beside, c), 255);
    }
}

#[test]
fn texel_counter_is_exact() {
    let sun = light(0.0, 0.0);
    let caster = sun.caster(Mat4::IDENTITY);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
    assert_eq!(*map.stats(), ShadowStats::default());
    // Texel column i has its centre at world x = (i + 0.5)/16 - 4 (up to the extents'
    // widening for rounding, 2^-17·13 NDC, 0.006 texel here): the quad's x in
    // [-0.5, 0.5] covers the centres of columns 56..=71 (16), the floor's [-2.5, 2.5]
    // columns 24..=103 (80); rows alike.
    let quad = map.draw(&occluder_quad(), &caster, CullMode::None);
    assert_eq!(quad.texels_written, 16 * 16);
    assert_eq!(quad.texels_tested, 16 * 16);
    assert_eq!(quad.triangles_in, 2);
    assert_eq!(quad.triangles_rasterized, 2);
    // The floor behind it fails the depth test under the quad.
    let fl = map.draw(&floor(), &caster, CullMode::None);
    assert_eq!(fl.texels_tested, 80 * 80);
    assert_eq!(fl.texels_written, 80 * 80 - 16 * 16);
    assert_eq!(map.stats().texels_written, 80 * 80);
    let drawn = map.texels().iter().filter(|t| **t != CLEAR).count();
    assert_eq!(drawn, 80 * 80);
    // The floor is at the centre of the depth range: (0 + 1)/2 as a Depth16 value, exactly.
    assert_eq!(
        map.texel(24, 24),
        (((1u64 << 16) + (((1u64 << 31) * ((1 << 32) - 3 * (1 << 16))) >> 32)) >> 16) as u16
    );
    assert_eq!(map.texel(24, 24), 32767);
    assert_eq!(map.texel(23, 24), CLEAR);

    // Drawn the other way round, the quad overwrites the floor.
    map.clear();
    assert_eq!(*map.stats(), ShadowStats::default());
    assert_eq!(
        map.draw(&floor(), &caster, CullMode::None).texels_written,
        6400
    );
    assert_eq!(
        map.draw(&occluder_quad(), &caster, CullMode::None)
            .texels_written,
        256
    );
    assert_eq!(map.stats().texels_written, 6400 + 256);

    // No work: front-face culling removes the quad facing the light, and casters outside the
    // bounds fall outside the map.
    map.clear();
    let culled = map.draw(&occluder_quad(), &caster, CullMode::Front);
    assert_eq!(
        (
            culled.triangles_in,
            culled.triangles_rasterized,
            culled.texels_written
        ),
        (2, 0, 0)
    );
    let far = quad_mesh([
        [10.0, 1.0, 0.5],
        [11.0, 1.0, 0.5],
        [11.0, 1.0, -0.5],
        [10.0, 1.0, -0.5],
    ]);
    assert_eq!(map.draw(&far, &caster, CullMode::None).texels_written, 0);
    let empty = Mesh::new(&[], Indices::U16(&[])).unwrap();
    assert_eq!(
        map.draw(&empty, &caster, CullMode::None),
        ShadowStats::default()
    );
    assert_eq!(map.stats().texels_written, 0);
    assert!(map.texels().iter().all(|t| *t == CLEAR));
}

#[test]
fn flat_box_bounds_fill_the_map() {
    // The floor's own (flat) bounding box, lit from above: the floor is the whole map.
    let sun =
        LightSpace::directional_box([0.0, -1.0, 0.0], [-2.5, 0.0, -2.5], [2.5, 0.0, 2.5]).unwrap();
    let mut texels = vec![0u16; 100 * 100];
    let mut map = ShadowMap::new(&mut texels, 100, sun).unwrap();
    let s = map.draw(&floor(), &sun.caster(Mat4::IDENTITY), CullMode::None);
    assert_eq!(s.texels_written, 100 * 100);
    assert!(map.texels().iter().all(|t| *t == 32767));
    // Every floor point is lit (it compares against itself).
    for i in 0..50 {
        let x = -2.49 + i as f64 * 0.1;
        let l = sun.lanes(v3(x, 0.0, 0.37 * x));
        assert_eq!(map.visibility::<Pcf3x3>(&l, Scalar::ONE), 255);
    }
}

#[test]
fn box_bounds_are_fitted_tightly_in_the_lights_view() {
    // The corners of the box project inside the map and its depth range, and touch both ends
    // of the longer map axis (the square is the smallest one around them), also far from the
    // origin, where the rounding of the matrix entries matters most.
    let boxes = [
        ([-2.5f32, 0.0, -1.5], [2.5f32, 1.5, 1.5]),
        ([897.5f32, 5.0, -701.5], [902.5f32, 6.5, -698.5]),
    ];
    for (a, b, (min, max)) in [
        (0.0, 0.0),
        (0.3, 0.2),
        (0.8, 2.0),
        (1.2, -1.0),
        (1.5, 0.7),
        (3.0, 0.0),
    ]
    .into_iter()
    .flat_map(|(a, b)| boxes.map(|bx| (a, b, bx)))
    {
        let d = direction(a, b).map(|c| c as f32);
        let sun = LightSpace::directional_box(d, min, max).unwrap();
        let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
        for k in 0..8 {
            let c = [0, 1, 2].map(|i| if k >> i & 1 == 0 { min[i] } else { max[i] });
            let l = sun.lanes(Vec3::from_f32(c[0], c[1], c[2]).unwrap());
            for i in 0..3 {
                lo[i] = lo[i].min(l[i].to_bits());
                hi[i] = hi[i].max(l[i].to_bits());
            }
        }
        // Inside, and near the edges: the matrix entries are rounded to 2^-17, moving a
        // corner by up to e = 2^-17·(3·reach + 1) in NDC, and the extents are widened by e
        // (2^-16 of the map near the origin, 2% at 900 units).
        let reach = min
            .iter()
            .chain(max.iter())
            .fold(0f32, |m, c| m.max(c.abs())) as f64;
        let tol = (2.0 * (3.0 * reach + 1.0) / 131072.0 * (1 << 24) as f64) as i32 + 64;
        assert!(lo.iter().all(|v| *v >= 0) && hi.iter().all(|v| *v <= 1 << 24));
        let spans = [hi[0] - lo[0], hi[1] - lo[1]];
        assert!(
            spans.iter().any(|s| (s - (1 << 24)).abs() <= tol),
            "{a} {b}: {spans:?}"
        );
        // Depth: the range is the box's, widened by 1/64 each way, so the corners stay
        // 2^24·(1/130) from its ends.
        assert!(
            lo[2] > (1 << 24) / 131 && hi[2] < (1 << 24) - (1 << 24) / 131,
            "{a} {b}"
        );
    }
}

#[test]
fn pcf_penumbra_is_strictly_between() {
    let sun = light(0.0, 0.0);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
    let caster = sun.caster(Mat4::IDENTITY);
    map.draw(&floor(), &caster, CullMode::None);
    map.draw(&occluder_quad(), &caster, CullMode::None);
    let c = floor_cos(&sun);
    // Column 56 starts at x = -0.5 (the quad's edge, up to the extents' widening of 2^-17·13
    // NDC): a sample exactly on the boundary between columns 55 (floor) and 56 (under the
    // quad), half-way down the map, on the floor's depth.
    let floor_depth = sun.lanes(v3(-0.5, 0.0, 0.0))[2];
    let edge = [
        Scalar::from_bits(56 << 17),
        Scalar::from_bits(64 << 17),
        floor_depth,
    ];
    assert_eq!(map.visibility::<SingleTap>(&edge, c), 0);
    // The 2x2 filter weighs both columns by one half.
    assert_eq!(map.visibility::<Pcf2x2>(&edge, c), 128);
    // 3 of 9 taps lit.
    assert_eq!(map.visibility::<Pcf3x3>(&edge, c), 85);
    // Across the edge, from column 57 outwards to column 55 in steps of 1/32 texel: the 2x2
    // filter rises monotonically from 0 to 255, strictly between exactly when the sample is
    // strictly between the centres of columns 55 and 56 (steps 17 to 47).
    let mut last = 0;
    let mut between = 0;
    for k in 0..=64 {
        let u = Scalar::from_bits((57 * 32 - k) << 12);
        let v = map.visibility::<Pcf2x2>(&[u, edge[1], edge[2]], c);
        assert!(v >= last, "{k}: {v} after {last}");
        between += (v > 0 && v < 255) as u32;
        last = v;
    }
    assert_eq!(last, 255);
    assert_eq!(between, 31);
}

/// Counts floor samples on a dense grid where the map disagrees with the analytic truth:
/// `(clearly lit but not 255, clearly shadowed but not 0, lit count, shadowed count)`.
fn floor_errors<F: ShadowFilter>(
    map: &ShadowMap<'_>,
    sun: &LightSpace,
    toward: [f64; 3],
    with_box: bool,
) -> (u32, u32, u32, u32) {
    let c = floor_cos(sun);
    let m = margin::<F>();
    let (mut bad_lit, mut bad_shadow, mut lit, mut shadowed) = (0, 0, 0, 0);
    let n = 240;
    for i in 0..n {
        for j in 0..n {
            let x = -2.45 + 4.9 * (i as f64 + 0.37) / n as f64;
            let z = -2.45 + 4.9 * (j as f64 + 0.61) / n as f64;
            let t = if with_box {
                truth([x, 0.0, z], toward, m)
            } else {
                Truth::Lit
            };
            let v = map.visibility::<F>(&sun.lanes(v3(x, 0.0, z)), c);
            match t {
                Truth::Lit => {
                    lit += 1;
                    bad_lit += (v != 255) as u32;
                }
                Truth::Shadowed => {
                    shadowed += 1;
                    bad_shadow += (v != 0) as u32;
                }
                Truth::Penumbra => {}
            }
        }
    }
    (bad_lit, bad_shadow, lit, shadowed)
}

const ANGLES: [f64; 6] = [0.0, 0.35, 0.7, 1.05, 1.3, 1.45];

#[test]
fn no_acne_on_a_lit_floor_with_the_default_bias() {
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut acne = Vec::new();
    for a in ANGLES {
        let sun = light(a, 0.6);
        let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
        map.draw(&floor(), &sun.caster(Mat4::IDENTITY), CullMode::None);
        let t = direction(a, 0.6).map(|c| -c);
        assert_eq!(
            floor_errors::<SingleTap>(&map, &sun, t, false).0,
            0,
            "nearest {a}"
        );
        assert_eq!(floor_errors::<Pcf2x2>(&map, &sun, t, false).0, 0, "2x2 {a}");
        assert_eq!(floor_errors::<Pcf3x3>(&map, &sun, t, false).0, 0, "3x3 {a}");
        if a > 0.5 {
            // The test can fail: without bias, or without its slope term, the floor shadows
            // itself.
            map.set_bias(ShadowBias::NONE);
            let none = floor_errors::<SingleTap>(&map, &sun, t, false).0;
            map.set_bias(ShadowBias {
                slope: 0,
                ..ShadowBias::DEFAULT
            });
            let no_slope = floor_errors::<Pcf2x2>(&map, &sun, t, false).0;
            acne.push((a, none, no_slope));
        }
    }
    // Lit floor points drawn in shadow with no bias (nearest) and with no slope term (2x2).
    assert_eq!(
        acne,
        [
            (0.7, 28_733, 56_755),
            (1.05, 28_765, 56_997),
            (1.3, 28_700, 56_597),
            (1.45, 28_202, 54_663)
        ]
    );
}

#[test]
fn box_shadow_matches_the_analytic_shadow() {
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    for a in ANGLES {
        for cull in [CullMode::None, CullMode::Front] {
            let sun = light(a, 0.6);
            let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
            let caster = sun.caster(Mat4::IDENTITY);
            map.draw(&floor(), &caster, cull);
            map.draw(&box_mesh(BOX_MIN, BOX_MAX), &caster, cull);
            let t = direction(a, 0.6).map(|c| -c);
            for (name, (bl, bs, lit, sh)) in [
                ("nearest", floor_errors::<SingleTap>(&map, &sun, t, true)),
                ("2x2", floor_errors::<Pcf2x2>(&map, &sun, t, true)),
                ("3x3", floor_errors::<Pcf3x3>(&map, &sun, t, true)),
            ] {
                assert_eq!((bl, bs), (0, 0), "{name} {a} {cull:?}");
                // Not vacuous: both kinds of points are there in numbers (at the lowest
                // suns the shadow falls beyond the floor).
                assert!(
                    lit > 30_000 && (a > 1.1 || sh > 300),
                    "{name} {a}: {lit} {sh}"
                );
            }
        }
    }
}

#[test]
fn front_culling_needs_no_bias_on_closed_casters() {
    // The box's lit faces compare against its back faces: lit even without any bias, while
    // with both faces in the map the same samples show acne. The samples keep 0.15 units
    // (over 1.5 texels in the map) from the faces' edges: at the silhouette a lit face meets a
    // back face at the same depth, and there front-face culling alone does not help.
    let a = 0.9;
    let (lo, hi) = ([-0.5, 1.0, -0.5], [0.5, 2.0, 0.5]);
    let sun = light(a, 0.6);
    let toward = direction(a, 0.6).map(|c| -c);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut acne = [0u32; 2];
    for (k, cull) in [CullMode::Front, CullMode::None].into_iter().enumerate() {
        let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
        map.draw(&box_mesh(lo, hi), &sun.caster(Mat4::IDENTITY), cull);
        map.set_bias(ShadowBias::NONE);
        // Samples on the top face and on the two side faces that face the light.
        let n = 60;
        for i in 0..n {
            for j in 0..n {
                let (s, t) = (
                    (i as f64 + 0.5) / n as f64 - 0.5,
                    (j as f64 + 0.5) / n as f64 - 0.5,
                );
                let faces = [
                    ([s * 0.7, 2.0, t * 0.7], [0.0, 1.0, 0.0]),
                    ([-0.5, 1.5 + t * 0.7, s * 0.7], [-1.0, 0.0, 0.0]),
                    ([s * 0.7, 1.5 + t * 0.7, -0.5], [0.0, 0.0, -1.0]),
                ];
                for (p, nrm) in faces {
                    let c = nrm[0] * toward[0] + nrm[1] * toward[1] + nrm[2] * toward[2];
                    assert!(c > 0.1, "{nrm:?} faces the light");
                    let l = sun.lanes(v3(p[0], p[1], p[2]));
                    let v = map.visibility::<SingleTap>(&l, Scalar::from_num(c));
                    acne[k] += (v != 255) as u32;
                }
            }
        }
    }
    assert_eq!(acne, [0, 5_468]);
}

#[test]
fn banded_map_equals_the_full_map() {
    let sun = light(0.7, 0.6);
    let caster = sun.caster(Mat4::IDENTITY);
    let (fl, bx) = (floor(), box_mesh(BOX_MIN, BOX_MAX));
    let mut full_texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut full = ShadowMap::new(&mut full_texels, SIZE, sun).unwrap();
    full.draw(&fl, &caster, CullMode::None);
    full.draw(&bx, &caster, CullMode::None);
    let c = floor_cos(&sun);
    for rows in [16u32, 24, 1, 128] {
        let mut band_texels = vec![0u16; (SIZE * rows) as usize];
        let mut band = ShadowMap::banded(&mut band_texels, SIZE, rows, sun).unwrap();
        let mut stitched = vec![0u16; (SIZE * SIZE) as usize];
        let mut written = 0;
        let mut row0 = 0;
        while row0 < SIZE {
            band.set_band(row0).unwrap();
            let r = band.band();
            assert_eq!(r, row0..(row0 + rows).min(SIZE));
            written += band.draw(&fl, &caster, CullMode::None).texels_written;
            written += band.draw(&bx, &caster, CullMode::None).texels_written;
            let n = (r.len() as u32 * SIZE) as usize;
            assert_eq!(band.texels().len(), n);
            stitched[(row0 * SIZE) as usize..][..n].copy_from_slice(band.texels());
            // Lookups whose taps lie in the band agree with the full map; others are lit.
            for i in 0..200 {
                let x = -2.4 + 4.8 * (i as f64 + 0.5) / 200.0;
                for z in [-2.0, -0.9, -0.3, 0.0, 0.2, 0.55, 1.1, 2.3] {
                    let l = sun.lanes(v3(x, 0.0, z));
                    let need = band.rows_for::<Pcf3x3>(l[1], l[1]);
                    let got = band.visibility::<Pcf3x3>(&l, c);
                    if need.start >= r.start && need.end <= r.end {
                        assert_eq!(got, full.visibility::<Pcf3x3>(&l, c), "{rows} {x} {z}");
                    } else if need.end <= r.start || need.start >= r.end {
                        assert_eq!(got, 255);
                    }
                }
            }
            row0 += rows;
        }
        assert_eq!(stitched, full.texels(), "{rows} rows");
        assert_eq!(written, full.stats().texels_written, "{rows} rows");
    }
}

/// The camera of the end-to-end tests.
const W: u32 = 160;
const H: u32 = 120;

/// Two views: from above at an angle, and low across the floor (`w` from about 0.5 to 6
/// over one triangle).
const EYES: [([f32; 3], [f32; 3]); 2] = [
    ([0.5, 2.6, 3.6], [0.0, 0.0, -0.2]),
    ([0.3, 0.45, 2.9], [0.0, 0.0, -2.5]),
];

fn camera(view: usize) -> Mat4F {
    let (eye, target) = EYES[view];
    let view = Mat4F::look_at(eye, target, [0.0, 1.0, 0.0]).unwrap();
    Mat4F::perspective(1.0, W as f32 / H as f32, 0.5, 20.0)
        .unwrap()
        .mul(&view)
}

/// Camera position, then the light lanes `u, v, d` and clip `w` (perspective-corrected).
struct LitVs {
    mvp: Mat4,
    light: LightSpace,
}

impl VertexShader<4> for LitVs {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<4>> {
        let world = LightSpace::world_position(&Mat4::IDENTITY, v.position)?;
        let [u, vv, d] = self.light.lanes(world);
        Some(with_clip_w(ClipVertex {
            position: self.mvp.transform_clip(v.position)?,
            varyings: [u, vv, d, Scalar::ZERO],
        }))
    }
}

/// Visibility in red, blue = "floor drawn here".
struct VisFs<'a, F> {
    map: ShadowView<'a>,
    c: Scalar,
    filter: core::marker::PhantomData<F>,
}

impl<F: ShadowFilter> FragmentShader<4, Rgb888> for VisFs<'_, F> {
    const MAY_DISCARD: bool = false;
    fn shade(&self, v: &[Scalar; 4]) -> Option<Rgb888> {
        let vis = self.map.visibility::<F>(&[v[0], v[1], v[2]], self.c);
        Some(Rgb888::new(vis, 0, 255))
    }
}

/// One lane's raw value, 24 bits, as the colour.
struct LaneFs(usize);

impl FragmentShader<4, Rgb888> for LaneFs {
    const MAY_DISCARD: bool = false;
    fn shade(&self, v: &[Scalar; 4]) -> Option<Rgb888> {
        let b = v[self.0].to_bits().clamp(0, (1 << 24) - 1) as u32;
        Some(Rgb888::new((b >> 16) as u8, (b >> 8) as u8, b as u8))
    }
}

fn render_floor<FS: FragmentShader<4, Rgb888>>(
    view: usize,
    sun: &LightSpace,
    fs: FS,
) -> FrameBuffer<Rgb888> {
    let vp = Viewport::new(W, H, SubPixelBits::DEFAULT).unwrap();
    let vs = LitVs {
        mvp: camera(view).to_fixed().unwrap(),
        light: *sun,
    };
    let fs = PerspectiveFs::<_, Exact, 5>::new(fs);
    let mut color = vec![Rgb888::BLACK; (W * H) as usize];
    let mut depth = vec![0u16; (W * H) as usize];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(W, 16), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(W, H);
    r.render(&mut fb, |t| {
        t.draw(&floor(), &vs, &fs, &RenderState::default())
    })
    .unwrap();
    fb
}

/// The floor point seen at the centre of pixel `(i, j)` through the fixed-point camera
/// matrix: solves `(M0 - x_ndc M3)·p = 0`, `(M1 - y_ndc M3)·p = 0` for `p = (x, 0, z, 1)`.
fn floor_point(view: usize, i: u32, j: u32) -> [f64; 3] {
    let m = camera(view)
        .to_fixed()
        .unwrap()
        .to_bits()
        .map(|r| r.map(|e| e as f64 / 65536.0));
    let nx = (i as f64 + 0.5) / W as f64 * 2.0 - 1.0;
    let ny = 1.0 - (j as f64 + 0.5) / H as f64 * 2.0;
    let row = |r: usize, n: f64| [0, 2, 3].map(|k| m[r][k] - n * m[3][k]);
    let (a, b) = (row(0, nx), row(1, ny));
    let det = a[0] * b[1] - a[1] * b[0];
    let x = (-a[2] * b[1] + a[1] * b[2]) / det;
    let z = (-a[0] * b[2] + a[2] * b[0]) / det;
    [x, 0.0, z]
}

#[test]
fn camera_view_interpolates_the_light_depth_within_a_fraction_of_a_unit() {
    // The constant bias must cover the error of the depth lane against the depth its own
    // (u, v) lanes give on the receiver plane: measured here on the floor, the lanes
    // interpolated perspective-correctly across the camera's two floor triangles.
    for (view, a) in [0, 1]
        .into_iter()
        .flat_map(|v| [0.0, 0.7, 1.3].map(|a| (v, a)))
    {
        let sun = light(a, 0.6);
        let lanes: Vec<FrameBuffer<Rgb888>> = (0..3)
            .map(|k| render_floor(view, &sun, LaneFs(k)))
            .collect();
        let m = sun
            .matrix()
            .to_bits()
            .map(|r| r.map(|e| e as f64 / 65536.0));
        let mut worst = 0f64;
        let mut pixels = 0;
        for j in 0..H {
            for i in 0..W {
                let get = |k: usize| {
                    let c = lanes[k].get(i, j).unwrap();
                    ((c.r() as u32) << 16 | (c.g() as u32) << 8 | c.b() as u32) as f64
                };
                let (u, v, d) = (get(0), get(1), get(2));
                if u == 0.0 && v == 0.0 && d == 0.0 {
                    continue;
                }
                pixels += 1;
                // u = (M0·p + 1)/2, v = (1 - M1·p)/2 with p = (x, 0, z, 1): solve for x, z.
                let (nu, nv) = (u / (1 << 23) as f64 - 1.0, 1.0 - v / (1 << 23) as f64);
                let (a0, b0) = (
                    [m[0][0], m[0][2], m[0][3] - nu],
                    [m[1][0], m[1][2], m[1][3] - nv],
                );
                let det = a0[0] * b0[1] - a0[1] * b0[0];
                let x = (-a0[2] * b0[1] + a0[1] * b0[2]) / det;
                let z = (-a0[0] * b0[2] + a0[2] * b0[0]) / det;
                let want = (m[2][0] * x + m[2][2] * z + m[2][3] + 1.0) * (1 << 23) as f64;
                // In texel depth units: 65533 per 2^24 raw.
                let err = (d - want).abs() * 65533.0 / (1 << 24) as f64;
                worst = worst.max(err);
            }
        }
        assert_eq!(pixels, [11_243, 9_443][view], "view {view} angle {a}");
        eprintln!("view {view} angle {a}: {pixels} px, worst {worst} depth units");
        assert!(worst < 0.5, "view {view} angle {a}: {worst} depth units");
    }
}

fn camera_errors<F: ShadowFilter>(
    view: usize,
    sun: &LightSpace,
    map: &ShadowMap<'_>,
    toward: [f64; 3],
) -> (u32, u32, u32, u32) {
    let fs = VisFs::<F> {
        map: map.view(),
        c: floor_cos(sun),
        filter: core::marker::PhantomData,
    };
    let fb = render_floor(view, sun, fs);
    let m = margin::<F>();
    let (mut bad_lit, mut bad_shadow, mut lit, mut shadowed) = (0, 0, 0, 0);
    for j in 0..H {
        for i in 0..W {
            let c = fb.get(i, j).unwrap();
            if c.b() != 255 {
                continue;
            }
            let p = floor_point(view, i, j);
            if p[0].abs() > 2.45 || p[2].abs() > 2.45 {
                continue;
            }
            match truth(p, toward, m) {
                Truth::Lit => {
                    lit += 1;
                    bad_lit += (c.r() != 255) as u32;
                }
                Truth::Shadowed => {
                    shadowed += 1;
                    bad_shadow += (c.r() != 0) as u32;
                }
                Truth::Penumbra => {}
            }
        }
    }
    (bad_lit, bad_shadow, lit, shadowed)
}

#[test]
fn camera_view_of_the_shadowed_floor_matches_the_analytic_shadow() {
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut shadowed = [0u32; 3];
    let mut lit_px = Vec::new();
    for (view, a) in [0, 1]
        .into_iter()
        .flat_map(|v| [0.0, 0.35, 0.7, 1.05, 1.3].map(|a| (v, a)))
    {
        let sun = light(a, 0.6);
        let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
        let caster = sun.caster(Mat4::IDENTITY);
        map.draw(&floor(), &caster, CullMode::None);
        map.draw(&box_mesh(BOX_MIN, BOX_MAX), &caster, CullMode::None);
        let t = direction(a, 0.6).map(|c| -c);
        let mut lits = [0u32; 3];
        for (k, (name, (bl, bs, lit, sh))) in [
            ("nearest", camera_errors::<SingleTap>(view, &sun, &map, t)),
            ("2x2", camera_errors::<Pcf2x2>(view, &sun, &map, t)),
            ("3x3", camera_errors::<Pcf3x3>(view, &sun, &map, t)),
        ]
        .into_iter()
        .enumerate()
        {
            assert_eq!((bl, bs), (0, 0), "{name} view {view} {a}");
            lits[k] = lit;
            shadowed[k] += sh;
        }
        lit_px.push(lits);
    }
    // Clearly lit pixels per view and angle (nearest, 2x2, 3x3), and clearly shadowed pixels
    // per filter over all of them.
    assert_eq!(
        lit_px,
        [
            [10_473, 10_391, 10_301],
            [10_142, 9_993, 9_832],
            [9_504, 9_230, 8_932],
            [8_496, 8_237, 7_977],
            [10_597, 10_317, 9_999],
            [9_067, 8_996, 8_924],
            [8_740, 8_593, 8_464],
            [8_089, 7_857, 7_628],
            [8_306, 8_062, 7_788],
            [9_429, 9_429, 9_429],
        ]
    );
    assert_eq!(shadowed, [2_566, 1_763, 1_140]);
}

#[test]
fn bias_follows_its_formula() {
    let sun = light(0.0, 0.0);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
    assert_eq!(map.bias(), ShadowBias::DEFAULT);
    // ratio: half extent 4 over depth half extent 4·65/64, inflated by 2^-5, rounded up.
    let ratio = ((4.0f32 / (4.0 * 65.0 / 64.0)) * 65536.0 * (1.0 + 1.0 / 32.0) + 1.0) as u64;
    let slope_unit = ((((1u64 << 32) - 3 * (1 << 16)) * ratio) >> 16).div_ceil(SIZE as u64);
    let slope_k = (slope_unit * 256) >> 8;
    for (cos, tan) in [(1.0, 0u64), (0.5, 444), (0.0625, 2048)] {
        let c = Scalar::from_num(cos);
        for (got, reach) in [
            (map.depth_bias::<SingleTap>(c), 193u64),
            (map.depth_bias::<Pcf2x2>(c), 374),
            (map.depth_bias::<Pcf3x3>(c), 555),
        ] {
            assert_eq!(got, (4 << 16) + ((slope_k * tan * reach) >> 16), "{cos}");
        }
    }
    // In depth units per texel per unit of tan: 65533/128 times the xy/depth ratio 64/65,
    // times the 2^-5 inflation: 519.8.
    let per_texel = slope_unit as f64 / 65536.0;
    assert!(
        (per_texel - 65533.0 / 128.0 * 64.0 / 65.0 * 1.03125).abs() < 0.01,
        "{per_texel}"
    );
}

#[test]
fn bad_inputs_are_errors() {
    use fixel::math::{FloatError, MatrixError};
    let s = |d: [f32; 3], c: [f32; 3], r: f32| LightSpace::directional_sphere(d, c, r);
    let down = [0.0, -1.0, 0.0];
    assert_eq!(
        s([f32::NAN, -1.0, 0.0], [0.0; 3], 1.0),
        Err(ShadowError::Float(FloatError::NotANumber))
    );
    assert_eq!(
        s([0.0, f32::INFINITY, 0.0], [0.0; 3], 1.0),
        Err(ShadowError::Float(FloatError::Infinite))
    );
    assert_eq!(s([0.0; 3], [0.0; 3], 1.0), Err(ShadowError::ZeroDirection));
    assert_eq!(
        s([1e-7, 0.0, 0.0], [0.0; 3], 1.0),
        Err(ShadowError::ZeroDirection)
    );
    assert_eq!(
        s(down, [0.0, f32::NAN, 0.0], 1.0),
        Err(ShadowError::Float(FloatError::NotANumber))
    );
    assert_eq!(
        s(down, [1e6, 0.0, 0.0], 1.0),
        Err(ShadowError::Float(FloatError::OutOfRange))
    );
    assert_eq!(s(down, [0.0; 3], 0.0), Err(ShadowError::Bounds));
    assert_eq!(s(down, [0.0; 3], -1.0), Err(ShadowError::Bounds));
    assert_eq!(s(down, [0.0; 3], 2000.0), Err(ShadowError::Bounds));
    assert_eq!(
        s(down, [0.0; 3], f32::NAN),
        Err(ShadowError::Float(FloatError::NotANumber))
    );
    // Tiny bounds far from the origin: the translation does not fit Q16.16.
    assert_eq!(
        s(down, [16000.0, 0.0, 0.0], 0.01),
        Err(ShadowError::Matrix(MatrixError::Float(
            FloatError::OutOfRange
        )))
    );
    let b = |min: [f32; 3], max: [f32; 3]| LightSpace::directional_box(down, min, max);
    assert_eq!(
        b([1.0, 0.0, 0.0], [0.0, 1.0, 1.0]),
        Err(ShadowError::Bounds)
    );
    assert_eq!(b([1.0; 3], [1.0; 3]), Err(ShadowError::Bounds));
    assert_eq!(
        b([0.0; 3], [f32::INFINITY; 3]),
        Err(ShadowError::Float(FloatError::Infinite))
    );
    assert_eq!(b([-3000.0; 3], [3000.0; 3]), Err(ShadowError::Bounds));
    // A vertical flat box is fine: its depth range is widened.
    assert!(b([-1.0, 0.0, -1.0], [1.0, 0.0, 1.0]).is_ok());

    let sun = light(0.0, 0.0);
    let mut t = vec![0u16; 64 * 64];
    assert_eq!(
        ShadowMap::new(&mut t, 0, sun).err(),
        Some(ShadowError::MapSize)
    );
    assert_eq!(
        ShadowMap::new(&mut t, 4097, sun).err(),
        Some(ShadowError::MapSize)
    );
    assert_eq!(
        ShadowMap::new(&mut t, 65, sun).err(),
        Some(ShadowError::StorageTooSmall {
            needed: 65 * 65,
            given: 64 * 64
        })
    );
    assert_eq!(
        ShadowMap::banded(&mut t, 64, 0, sun).err(),
        Some(ShadowError::Band)
    );
    assert_eq!(
        ShadowMap::banded(&mut t, 64, 65, sun).err(),
        Some(ShadowError::Band)
    );
    let mut band = ShadowMap::banded(&mut t, 128, 32, sun).unwrap();
    assert_eq!(band.set_band(128), Err(ShadowError::Band));
    assert_eq!(band.set_band(u32::MAX), Err(ShadowError::Band));
    assert_eq!(band.set_band(100), Ok(()));
    assert_eq!(band.band(), 100..128);
}

#[test]
fn extreme_inputs_do_not_panic() {
    let sun = light(0.3, 0.2);
    let mut texels = vec![0u16; (SIZE * SIZE) as usize];
    let mut map = ShadowMap::new(&mut texels, SIZE, sun).unwrap();
    map.draw(&floor(), &sun.caster(Mat4::IDENTITY), CullMode::None);
    map.draw(
        &box_mesh(BOX_MIN, BOX_MAX),
        &sun.caster(Mat4::IDENTITY),
        CullMode::None,
    );
    let raw = [i32::MIN, -(1 << 30), -1, 0, 1, 1 << 23, 1 << 30, i32::MAX];
    for &u in &raw {
        for &v in &raw {
            for &d in &raw {
                let l = [u, v, d].map(Scalar::from_bits);
                for c in [
                    Scalar::MIN,
                    Scalar::ZERO,
                    Scalar::DELTA,
                    Scalar::ONE,
                    Scalar::MAX,
                ] {
                    let a = map.visibility::<SingleTap>(&l, c);
                    let b = map.visibility::<Pcf2x2>(&l, c);
                    let e = map.visibility::<Pcf3x3>(&l, c);
                    if c <= Scalar::ZERO {
                        assert_eq!((a, b, e), (0, 0, 0));
                    }
                    // Two texels (2^18 raw at 128²) beyond an edge: every tap is off the map.
                    let off = |x: i32| !(-(1 << 18)..=(1 << 24) + (1 << 18)).contains(&x);
                    if c > Scalar::ZERO && (off(u) || off(v)) {
                        assert_eq!((a, b, e), (255, 255, 255), "{u} {v} {d}");
                    }
                    let _ = map.rows_for::<Pcf3x3>(l[0], l[1]);
                    let _ = map.depth_bias::<Pcf3x3>(c);
                }
            }
        }
    }
    // Lanes of extreme world positions stay within their clamp.
    for &x in &raw {
        for &y in &[i32::MIN, 0, i32::MAX] {
            let l = sun.lanes(Vec3::from_bits(x, y, x.wrapping_neg()));
            assert!(l
                .iter()
                .all(|c| (-(1 << 24)..1 << 25).contains(&c.to_bits())));
        }
    }
    // Casters at the position limit, and a model matrix that takes them beyond it.
    let big = quad_mesh([
        [-16384.0, 1.0, 16384.0],
        [16384.0, 1.0, 16384.0],
        [16384.0, 16384.0, -16384.0],
        [-16384.0, -16384.0, -16384.0],
    ]);
    let s = map.draw(&big, &sun.caster(Mat4::IDENTITY), CullMode::None);
    assert_eq!(s.triangles_in, 2);
    let scale = Mat4F::scale([4.0; 3]).unwrap().to_fixed().unwrap();
    assert_eq!(
        LightSpace::world_position(&scale, v3(16384.0, 0.0, 0.0)),
        None
    );
    let s = map.draw(&big, &sun.caster(scale), CullMode::None);
    assert_eq!(
        (s.triangles_in, s.triangles_rasterized, s.texels_written),
        (2, 0, 0)
    );
    // Lights at the limits of their inputs.
    assert!(LightSpace::directional_sphere([1e-5, -1e-5, 0.0], [0.0; 3], 1024.0).is_ok());
    assert!(LightSpace::directional_sphere([16384.0, 16384.0, -16384.0], [10.0; 3], 0.01).is_ok());
    let _ = LightSpace::directional_sphere([-1.0, 1e-3, 16384.0], [16384.0; 3], 1024.0);
    let _ = LightSpace::directional_box([0.0, 0.0, 1.0], [-16384.0; 3], [16384.0; 3]);
    // The largest map size.
    let mut t = vec![0u16; 4096];
    let mut m = ShadowMap::banded(&mut t, 4096, 1, sun).unwrap();
    m.set_band(4095).unwrap();
    m.draw(&floor(), &sun.caster(Mat4::IDENTITY), CullMode::None);
    assert_eq!(m.stats().texels_written, 0); // the floor does not reach the last row
}
