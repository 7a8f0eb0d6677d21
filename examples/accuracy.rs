//! What accuracy costs in time: every accuracy knob of `fixel::scene::Settings`
//! measured on S1 and S3 against an exact `f64` reference, and the peers (euc 0.5,
//! embedded-3dgfx 0.7) on S1 in the same run.
//!
//! ```sh
//! cargo run --release --example accuracy   # writes results/accuracy.md and results/accuracy.svg
//! ```
//!
//! - **S1** is rendered as a `Scene` (one object: the S1 sphere and camera, 320x240, one
//!   full-frame tile) in three variants: flat (unlit constant colour), gouraud (unlit vertex
//!   colours) and lit (normals, S3's light, Phong by default), over 20 frames (0, 10, ..., 190);
//!   also through the core API as `benches/s1.rs` runs it (vertex cache), which is the path
//!   compared with the peers. Errors are summed over the 20 frames.
//! - **S3** is `scenes::s3::scene(Effects::ALL)` (static sky), frame 0.
//! - Each knob is varied alone from the default settings; then the two corners: the cheapest
//!   setting of every knob by construction ([`FASTEST`]), and for each knob the setting with
//!   the least mean error in the one-knob sweep.
//! - Times are host times per frame after warm-up, every configuration of a scene timed
//!   interleaved with the others; the table gives the median and the fastest frame, and ratios
//!   use the fastest (`measure::Timing` says why: the machine is noisy and shared).
//! - The peers run on their fastest paths for the same image ([`PEER_JOBS`]; `s1::EmbPath`
//!   says which of embedded-3dgfx's), Gouraud paired with fixel's by how it interpolates
//!   colour. `accuracy count JOB` renders one job's frames for callgrind
//!   (`measure::callgrind_command`); the example runs it for every job when valgrind is
//!   installed and reports instructions per frame.
//! - `results/accuracy.md` embeds `accuracy/method.md` and `accuracy/reading.md` (the static
//!   text) around the generated tables and targets.
//!
//! The reference is `fixel::host::reference::ReferenceFrame` for coverage and depth, with the
//! shading of `examples/accuracy/reference.rs` (its docs say what is exact and what is not).

#[path = "accuracy/chart.rs"]
mod chart;
#[path = "accuracy/fixel_run.rs"]
mod fixel_run;
#[path = "accuracy/measure.rs"]
mod measure;
#[path = "accuracy/reference.rs"]
mod reference;
#[path = "accuracy/s1.rs"]
mod s1;
#[path = "accuracy/shading.rs"]
mod shading;

use fixel::host::metrics::Metrics;
use fixel::scene::{
    AttributePrecision, DepthMode, FilterMode, PerspectiveChoice, Shading, ShadowFilterMode,
};
use fixel_run::{Knob, Owned};
use measure::{combine, rmse, time_interleaved, Job, Row, Timing};
use reference::{SceneTruth, ShadowTruth};
use s1::Variant;
use std::fmt::Write as _;
use std::time::Instant;

/// S1 frames measured.
const S1_FRAMES: [u32; 20] = [
    0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160, 170, 180, 190,
];
/// Timed passes (after `WARMUP`): S1 passes time each of the 20 frames.
const RUNS_S1: usize = 9;
const RUNS_S3: usize = 61;
const WARMUP: usize = 2;

/// The knobs and the settings of each (the default setting included).
fn knob_settings() -> Vec<Vec<Knob>> {
    vec![
        [0u8, 2, 4, 8].map(Knob::SubPixel).to_vec(),
        [DepthMode::Z16, DepthMode::Z32].map(Knob::Depth).to_vec(),
        [
            PerspectiveChoice::Affine,
            PerspectiveChoice::Every16,
            PerspectiveChoice::Every8,
            PerspectiveChoice::Exact,
            PerspectiveChoice::Adaptive,
        ]
        .map(Knob::Perspective)
        .to_vec(),
        [AttributePrecision::Q16, AttributePrecision::Q21]
            .map(Knob::Precision)
            .to_vec(),
        [Shading::Flat, Shading::Gouraud, Shading::Phong]
            .map(Knob::Shading)
            .to_vec(),
        [FilterMode::Nearest, FilterMode::Bilinear]
            .map(Knob::Filter)
            .to_vec(),
        [
            ShadowFilterMode::None,
            ShadowFilterMode::Pcf2x2,
            ShadowFilterMode::Pcf3x3,
        ]
        .map(Knob::Shadow)
        .to_vec(),
    ]
}

/// One configuration: its label, its knobs, its error (and, after timing, its time).
struct Case {
    knob: String,
    setting: String,
    knobs: Vec<Knob>,
    time: Timing,
    metrics: Metrics,
}

/// The fastest setting of each knob by construction (the least work per pixel or per
/// triangle). Attribute precision is left at its default: it only applies with exact
/// perspective, which this corner does not use.
const FASTEST: [Option<Knob>; 7] = [
    Some(Knob::SubPixel(0)),
    Some(Knob::Depth(DepthMode::Z16)),
    Some(Knob::Perspective(PerspectiveChoice::Affine)),
    None,
    Some(Knob::Shading(Shading::Flat)),
    Some(Knob::Filter(FilterMode::Nearest)),
    Some(Knob::Shadow(ShadowFilterMode::None)),
];

/// A scene to sweep: its frames (built from the default), its truths, what it responds to.
struct Sweep {
    name: String,
    frames: Vec<Owned>,
    truths: Vec<SceneTruth>,
    /// Indices into `knob_settings()` of the knobs this scene has a code path for.
    knobs: Vec<usize>,
    depth_order: bool,
}

impl Sweep {
    fn configured(&self, knobs: &[Knob]) -> Vec<Owned> {
        self.frames
            .iter()
            .map(|o| {
                let mut o = o.clone();
                let phong = fixel_run::phong_objects(&o);
                for k in knobs {
                    k.apply(&mut o, &phong);
                }
                o
            })
            .collect()
    }

    /// The error of one configuration over all frames (time still to be measured).
    fn case(&self, knob: &str, setting: &str, knobs: Vec<Knob>) -> Result<Case, String> {
        let frames = self.configured(&knobs);
        let per_frame: Vec<Metrics> = frames
            .iter()
            .zip(&self.truths)
            .map(|(o, t)| fixel_run::measure(o, t, self.depth_order))
            .collect::<Result<_, _>>()?;
        let metrics = combine(&per_frame).ok_or("no frames")?;
        eprintln!(
            "  {} {knob} {setting}: mean {:.3} LSB, {} mismatches",
            self.name,
            metrics.mean_error,
            metrics.mismatches()
        );
        Ok(Case {
            knob: knob.into(),
            setting: setting.into(),
            knobs,
            time: Timing {
                median: f64::NAN,
                min: f64::NAN,
            },
            metrics,
        })
    }

    /// The default, each knob alone, and the two corners: the fastest setting of each knob by
    /// construction ([`FASTEST`]) and the setting of each with the least mean error in the
    /// one-knob sweep (the default unless one is better by more than 0.001 LSB; errors are
    /// deterministic, so this choice is not noise).
    fn cases(&self) -> Result<Vec<Case>, String> {
        let all = knob_settings();
        let base = &self.frames[0];
        let phong = fixel_run::phong_objects(base);
        let mut cases = vec![self.case("default", "all defaults", vec![])?];
        let mut fastest = Vec::new();
        let mut accurate = Vec::new();
        for &k in &self.knobs {
            let default = all[k]
                .iter()
                .copied()
                .find(|s| s.is_set(base, &phong))
                .ok_or("a knob without its default")?;
            let mut exact = (default, cases[0].metrics.mean_error);
            for &s in &all[k] {
                if s == default {
                    continue;
                }
                let c = self.case(s.name(), &s.setting(), vec![s])?;
                if c.metrics.mean_error < exact.1 - 1e-3 {
                    exact = (s, c.metrics.mean_error);
                }
                cases.push(c);
            }
            fastest.extend(FASTEST[k]);
            accurate.push(exact.0);
        }
        let label = |ks: &[Knob]| {
            ks.iter()
                .map(|k| format!("{} {}", k.name(), k.setting()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (lf, la) = (label(&fastest), label(&accurate));
        cases.push(self.case("corner", &format!("fastest: {lf}"), fastest)?);
        cases.push(self.case("corner", &format!("most accurate: {la}"), accurate)?);
        Ok(cases)
    }

    /// Timing jobs for `cases`, in order.
    fn jobs<'a>(&self, cases: &[Case]) -> Result<Vec<Job<'a>>, String> {
        cases
            .iter()
            .map(|c| fixel_run::SceneJob::new(self.configured(&c.knobs)).map(|j| j.into_job()))
            .collect()
    }
}

fn s1_sweep(v: Variant, knobs: Vec<usize>) -> Result<Sweep, String> {
    let frames: Vec<Owned> = S1_FRAMES.iter().map(|&k| s1::scene(v, k)).collect();
    let truths = frames
        .iter()
        .map(|o| reference::render(&o.scene(), ShadowTruth::Map(o.settings.shadow_filter)))
        .collect::<Result<_, _>>()?;
    Ok(Sweep {
        name: v.name().into(),
        frames,
        truths,
        knobs,
        depth_order: false,
    })
}

/// The Cortex-M4 section: instructions per frame of the knob settings the firmware harness
/// runs (S2, the core path), from `results/firmware.md` as `firmware/run.sh` writes it, next to
/// the host error of the same shaders on S1.
fn cortex_m4_section(rows: &[Row]) -> String {
    let mut out = String::from("## Cortex-M4 instructions (S2 under QEMU)\n\n");
    let Ok(text) = std::fs::read_to_string("results/firmware.md") else {
        out.push_str(
            "`results/firmware.md` is missing: run `firmware/run.sh > results/firmware.md` \
             (it needs `qemu-system-arm` and the thumb targets) and this example again.\n\n",
        );
        return out;
    };
    // `| m4 | variant | frame 0 | frame 50 | frame 100 | frame 150 | flush | total | geometry |
    // shaded | insns/px | raster insns/px |` and `| m4 | variant | full | half | px | per px |`.
    let mut frames = Vec::new();
    let mut loops = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| m4 | ")) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        match cells.len() {
            12 => frames.push((
                cells[1].to_string(),
                cells[2].to_string(),
                cells[11].to_string(),
            )),
            6 => loops.push((cells[1].to_string(), cells[5].trim_matches('*').to_string())),
            _ => {}
        }
    }
    let host = |scene: &str, setting: &str| {
        rows.iter()
            .find(|r| r.scene == scene && r.setting == setting)
    };
    let error_of = |variant: &str| {
        let row = match variant {
            "flat" => host("S1 flat", PEER_JOBS[0].1),
            "gouraud" => host("S1 gouraud", PEER_JOBS[1].1),
            // The scene path's every-16 setting: the same interpolation of the same colours.
            "gouraud-every16" => host("S1 gouraud", "every 16 px"),
            "gouraud-exact" => host("S1 gouraud", PEER_JOBS[2].1),
            _ => None,
        };
        row.map_or("-".to_string(), |r| {
            format!(
                "{:.3} mean, {} over 1 LSB",
                r.metrics.mean_error, r.metrics.off_by_more_than_1
            )
        })
    };
    let _ = writeln!(
        out,
        "`firmware/run.sh` (opt-level \"s\", `-icount shift=0`) renders S2 (S1 at 240x240, Rgb565, \
         240x16 bands, vertex cache) on the Cortex-M4F for the knob settings its image carries: \
         the shading (flat, Gouraud) and the perspective correction of Gouraud colour \
         (screen-linear, every 16 pixels, exact). Instructions per frame exclude the harness's \
         flush; the pixel loop is the per-pixel cost of the raster inner loop alone (a \
         full-screen quad minus its half). Error: the same shader on S1 on the host, over the 20 \
         frames (the table above). Bit-identity with the host is asserted by \
         `tests-repo/tests/firmware.rs`.\n\n\
         | variant | frame 0 instructions | raster instructions per shaded pixel | pixel loop per pixel | host error (S1) |\n\
         |---|---:|---:|---:|---|"
    );
    for (variant, f0, raster) in &frames {
        let lp = loops
            .iter()
            .find(|(v, _)| v == variant)
            .map_or("-", |(_, p)| p.as_str());
        let _ = writeln!(
            out,
            "| {variant} | {f0} | {raster} | {lp} | {} |",
            error_of(variant)
        );
    }
    out.push('\n');
    out
}

/// Coverage mismatches over the S1 frames against the ideal geometry of each truth.
fn unsnapped_mismatches(truths: &[SceneTruth], mut covered: impl FnMut(u32) -> Vec<bool>) -> usize {
    S1_FRAMES
        .iter()
        .zip(truths)
        .map(|(&k, t)| {
            let c = covered(k);
            c.iter().zip(&t.unsnapped).filter(|(a, b)| a != b).count()
        })
        .sum()
}

/// A peer's (or the core path's) frames measured against the truths.
fn measure_frames(
    truths: &[SceneTruth],
    mut frame: impl FnMut(u32) -> s1::Frame,
) -> Result<Metrics, String> {
    let per: Vec<Metrics> = S1_FRAMES
        .iter()
        .zip(truths)
        .map(|(&k, t)| frame(k).measure(t))
        .collect::<Result<_, _>>()?;
    combine(&per).ok_or_else(|| "no frames".into())
}

fn rows_of(scene: &str, cases: &[Case]) -> Vec<Row> {
    let d = cases[0].time;
    cases
        .iter()
        .map(|c| Row {
            scene: scene.into(),
            knob: c.knob.clone(),
            setting: c.setting.clone(),
            time: c.time,
            default: d,
            metrics: c.metrics,
            peer: false,
        })
        .collect()
}

fn short(r: &Row) -> String {
    let s = r.setting.split(':').next().unwrap_or(&r.setting);
    match r.knob.as_str() {
        "default" => "default".into(),
        "corner" | "peer" | "core API" => format!("{} {s}", r.knob),
        k => format!("{k} {s}"),
    }
}

fn panel(title: &str, rows: &[&Row]) -> chart::Panel {
    chart::Panel {
        title: title.into(),
        points: rows
            .iter()
            .map(|r| chart::Point {
                label: if r.peer { r.setting.clone() } else { short(r) },
                time_ms: r.time.min,
                error: rmse(&r.metrics),
                peer: r.peer,
            })
            .collect(),
    }
}

/// Where a configuration's errors are, summed over its frames.
#[derive(Default)]
struct Breakdown {
    /// Pixels over 1 LSB, by the reference's visible object.
    by_object: Vec<usize>,
    over: usize,
    /// ... of which a 4-neighbour shows another object.
    silhouette: usize,
    /// ... of which (not at a silhouette) a receiver whose colour is the reference's lit and
    /// shadowed colours mixed in another proportion than the reference's visibility (to within
    /// 1.5 LSB): a shadow-map or filter visibility error.
    shadow_edge: usize,
    /// Those neither at a silhouette nor near a shadow edge, and how many of them are at most
    /// 1.5 LSB off.
    other: usize,
    other_small: usize,
    /// Coverage mismatches: count, a few positions, the largest distance to a projected edge.
    mismatches: usize,
    listed: Vec<String>,
    farthest: f64,
}

fn breakdown(frames: &[Owned], truths: &[SceneTruth]) -> Result<Breakdown, String> {
    let mut out = Breakdown {
        by_object: vec![0; frames[0].objects.len() + 1],
        ..Breakdown::default()
    };
    for (k, (o, truth)) in frames.iter().zip(truths).enumerate() {
        let rgb = fixel_run::render_rgb(o)?;
        let covered = fixel_run::coverage(o, &rgb)?;
        let (w, h) = (o.settings.width as usize, o.settings.height as usize);
        let nbs = |x: usize, y: usize| {
            [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ]
            .into_iter()
            .filter(move |(a, b)| *a < w && *b < h)
            .map(move |(a, b)| b * w + a)
        };
        // fixel's colour as `shadowed + v·(lit - shadowed)`: the visibility it used, and how
        // far the colour is from that line.
        let visibility_differs = |i: usize| {
            let Some(sh) = truth.shadow[i] else {
                return false;
            };
            let (lit, dark) = (sh.lit, sh.dark);
            let f: [f64; 3] = core::array::from_fn(|c| f64::from(rgb[3 * i + c]));
            let d: [f64; 3] = core::array::from_fn(|c| lit[c] - dark[c]);
            let dd: f64 = d.iter().map(|v| v * v).sum();
            if dd < 1.0 {
                return false;
            }
            let v = (0..3).map(|c| (f[c] - dark[c]) * d[c]).sum::<f64>() / dd;
            let off_line = (0..3)
                .map(|c| (f[c] - dark[c] - v * d[c]).abs())
                .fold(0.0, f64::max);
            off_line <= 1.5 && (v - sh.visibility).abs() > 0.01
        };
        let scene = o.scene();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if covered[i] != truth.ids[i].is_some() {
                    out.mismatches += 1;
                    if out.listed.len() < 4 {
                        out.listed.push(format!("({x}, {y}) in frame {k}"));
                    }
                    let d = reference::nearest_edge(&scene, x as f64 + 0.5, y as f64 + 0.5)?;
                    out.farthest = out.farthest.max(d);
                }
                let Some(id) = truth.ids[i] else { continue };
                if !covered[i] {
                    continue;
                }
                let e = (0..3)
                    .map(|c| (f64::from(rgb[3 * i + c]) - truth.rgb[i][c]).abs())
                    .fold(0.0, f64::max);
                if e <= 1.0 {
                    continue;
                }
                out.over += 1;
                out.by_object[id as usize] += 1;
                if nbs(x, y).any(|j| truth.ids[j] != truth.ids[i]) {
                    out.silhouette += 1;
                } else if visibility_differs(i) {
                    out.shadow_edge += 1;
                } else {
                    out.other += 1;
                    out.other_small += (e <= 1.5) as usize;
                }
            }
        }
    }
    Ok(out)
}

impl Breakdown {
    fn colour(&self, names: &[&str]) -> String {
        let objs: Vec<String> = self
            .by_object
            .iter()
            .enumerate()
            .filter(|(_, n)| **n > 0)
            .map(|(i, n)| format!("{} {n}", names.get(i).copied().unwrap_or("?")))
            .collect();
        if self.over == 0 {
            return "no pixel over 1 LSB".into();
        }
        format!(
            "{} over 1 LSB ({}): {} at a silhouette, {} more with another shadow visibility \
             than the reference's, {} elsewhere ({} of these at most 1.5 LSB off)",
            self.over,
            objs.join(", "),
            self.silhouette,
            self.shadow_edge,
            self.other,
            self.other_small,
        )
    }

    fn coverage(&self) -> String {
        if self.mismatches == 0 {
            return "no coverage mismatch".into();
        }
        format!(
            "{} coverage mismatches (e.g. {}), every one within {:.4} px of a projected \
             triangle edge",
            self.mismatches,
            self.listed.join(", "),
            self.farthest
        )
    }
}

/// With `ACCURACY_DEBUG=dir`: fixel's frame, the reference (rounded) and the error (x16,
/// coverage mismatches in magenta) as PNGs, and the mismatched pixels on stderr.
fn debug_images(dir: &str, name: &str, o: &Owned, truth: &SceneTruth) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let (w, h) = (o.settings.width, o.settings.height);
    let rgb = fixel_run::render_rgb(o)?;
    let covered = fixel_run::coverage(o, &rgb)?;
    let ids = fixel_run::visible_objects(o, &covered)?;
    for (i, (m, t)) in ids.iter().zip(&truth.ids).enumerate() {
        if covered[i] && t.is_some() && m != t {
            eprintln!(
                "  {name}: visible object at ({}, {}): fixel {m:?}, reference {t:?}",
                i as u32 % w,
                i as u32 / w
            );
        }
    }
    let truth8: Vec<u8> = truth
        .rgb
        .iter()
        .flat_map(|p| p.map(|v| (v + 0.5).floor().clamp(0.0, 255.0) as u8))
        .collect();
    let mut diff = Vec::with_capacity(rgb.len());
    for i in 0..(w * h) as usize {
        if covered[i] != truth.ids[i].is_some() {
            eprintln!(
                "  {name}: coverage mismatch at ({}, {}): truth {:?}",
                i as u32 % w,
                i as u32 / w,
                truth.ids[i]
            );
            diff.extend_from_slice(&[255, 0, 255]);
            continue;
        }
        let off = (0..3).any(|k| (f64::from(rgb[3 * i + k]) - truth.rgb[i][k]).abs() > 1.0);
        if off && std::env::var("ACCURACY_DEBUG_LIST").is_ok() {
            eprintln!(
                "  {name}: ({}, {}) id {:?} shadow {:?}: fixel {:?} truth {:.2?}",
                i as u32 % w,
                i as u32 / w,
                truth.ids[i],
                truth.shadow[i],
                &rgb[3 * i..3 * i + 3],
                truth.rgb[i]
            );
        }
        for k in 0..3 {
            let e = (f64::from(rgb[3 * i + k]) - truth.rgb[i][k]).abs();
            diff.push((e * 16.0).clamp(0.0, 255.0) as u8);
        }
    }
    let write = |suffix: &str, data: &[u8]| {
        fixel::host::write_png(format!("{dir}/{name}-{suffix}.png"), w, h, data)
            .map_err(|e| format!("{e:?}"))
    };
    write("fixel", &rgb)?;
    write("reference", &truth8)?;
    write("error", &diff)
}

/// The S1 jobs of the core path and the peers, each on the path it is compared on, by the
/// name the example's `count` mode takes: `(name, label, path, colour interpolation)`.
const PEER_JOBS: [(&str, &str, &str, &str); 8] = [
    (
        "fixel-flat",
        "fixel, vertex cache (benches/s1.rs)",
        "`Renderer`, `ShadedMesh` (vertex cache), `TransformVs` + `ConstantColor`",
        "-",
    ),
    (
        "fixel-gouraud-linear",
        "fixel, vertex cache, screen-linear colour (benches/s1.rs)",
        "`Renderer`, `ShadedMesh`, `GouraudVs` + `GouraudFs`",
        "screen-linear",
    ),
    (
        "fixel-gouraud-exact",
        "fixel, vertex cache, perspective-correct colour (exact)",
        "`Renderer`, `ShadedMesh`, `GouraudPerspectiveVs` + `PerspectiveFs<GouraudFs, Exact, 5>`",
        "perspective-correct",
    ),
    (
        "euc-flat",
        "euc 0.5",
        "`Pipeline::draw`, `Triangles` with back-face culling, no varying",
        "-",
    ),
    (
        "euc-gouraud",
        "euc 0.5 (perspective-correct colour)",
        "`Pipeline::draw`, `Triangles` with back-face culling, colour varying",
        "perspective-correct",
    ),
    (
        "emb3d-flat-record",
        "embedded-3dgfx 0.7, record + execute",
        "`K3dMesh` (`RenderMode::Solid`), `K3dengine::record` + `execute` (`FrameCtx`)",
        "-",
    ),
    (
        "emb3d-flat",
        "embedded-3dgfx 0.7, immediate",
        "`K3dengine::transform_point` per vertex, `draw_zbuffered` of `ColoredTriangleWithDepth`",
        "-",
    ),
    (
        "emb3d-gouraud",
        "embedded-3dgfx 0.7, immediate (screen-linear colour)",
        "`K3dengine::transform_point` per vertex, `draw_zbuffered` of `GouraudTriangleWithDepth`",
        "screen-linear, Rgb565",
    ),
];

/// The job `name` of [`PEER_JOBS`] over the S1 frames.
fn peer_job<'a>(name: &str) -> Option<Job<'a>> {
    use s1::{Core, Emb3d, EmbPath, Euc, FixelCore};
    let f = &S1_FRAMES;
    Some(match name {
        "fixel-flat" => FixelCore::new().into_job(f, Core::Flat),
        "fixel-gouraud-linear" => FixelCore::new().into_job(f, Core::Gouraud),
        "fixel-gouraud-exact" => FixelCore::new().into_job(f, Core::GouraudExact),
        "euc-flat" => Euc::new().into_job(f, true),
        "euc-gouraud" => Euc::new().into_job(f, false),
        "emb3d-flat-record" => Emb3d::new().into_job(f, EmbPath::FlatRecord),
        "emb3d-flat" => Emb3d::new().into_job(f, EmbPath::Flat),
        "emb3d-gouraud" => Emb3d::new().into_job(f, EmbPath::Gouraud),
        _ => return None,
    })
}

fn main() -> Result<(), String> {
    let start = Instant::now();
    // `accuracy count JOB`: one untimed pass over the S1 frames, then one in
    // `measure::counted_frames`, the region `measure::callgrind_command` counts.
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("count") {
        let name = args.get(2).map_or("", String::as_str);
        let mut job = peer_job(name).ok_or_else(|| format!("no job {name:?}"))?;
        for &k in &job.frames.clone() {
            (job.run)(k);
        }
        measure::counted_frames(&mut job);
        return Ok(());
    }
    let mut rows: Vec<Row> = Vec::new();

    // ---- S1 ----
    eprintln!("S1 references ({} frames x 3 variants)", S1_FRAMES.len());
    let flat = s1_sweep(Variant::Flat, vec![0])?;
    let gouraud = s1_sweep(Variant::Gouraud, vec![0, 1, 2, 3])?;
    let lit = s1_sweep(Variant::Lit, vec![0, 2, 3, 4])?;
    let mut flat_cases = flat.cases()?;
    let mut gouraud_cases = gouraud.cases()?;
    let mut lit_cases = lit.cases()?;

    // Core API and peers: errors now, times below in the same interleaved run.
    eprintln!("S1 core API and peers");
    let core = |c: s1::Core| move |k| s1::FixelCore::new().frame(k, c);
    let core_flat = measure_frames(&flat.truths, core(s1::Core::Flat))?;
    let core_gouraud = measure_frames(&gouraud.truths, core(s1::Core::Gouraud))?;
    let core_gouraud_exact = measure_frames(&gouraud.truths, core(s1::Core::GouraudExact))?;
    // Coverage against the ideal geometry (unrounded clip positions, no snapping).
    let unsnapped_core = unsnapped_mismatches(&flat.truths, |k| {
        s1::FixelCore::new().frame(k, s1::Core::Flat).covered
    });
    let unsnapped_euc =
        unsnapped_mismatches(&flat.truths, |k| s1::Euc::new().frame(k, true).covered);
    let mut euc = s1::Euc::new();
    let euc_flat = measure_frames(&flat.truths, |k| euc.frame(k, true))?;
    let euc_gouraud = measure_frames(&gouraud.truths, |k| euc.frame(k, false))?;
    let mut emb = s1::Emb3d::new();
    let emb_flat_record = measure_frames(&flat.truths, |k| emb.frame(k, s1::EmbPath::FlatRecord))?;
    let emb_flat = measure_frames(&flat.truths, |k| emb.frame(k, s1::EmbPath::Flat))?;
    let emb_gouraud = measure_frames(&gouraud.truths, |k| emb.frame(k, s1::EmbPath::Gouraud))?;
    // embedded-3dgfx's two flat paths draw the same image (and write the same pixels).
    for &k in &S1_FRAMES {
        let (a, b) = (
            emb.frame(k, s1::EmbPath::FlatRecord),
            emb.frame(k, s1::EmbPath::Flat),
        );
        if a.rgb != b.rgb || a.writes != b.writes {
            return Err(format!(
                "embedded-3dgfx: immediate and record + execute differ on frame {k}"
            ));
        }
    }
    eprintln!("S1 instructions (callgrind)");
    let insns: Vec<Option<u64>> = PEER_JOBS
        .iter()
        .map(|(name, ..)| {
            let n = measure::instructions(name);
            eprintln!("  {name}: {n:?}");
            n
        })
        .collect();

    eprintln!("S1 timing (interleaved)");
    let mut jobs = flat.jobs(&flat_cases)?;
    jobs.extend(gouraud.jobs(&gouraud_cases)?);
    jobs.extend(lit.jobs(&lit_cases)?);
    for (name, ..) in PEER_JOBS {
        jobs.push(peer_job(name).ok_or("a job of PEER_JOBS")?);
    }
    let times = time_interleaved(&mut jobs, WARMUP, RUNS_S1);
    drop(jobs);
    let mut t = times.iter().copied();
    for c in flat_cases
        .iter_mut()
        .chain(gouraud_cases.iter_mut())
        .chain(lit_cases.iter_mut())
    {
        c.time = t.next().ok_or("missing time")?;
    }
    let peer_times: Vec<Timing> = t.collect();
    if peer_times.len() != PEER_JOBS.len() {
        return Err("missing time".into());
    }
    let (flat_rows, gouraud_rows, lit_rows) = (
        rows_of("S1 flat", &flat_cases),
        rows_of("S1 gouraud", &gouraud_cases),
        rows_of("S1 lit", &lit_cases),
    );
    let (flat_default, gouraud_default) = (flat_cases[0].time, gouraud_cases[0].time);
    let peer =
        |scene: &str, knob: &str, setting: &str, t: Timing, d: Timing, m: Metrics, peer| Row {
            scene: scene.into(),
            knob: knob.into(),
            setting: setting.into(),
            time: t,
            default: d,
            metrics: m,
            peer,
        };
    // In the order of `PEER_JOBS`.
    let peer_metrics = [
        core_flat,
        core_gouraud,
        core_gouraud_exact,
        euc_flat,
        euc_gouraud,
        emb_flat_record,
        emb_flat,
        emb_gouraud,
    ];
    let peer_rows: Vec<Row> = PEER_JOBS
        .iter()
        .zip(&peer_times)
        .zip(peer_metrics)
        .map(|(((name, setting, ..), &t), m)| {
            let (scene, d) = if name.contains("flat") {
                ("S1 flat", flat_default)
            } else {
                ("S1 gouraud", gouraud_default)
            };
            let is_peer = !name.starts_with("fixel");
            let knob = if is_peer { "peer" } else { "core API" };
            peer(scene, knob, setting, t, d, m, is_peer)
        })
        .collect();
    let peer_row = |name: &str| {
        PEER_JOBS
            .iter()
            .position(|(n, ..)| *n == name)
            .map(|i| (&peer_rows[i], insns[i]))
            .ok_or_else(|| format!("no job {name}"))
    };

    // S1 frame 0 alone, exact (default) settings.
    let s1_frame0 = fixel_run::measure(&flat.frames[0], &flat.truths[0], false)?;
    let s1_frame0_gouraud = fixel_run::measure(&gouraud.frames[0], &gouraud.truths[0], false)?;

    // ---- S3 ----
    eprintln!("S3 reference");
    let s3_base = Owned::s3();
    let t = Instant::now();
    let s3_truth = reference::render(
        &s3_base.scene(),
        ShadowTruth::Map(s3_base.settings.shadow_filter),
    )?;
    eprintln!(
        "  reference in {:.1} s: {} receiver pixels, {} in shadow, {} in a penumbra; pane over {} pixels, {} cut",
        t.elapsed().as_secs_f64(),
        s3_truth.receivers,
        s3_truth.shadowed,
        s3_truth.penumbra,
        s3_truth.blended,
        s3_truth.cut
    );
    let s3 = Sweep {
        name: "S3".into(),
        frames: vec![s3_base.clone()],
        truths: vec![s3_truth],
        knobs: (0..7).collect(),
        depth_order: true,
    };
    if let Ok(dir) = std::env::var("ACCURACY_DEBUG") {
        debug_images(&dir, "s3", &s3.frames[0], &s3.truths[0])?;
        debug_images(&dir, "s1-lit", &lit.frames[0], &lit.truths[0])?;
        debug_images(&dir, "s1-gouraud", &gouraud.frames[0], &gouraud.truths[0])?;
    }
    let mut s3_cases = s3.cases()?;
    eprintln!("S3 timing (interleaved)");
    let mut jobs = s3.jobs(&s3_cases)?;
    let times = time_interleaved(&mut jobs, WARMUP, RUNS_S3);
    drop(jobs);
    for (c, t) in s3_cases.iter_mut().zip(times) {
        c.time = t;
    }
    let s3_rows = rows_of("S3", &s3_cases);
    // fixel's coverage equals the snapped reference's (target 1), so the grid's cost on S3 is
    // the difference between the reference's snapped and ideal opaque geometry.
    let s3_unsnapped = {
        let t = &s3.truths[0];
        t.snapped
            .iter()
            .zip(&t.unsnapped)
            .filter(|(a, b)| a != b)
            .count()
    };
    eprintln!("S3 against hard shadows");
    let hard_truth = reference::render(&s3_base.scene(), ShadowTruth::Ray)?;
    let mut hard_shadows = Vec::new();
    for c in s3_cases
        .iter()
        .filter(|c| c.knob == "default" || c.knob == "shadow filter")
    {
        let o = &s3.configured(&c.knobs)[0];
        let name = if c.knob == "default" {
            format!(
                "{} (default)",
                Knob::Shadow(o.settings.shadow_filter).setting()
            )
        } else {
            c.setting.clone()
        };
        hard_shadows.push((name, fixel_run::measure(o, &hard_truth, true)?));
    }

    // ---- where the errors are ----
    eprintln!("breakdowns");
    let bd_s3 = breakdown(&s3.frames, &s3.truths)?;
    let bd_flat = breakdown(&flat.frames, &flat.truths)?;
    let bd_gouraud = breakdown(&gouraud.frames, &gouraud.truths)?;
    let bd_lit = breakdown(&lit.frames, &lit.truths)?;

    // ---- outputs ----
    let mut all: Vec<Row> = Vec::new();
    all.extend(flat_rows.iter().cloned());
    all.extend(gouraud_rows.iter().cloned());
    all.extend(lit_rows.iter().cloned());
    all.extend(peer_rows.iter().cloned());
    all.extend(s3_rows.iter().cloned());
    rows.extend(all);

    let peers_flat: Vec<&Row> = peer_rows.iter().filter(|r| r.scene == "S1 flat").collect();
    let peers_gouraud: Vec<&Row> = peer_rows
        .iter()
        .filter(|r| r.scene == "S1 gouraud")
        .collect();
    let mut p_flat: Vec<&Row> = flat_rows.iter().collect();
    p_flat.extend(peers_flat.iter().copied());
    let mut p_gouraud: Vec<&Row> = gouraud_rows.iter().collect();
    p_gouraud.extend(peers_gouraud.iter().copied());
    let panels = vec![
        panel("S1 flat, 20 frames: fixel and the peers", &p_flat),
        panel("S1 gouraud, 20 frames: fixel and the peers", &p_gouraud),
        panel("S1 lit, 20 frames", &lit_rows.iter().collect::<Vec<_>>()),
        panel("S3, frame 0", &s3_rows.iter().collect::<Vec<_>>()),
    ];
    std::fs::create_dir_all("results").map_err(|e| e.to_string())?;
    let svg = chart::svg(
        &panels,
        "fixel: host time per frame vs error against the exact f64 reference",
        "RMS error over the image, LSB",
    );
    std::fs::write("results/accuracy.svg", svg).map_err(|e| e.to_string())?;

    let mut md = String::new();
    let _ = writeln!(md, "# Accuracy and its cost\n");
    let _ = writeln!(
        md,
        "Written by `cargo run --release --example accuracy` (this run: {:.0} s). Chart: \
         [accuracy.svg](accuracy.svg) (time against RMS error over the whole image, log-log, \
         Pareto front in red).\n",
        start.elapsed().as_secs_f64()
    );
    md.push_str(include_str!("accuracy/method.md"));
    let _ = writeln!(md, "\n## Results\n");
    md.push_str(&measure::markdown_table(&rows));
    let _ = writeln!(
        md,
        "\nKnobs without a code path in a scene are not listed for it: S1 flat interpolates no \
         lane, so perspective and attribute precision do nothing there; S1 has no texture or \
         shadow.\n"
    );

    // Targets.
    let s1_exact = [&flat_rows[0], &gouraud_rows[0], &lit_rows[0]];
    let (s3_exact, s3_fast, s3_accurate) = (
        &s3_rows[0],
        &s3_rows[s3_rows.len() - 2],
        &s3_rows[s3_rows.len() - 1],
    );
    let s3_names = ["floor", "torus", "ball", "pane"];
    let _ = writeln!(md, "## Targets\n");
    let zero_cov =
        s1_exact.iter().all(|r| r.metrics.mismatches() == 0) && s3_exact.metrics.mismatches() == 0;
    let _ = writeln!(
        md,
        "1. **Exact settings give zero coverage mismatches on S1 and S3: {}.** Default \
         settings (8 sub-pixel bits, exact perspective), against the reference that follows \
         fixel's rasterization rules (the vertex stage's exact Q32.32 clip positions, snapped to \
         1/256 px, top-left rule): S1 frame 0 {} (flat), {} (gouraud); over the 20 frames {} \
         in each variant (the same geometry): {}; S3: {}. `tests/suite/host/reference.rs` checks the same \
         on all 200 S1 frames. Against the *ideal* geometry (unrounded clip positions, no \
         snapping) fixel's core path has {} mismatches over the 20 S1 frames and S3 {}, every \
         one within a few thousandths of a pixel of an edge: that is what the 1/256 grid \
         costs, and euc, which rasterizes unsnapped `f32` \
         vertices, has {} there. Fewer sub-pixel bits multiply the mismatches (table).",
        if zero_cov { "met" } else { "not met" },
        s1_frame0.mismatches(),
        s1_frame0_gouraud.mismatches(),
        flat_rows[0].metrics.mismatches(),
        bd_flat.coverage(),
        bd_s3.coverage(),
        unsnapped_core,
        s3_unsnapped,
        unsnapped_euc,
    );
    let within_ok =
        s1_exact.iter().all(|r| r.metrics.within_1 >= 0.999) && s3_exact.metrics.within_1 >= 0.999;
    let within = |r: &Row| {
        format!(
            "{:.3}% ({} of {} pixels)",
            100.0 * r.metrics.within_1,
            r.metrics.compared - r.metrics.off_by_more_than_1,
            r.metrics.compared
        )
    };
    let _ = writeln!(
        md,
        "2. **Colour error at most 1 LSB per channel on 99.9% of pixels (exact settings): {}.** \
         Within 1 LSB in every channel: S1 flat {}, S1 gouraud {}, S1 lit {}, S3 {}. The \
         rest:\n\
         \x20   - S1 gouraud: {}.\n\
         \x20   - S1 lit: {}.\n\
         \x20   - S3: {}. Largest error {:.1} LSB.",
        if within_ok { "met" } else { "not met" },
        within(s1_exact[0]),
        within(s1_exact[1]),
        within(s1_exact[2]),
        within(s3_exact),
        bd_gouraud.colour(&["sphere"]),
        bd_lit.colour(&["sphere"]),
        bd_s3.colour(&s3_names),
        s3_exact.metrics.max_error,
    );
    let _ = writeln!(
        md,
        "\n   The S3 reference's shadows are an exact shadow map: fixel's light matrix and \
         256² grid, each tap lit when the ray from the receiver plane under its texel centre \
         to the light meets no caster, filtered with the setting's weights (2x2 bilinear by \
         default). Against exact *hard* shadows (one ray from each pixel), which no 256² map \
         reproduces, the shadow filters measure:\n"
    );
    let _ = writeln!(
        md,
        "   | shadow filter | max err | mean err | PSNR dB | >1 LSB | within 1 LSB |\n   \
         |---|---:|---:|---:|---:|---:|"
    );
    for (name, m) in &hard_shadows {
        let _ = writeln!(
            md,
            "   | {name} | {:.2} | {:.3} | {:.2} | {} | {:.3}% |",
            m.max_error,
            m.mean_error,
            m.psnr,
            m.off_by_more_than_1,
            100.0 * m.within_1
        );
    }
    let _ = writeln!(md);
    let speed = s3_accurate.time.min / s3_fast.time.min;
    let speed_median = s3_accurate.time.median / s3_fast.time.median;
    let _ = writeln!(
        md,
        "3. **The fastest settings at least 1.5x faster than the exact ones on S3: {}.** \
         Fastest corner {:.3} ms, most accurate corner {:.3} ms (fastest frames): {speed:.2}x; \
         on medians {:.3} against {:.3} ms, {speed_median:.2}x. The default (the exact path \
         with 2x2 PCF) takes {:.3} ms.",
        if speed >= 1.5 { "met" } else { "not met" },
        s3_fast.time.min,
        s3_accurate.time.min,
        s3_fast.time.median,
        s3_accurate.time.median,
        s3_exact.time.min,
    );
    let (core_flat, n_core_flat) = peer_row("fixel-flat")?;
    let (core_linear, n_core_linear) = peer_row("fixel-gouraud-linear")?;
    let (core_g, n_core_g) = peer_row("fixel-gouraud-exact")?;
    let (euc_flat, n_euc_flat) = peer_row("euc-flat")?;
    let (euc_g, n_euc_g) = peer_row("euc-gouraud")?;
    let (emb_record, n_emb_record) = peer_row("emb3d-flat-record")?;
    let (emb_flat, n_emb_flat) = peer_row("emb3d-flat")?;
    let (emb_g, n_emb_g) = peer_row("emb3d-gouraud")?;
    let errs = |r: &Row| {
        r.metrics.mismatches()
            + r.metrics.double_hits_measured.unwrap_or(0)
            + r.metrics.off_by_more_than_1
    };
    let per_frame = |n: Option<u64>| n.map(|n| n as f64 / S1_FRAMES.len() as f64);
    // Instructions per frame and fastest frame of a job.
    let cost = |r: &Row, n: Option<u64>| match per_frame(n) {
        Some(n) => format!("{:.2}M instructions, {:.3} ms", n / 1e6, r.time.min),
        None => format!("{:.3} ms", r.time.min),
    };
    // A job against fixel's: the ratios of instructions and of fastest frames.
    let ratio = |r: &Row, n: Option<u64>, f: &Row, fnn: Option<u64>| match (n, fnn) {
        (Some(n), Some(m)) => format!(
            "{:.2}x instructions, {:.2}x time",
            n as f64 / m as f64,
            r.time.min / f.time.min
        ),
        _ => format!("{:.2}x time", r.time.min / f.time.min),
    };
    // Faster: in fastest frames and, where counted, in instructions.
    let beats = |f: &Row, fnn: Option<u64>, r: &Row, n: Option<u64>| {
        f.time.min < r.time.min && fnn.zip(n).is_none_or(|(a, b)| a < b)
    };
    let faster = beats(core_flat, n_core_flat, euc_flat, n_euc_flat)
        && beats(core_flat, n_core_flat, emb_flat, n_emb_flat)
        && beats(core_flat, n_core_flat, emb_record, n_emb_record)
        && beats(core_linear, n_core_linear, emb_g, n_emb_g)
        && beats(core_g, n_core_g, euc_g, n_euc_g);
    let fewer = errs(core_flat) < errs(euc_flat)
        && errs(core_flat) < errs(emb_flat)
        && errs(core_linear) < errs(emb_g)
        && errs(core_g) < errs(euc_g);
    let _ = writeln!(
        md,
        "4. **fixel faster than both peers on S1, with fewer errors, like with like: {}** \
         (faster: {}; fewer errors: {}). Each renderer on its fastest path for the same image \
         (section \"The peers\" below), colour interpolated the same way: flat with flat; \
         fixel's screen-linear Gouraud with embedded-3dgfx's, which is screen-linear; fixel's \
         perspective-correct Gouraud (the exact setting) with euc's, which is \
         perspective-correct. Per frame:\n\
         \x20   - flat: fixel {}; euc {} ({} fixel's); embedded-3dgfx {} ({}).\n\
         \x20   - Gouraud, screen-linear: fixel {}; embedded-3dgfx {} ({}).\n\
         \x20   - Gouraud, perspective-correct: fixel {}; euc {} ({}).\n\
         \x20   - Errors over the 20 frames, counted as coverage mismatches + pixels written \
         twice + pixels over 1 LSB: flat fixel {}, euc {}, embedded-3dgfx {}; screen-linear \
         Gouraud fixel {}, embedded-3dgfx {}; perspective-correct Gouraud fixel {}, euc {}.\n\
         \x20   - fixel's screen-linear Gouraud puts {} pixels over 1 LSB (by up to {:.2} LSB) \
         against the perspective-correct reference; perspective correction removes them for \
         {:.0}% more time on the core path.\n\
         \x20   - euc rasterizes the unsnapped `f32` vertices: its coverage errors are the {} \
         pixels whose centres lie within 1/512 px of an edge, on the other side of it from the \
         snapped edge (against the ideal geometry it has {}; fixel {}). It wrote no pixel twice \
         on these frames (its edge test is inclusive: a centre exactly on a shared edge would \
         be drawn twice).\n\
         \x20   - embedded-3dgfx truncates vertices to whole pixels and writes Rgb565, so its \
         flat colour is off by 2 LSB everywhere (the flat colour's green, 128, is 130 in \
         Rgb565) and its Gouraud colour by up to {:.1} LSB; its coverage is off by thousands \
         of pixels with {} pixels written twice (flat).\n",
        if faster && fewer { "met" } else { "not met" },
        if faster { "yes" } else { "no" },
        if fewer { "yes" } else { "no" },
        cost(core_flat, n_core_flat),
        cost(euc_flat, n_euc_flat),
        ratio(euc_flat, n_euc_flat, core_flat, n_core_flat),
        cost(emb_flat, n_emb_flat),
        ratio(emb_flat, n_emb_flat, core_flat, n_core_flat),
        cost(core_linear, n_core_linear),
        cost(emb_g, n_emb_g),
        ratio(emb_g, n_emb_g, core_linear, n_core_linear),
        cost(core_g, n_core_g),
        cost(euc_g, n_euc_g),
        ratio(euc_g, n_euc_g, core_g, n_core_g),
        errs(core_flat),
        errs(euc_flat),
        errs(emb_flat),
        errs(core_linear),
        errs(emb_g),
        errs(core_g),
        errs(euc_g),
        core_linear.metrics.off_by_more_than_1,
        core_linear.metrics.max_error,
        100.0 * (core_g.time.min / core_linear.time.min - 1.0),
        euc_flat.metrics.mismatches(),
        unsnapped_euc,
        unsnapped_core,
        emb_g.metrics.max_error,
        emb_flat.metrics.double_hits_measured.unwrap_or(0),
    );

    // The peers, job by job.
    let _ = writeln!(
        md,
        "## The peers\n\n\
         Each job renders the 20 S1 frames and nothing else: clear colour and depth, draw, \
         and for fixel the flush of its full-frame tile into a host frame buffer (the peers \
         draw into theirs directly). The frames measured for error, the masks and the \
         pixel-write counts come from separate, untimed runs of the same code. Instructions \
         are counted by callgrind, one job at a time, over one pass of the 20 frames after an \
         untimed one (the example runs this for each job; without valgrind the column is \
         empty):\n\n\
         ```sh\n\
         cargo build --release --example accuracy\n\
         valgrind --tool=callgrind --callgrind-out-file=/dev/null --collect-atstart=no \\\n\
         \x20   --toggle-collect='*counted_frames*' target/release/examples/accuracy count JOB\n\
         ```\n\n\
         Times are the fastest frames of the interleaved S1 run above. Each ratio is against \
         fixel's job of the same kind (flat, screen-linear or perspective-correct Gouraud).\n\n\
         | scene | JOB | renderer and path | colour interpolation | instructions per frame | \
         vs fixel | fastest frame ms | vs fixel | errors |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|"
    );
    for (name, base) in [
        ("fixel-flat", "fixel-flat"),
        ("euc-flat", "fixel-flat"),
        ("emb3d-flat", "fixel-flat"),
        ("emb3d-flat-record", "fixel-flat"),
        ("fixel-gouraud-linear", "fixel-gouraud-linear"),
        ("emb3d-gouraud", "fixel-gouraud-linear"),
        ("fixel-gouraud-exact", "fixel-gouraud-exact"),
        ("euc-gouraud", "fixel-gouraud-exact"),
    ] {
        let (r, n) = peer_row(name)?;
        let (b, bn) = peer_row(base)?;
        let (_, _, path, interpolation) = PEER_JOBS
            .iter()
            .find(|j| j.0 == name)
            .ok_or("a job of PEER_JOBS")?;
        let n_cell = per_frame(n).map_or("-".into(), |n| format!("{n:.0}"));
        let n_ratio = n
            .zip(bn)
            .map_or("-".into(), |(a, b)| format!("{:.2}", a as f64 / b as f64));
        let _ = writeln!(
            md,
            "| {} | `{name}` | {path} | {interpolation} | {n_cell} | {n_ratio} | {:.3} | {:.2} | {} |",
            r.scene,
            r.time.min,
            r.time.min / b.time.min,
            errs(r),
        );
    }
    let _ = writeln!(
        md,
        "\nembedded-3dgfx's public paths for S1 flat draw the same image (the example checks \
         it on every frame): through the engine (`record` + `execute`) {}, immediately \
         ({}) {}. `record` transforms each face's three vertices again instead of each vertex \
         once, clips every face against five planes and stores the primitives; `execute` then \
         draws them with the same per-primitive rasterizer and tracks a dirty region. \
         `execute_tiled` adds a binning pass before the same rasterizer, and its bins are a \
         `heapless::Vec` of `BIN_CAP` tiles of `BIN_CAP` triangle indices each, so holding \
         S1's triangles would take several megabytes: it is not measured. For vertex colours \
         the immediate path is the only one: no render mode draws unlit vertex colours \
         (`GouraudLightDir` lights them).\n",
        cost(emb_record, n_emb_record),
        PEER_JOBS[6].2,
        cost(emb_flat, n_emb_flat),
    );

    md.push_str(&cortex_m4_section(&rows));

    // Reading.
    let _ = writeln!(md, "## Reading: what each accuracy step costs\n");
    let _ = writeln!(
        md,
        "Per setting, against the scene's default in the same run (fastest frames; mean error \
         over covered pixels; mismatches are coverage):\n"
    );
    for (scene, rows) in [
        ("S1 gouraud", &gouraud_rows),
        ("S1 lit", &lit_rows),
        ("S3", &s3_rows),
    ] {
        let d = &rows[0];
        let mut lines = Vec::new();
        for r in rows.iter().skip(1) {
            lines.push(format!(
                "{} {:+.0}% time, {:.3} LSB mean, {:.1} dB, {} mismatches",
                short(r),
                100.0 * (r.ratio() - 1.0),
                r.metrics.mean_error,
                r.metrics.psnr,
                r.metrics.mismatches()
            ));
        }
        let _ = writeln!(
            md,
            "- **{scene}** (default {:.3} ms, {:.3} LSB mean, {:.1} dB, {} mismatches): {}.",
            d.time.min,
            d.metrics.mean_error,
            d.metrics.psnr,
            d.metrics.mismatches(),
            lines.join("; ")
        );
    }
    let _ = writeln!(md);
    md.push_str(include_str!("accuracy/reading.md"));
    std::fs::write("results/accuracy.md", md).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote results/accuracy.md and results/accuracy.svg in {:.0} s",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
