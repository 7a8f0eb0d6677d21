//! An exact `f64` reference renderer: the ground truth for error measurements.
