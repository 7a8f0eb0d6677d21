//! The error logic of `examples/accuracy.rs`: the Pareto front of the chart, metrics combined
//! over frames, medians, and the chart's marks.

use super::chart::{pareto_front, svg, Panel, Point};
use super::measure::{combine, median, mse_of};
use fixel::host::metrics::{psnr, Metrics};

#[test]
fn pareto_front_of_a_known_set() {
    let points = [
        (1.0, 5.0),      // 0: front
        (2.0, 3.0),      // 1: front
        (3.0, 4.0),      // 2: dominated by 1
        (4.0, 1.0),      // 3: front
        (2.0, 3.0),      // 4: equal to 1: neither dominates, both stay
        (5.0, 5.0),      // 5: dominated by everything but 6
        (0.5, 10.0),     // 6: front (fastest)
        (f64::NAN, 0.0), // 7: never on the front
        (4.0, 2.0),      // 8: same time as 3, larger error: dominated
    ];
    assert_eq!(pareto_front(&points), vec![6, 0, 1, 4, 3]);
}

#[test]
fn pareto_front_edge_cases() {
    assert_eq!(pareto_front(&[]), Vec::<usize>::new());
    assert_eq!(pareto_front(&[(3.0, 3.0)]), vec![0]);
    // Same error, different times: only the faster one.
    assert_eq!(pareto_front(&[(2.0, 1.0), (1.0, 1.0)]), vec![1]);
    // A point better in both dominates every other.
    assert_eq!(pareto_front(&[(2.0, 2.0), (1.0, 1.0), (1.5, 3.0)]), vec![1]);
}

fn metrics(pixels: usize, compared: usize, mean: f64, mse: f64) -> Metrics {
    Metrics {
        pixels,
        covered_truth: compared + 1,
        covered_measured: compared,
        missing: 1,
        extra: 0,
        double_hits_truth: 0,
        double_hits_measured: Some(1),
        compared,
        max_error: mean * 2.0,
        mean_error: mean,
        psnr: psnr(mse),
        off_by_more_than_1: 1,
        within_1: 0.0,
        depth_order_errors: Some(2),
    }
}

#[test]
fn metrics_combine_over_frames() {
    let a = metrics(4, 2, 1.0, 1.0);
    let mut b = metrics(4, 1, 4.0, 3.0);
    b.double_hits_measured = None;
    b.depth_order_errors = Some(3);
    let m = combine(&[a, b]).unwrap();
    assert_eq!(
        (
            m.pixels,
            m.covered_truth,
            m.covered_measured,
            m.missing,
            m.compared
        ),
        (8, 5, 3, 2, 3)
    );
    // Weighted by compared pixels: (1·2 + 4·1) / 3.
    assert!((m.mean_error - 2.0).abs() < 1e-12, "{}", m.mean_error);
    assert_eq!(m.max_error, 8.0);
    assert_eq!(m.off_by_more_than_1, 2);
    assert!((m.within_1 - 1.0 / 3.0).abs() < 1e-12);
    // Total squared error (1·12 + 3·12) over 24 channel values: MSE 2.
    assert!((mse_of(m.psnr) - 2.0).abs() < 1e-9, "{}", mse_of(m.psnr));
    // A count known in one frame only is unknown for both.
    assert_eq!(m.double_hits_measured, None);
    assert_eq!(m.depth_order_errors, Some(5));
    assert!(combine(&[]).is_none());
    // Identical frames stay identical.
    let mut exact = metrics(4, 2, 0.0, 0.0);
    exact.psnr = f64::INFINITY;
    assert_eq!(combine(&[exact, exact]).unwrap().psnr, f64::INFINITY);
    assert_eq!(mse_of(f64::INFINITY), 0.0);
}

#[test]
fn median_of_odd_even_and_empty() {
    assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    assert!(median(&mut []).is_nan());
}

#[test]
fn chart_marks_every_point_and_connects_the_front() {
    let p = |label: &str, t: f64, e: f64, peer: bool| Point {
        label: label.into(),
        time_ms: t,
        error: e,
        peer,
    };
    let panel = Panel {
        title: "test <panel>".into(),
        points: vec![
            p("a", 1.0, 4.0, false),
            p("b", 2.0, 1.0, false),
            p("c", 3.0, 3.0, false),
            p("peer", 0.5, 0.0, true),
        ],
    };
    let s = svg(&[panel], "t", "err");
    assert_eq!(s.matches("<circle").count(), 3);
    // One square per peer (the background and the plot frame are the other rects).
    assert_eq!(s.matches(r#"width="8" height="8""#).count(), 1);
    // The front is the peer (error 0, fastest) alone: it dominates every other point, so no
    // line is drawn.
    assert_eq!(s.matches("<polyline").count(), 0);
    assert!(s.contains("test &lt;panel&gt;"));
    let two = Panel {
        title: "front".into(),
        points: vec![
            p("a", 1.0, 4.0, false),
            p("b", 2.0, 1.0, false),
            p("c", 3.0, 3.0, false),
        ],
    };
    let s = svg(&[two], "t", "err");
    let line = s.split("<polyline points=\"").nth(1).unwrap();
    let coords = line.split('"').next().unwrap();
    assert_eq!(coords.split(' ').count(), 2, "{coords}");
}
