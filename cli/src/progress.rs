//! Progress of `fixel render` on stderr: per frame and, within a frame, per tile row (the
//! display records every tile the renderer flushes, see `debug::Recorder`).
//!
//! On a terminal it is a progress bar that advances with every tile. When stderr is not a
//! terminal (a log, a pipe), it is plain lines: one when the first frame starts, then at
//! most one a second. `-q` shows neither.

use std::io::{IsTerminal, Write as _};
use std::time::{Duration, Instant};

/// How often the plain lines are written, at most.
const LINE_EVERY: Duration = Duration::from_secs(1);

enum Mode {
    Off,
    Bar(indicatif::ProgressBar),
    Lines { last: Option<Instant> },
}

/// The progress of a run of frames.
pub struct Progress {
    mode: Mode,
    started: Instant,
    /// Frames of the run.
    count: u32,
    /// Tiles across the screen and down.
    tiles_across: u32,
    rows: u32,
    /// The frame being rendered and its index in the run.
    frame: u32,
    index: u32,
    /// The tile row the last update named.
    row: u32,
    /// Tiles flushed in the frame.
    done: u64,
}

impl Progress {
    /// Progress of `count` frames of `tiles_across x rows` tiles; nothing when `quiet`.
    pub fn new(quiet: bool, count: u32, tiles_across: u32, rows: u32) -> Progress {
        let mode = if quiet {
            Mode::Off
        } else if std::io::stderr().is_terminal() {
            let len = u64::from(count) * u64::from(tiles_across) * u64::from(rows);
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(len),
                indicatif::ProgressDrawTarget::stderr(),
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {msg}, {elapsed} elapsed, {eta} left",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix("rendering");
            Mode::Bar(bar)
        } else {
            Mode::Lines { last: None }
        };
        Progress {
            mode,
            started: Instant::now(),
            count,
            tiles_across: tiles_across.max(1),
            rows: rows.max(1),
            frame: 0,
            index: 0,
            row: 0,
            done: 0,
        }
    }

    fn text(&self) -> String {
        format!(
            "frame {} ({} of {}), tile row {} of {}",
            self.frame,
            self.index + 1,
            self.count,
            self.row + 1,
            self.rows
        )
    }

    fn show(&mut self, force: bool) {
        let text = self.text();
        match &mut self.mode {
            Mode::Off => {}
            Mode::Bar(bar) => bar.set_message(text),
            Mode::Lines { last } => {
                let now = Instant::now();
                if force || last.is_none_or(|t| now.duration_since(t) >= LINE_EVERY) {
                    *last = Some(now);
                    let elapsed = now.duration_since(self.started).as_secs_f64();
                    let per_frame = u64::from(self.tiles_across) * u64::from(self.rows);
                    let total = per_frame * u64::from(self.count);
                    let done = self.tiles_before() + self.done;
                    let left = if done == 0 {
                        String::new()
                    } else {
                        let rest = elapsed * (total - done.min(total)) as f64 / done as f64;
                        format!(", about {rest:.0} s left")
                    };
                    let mut err = std::io::stderr().lock();
                    let _ = writeln!(err, "rendering {text}, {elapsed:.1} s elapsed{left}");
                }
            }
        }
    }

    /// Frame `frame`, the `index`-th of the run (from 0), starts.
    pub fn frame(&mut self, index: u32, frame: u32) {
        self.index = index;
        self.frame = frame;
        self.row = 0;
        self.done = 0;
        if let Mode::Bar(bar) = &self.mode {
            bar.set_position(self.tiles_before());
        }
        let first = matches!(self.mode, Mode::Lines { last: None });
        self.show(first);
    }

    fn tiles_before(&self) -> u64 {
        u64::from(self.index) * u64::from(self.tiles_across) * u64::from(self.rows)
    }

    /// The renderer has flushed `flushed` tiles of the frame.
    pub fn tiles(&mut self, flushed: usize) {
        if matches!(self.mode, Mode::Off) {
            return;
        }
        let done = (flushed as u64).min(u64::from(self.tiles_across) * u64::from(self.rows));
        self.done = done;
        if let Mode::Bar(bar) = &self.mode {
            bar.set_position(self.tiles_before() + done);
        }
        let row = ((done / u64::from(self.tiles_across)) as u32).min(self.rows - 1);
        if row != self.row {
            self.row = row;
            self.show(false);
        }
    }

    /// The run is over: the bar is cleared (the summary follows).
    pub fn finish(self) {
        if let Mode::Bar(bar) = self.mode {
            bar.finish_and_clear();
        }
    }
}
