//! `fixel`: the host simulator. Renders a scene file (TOML, see `examples/scenes/README.md`)
//! to PNG with the library's fixed-point renderer, exactly as a microcontroller would render
//! it, prints the render plan and the RAM it needs, and writes the scene as a Rust module for a
//! `no_std` firmware crate (`export`, docs/simulator.md).
//!
//! ```text
//! fixel render scene.toml -o out.png [--size 320x240] [--tile 320x16] [--format rgb565]
//!              [--frames 0..200] [--apng anim.png] [--debug depth,overdraw,tiles] [--plan]
//!              [--eye X,Y,Z] [--target X,Y,Z] [--orbit DEGREES]
//! fixel plan scene.toml [settings]
//! fixel export scene.toml [-o module.rs] [--frame N] [settings]
//! ```
//!
//! Exit codes: 0 success, 1 render failure, 2 usage, 3 scene file, 4 asset (OBJ, PNG),
//! 5 impossible settings, 6 output. Nothing panics on any input: every failure is a
//! message naming the file, the line and the key. A setting that has no effect on the scene
//! is named in a warning on stderr.

mod build;
mod debug;
mod error;
mod export;
mod load;
mod progress;
mod run;
mod schema;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// The fixel host simulator: renders scene files (TOML; reference in examples/scenes/README.md)
/// to PNG with the fixed-point tile renderer, bit for bit as a microcontroller would, prints
/// the render plan and the RAM it needs there, and writes a scene as a Rust module for firmware.
#[derive(Debug, Parser)]
#[command(name = "fixel", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene file to PNG (one per frame), with progress on stderr and a summary of
    /// the work and memory.
    Render(RenderArgs),
    /// Print the render plan (passes, varyings, buffers, RAM on a microcontroller) without
    /// rendering.
    Plan(PlanArgs),
    /// Write the scene as a Rust module for a no_std firmware crate: its meshes, textures and
    /// cube maps as static data, the Scene, a Profile of exactly the features its plan uses
    /// (for fixel::scene::render_with) and the buffer sizes of the plan (docs/simulator.md).
    Export(export::ExportArgs),
}

/// `fixel render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML); `-` reads it from standard input (its relative asset paths then
    /// resolve against the current directory).
    pub scene: PathBuf,
    /// Output PNG (.png or no extension). With several frames, the frame number is added:
    /// out-0007.png. An existing directory (or a name ending in /) gets the scene file's
    /// name: DIR/SCENE.png. Missing directories are created. `-` writes the PNG to standard
    /// output (one frame, no --debug; the summary then goes to stderr).
    /// Default: the scene file's name with .png in the current directory (scene.png for `-`).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Frames to render: N, A..B (B excluded), A..=B, or all ([render] frames of the scene).
    /// At most 10000 frames unless --allow-many-frames.
    #[arg(long, value_name = "RANGE", value_parser = run::parse_frames)]
    pub frames: Option<run::FrameSpec>,
    /// Render more than 10000 frames in one run.
    #[arg(long)]
    pub allow_many_frames: bool,
    /// Turn the camera by DEGREES about the vertical line (world +y) through its target over
    /// the frames of the run, for previews: the k-th frame of n (from 0) is turned by
    /// DEGREES·k/n.
    #[arg(long, value_name = "DEGREES", value_parser = run::parse_degrees, allow_hyphen_values = true)]
    pub orbit: Option<f64>,
    /// Also write all frames as one animated PNG (.png, .apng or no extension).
    #[arg(long, value_name = "FILE")]
    pub apng: Option<PathBuf>,
    /// Frames per second of the animated PNG [default: 25].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub fps: Option<u16>,
    /// Debug views written next to each frame: depth, overdraw, tiles (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "VIEWS")]
    pub debug: Vec<run::DebugView>,
    /// Print the plan and stop without rendering.
    #[arg(long)]
    pub plan: bool,
    /// No progress and no summary (errors, warnings and notes are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub settings: build::Overrides,
}

/// `fixel plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    #[command(flatten)]
    pub settings: build::Overrides,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run::render(&args),
        Command::Plan(args) => run::plan(&args.scene, &args.settings),
        Command::Export(args) => {
            let words: Vec<String> = std::env::args().skip(1).collect();
            export::export(&args, &export::command_line(&words))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.exit as u8)
        }
    }
}
