//! Host-side harness (feature `std`): a frame buffer that any renderer can flush into,
//! PNG output and input for golden images, and a strict test target.

pub mod assets;
pub mod metrics;
pub mod primitives;
pub mod reference;

use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Point, Size};
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use embedded_graphics_core::primitives::{PointsIter, Rectangle};
use embedded_graphics_core::Pixel;
use std::path::Path;
use std::vec;
use std::vec::Vec;

/// A whole frame in memory; implements `DrawTarget` (out-of-bounds writes are dropped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameBuffer<C> {
    width: u32,
    height: u32,
    pixels: Vec<C>,
}

impl<C: Copy + Default> FrameBuffer<C> {
    /// A `width x height` buffer filled with `C::default()`.
    pub fn new(width: u32, height: u32) -> Self {
        FrameBuffer {
            width,
            height,
            pixels: vec![C::default(); (width * height) as usize],
        }
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[C] {
        &self.pixels
    }

    /// The pixel at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> Option<C> {
        if x < self.width && y < self.height {
            self.pixels.get((y * self.width + x) as usize).copied()
        } else {
            None
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }
}

impl<C: Copy + Into<Rgb888>> FrameBuffer<C> {
    /// The frame as packed 8-bit RGB.
    pub fn to_rgb8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            let c: Rgb888 = (*p).into();
            out.extend_from_slice(&[c.r(), c.g(), c.b()]);
        }
        out
    }

    /// Writes the frame as an 8-bit RGB PNG.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), PngError> {
        write_png(path, self.width, self.height, &self.to_rgb8())
    }
}

impl<C: embedded_graphics_core::pixelcolor::PixelColor + Default> DrawTarget for FrameBuffer<C> {
    type Color = C;
    type Error = core::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<C>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Self::Error> {
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.width && (p.y as u32) < self.height {
                self.pixels[(p.y as u32 * self.width + p.x as u32) as usize] = c;
            }
        }
        Ok(())
    }

    fn fill_contiguous<I: IntoIterator<Item = C>>(
        &mut self,
        area: &Rectangle,
        colors: I,
    ) -> Result<(), Self::Error> {
        let full = Rectangle::new(Point::zero(), self.size());
        if full.intersection(area) == *area {
            // Fast path: the area is inside the frame, copy row by row.
            let (x0, y0) = (area.top_left.x as usize, area.top_left.y as usize);
            let w = area.size.width as usize;
            let mut it = colors.into_iter();
            for row in 0..area.size.height as usize {
                let start = (y0 + row) * self.width as usize + x0;
                for (dst, c) in self.pixels[start..start + w].iter_mut().zip(&mut it) {
                    *dst = c;
                }
            }
            Ok(())
        } else {
            self.draw_iter(area.points().zip(colors).map(|(p, c)| Pixel(p, c)))
        }
    }
}

impl<C> OriginDimensions for FrameBuffer<C> {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

/// A PNG could not be written or read.
#[derive(Debug)]
#[non_exhaustive]
pub enum PngError {
    /// File system error.
    Io(std::io::Error),
    /// Encoder error.
    Encode(png::EncodingError),
    /// Decoder error.
    Decode(png::DecodingError),
    /// The PNG is not 8-bit RGB or RGBA.
    Format,
}

impl std::fmt::Display for PngError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PngError::Io(e) => write!(f, "i/o error: {e}"),
            PngError::Encode(e) => write!(f, "png encoding error: {e}"),
            PngError::Decode(e) => write!(f, "png decoding error: {e}"),
            PngError::Format => write!(f, "unsupported png format (need 8-bit rgb or rgba)"),
        }
    }
}

impl std::error::Error for PngError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PngError::Io(e) => Some(e),
            PngError::Encode(e) => Some(e),
            PngError::Decode(e) => Some(e),
            PngError::Format => None,
        }
    }
}

/// Writes packed 8-bit RGB pixels as a PNG.
pub fn write_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), PngError> {
    let file = std::fs::File::create(path).map_err(PngError::Io)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(PngError::Encode)?;
    w.write_image_data(rgb).map_err(PngError::Encode)?;
    w.finish().map_err(PngError::Encode)
}

/// Reads a PNG as `(width, height, packed 8-bit RGB)`; RGBA is reduced to RGB.
pub fn read_png(path: impl AsRef<Path>) -> Result<(u32, u32, Vec<u8>), PngError> {
    let file = std::fs::File::open(path).map_err(PngError::Io)?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().map_err(PngError::Decode)?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or(PngError::Format)?];
    let info = reader.next_frame(&mut buf).map_err(PngError::Decode)?;
    if info.bit_depth != png::BitDepth::Eight {
        return Err(PngError::Format);
    }
    let data = &buf[..info.buffer_size()];
    let rgb = match info.color_type {
        png::ColorType::Rgb => data.to_vec(),
        png::ColorType::Rgba => data
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        _ => return Err(PngError::Format),
    };
    Ok((info.width, info.height, rgb))
}

/// 64-bit FNV-1a hash, for golden hashes of frames.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// What a [`StrictTarget`] saw that breaks the flush contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StrictError {
    /// A write outside the screen.
    OutOfBounds(Point),
    /// A second write to the same pixel in one frame.
    Overdraw(Point),
    /// A flush that was not one whole rectangle via `fill_contiguous`/`fill_solid`.
    NotBulk,
}

impl std::fmt::Display for StrictError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StrictError::OutOfBounds(p) => {
                write!(
                    f,
                    "a flush at ({}, {}) reaches outside the screen",
                    p.x, p.y
                )
            }
            StrictError::Overdraw(p) => {
                write!(f, "pixel ({}, {}) was written twice in one frame", p.x, p.y)
            }
            StrictError::NotBulk => f.write_str(
                "a flush was not one whole rectangle through fill_contiguous or fill_solid",
            ),
        }
    }
}

impl std::error::Error for StrictError {}

/// A test display that fails on any write outside the screen, on any pixel written twice,
/// and on per-pixel writes (`draw_iter`): it checks the tile flush contract.
#[derive(Debug, Clone)]
pub struct StrictTarget<C> {
    /// The frame as drawn.
    pub frame: FrameBuffer<C>,
    written: Vec<bool>,
    /// Rectangles flushed, in order.
    pub flushes: Vec<Rectangle>,
}

impl<C: Copy + Default> StrictTarget<C> {
    /// A `width x height` strict display.
    pub fn new(width: u32, height: u32) -> Self {
        StrictTarget {
            frame: FrameBuffer::new(width, height),
            written: vec![false; (width * height) as usize],
            flushes: Vec::new(),
        }
    }

    fn mark(&mut self, area: &Rectangle) -> Result<(), StrictError> {
        let full = Rectangle::new(Point::zero(), self.frame.size());
        if full.intersection(area) != *area {
            return Err(StrictError::OutOfBounds(area.top_left));
        }
        for p in area.points() {
            let i = (p.y as u32 * self.frame.width + p.x as u32) as usize;
            if std::mem::replace(&mut self.written[i], true) {
                return Err(StrictError::Overdraw(p));
            }
        }
        self.flushes.push(*area);
        Ok(())
    }

    /// True when every pixel of the screen was written exactly once.
    pub fn complete(&self) -> bool {
        self.written.iter().all(|w| *w)
    }
}

impl<C: embedded_graphics_core::pixelcolor::PixelColor + Default> DrawTarget for StrictTarget<C> {
    type Color = C;
    type Error = StrictError;

    fn draw_iter<I: IntoIterator<Item = Pixel<C>>>(&mut self, _: I) -> Result<(), StrictError> {
        Err(StrictError::NotBulk)
    }

    fn fill_contiguous<I: IntoIterator<Item = C>>(
        &mut self,
        area: &Rectangle,
        colors: I,
    ) -> Result<(), StrictError> {
        self.mark(area)?;
        let n = area.size.width as usize * area.size.height as usize;
        let mut count = 0;
        let _ = self
            .frame
            .fill_contiguous(area, colors.into_iter().inspect(|_| count += 1));
        if count != n {
            return Err(StrictError::NotBulk);
        }
        Ok(())
    }

    fn fill_solid(&mut self, area: &Rectangle, color: C) -> Result<(), StrictError> {
        self.mark(area)?;
        let _ = self.frame.fill_solid(area, color);
        Ok(())
    }
}

impl<C> OriginDimensions for StrictTarget<C> {
    fn size(&self) -> Size {
        Size::new(self.frame.width, self.frame.height)
    }
}

/// A scene rendered on the host: the frame, the plan it ran and what it did.
#[derive(Debug, Clone)]
pub struct RenderedScene<'a, C> {
    /// The frame.
    pub frame: FrameBuffer<C>,
    /// The plan that ran (with its scene).
    pub plan: crate::scene::Plan<'a>,
    /// What each effect did.
    pub stats: crate::scene::SceneStats,
}

/// Plans `scene`, allocates exactly the buffers the plan asks for and renders one Rgb888 frame.
///
/// ```
/// let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
/// let out = fixel::host::render_scene(&s3.scene()).unwrap();
/// assert_eq!(out.stats.cube_faces_rendered, 0); // the static sky: no environment pass
/// assert!(out.stats.frame.fragments_passed > 10_000);
/// ```
///
/// This and [`render_scene_rgb565`] are plain functions: the scene renderer's pixel loops for
/// the two host colours are compiled once, in this crate. Crates built at opt-level 0 or 1
/// (tests, examples, the simulator in its dev profile) share those copies through rustc's
/// shared generics even where they call [`crate::scene::render`] with a display of their own.
pub fn render_scene<'a>(
    scene: &crate::scene::Scene<'a>,
) -> Result<RenderedScene<'a, Rgb888>, crate::scene::SceneRenderError<core::convert::Infallible>> {
    render_scene_as(scene)
}

/// [`render_scene`] in Rgb565, the colour of most panels: the frame a firmware image renders.
///
/// ```
/// let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::NONE).unwrap();
/// let out = fixel::host::render_scene_rgb565(&s3.scene()).unwrap();
/// assert_eq!(out.frame.pixels().len(), 320 * 240);
/// ```
pub fn render_scene_rgb565<'a>(
    scene: &crate::scene::Scene<'a>,
) -> Result<
    RenderedScene<'a, embedded_graphics_core::pixelcolor::Rgb565>,
    crate::scene::SceneRenderError<core::convert::Infallible>,
> {
    render_scene_as(scene)
}

fn render_scene_as<'a, C>(
    scene: &crate::scene::Scene<'a>,
) -> Result<RenderedScene<'a, C>, crate::scene::SceneRenderError<core::convert::Infallible>>
where
    C: embedded_graphics_core::pixelcolor::PixelColor
        + Default
        + From<Rgb888>
        + crate::shade::blend::Blend,
{
    use embedded_graphics_core::pixelcolor::Rgb565;
    let plan = crate::scene::Plan::new(scene, core::mem::size_of::<C>())?;
    let s = &scene.settings;
    let n = plan.tile_pixels();
    let mut color = vec![C::default(); n];
    let mut depth16 = vec![
        0u16;
        if s.depth == crate::scene::DepthMode::Z16 {
            n
        } else {
            0
        }
    ];
    let mut depth32 = vec![
        0u32;
        if s.depth == crate::scene::DepthMode::Z32 {
            n
        } else {
            0
        }
    ];
    let mut shadow = vec![0u16; plan.shadow_texels()];
    let mut environment = vec![0u16; plan.environment_texels()];
    let mut environment_band = vec![Rgb565::default(); plan.environment_band_texels()];
    let mut environment_depth = vec![0u16; plan.environment_band_texels()];
    let mut sort = vec![crate::order::SortEntry::EMPTY; plan.sort_entries()];
    let mut buffers = crate::scene::SceneBuffers {
        color: &mut color,
        depth16: &mut depth16,
        depth32: &mut depth32,
        shadow: &mut shadow,
        environment: &mut environment,
        environment_band: &mut environment_band,
        environment_depth: &mut environment_depth,
        sort: &mut sort,
    };
    let mut frame = FrameBuffer::new(s.width, s.height);
    let stats = crate::scene::render(&plan, &mut buffers, &mut frame)?;
    Ok(RenderedScene { frame, plan, stats })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;
    use std::string::ToString;

    #[test]
    fn error_messages() {
        assert_eq!(
            StrictError::OutOfBounds(Point::new(0, 32)).to_string(),
            "a flush at (0, 32) reaches outside the screen"
        );
        assert_eq!(
            StrictError::Overdraw(Point::new(3, 4)).to_string(),
            "pixel (3, 4) was written twice in one frame"
        );
        assert_eq!(
            StrictError::NotBulk.to_string(),
            "a flush was not one whole rectangle through fill_contiguous or fill_solid"
        );
        assert_eq!(
            PngError::Format.to_string(),
            "unsupported png format (need 8-bit rgb or rgba)"
        );
        let io = PngError::Io(std::io::Error::new(std::io::ErrorKind::NotFound, "no file"));
        assert_eq!(io.to_string(), "i/o error: no file");
        assert_eq!(
            io.source().map(|e| e.to_string()).as_deref(),
            Some("no file")
        );
    }
}
