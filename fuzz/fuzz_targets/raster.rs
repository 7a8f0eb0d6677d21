//! Setup and rasterization: one triangle of arbitrary clip (or screen) coordinates and
//! varyings drawn into a small screen in arbitrary tiles, through a `StrictTarget`.
//!
//! Invariants: no panic (overflow checks are on); the flush contract (every pixel flushed
//! exactly once, nothing outside the screen, bulk writes only); coverage inside the screen and
//! identical for any tile shape; for a triangle that needs no clipping, coverage equal to the
//! i128 brute-force reference on the snapped vertices and fragment counts equal to it; every
//! covered pixel's varyings within the vertex range widened by the documented error bound.
#![no_main]

mod common;

use arbitrary::Arbitrary;
use common::*;
use embedded_graphics_core::geometry::Size;
use fixel::host::StrictTarget;
use fixel::math::Vec3;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::{
    CullMode, Depth16, DepthState, DepthTest, RenderState, Renderer, SubPixelBits, Viewport,
};
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
struct Input {
    w: u8,
    h: u8,
    s: u8,
    tw: u8,
    th: u8,
    cull: u8,
    /// Screen mode: `x`, `y` are the raw clip coordinates at `w = 1`, clamped to the guard band.
    screen: bool,
    v: [([i32; 4], [i32; 3]); 3],
}

fn render(
    vp: Viewport,
    tile: (u32, u32),
    table: &[([i32; 4], [i32; 3])],
    cull: CullMode,
) -> (Vec<Probe>, fixel::pipeline::Stats) {
    let n = (tile.0 * tile.1) as usize;
    let (mut color, mut depth) = (vec![Probe::default(); n], vec![0u16; n]);
    let mut r =
        Renderer::<Probe, Depth16>::new(vp, Size::new(tile.0, tile.1), &mut color, &mut depth)
            .unwrap();
    let ids: Vec<Vec3> = (0..3).map(|i| Vec3::from_bits(i, 0, 0)).collect();
    let tris = [[0u32, 1, 2]];
    let mesh = Mesh::new(&ids, Indices::U32(&tris)).unwrap();
    let state = RenderState::DEFAULT.with_cull(cull).with_depth(DepthState::new(DepthTest::Always, false));
    let mut target = StrictTarget::<Probe>::new(vp.width(), vp.height());
    r.render(&mut target, |t| {
        t.draw(&mesh, &VTable(table), &Record, &state)
    })
    .expect("flush contract");
    assert!(target.complete(), "a pixel was never flushed");
    (target.frame.pixels().to_vec(), *r.stats())
}

fuzz_target!(|inp: Input| {
    let sub = SubPixelBits::new(inp.s % 9).unwrap();
    let vp = Viewport::new(inp.w as u32 % 48 + 1, inp.h as u32 % 48 + 1, sub).unwrap();
    let (kx, ky) = vp.guard_band();
    let table: Vec<([i32; 4], [i32; 3])> = inp
        .v
        .iter()
        .map(|&(p, a)| {
            let p = if inp.screen {
                let one = 1i64 << 16;
                let c = |v: i32, k: i64| (v as i64).clamp(-k * one, k * one) as i32;
                [
                    c(p[0], kx),
                    c(p[1], ky),
                    p[2].clamp(-(1 << 16), 1 << 16),
                    1 << 16,
                ]
            } else {
                p
            };
            (p, a.map(|c| c.clamp(-L, L)))
        })
        .collect();
    let cull = [CullMode::None, CullMode::Back, CullMode::Front][inp.cull as usize % 3];
    let full = (vp.width(), vp.height());
    let (px, stats) = render(vp, full, &table, cull);
    let tile = (
        inp.tw as u32 % vp.width() + 1,
        inp.th as u32 % vp.height() + 1,
    );
    let (tiled, _) = render(vp, tile, &table, cull);
    assert_eq!(px, tiled, "tile {tile:?} differs from one full-screen tile");
    let drawn = px.iter().filter(|p| p.hit).count() as u32;
    assert!(stats.fragments_passed >= drawn && stats.fragments_passed <= stats.fragments_tested);
    // Varyings: pieces of a clipped triangle interpolate values between the vertices' values.
    let bound = (vp.width() + vp.height()) as i64 / 2 + 4;
    for p in px.iter().filter(|p| p.hit) {
        for k in 0..3 {
            let vals = table.iter().map(|t| t.1[k] as i64);
            let (lo, hi) = (vals.clone().min().unwrap(), vals.max().unwrap());
            let x = p.v[k] as i64;
            assert!(
                x >= lo - bound && x <= hi + bound,
                "lane {k}: {x} outside {lo}..{hi}"
            );
        }
    }
    let codes: Vec<u16> = table
        .iter()
        .map(|t| vp.outcode(&position(q16(t.0))).0)
        .collect();
    if (codes[0] | codes[1] | codes[2]) & Outcode::MUST_CLIP == 0
        && codes[0] & codes[1] & codes[2] & Outcode::REJECT == 0
    {
        let sv: Vec<[i128; 2]> = table
            .iter()
            .map(|t| {
                let s = vp.project(&clip_vertex(q16(t.0), t.1));
                assert!(s.x.unsigned_abs() < 1 << 23 && s.y.unsigned_abs() < 1 << 23);
                [s.x as i128, s.y as i128]
            })
            .collect();
        let mut want = vec![0u32; px.len()];
        raster_ref(&vp, [sv[0], sv[1], sv[2]], cull, &mut want);
        let got: Vec<u32> = px.iter().map(|p| p.hit as u32).collect();
        assert_eq!(got, want, "coverage differs from the i128 reference");
        assert_eq!(stats.fragments_passed, drawn);
    }
});
