//! Image error metrics against a reference: coverage mismatches, colour error, PSNR.
//!
//! [`compare`] measures a rendered 8-bit frame ([`Measured`]: fixel's output) against the
//! ground truth ([`Truth`]: normally a [`ReferenceFrame`] and the [`RefImage`] shaded from it)
//! and returns a [`Metrics`]. Definitions (all counts are pixels):
//!
//! - **coverage**: *missing* = covered by the truth but not by the measured frame (cracks),
//!   *extra* = covered by the measured frame only;
//! - **double hits**: pixels whose centre more than one polygon covered in the truth, and, when
//!   the caller provides per-pixel write counts, pixels the measured renderer wrote more than
//!   once (both mean overlap on a watertight mesh drawn with culling);
//! - **colour error**, over the pixels covered in both (*compared*), per 8-bit channel in LSB:
//!   `e = |measured - truth|` with the truth's unrounded `f64` value. `max_error` is the largest
//!   `e`, `mean_error` the mean of `e` over all three channels of all compared pixels (0 when
//!   nothing is compared); `off_by_more_than_1` counts compared pixels with `e > 1` in some
//!   channel and `within_1` is the fraction of compared pixels with `e <= 1` in all three
//!   (1 when nothing is compared). A correctly rounded 8-bit image has `e <= 0.5`; compare
//!   against [`RefImage::rounded`] instead to measure against the ideal 8-bit image.
//! - **PSNR** over the whole image (every pixel, all three channels, background included):
//!   `10·log10(255² / MSE)` dB; identical images (`MSE = 0`) give `f64::INFINITY`, printed as
//!   `inf`. Against unrounded truth, uniform rounding alone limits it to about 58.9 dB.
//! - **depth-order errors**, when the caller provides the measured visible triangle per
//!   pixel: pixels covered in both whose visible triangle differs from the truth's.
//!
//! ```
//! use fixel::host::metrics::{compare, Measured, Truth};
//!
//! let truth_rgb = [[10.0, 20.0, 30.0], [0.0; 3]];
//! let ids = [Some(0), None];
//! let truth = Truth { rgb: &truth_rgb, ids: &ids, hits: &[1, 0] };
//! let rgb = [13, 20, 30, 0, 0, 0];
//! let covered = [true, false];
//! let m = compare(&Measured::new(&rgb, &covered), &truth).unwrap();
//! assert_eq!((m.missing, m.extra, m.max_error, m.off_by_more_than_1), (0, 0, 3.0, 1));
//! assert_eq!(m.mean_error, 1.0);
//! ```

use super::reference::{RefImage, ReferenceFrame};
use std::format;
use std::string::String;
use std::vec::Vec;

/// The frame being measured: packed 8-bit RGB, its coverage, and optionally what else its
/// renderer can tell.
#[derive(Debug, Clone, Copy)]
pub struct Measured<'a> {
    /// Packed RGB, 3 bytes per pixel, row-major.
    pub rgb: &'a [u8],
    /// Which pixels were drawn (e.g. [`mask_not_clear`]).
    pub covered: &'a [bool],
    /// The visible triangle per pixel, if known (for depth-order errors).
    pub ids: Option<&'a [Option<u32>]>,
    /// Fragments written per pixel, if known (for double hits).
    pub writes: Option<&'a [u32]>,
}

impl<'a> Measured<'a> {
    /// A frame known by its colours and coverage only.
    pub fn new(rgb: &'a [u8], covered: &'a [bool]) -> Self {
        Measured {
            rgb,
            covered,
            ids: None,
            writes: None,
        }
    }
}

/// The ground truth: exact colours, visible triangle and covering count per pixel.
#[derive(Debug, Clone, Copy)]
pub struct Truth<'a> {
    /// `0..255`-scale RGB per pixel, row-major (background where uncovered).
    pub rgb: &'a [[f64; 3]],
    /// The visible triangle per pixel (`None`: uncovered).
    pub ids: &'a [Option<u32>],
    /// How many polygons covered each pixel centre.
    pub hits: &'a [u32],
}

impl<'a> Truth<'a> {
    /// The truth of a reference frame and the image shaded from it.
    pub fn new(frame: &'a ReferenceFrame, image: &'a RefImage) -> Self {
        Truth {
            rgb: image.pixels(),
            ids: frame.ids(),
            hits: frame.hit_counts(),
        }
    }
}

/// The inputs of [`compare`] do not describe images of the same size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LengthError {
    /// Which input.
    pub what: &'static str,
    /// The length needed (from `truth.rgb`).
    pub expected: usize,
    /// The length given.
    pub given: usize,
}

impl std::fmt::Display for LengthError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} has length {}, expected {}",
            self.what, self.given, self.expected
        )
    }
}

impl std::error::Error for LengthError {}

/// How a measured frame differs from the truth (definitions in the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Pixels in the image.
    pub pixels: usize,
    /// Pixels the truth covers.
    pub covered_truth: usize,
    /// Pixels the measured frame covers.
    pub covered_measured: usize,
    /// Covered by the truth only (cracks).
    pub missing: usize,
    /// Covered by the measured frame only.
    pub extra: usize,
    /// Truth pixels whose centre more than one polygon covered.
    pub double_hits_truth: usize,
    /// Measured pixels written more than once, if write counts were given.
    pub double_hits_measured: Option<usize>,
    /// Pixels covered in both (the colour statistics are over these).
    pub compared: usize,
    /// Largest absolute channel error (LSB).
    pub max_error: f64,
    /// Mean absolute channel error (LSB).
    pub mean_error: f64,
    /// Peak signal-to-noise ratio over the whole image in dB (`inf` when identical).
    pub psnr: f64,
    /// Compared pixels off by more than 1 LSB in some channel.
    pub off_by_more_than_1: usize,
    /// Fraction of compared pixels within 1 LSB in every channel.
    pub within_1: f64,
    /// Pixels covered in both with a different visible triangle, if ids were given.
    pub depth_order_errors: Option<usize>,
}

/// PSNR in dB of 8-bit data for a mean squared error: `10·log10(255² / mse)`, `inf` at 0.
pub fn psnr(mse: f64) -> f64 {
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0 * 255.0 / mse).log10()
    }
}

/// Coverage of a frame cleared to `clear`: the pixels of packed RGB `rgb` that differ from it.
pub fn mask_not_clear(rgb: &[u8], clear: [u8; 3]) -> Vec<bool> {
    rgb.chunks_exact(3).map(|p| p != clear).collect()
}

/// Measures `measured` against `truth`; every slice must have `truth.rgb.len()` pixels.
pub fn compare(measured: &Measured<'_>, truth: &Truth<'_>) -> Result<Metrics, LengthError> {
    let n = truth.rgb.len();
    let check = |what: &'static str, given: usize, expected: usize| {
        if given == expected {
            Ok(())
        } else {
            Err(LengthError {
                what,
                expected,
                given,
            })
        }
    };
    check("truth.ids", truth.ids.len(), n)?;
    check("truth.hits", truth.hits.len(), n)?;
    check("measured.rgb", measured.rgb.len(), 3 * n)?;
    check("measured.covered", measured.covered.len(), n)?;
    if let Some(ids) = measured.ids {
        check("measured.ids", ids.len(), n)?;
    }
    if let Some(w) = measured.writes {
        check("measured.writes", w.len(), n)?;
    }
    let mut m = Metrics {
        pixels: n,
        covered_truth: 0,
        covered_measured: 0,
        missing: 0,
        extra: 0,
        double_hits_truth: truth.hits.iter().filter(|h| **h > 1).count(),
        double_hits_measured: measured
            .writes
            .map(|w| w.iter().filter(|c| **c > 1).count()),
        compared: 0,
        max_error: 0.0,
        mean_error: 0.0,
        psnr: 0.0,
        off_by_more_than_1: 0,
        within_1: 1.0,
        depth_order_errors: measured.ids.map(|_| 0),
    };
    let (mut sum, mut sq) = (0.0, 0.0);
    for i in 0..n {
        let (t, c) = (truth.ids[i].is_some(), measured.covered[i]);
        m.covered_truth += t as usize;
        m.covered_measured += c as usize;
        m.missing += (t && !c) as usize;
        m.extra += (c && !t) as usize;
        let e: [f64; 3] =
            core::array::from_fn(|k| (f64::from(measured.rgb[3 * i + k]) - truth.rgb[i][k]).abs());
        sq += e.iter().map(|v| v * v).sum::<f64>();
        if t && c {
            m.compared += 1;
            sum += e.iter().sum::<f64>();
            m.max_error = e.iter().fold(m.max_error, |a, b| a.max(*b));
            m.off_by_more_than_1 += e.iter().any(|v| *v > 1.0) as usize;
            if let (Some(count), Some(ids)) = (m.depth_order_errors.as_mut(), measured.ids) {
                *count += (ids[i] != truth.ids[i]) as usize;
            }
        }
    }
    if m.compared > 0 {
        m.mean_error = sum / (3 * m.compared) as f64;
        m.within_1 = (m.compared - m.off_by_more_than_1) as f64 / m.compared as f64;
    }
    m.psnr = psnr(if n == 0 { 0.0 } else { sq / (3 * n) as f64 });
    Ok(m)
}

fn opt(v: Option<usize>) -> String {
    v.map_or_else(|| String::from("-"), |v| format!("{v}"))
}

impl Metrics {
    /// Pixels covered by exactly one of the two frames (`missing + extra`).
    pub fn mismatches(&self) -> usize {
        self.missing + self.extra
    }

    /// The header (two lines: names and alignment) of a markdown table of
    /// [`Metrics::markdown_row`]s.
    pub const MARKDOWN_HEADER: &'static str = "| case | covered (truth) | covered | missing | extra \
        | double hits | compared | max err | mean err | PSNR dB | >1 LSB | within 1 LSB | depth order |\n\
        |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|";

    /// One markdown table row labelled `label` (columns as in [`Metrics::MARKDOWN_HEADER`]).
    /// Double hits are `truth/measured`; `-` marks what was not measured.
    pub fn markdown_row(&self, label: &str) -> String {
        format!(
            "| {label} | {} | {} | {} | {} | {}/{} | {} | {:.3} | {:.4} | {:.2} | {} | {:.4} | {} |",
            self.covered_truth,
            self.covered_measured,
            self.missing,
            self.extra,
            self.double_hits_truth,
            opt(self.double_hits_measured),
            self.compared,
            self.max_error,
            self.mean_error,
            self.psnr,
            self.off_by_more_than_1,
            self.within_1,
            opt(self.depth_order_errors),
        )
    }
}

impl std::fmt::Display for Metrics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "coverage: {} truth, {} measured of {} pixels; {} missing, {} extra",
            self.covered_truth, self.covered_measured, self.pixels, self.missing, self.extra
        )?;
        writeln!(
            f,
            "double hits: {} truth, {} measured",
            self.double_hits_truth,
            opt(self.double_hits_measured)
        )?;
        writeln!(
            f,
            "colour over {} pixels: max {:.3} LSB, mean {:.4} LSB, {} off by more than 1 LSB \
             ({:.2}% within 1 LSB)",
            self.compared,
            self.max_error,
            self.mean_error,
            self.off_by_more_than_1,
            100.0 * self.within_1
        )?;
        write!(
            f,
            "PSNR {:.2} dB; depth-order errors: {}",
            self.psnr,
            opt(self.depth_order_errors)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::LengthError;
    use std::string::ToString;

    #[test]
    fn error_message() {
        let e = LengthError {
            what: "measured.rgb",
            expected: 230_400,
            given: 100,
        };
        assert_eq!(
            e.to_string(),
            "measured.rgb has length 100, expected 230400"
        );
    }
}
