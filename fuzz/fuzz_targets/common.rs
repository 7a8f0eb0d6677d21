//! Shared by the fuzz targets: a recording "colour", a table vertex shader, the i128
//! brute-force coverage reference.
#![allow(dead_code)]

use embedded_graphics_core::pixelcolor::PixelColor;
use fixel::math::{ClipPosition, Scalar};
use fixel::mesh::VertexAttributes;
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::{ClipVertex, CullMode, Viewport};
use fixel::prelude::*;

/// Varying limit 2^14 in raw Q16.16.
pub const L: i32 = 1 << 30;

/// What a pixel received from the fragment shader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Probe {
    pub hit: bool,
    pub v: [i32; 3],
}

impl PixelColor for Probe {
    type Raw = ();
}

pub struct Record;

impl FragmentShader<3, Probe> for Record {
    fn shade(&self, v: &[Scalar; 3]) -> Option<Probe> {
        Some(Probe {
            hit: true,
            v: v.map(|s| s.to_bits()),
        })
    }
}

/// Vertex `i` (mesh position `(i, 0, 0)`) is shaded to `table[i]`.
pub struct VTable<'a>(pub &'a [([i32; 4], [i32; 3])]);

impl VertexShader<3> for VTable<'_> {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let (p, a) = self.0.get(v.position.x.to_bits() as usize)?;
        Some(clip_vertex(q16(*p), *a))
    }
}

/// Raw Q16.16 clip coordinates as raw Q32.32, exactly.
pub fn q16(p: [i32; 4]) -> [i64; 4] {
    p.map(|c| (c as i64) << 16)
}

/// Any raw Q32.32 position (`i64::MIN`, outside the format, becomes `i64::MIN + 1`).
pub fn position(p: [i64; 4]) -> ClipPosition {
    ClipPosition::from_bits(p.map(|c| c.max(i64::MIN + 1))).unwrap()
}

pub fn clip_vertex(p: [i64; 4], a: [i32; 3]) -> ClipVertex<3> {
    ClipVertex {
        position: position(p),
        varyings: a.map(Scalar::from_bits),
    }
}

/// Signed distances (inside >= 0) of a clip position from the seven clip planes.
pub fn distances(vp: &Viewport, p: [i128; 4]) -> [(u16, i128); 7] {
    let (kx, ky) = vp.guard_band();
    let (kx, ky) = (kx as i128, ky as i128);
    let [x, y, z, w] = p;
    [
        (Outcode::NEAR, z + w),
        (Outcode::W_MIN, w - (1 << 16)),
        (Outcode::FAR, w - z),
        (Outcode::GUARD_LEFT, kx * w + x),
        (Outcode::GUARD_RIGHT, kx * w - x),
        (Outcode::GUARD_BOTTOM, ky * w + y),
        (Outcode::GUARD_TOP, ky * w - y),
    ]
}

/// How far (raw units) a clipped vertex may lie outside a plane it was *not* clipped against
/// but all inputs satisfy: each component of a new vertex is rounded by up to half a unit, so a
/// distance `K·w ± x` moves by up to `(K + 1)/2`, `w ± z` by up to 1 (2 with margin).
pub fn rounding_slack(vp: &Viewport, bit: u16) -> i128 {
    let (kx, ky) = vp.guard_band();
    let (kx, ky) = (kx as i128, ky as i128);
    match bit {
        Outcode::GUARD_LEFT | Outcode::GUARD_RIGHT => kx + 2,
        Outcode::GUARD_BOTTOM | Outcode::GUARD_TOP => ky + 2,
        _ => 2,
    }
}

/// Per-pixel coverage of the snapped triangle `v` (half sub-pixel units) by i128 edge
/// functions at every pixel centre, top-left rule, with `cull`.
pub fn raster_ref(vp: &Viewport, v: [[i128; 2]; 3], cull: CullMode, hits: &mut [u32]) {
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
        core::mem::swap(&mut b, &mut c);
    }
    let unit = 1i128 << vp.subpixel().get();
    let (w, h) = (vp.width() as i128, vp.height() as i128);
    for j in 0..h {
        for i in 0..w {
            let (px, py) = ((2 * i + 1) * unit, (2 * j + 1) * unit);
            let inside = [(a, b), (b, c), (c, a)].iter().all(|&(p, q)| {
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let e = dx * (py - p[1]) - dy * (px - p[0]);
                e > 0 || (e == 0 && (dy < 0 || (dy == 0 && dx > 0)))
            });
            hits[(j * w + i) as usize] += inside as u32;
        }
    }
}
