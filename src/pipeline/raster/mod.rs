//! Back-face culling, triangle setup and rasterization with integer edge functions.
//!
//! **Input:** three [`ScreenVertex`](crate::pipeline::viewport::ScreenVertex)es (snapped, inside the guard band: `|X|, |Y| < 2^23` half
//! sub-pixel units). **Output:** fragments at the covered pixel centres of one tile, each
//! depth-tested against the tile's z-buffer, shaded by the fragment shader and written.
//!
//! # Culling
//!
//! The signed area `A = (x1-x0)(y2-y0) - (x2-x0)(y1-y0)` is computed on the *snapped*
//! integers (`|A| < 2^49`, `i64`), so culling and coverage can never disagree. Screen `y`
//! points down, so a triangle that is counter-clockwise in NDC (front-facing) has `A < 0`.
//! `A == 0` (zero area after snapping: coincident or collinear vertices) draws nothing.
//! Front-facing triangles get `v1` and `v2` swapped so that `A > 0` from here on.
//!
//! # Edge functions and the fill rule
//!
//! For the edge `a → b`, `E(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)`, positive
//! inside. A pixel is covered when its centre has `E > 0` for all three edges, or `E = 0` on
//! an edge that is *top* (`dy = 0, dx > 0`) or *left* (`dy < 0`): the top-left rule, so a pixel
//! centre on an edge shared by two triangles is drawn by exactly one of them. It is applied as
//! a bias: non-top-left edges use `E - 1` (all `E` are multiples of 4, so `E - 1 >= 0`
//! exactly when `E > 0`), and a centre is covered when all three biased values are `>= 0`.
//!
//! **No overflow.** With `|X|, |Y| < 2^23`: coordinate differences are below `2^24`, each
//! product below `2^48`, so `E` at any pixel centre of the bounding box is below `2^49` and
//! the per-pixel steps `-dy·2^(s+1)`, `dx·2^(s+1)` below `2^33`: `i64` always suffices.
//! When the bounding box is smaller than `2^15` units in both directions (under 64 pixels at 8
//! sub-pixel bits), `|E| < 2·2^15·2^15 = 2^31` at every centre of the box and steps are below
//! `2^24`: those triangles (nearly all of a typical mesh) run with `i32` edge functions,
//! formed directly in `i32` from the snapped vertices. The rasterizer forms `E` exactly at the
//! first centre of the tile-clipped box and steps it by rows; stepping past the last row uses
//! wrapping adds, which cannot panic and whose result is never used.
//!
//! **Spans.** On a row, each biased edge value is affine in `x`, so its inside set is a
//! half-line: an edge failing at the row's first pixel with `ex <= 0` fails on the whole row;
//! one failing with `ex > 0` starts passing `ceil(-e / ex)` pixels later; one passing with
//! `ex < 0` keeps passing for `floor(e / -ex) + 1` pixels. The covered span is the
//! intersection of the three, found with three divisions per row (`UDIV` on a Cortex-M4; a
//! 12-step loop where there is no divider, and for the rare `i64` rows, since the result is
//! capped at the row length, at most 4096): the same pixels a test of every centre finds, and
//! the pixel loops never test coverage.
//!
//! # Pixel kernels
//!
//! A covered span goes to one of three kernels, chosen at compile time from the number of
//! lanes `N` and the shader's constants. The per-pixel kernels share one body (`pixel`):
//! depth test, shade, colour write, depth write (only for a fragment that was not discarded),
//! one step of the lanes. The depth test and the depth-only loop are the depth stage's
//! ([`crate::pipeline::depth`]).
//!
//! | kernel | runs when | why |
//! |---|---|---|
//! | `span_simple`: `pixel` in a loop inlined into the row loop | `N == 0` (no varyings) | the loop needs few registers, and one stack frame fewer matters on the Cortex-M0 |
//! | `depth_run`, then `shade_run` ([`FragmentShader::shade_span`](crate::pipeline::FragmentShader::shade_span)) on the pixels that passed; `span_rest` (the general loop) after the first that failed | `N > 0`, the shader never discards ([`FragmentShader::MAY_DISCARD`](crate::pipeline::FragmentShader::MAY_DISCARD) `false`) and does not blend ([`FragmentShader::READS_TARGET`](crate::pipeline::FragmentShader::READS_TARGET) `false`) | no depth write waits for a colour, so the depths go first; then two small loops keep their values in registers, and a shader's own span loop can beat one call per pixel |
//! | `span`: `pixel` per pixel, out of line | `N > 0` and the shader may discard or blends | a discarded fragment writes no depth, and blending reads the colour the previous fragment wrote |
//!
//! Pixels of a span are distinct, so testing the depths of a run before shading it writes
//! the same bits as the per-pixel order.
//!
//! # Files
//!
//! `setup.rs`: culling and setup (the set-up triangle, its plane equations, and `coarse`,
//! what triangle bins and the sort pass decide from the snapped vertices). `edge.rs`: the
//! edge-function integers, the edge functions at a pixel centre, the covered span of a row.
//! `span.rs`: the row loop (`rasterize`) and the pixel kernels.
//!
//! # Plane equations (depth and varyings)
//!
//! Each lane (depth, and every varying) is an affine function of the pixel position:
//! `a(p) = a0 + gx·(p.x - x0) + gy·(p.y - y0)` with
//! `gx = ((a1-a0)(y2-y0) - (a2-a0)(y1-y0)) / A`, `gy = ((a2-a0)(x1-x0) - (a1-a0)(x2-x0)) / A`.
//!
//! - Lane values are below `2^38` in magnitude (depth: [`crate::pipeline::depth`]; varyings: `2^30`),
//!   so the numerators are below `2^38·2^24·2 = 2^63`: `i64`.
//! - `1/A` is one reciprocal per triangle, `R = floor(2^Q / A)` with `Q = 63` when
//!   `A < 2^31` and `Q = 94` otherwise (rare), so `R < 2^64` and its relative error is below
//!   `2^-32` in both cases. Both are exact integer quotients computed without a 64- or 128-bit
//!   division routine ([`crate::math`]: `recip63`, `recip94`).
//! - `G = num·R >> (Q - 32)` is the gradient with 32 extra fraction bits (`|num·R| < 2^127`).
//!   The same `R` scales both gradients, so its error scales `a(p) - a0` as a whole: at a
//!   covered pixel the error it causes is below `2^-32·|a1 - a0|`-ish, i.e. at most 1 lane unit.
//! - The lane at the bounding-box origin and the per-pixel steps are `round(G·Δ / 2^32)`
//!   (`|G·Δ| < 2^95·2^24 = 2^119`, no overflow), then truncated to the lane width. Every pixel's
//!   value is `C + i·Sx + j·Sy` with wrapping integer arithmetic: an exact function of the pixel
//!   position, so it is the same whatever tile or row the rasterizer starts from (tile
//!   invariance), and at a covered pixel it differs from the true plane by at most
//!   `(i + j)/2 + 2` lane units (`< 2^14` for any admitted triangle). Pixels outside the
//!   triangle may wrap; they are never shaded.
//! - **32-bit lanes without `i128`.** Depth16 lanes and the varyings are 32 bits wide, so
//!   only `C, Sx, Sy mod 2^32` matter. The low `32 + k` bits of a sum or product depend only
//!   on the low `32 + k` bits of its operands, so `G mod 2^64` (bits `Q - 32 .. Q + 32` of the
//!   exact 128-bit product `num·R`, from four `32 x 32 -> 64` multiplies) and wrapping `u64`
//!   arithmetic give bits `32..64` of `G·Δ + 2^31` exactly: the same bits as the `i128`
//!   formulas above, which wider lanes ([`crate::pipeline::Depth32`]) still use.

mod edge;
mod setup;
mod span;

pub(crate) use setup::{coarse, rejected, setup, Setup, Triangle};
pub(crate) use span::{rasterize, RasterCounts, TileView};

/// Which faces are discarded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CullMode {
    /// Draw both faces.
    None,
    /// Discard back faces (clockwise in NDC), the default.
    #[default]
    Back,
    /// Discard front faces (counter-clockwise in NDC).
    Front,
}
