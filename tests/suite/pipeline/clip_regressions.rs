//! Regression tests for the two clipper bugs the hard-case suite and the property tests found
//! (both fixed in `src/pipeline/clip.rs`; each test's doc gives the diagnosis). The other suites now hold
//! the clipper to the exact invariants too: no slack outside requested planes, no folds.

use crate::common::hard;

use crate::common::*;
use fixel::pipeline::clip::clip_triangle;
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::{CullMode, Depth16};
use hard::*;

/// Bug (src/pipeline/clip.rs, `clip_triangle` and `Plane::clamp`): the module promises that every output
/// vertex is inside every requested plane, but the clamp after an intersection restores only
/// the plane that created the vertex. A later plane's intersection on an edge that lies on an
/// earlier *guard* plane rounds `w` by up to half a unit, which moves the vertex up to `K/2` raw
/// units outside that guard plane (`K·w` moves by `K/2`). Here: the near-plane vertices land on
/// w = 0, the eye plane puts new ones at w = 2^-16, the guard planes cut those edges, and one
/// output vertex is `[-5663, -7502, 11, 22]`: `K·w + x = 256·22 - 5663 = -31`, i.e. x/w = -257.4
/// with K = 256. Harmless for coverage (the guard planes are far off screen and the projection
/// range has headroom), but the stated invariant is false. Suggested fix: after the plane loop,
/// apply `Plane::clamp` for every requested plane to every output vertex (deterministic per
/// vertex, so shared edges stay bit-identical).
#[test]
fn regression_clipped_vertex_lies_outside_an_earlier_guard_plane() {
    let scr = Screen::new(64, 48, 8);
    let h = ONE / 2;
    let tri = [
        [h / 2, h / 2, h, ONE],
        [-h, -h / 2, -h, -ONE],
        [h, -h, h, ONE],
    ];
    let planes = planes_for(scr, &tri).unwrap();
    let poly = clip_triangle(&scr.viewport(), tri.map(|p| cv(p, [])), planes);
    for v in &poly {
        let b = v.position_bits();
        for (bit, d) in plane_distances_wide(scr, &b) {
            assert!(
                planes & bit == 0 || d >= 0,
                "output vertex {b:?} is {} raw units outside plane {bit}",
                -d
            );
        }
    }
}

/// Bug (src/pipeline/clip.rs, `lerp`/`intersect`): the clipper promises a convex polygon, but it rounds
/// each homogeneous coordinate of an intersection to a raw unit independently. When the new
/// vertex's `w` is small, rounding `w` moves its projection by `|x/w|·δw/w`: here the guard-top
/// plane cuts the edge from `(-12, -40, 0, 99)` to `(-3729, 2405, 0, 1)` at exact `w = 1.0275`,
/// rounded to 1, so `x/w` jumps from -3628 to -3728 (200 px on this 4 px wide screen). The
/// polygon folds, the fan piece `(P0, v2, P3)` turns over, and pixel (0, 3) is covered by both
/// pieces: shaded twice with culling off, and the reversed piece is culled away with culling
/// on (a hole). Suggested fix: homogeneous coordinates are scale-invariant, so scale the exact
/// intersection by a power of two that brings its largest component near 2^30 before rounding
/// (relative error 2^-30 instead of 1/w; w stays >= 1 so the eye plane still holds; varyings use
/// the unscaled parameter), or carry the exact rational to the projection.
#[test]
fn regression_clipped_polygon_folds_when_an_intersection_has_a_tiny_w() {
    let scr = Screen::new(4, 7, 5);
    let tri = [[-3729, 2405, 0, 1], [0, -1, 0, 1], [-12, -40, 0, 99]];
    assert_eq!(planes_for(scr, &tri), Some(Outcode::GUARD_TOP));
    let vs = tri.map(|v| (v, []));
    let f = render_probe::<0, Depth16>(scr, (4, 7), &vs, &[[0, 1, 2]], &always(CullMode::None));
    let drawn = f.px.iter().filter(|p| p.hit).count() as u32;
    assert_eq!(
        f.stats.fragments_passed, drawn,
        "a pixel was shaded twice by one triangle"
    );
    let hits = pieces_cover(scr, &pipeline_pieces(scr, vs), CullMode::None);
    assert!(
        hits.iter().all(|&h| h <= 1),
        "the clipped polygon folds over itself: {hits:?}"
    );
}
