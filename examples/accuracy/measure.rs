//! Timing, metrics over several frames, and the rows of `results/accuracy.md`.

use fixel::host::metrics::{psnr, Metrics};
use std::time::Instant;

/// Median of `samples` (the mean of the two middle values for an even count; NaN when empty).
pub fn median(samples: &mut [f64]) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    if n % 2 == 1 {
        samples[n / 2]
    } else {
        0.5 * (samples[n / 2 - 1] + samples[n / 2])
    }
}

/// A renderer to time: `run(k)` renders frame `k`; `frames` are timed one by one.
pub struct Job<'a> {
    pub frames: Vec<u32>,
    pub run: Box<dyn FnMut(u32) + 'a>,
}

/// Host time per frame of a job: the median and the fastest sample, in milliseconds. On a
/// machine whose load exceeds its cores, a frame is preempted at random and the median
/// measures the scheduler as much as the renderer; the fastest of many samples of the same
/// deterministic work is the uncontended cost, so ratios and targets use it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    pub median: f64,
    pub min: f64,
}

/// Host time per frame of every job, measured interleaved: `warmup`
/// untimed rounds, then `runs` rounds, each round rendering every frame of every job once in
/// turn, each frame timed on its own. On a shared, noisy machine a load change then hits every
/// job alike instead of whichever one happened to be running, so the ratios between jobs are
/// much steadier than back-to-back measurements.
pub fn time_interleaved(jobs: &mut [Job<'_>], warmup: usize, runs: usize) -> Vec<Timing> {
    for _ in 0..warmup {
        for j in jobs.iter_mut() {
            for &k in &j.frames {
                (j.run)(k);
            }
        }
    }
    let mut samples: Vec<Vec<f64>> = jobs.iter().map(|_| Vec::new()).collect();
    for _ in 0..runs {
        for (j, s) in jobs.iter_mut().zip(samples.iter_mut()) {
            for &k in &j.frames {
                let t = Instant::now();
                (j.run)(k);
                s.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    samples
        .iter_mut()
        .map(|s| Timing {
            median: median(s),
            min: s.iter().copied().fold(f64::INFINITY, f64::min),
        })
        .collect()
}

/// Renders every frame of `job` once: the region `instructions` counts (kept out of line so
/// that callgrind can toggle collection on it).
#[inline(never)]
pub fn counted_frames(job: &mut Job<'_>) {
    for &k in &job.frames {
        (job.run)(k);
    }
}

/// The callgrind command that counts the instructions of the example's job `name`:
/// collection only inside [`counted_frames`], which the example's `count` mode calls once
/// after one untimed pass over the same frames.
pub fn callgrind_command(exe: &str, name: &str) -> Vec<String> {
    [
        "valgrind",
        "--tool=callgrind",
        "--callgrind-out-file=/dev/null",
        "--collect-atstart=no",
        "--toggle-collect=*counted_frames*",
        exe,
        "count",
        name,
    ]
    .map(String::from)
    .to_vec()
}

/// Instructions executed by the example's job `name` over its frames, from callgrind (`None`
/// if valgrind is not installed or the run fails). Deterministic: the same binary and job give
/// the same count on any load.
pub fn instructions(name: &str) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let cmd = callgrind_command(exe.to_str()?, name);
    let out = std::process::Command::new(&cmd[0])
        .args(&cmd[1..])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&out.stderr);
    let line = text.lines().find(|l| l.contains("Collected :"))?;
    line.rsplit(':').next()?.trim().parse().ok()
}

/// The mean squared error behind a PSNR (0 for `inf`).
pub fn mse_of(psnr_db: f64) -> f64 {
    if psnr_db.is_infinite() {
        0.0
    } else {
        255.0 * 255.0 / 10f64.powf(psnr_db / 10.0)
    }
}

/// RMS error over the whole image in LSB (background included), from the PSNR.
pub fn rmse(m: &Metrics) -> f64 {
    mse_of(m.psnr).sqrt()
}

fn sum_opt(a: Option<usize>, b: Option<usize>) -> Option<usize> {
    Some(a? + b?)
}

/// The metrics of several frames as one: counts add up, `max_error` is the largest, the mean
/// error is weighted by the compared pixels, and the PSNR is that of the total squared error
/// over all pixels of all frames. An optional count is known only if every frame has it.
/// `None` for no frames.
pub fn combine(frames: &[Metrics]) -> Option<Metrics> {
    let first = frames.first()?;
    let mut m = *first;
    let mut sum_err = first.mean_error * (3 * first.compared) as f64;
    let mut sum_sq = mse_of(first.psnr) * (3 * first.pixels) as f64;
    for f in &frames[1..] {
        m.pixels += f.pixels;
        m.covered_truth += f.covered_truth;
        m.covered_measured += f.covered_measured;
        m.missing += f.missing;
        m.extra += f.extra;
        m.double_hits_truth += f.double_hits_truth;
        m.double_hits_measured = sum_opt(m.double_hits_measured, f.double_hits_measured);
        m.compared += f.compared;
        m.max_error = m.max_error.max(f.max_error);
        m.off_by_more_than_1 += f.off_by_more_than_1;
        m.depth_order_errors = sum_opt(m.depth_order_errors, f.depth_order_errors);
        sum_err += f.mean_error * (3 * f.compared) as f64;
        sum_sq += mse_of(f.psnr) * (3 * f.pixels) as f64;
    }
    m.mean_error = if m.compared > 0 {
        sum_err / (3 * m.compared) as f64
    } else {
        0.0
    };
    m.within_1 = if m.compared > 0 {
        (m.compared - m.off_by_more_than_1) as f64 / m.compared as f64
    } else {
        1.0
    };
    m.psnr = psnr(if m.pixels == 0 {
        0.0
    } else {
        sum_sq / (3 * m.pixels) as f64
    });
    Some(m)
}

/// One row of the results table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Scene (and variant).
    pub scene: String,
    /// The knob varied, or "default", "corner", "peer".
    pub knob: String,
    /// Its setting.
    pub setting: String,
    /// Host time per frame.
    pub time: Timing,
    /// Time of the scene's default settings in the same run (for the ratio).
    pub default: Timing,
    /// Error against the reference (over all frames measured).
    pub metrics: Metrics,
    /// A peer renderer.
    pub peer: bool,
}

impl Row {
    /// Fastest frame over the default's fastest frame (see [`Timing`] for why the fastest).
    pub fn ratio(&self) -> f64 {
        self.time.min / self.default.min
    }
}

fn opt(v: Option<usize>) -> String {
    v.map_or_else(|| String::from("-"), |v| v.to_string())
}

/// The Markdown table of `rows`.
pub fn markdown_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scene | knob | setting | median ms | min ms | ratio vs default (min) | coverage \
         missing / extra | double hits | depth order | max err | mean err | PSNR dB | >1 LSB | \
         within 1 LSB |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let m = &r.metrics;
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.2} | {} / {} | {} | {} | {:.2} | {:.3} | {:.2} | {} | {:.3}% |\n",
            r.scene,
            r.knob,
            r.setting,
            r.time.median,
            r.time.min,
            r.ratio(),
            m.missing,
            m.extra,
            opt(m.double_hits_measured),
            opt(m.depth_order_errors),
            m.max_error,
            m.mean_error,
            m.psnr,
            m.off_by_more_than_1,
            100.0 * m.within_1,
        ));
    }
    s
}
