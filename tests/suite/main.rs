//! fixel's integration tests, one test crate organised by the library's layers (`src/lib.rs`,
//! "Layers"): the crate and its scene layer are linked and monomorphised once for all of them.
//!
//! Run one part with a name filter, e.g. `cargo test --test suite pipeline::clipping` (the suite
//! requires the features `std` and `scenes`, which the workspace enables). The tests that need
//! files the published crate does not ship, the firmware images under QEMU among them, are the
//! package `fixel-tests-repo` (`tests-repo/`).
//!
//! - [`common`]: the shared helpers (a clip-space vertex source, render helpers through
//!   `StrictTarget`, the brute-force i128 reference rasterizer, a deterministic RNG) and
//!   [`common::hard`], the probes and exact references of the hard cases and property tests.
//! - `pipeline`: viewport and snapping, clipping, culling, the fill rule, tiles, configuration
//!   errors, degenerate input, the hard cases and the property tests.
//! - `shade`: lighting, shadow mapping, textures, cube maps, perspective-correct interpolation.
//! - `order`: the sorted mesh and the painter's algorithm.
//! - `scene`: the scene layer on S3 (render plan, effects, shadows, the pane) and the plan's
//!   checks (a plan carries its scene; every limit refused with its value).
//! - `host`: assets, the `f64` reference renderer, the error metrics.
//! - `accuracy`: the error logic of `examples/accuracy.rs` and the targets of
//!   `results/accuracy.md` (the example's modules, included by path).
//! - `golden`: golden hashes and images of S1, S2 and every S3 effect set.
//! - `layers`: imports point down the layers.
//! - `doc_features`: the doc examples that use `host` or `scenes` are compiled only with them.

mod common;
mod doc_features;
mod golden;
mod layers;

mod pipeline {
    mod clip_exact;
    mod clip_regressions;
    mod clip_space;
    mod clipping;
    mod config;
    mod culling;
    mod degenerate;
    mod double_band;
    mod fill_rule;
    mod hard_cases;
    mod hard_cases_numeric;
    mod hard_cases_watertight;
    mod properties;
    mod snapping;
    mod tile_2d;
    mod tiles;
}

mod shade {
    mod cubemap;
    mod lighting;
    mod perspective;
    mod shadow;
    mod texture;
    mod textured;
}

mod order {
    mod painter;
    mod sort;
}

mod scene {
    mod plan;
    mod s3;
    pub mod s4;
}

mod host {
    mod assets;
    mod metrics;
    mod reference;
}

mod accuracy {
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/chart.rs"]
    mod chart;
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/fixel_run.rs"]
    mod fixel_run;
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/measure.rs"]
    mod measure;
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/reference.rs"]
    mod reference;
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/s1.rs"]
    mod s1;
    #[allow(dead_code)]
    #[path = "../../../examples/accuracy/shading.rs"]
    mod shading;

    mod metrics;
    mod targets;
}
