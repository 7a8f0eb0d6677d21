//! Debug views written next to the frame, and the display that records how tiles were
//! flushed.
//!
//! - **depth**: the frame's depth buffer as grey (nearest covered pixel white, farthest
//!   covered pixel dark grey, nothing drawn black). Read from the renderer's own depth tile
//!   after a frame rendered in one full-screen tile (the output does not depend on the tile
//!   size), so it is exactly the depth the frame was tested against. Not available in
//!   painter's mode (there is no depth buffer).
//! - **overdraw**: how many fragments each pixel received in the colour passes, as a heat
//!   map. `fixel::scene` counts fragments only per frame, so this view re-rasterizes every
//!   object of the colour passes with the library's tile renderer (same camera, model
//!   matrices, cull modes and sub-pixel bits) and a fragment shader that reads the pixel
//!   under it and adds one (the blending hook), with the depth test off: each pixel ends up
//!   with its depth complexity. Alpha-tested texels count as fragments (they are rasterized
//!   before they are discarded).
//! - **tiles**: the frame with the tile grid drawn over it (1-pixel lines along every tile's
//!   top and left edge and the screen's right and bottom edge) and every tile the renderer
//!   flushed with `fill_solid` (no fragment in it) dimmed to a third.

use crate::progress::Progress;
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Size};
use embedded_graphics_core::pixelcolor::{PixelColor, Rgb888, RgbColor};
use embedded_graphics_core::primitives::Rectangle;
use embedded_graphics_core::Pixel;
use fixel::host::FrameBuffer;
use fixel::math::{Mat4F, MatrixError, Scalar};
use fixel::pipeline::FragmentShader;
use fixel::pipeline::RenderState;
use fixel::pipeline::Viewport;
use fixel::pipeline::{Depth16, Renderer};
use fixel::pipeline::{DepthState, DepthTest};
use fixel::scene::Scene;
use fixel::shade::TransformVs;

/// A frame buffer that also records every flush: its rectangle and whether it was a
/// `fill_solid` (an empty tile), and reports each flush to the progress display.
pub struct Recorder<C> {
    /// The frame.
    pub frame: FrameBuffer<C>,
    /// `(tile, solid)` in flush order.
    pub flushes: Vec<(Rectangle, bool)>,
    /// Told the number of tiles flushed after every flush.
    pub progress: Option<Progress>,
}

impl<C: Copy + Default> Recorder<C> {
    /// A `width x height` recorder.
    pub fn new(width: u32, height: u32) -> Self {
        Recorder {
            frame: FrameBuffer::new(width, height),
            flushes: Vec::new(),
            progress: None,
        }
    }
}

impl<C: PixelColor + Default> DrawTarget for Recorder<C> {
    type Color = C;
    type Error = core::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<C>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Self::Error> {
        self.frame.draw_iter(pixels)
    }

    fn fill_contiguous<I: IntoIterator<Item = C>>(
        &mut self,
        area: &Rectangle,
        colors: I,
    ) -> Result<(), Self::Error> {
        self.flushes.push((*area, false));
        if let Some(p) = &mut self.progress {
            p.tiles(self.flushes.len());
        }
        self.frame.fill_contiguous(area, colors)
    }

    fn fill_solid(&mut self, area: &Rectangle, color: C) -> Result<(), Self::Error> {
        self.flushes.push((*area, true));
        if let Some(p) = &mut self.progress {
            p.tiles(self.flushes.len());
        }
        self.frame.fill_solid(area, color)
    }
}

impl<C> OriginDimensions for Recorder<C> {
    fn size(&self) -> Size {
        self.frame.size()
    }
}

/// The tile grid over `rgb` (packed 8-bit RGB of a `width`-wide frame).
pub fn tile_grid(rgb: &[u8], width: u32, height: u32, flushes: &[(Rectangle, bool)]) -> Vec<u8> {
    let mut out = rgb.to_vec();
    let (w, h) = (width as usize, height as usize);
    let mut put = |x: usize, y: usize, c: [u8; 3]| {
        if x < w && y < h {
            let i = 3 * (y * w + x);
            out[i..i + 3].copy_from_slice(&c);
        }
    };
    const LINE: [u8; 3] = [255, 0, 255];
    let mut dim = Vec::new();
    for (r, solid) in flushes {
        let (x0, y0) = (r.top_left.x.max(0) as usize, r.top_left.y.max(0) as usize);
        let (tw, th) = (r.size.width as usize, r.size.height as usize);
        if *solid {
            dim.push((x0, y0, tw, th));
        }
        for x in x0..x0 + tw {
            put(x, y0, LINE);
        }
        for y in y0..y0 + th {
            put(x0, y, LINE);
        }
    }
    for x in 0..w {
        put(x, h.saturating_sub(1), LINE);
    }
    for y in 0..h {
        put(w.saturating_sub(1), y, LINE);
    }
    for (x0, y0, tw, th) in dim {
        for y in y0 + 1..(y0 + th).min(h.saturating_sub(1)) {
            for x in x0 + 1..(x0 + tw).min(w.saturating_sub(1)) {
                let i = 3 * (y * w + x);
                for c in &mut out[i..i + 3] {
                    *c /= 3;
                }
            }
        }
    }
    out
}

/// Depth values as grey: `covered` pixels (depth below `clear`) from white (nearest) to
/// grey 48 (farthest), the rest black. Returns the RGB bytes and the covered depth range.
pub fn depth_grey<D: Copy + Into<u64>>(depth: &[D], clear: D) -> (Vec<u8>, Option<(u64, u64)>) {
    let clear = clear.into();
    let covered = depth.iter().map(|d| (*d).into()).filter(|d| *d < clear);
    let range = covered.fold(None, |r: Option<(u64, u64)>, d| match r {
        None => Some((d, d)),
        Some((lo, hi)) => Some((lo.min(d), hi.max(d))),
    });
    let mut out = Vec::with_capacity(depth.len() * 3);
    for d in depth {
        let d: u64 = (*d).into();
        let g = match range {
            Some((lo, hi)) if d < clear => {
                let span = (hi - lo).max(1);
                (255 - (d - lo) * (255 - 48) / span) as u8
            }
            _ => 0,
        };
        out.extend_from_slice(&[g, g, g]);
    }
    (out, range)
}

/// Adds one to the 24-bit count held in the pixel under each fragment.
struct CountFs;

impl FragmentShader<0, Rgb888> for CountFs {
    const READS_TARGET: bool = true;

    fn shade(&self, _: &[Scalar; 0]) -> Option<Rgb888> {
        Some(Rgb888::new(0, 0, 1))
    }

    fn shade_over(&self, _: &[Scalar; 0], dst: &Rgb888) -> Option<Rgb888> {
        let n = ((dst.r() as u32) << 16 | (dst.g() as u32) << 8 | dst.b() as u32).saturating_add(1);
        let n = n.min(0x00ff_ffff);
        Some(Rgb888::new((n >> 16) as u8, (n >> 8) as u8, n as u8))
    }
}

/// The camera's `projection · view`, built as `fixel::scene` builds it.
pub fn view_projection(scene: &Scene<'_>) -> Result<Mat4F, MatrixError> {
    let c = &scene.camera;
    let s = &scene.settings;
    let fov = c.fov_y_degrees * (core::f32::consts::PI / 180.0);
    let proj = Mat4F::perspective(fov, s.width as f32 / s.height as f32, c.near, c.far)?;
    let view = Mat4F::look_at(c.eye, c.target, c.up)?;
    Ok(proj.mul(&view))
}

/// Fragments per pixel of the colour passes (see the module docs), row-major.
pub fn overdraw_counts(scene: &Scene<'_>) -> Result<Vec<u32>, String> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let vp = Viewport::new(w, h, s.subpixel).map_err(|e| e.to_string())?;
    let pixels = (w * h) as usize;
    let mut color = vec![Rgb888::BLACK; pixels];
    let mut depth = vec![0u16; pixels];
    let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, h), &mut color, &mut depth)
        .map_err(|e| e.to_string())?;
    let vp_matrix = view_projection(scene).map_err(|e| e.to_string())?;
    let mut draws = Vec::with_capacity(scene.objects.len());
    for o in scene.objects {
        let mvp = vp_matrix
            .mul(&o.model)
            .to_fixed()
            .map_err(|e| e.to_string())?;
        draws.push((o.mesh, TransformVs { mvp }, o.cull));
    }
    let mut fb = FrameBuffer::<Rgb888>::new(w, h);
    r.render(&mut fb, |tile| {
        for (mesh, vs, cull) in &draws {
            let state = RenderState::DEFAULT
                .with_cull(*cull)
                .with_depth(DepthState::new(DepthTest::Always, false));
            tile.draw(mesh, vs, &CountFs, &state);
        }
    })
    .unwrap_or_else(|never| match never {});
    Ok(fb
        .pixels()
        .iter()
        .map(|c| (c.r() as u32) << 16 | (c.g() as u32) << 8 | c.b() as u32)
        .collect())
}

/// The heat-map colours for 0, 1, 2, ... fragments (7 and more: white).
pub const HEAT: [[u8; 3]; 8] = [
    [0, 0, 0],
    [0, 0, 170],
    [0, 150, 255],
    [0, 200, 60],
    [255, 230, 0],
    [255, 130, 0],
    [230, 0, 0],
    [255, 255, 255],
];

/// The counts as a heat map.
pub fn heat_map(counts: &[u32]) -> Vec<u8> {
    counts
        .iter()
        .flat_map(|&n| HEAT[(n as usize).min(HEAT.len() - 1)])
        .collect()
}
