//! Errors of the command, each with the exit code of its class and a message that names the
//! file, the place in it and what is wrong.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Exit codes, one per class of failure (the README of `examples/scenes` lists them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The renderer failed (not expected for a valid plan).
    Render = 1,
    /// The command line asks for something the simulator refuses (clap's own usage errors
    /// also exit with 2).
    Usage = 2,
    /// The scene file cannot be read, is not TOML, or a key or value in it is wrong.
    Scene = 3,
    /// An OBJ or PNG the scene names is missing or malformed.
    Asset = 4,
    /// The settings are impossible (a size out of range, tile larger than the screen, too
    /// many lights or objects, a material its mesh cannot feed).
    Settings = 5,
    /// An output file cannot be written.
    Output = 6,
}

/// A failure: its class and its message (already naming file, line and key).
#[derive(Debug)]
pub struct CliError {
    /// The class.
    pub exit: Exit,
    /// The message.
    pub message: String,
}

impl CliError {
    /// A failure of class `exit`.
    pub fn new(exit: Exit, message: impl Into<String>) -> Self {
        CliError {
            exit,
            message: message.into(),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// The scene file's text, to turn byte spans into lines and columns.
#[derive(Debug, Clone)]
pub struct Source {
    /// The file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
}

impl Source {
    /// `(line, column)`, both from 1, of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before.get(start..).map_or(1, |s| s.chars().count() + 1);
        (line, column)
    }

    /// `file:line:column` of a span.
    pub fn at(&self, span: &Range<usize>) -> String {
        let (line, column) = self.line_col(span.start);
        format!("{}:{line}:{column}", self.path.display())
    }

    /// The source line of a span with a caret line under the span.
    pub fn excerpt(&self, span: &Range<usize>) -> String {
        let (line, column) = self.line_col(span.start);
        let Some(text) = self.text.lines().nth(line - 1) else {
            return String::new();
        };
        let width = self
            .text
            .get(span.clone())
            .map_or(1, |s| s.lines().next().map_or(1, |l| l.chars().count()))
            .max(1);
        let gutter = line.to_string().len();
        format!(
            "{:gutter$} |\n{line} | {text}\n{:gutter$} | {}{}",
            "",
            "",
            " ".repeat(column - 1),
            "^".repeat(width)
        )
    }

    /// A message about the value at `span`, `key` naming it: `file:line:col: key: message`
    /// and the excerpt.
    pub fn error_at(&self, span: &Range<usize>, key: &str, message: &str) -> String {
        let excerpt = self.excerpt(span);
        if excerpt.is_empty() || self.text.trim().is_empty() {
            format!("{}: {key}: {message}", self.at(span))
        } else {
            format!("{}: {key}: {message}\n{excerpt}", self.at(span))
        }
    }
}

/// A path relative to the scene file's directory (absolute paths stay as they are). A scene
/// read from standard input (`load::STDIN_NAME`) has no directory: its paths are relative to
/// the current directory.
pub fn relative_to(scene: &Path, file: &Path) -> PathBuf {
    match scene.parent() {
        Some(dir) if file.is_relative() => dir.join(file),
        _ => file.to_path_buf(),
    }
}
