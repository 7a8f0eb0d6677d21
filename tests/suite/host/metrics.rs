//! Error metrics on synthetic images with known answers.

use fixel::host::metrics::{compare, mask_not_clear, psnr, LengthError, Measured, Metrics, Truth};
use fixel::host::reference::RefImage;

const W: usize = 10;
const H: usize = 10;
const N: usize = W * H;

/// A 10x10 gradient, every pixel covered by triangle 0.
fn gradient() -> Vec<u8> {
    (0..N)
        .flat_map(|i| [(i * 2) as u8, (255 - i) as u8, (i % 7 * 30) as u8])
        .collect()
}

fn truth_of(rgb: &[u8]) -> Vec<[f64; 3]> {
    RefImage::from_rgb8(W as u32, H as u32, rgb)
        .unwrap()
        .pixels()
        .to_vec()
}

fn all_covered() -> (Vec<Option<u32>>, Vec<u32>, Vec<bool>) {
    (vec![Some(0); N], vec![1; N], vec![true; N])
}

#[test]
fn identical_images_have_no_error_and_infinite_psnr() {
    let rgb = gradient();
    let t = truth_of(&rgb);
    let (ids, hits, covered) = all_covered();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&rgb, &covered), &truth).unwrap();
    assert_eq!(
        m,
        Metrics {
            pixels: N,
            covered_truth: N,
            covered_measured: N,
            missing: 0,
            extra: 0,
            double_hits_truth: 0,
            double_hits_measured: None,
            compared: N,
            max_error: 0.0,
            mean_error: 0.0,
            psnr: f64::INFINITY,
            off_by_more_than_1: 0,
            within_1: 1.0,
            depth_order_errors: None,
        }
    );
    assert_eq!(psnr(0.0), f64::INFINITY);
    assert!(m.to_string().contains("PSNR inf dB"));
}

#[test]
fn one_pixel_off_by_three() {
    let rgb = gradient();
    let t = truth_of(&rgb);
    let mut off = rgb.clone();
    off[3 * 42 + 1] -= 3;
    let (ids, hits, covered) = all_covered();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&off, &covered), &truth).unwrap();
    assert_eq!(m.max_error, 3.0);
    // 3 over 100 pixels x 3 channels.
    assert_eq!(m.mean_error, 0.01);
    assert_eq!(m.off_by_more_than_1, 1);
    assert_eq!(m.within_1, 0.99);
    // MSE = 9 / 300 = 0.03: PSNR = 10·log10(65025 / 0.03) = 63.36 dB.
    assert_eq!(m.psnr, 10.0 * (65025.0f64 / 0.03).log10());
    assert!((m.psnr - 63.3596).abs() < 1e-4, "{}", m.psnr);
    // Off by exactly 1 is within 1 LSB.
    let mut one = rgb.clone();
    one[0] += 1;
    let m = compare(&Measured::new(&one, &covered), &truth).unwrap();
    assert_eq!(
        (m.max_error, m.off_by_more_than_1, m.within_1),
        (1.0, 0, 1.0)
    );
}

#[test]
fn constant_offset_psnr_by_hand() {
    // Every channel 2 above a constant 100: MSE = 4, PSNR = 10·log10(65025 / 4)
    // = 10·log10(16256.25) = 42.1102 dB.
    let t = vec![[100.0; 3]; N];
    let rgb = vec![102u8; 3 * N];
    let (ids, hits, covered) = all_covered();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&rgb, &covered), &truth).unwrap();
    assert!((m.psnr - 42.1102).abs() < 1e-4, "{}", m.psnr);
    assert_eq!((m.max_error, m.mean_error), (2.0, 2.0));
    assert_eq!((m.off_by_more_than_1, m.within_1), (N, 0.0));
    // Against a fractional truth: 100.5 vs 100 everywhere, MSE = 0.25, PSNR = 54.1514 dB;
    // half an LSB is within 1.
    let t = vec![[100.5; 3]; N];
    let rgb = vec![100u8; 3 * N];
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&rgb, &covered), &truth).unwrap();
    assert!((m.psnr - 54.1514).abs() < 1e-4, "{}", m.psnr);
    assert_eq!((m.max_error, m.off_by_more_than_1), (0.5, 0));
}

#[test]
fn coverage_masks_with_known_mismatches() {
    // Truth covers rows 0..5 (50 px), the measured frame rows 1..6 (50 px): 10 missing (row 0),
    // 10 extra (row 5), 40 compared. Colour errors count only where both cover, PSNR everywhere.
    let clear = [0u8; 3];
    let mut t = vec![[0.0; 3]; N];
    let mut ids = vec![None; N];
    let mut rgb = vec![0u8; 3 * N];
    for i in 0..N {
        let row = i / W;
        if row < 5 {
            t[i] = [200.0, 100.0, 50.0];
            ids[i] = Some((i % 2) as u32);
        }
        if (1..6).contains(&row) {
            rgb[3 * i..3 * i + 3].copy_from_slice(&[200, 100, 50]);
        }
    }
    let covered = mask_not_clear(&rgb, clear);
    assert_eq!(covered.iter().filter(|c| **c).count(), 50);
    let hits: Vec<u32> = ids.iter().map(|i| i.is_some() as u32).collect();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&rgb, &covered), &truth).unwrap();
    assert_eq!(
        (m.covered_truth, m.covered_measured, m.missing, m.extra),
        (50, 50, 10, 10)
    );
    assert_eq!((m.mismatches(), m.compared, m.max_error), (20, 40, 0.0));
    // 20 pixels wrong by (200, 100, 50): MSE = 20·52500 / 300 = 3500.
    assert_eq!(m.psnr, psnr(3500.0));
    assert!((m.psnr - 12.6901).abs() < 1e-4, "{}", m.psnr);
}

#[test]
fn double_hits_and_depth_order_errors() {
    let rgb = gradient();
    let t = truth_of(&rgb);
    let (mut ids, mut hits, covered) = all_covered();
    // The truth: two surfaces, triangle 1 visible in column 0; 3 pixels covered twice.
    for y in 0..H {
        ids[y * W] = Some(1);
    }
    for i in [5, 6, 7] {
        hits[i] = 2;
    }
    // Measured: sees triangle 0 everywhere (10 depth-order errors), wrote 2 pixels twice.
    let measured_ids = vec![Some(0); N];
    let mut writes = vec![1u32; N];
    writes[50] = 2;
    writes[51] = 3;
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let measured = Measured {
        rgb: &rgb,
        covered: &covered,
        ids: Some(&measured_ids),
        writes: Some(&writes),
    };
    let m = compare(&measured, &truth).unwrap();
    assert_eq!(m.double_hits_truth, 3);
    assert_eq!(m.double_hits_measured, Some(2));
    assert_eq!(m.depth_order_errors, Some(10));
    // An uncovered measured pixel is a coverage error, not a depth-order error.
    let mut partial = covered.clone();
    partial[0] = false;
    let m = compare(
        &Measured {
            covered: &partial,
            ..measured
        },
        &truth,
    )
    .unwrap();
    assert_eq!((m.missing, m.depth_order_errors), (1, Some(9)));
}

#[test]
fn mismatched_lengths_are_reported() {
    let rgb = gradient();
    let t = truth_of(&rgb);
    let (ids, hits, covered) = all_covered();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    assert_eq!(
        compare(&Measured::new(&rgb[3..], &covered), &truth),
        Err(LengthError {
            what: "measured.rgb",
            expected: 3 * N,
            given: 3 * N - 3
        })
    );
    assert_eq!(
        compare(&Measured::new(&rgb, &covered[1..]), &truth).map(|_| ()),
        Err(LengthError {
            what: "measured.covered",
            expected: N,
            given: N - 1
        })
    );
    let short = Truth {
        ids: &ids[1..],
        ..truth
    };
    assert!(compare(&Measured::new(&rgb, &covered), &short).is_err());
    // An empty image: nothing compared, PSNR of identical (empty) images.
    let m = compare(
        &Measured::new(&[], &[]),
        &Truth {
            rgb: &[],
            ids: &[],
            hits: &[],
        },
    )
    .unwrap();
    assert_eq!((m.compared, m.mean_error, m.within_1), (0, 0.0, 1.0));
    assert_eq!(m.psnr, f64::INFINITY);
}

#[test]
fn markdown_and_display_formatting() {
    let rgb = gradient();
    let t = truth_of(&rgb);
    let mut off = rgb.clone();
    off[0] += 3;
    let (ids, hits, covered) = all_covered();
    let truth = Truth {
        rgb: &t,
        ids: &ids,
        hits: &hits,
    };
    let m = compare(&Measured::new(&off, &covered), &truth).unwrap();
    let columns = |s: &str| s.matches('|').count();
    let header: Vec<&str> = Metrics::MARKDOWN_HEADER.lines().collect();
    assert_eq!(header.len(), 2);
    let row = m.markdown_row("synthetic");
    assert_eq!(columns(header[0]), columns(&row));
    assert_eq!(columns(header[1]), columns(&row));
    assert_eq!(
        row,
        "| synthetic | 100 | 100 | 0 | 0 | 0/- | 100 | 3.000 | 0.0100 | 63.36 | 1 | 0.9900 | - |"
    );
    assert_eq!(
        m.to_string(),
        "coverage: 100 truth, 100 measured of 100 pixels; 0 missing, 0 extra\n\
         double hits: 0 truth, - measured\n\
         colour over 100 pixels: max 3.000 LSB, mean 0.0100 LSB, 1 off by more than 1 LSB \
         (99.00% within 1 LSB)\n\
         PSNR 63.36 dB; depth-order errors: -"
    );
}

#[test]
fn ref_image_rounding() {
    let mut img = RefImage::new(2, 2, [0.0; 3]);
    img.set(0, 0, [0.5, 1.49, 254.5]);
    img.set(1, 0, [-3.0, 300.0, f64::NAN]);
    img.set(5, 5, [1.0; 3]); // outside: ignored
    assert_eq!(img.to_rgb8(), vec![1, 1, 255, 0, 255, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(img.rounded().get(0, 0), Some([1.0, 1.0, 255.0]));
    assert_eq!(img.get(2, 0), None);
    assert!(RefImage::from_rgb8(2, 2, &[0; 11]).is_none());
}
