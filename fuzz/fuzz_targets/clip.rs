//! `fixel::pipeline::clip::clip_triangle` with arbitrary clip vertices, varyings, viewport and planes.
//!
//! Invariants: no panic; 0 or 3..=MAX_POLYGON vertices; every output vertex inside every
//! requested plane exactly, and inside the planes all inputs satisfy up to rounding; varyings between the input values;
//! a triangle inside every requested plane comes back unchanged; when the planes are the ones
//! the pipeline would request, the output is inside all clip planes and projects into the
//! rasterizer's exact range (`|X|, |Y| < 2^23`).
#![no_main]

mod common;

use arbitrary::Arbitrary;
use common::*;
use fixel::pipeline::clip::{clip_triangle, MAX_POLYGON};
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::{SubPixelBits, Viewport};
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
struct Input {
    w: u16,
    h: u16,
    s: u8,
    planes: u16,
    pipeline_planes: bool,
    /// Raw Q32.32 positions: the whole clip range.
    v: [([i64; 4], [i32; 3]); 3],
}

fuzz_target!(|inp: Input| {
    let sub = SubPixelBits::new(inp.s % 9).unwrap();
    let vp = Viewport::new(inp.w as u32 % 4096 + 1, inp.h as u32 % 4096 + 1, sub).unwrap();
    let v = inp.v.map(|(p, a)| (p, a.map(|c| c.clamp(-L, L))));
    let codes = v.map(|(p, _)| vp.outcode(&position(p)).0);
    let violated = (codes[0] | codes[1] | codes[2]) & Outcode::MUST_CLIP;
    let planes = if inp.pipeline_planes {
        violated
    } else {
        inp.planes & Outcode::MUST_CLIP
    };
    let tri = v.map(|(p, a)| clip_vertex(p, a));
    let poly = clip_triangle(&vp, tri, planes);
    assert!(
        poly.is_empty() || (3..=MAX_POLYGON).contains(&poly.len()),
        "{} vertices",
        poly.len()
    );
    if planes & violated == 0 {
        let back: Vec<_> = poly.iter().map(|v| v.input()).collect();
        assert_eq!(
            back,
            tri.map(Some).to_vec(),
            "a triangle inside every requested plane is unchanged"
        );
    }
    for out in &poly {
        let p = out.position_bits();
        for (bit, d) in distances(&vp, p) {
            // Requested planes hold exactly; planes that every input satisfies but that were
            // not requested hold up to the rounding of each new vertex's components (half a
            // unit each, times K for the guard planes).
            if planes & bit != 0 {
                assert!(d >= 0, "{p:?} outside requested plane {bit} by {}", -d);
            } else if violated & bit == 0 {
                assert!(
                    d >= -rounding_slack(&vp, bit),
                    "{p:?} outside unrequested plane {bit} by {}",
                    -d
                );
            }
        }
        for k in 0..3 {
            let vals = v.map(|(_, a)| a[k]);
            let x = out.varyings[k].to_bits();
            assert!(x >= *vals.iter().min().unwrap() && x <= *vals.iter().max().unwrap());
        }
        if inp.pipeline_planes {
            let s = vp.project_clipped(out);
            assert!(
                s.x.unsigned_abs() < 1 << 23 && s.y.unsigned_abs() < 1 << 23,
                "{p:?} -> {s:?}"
            );
        }
    }
});
