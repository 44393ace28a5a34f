//! `stickleg view RUN_DIR`: the run as one self-contained, animated HTML page.

use std::path::{Path, PathBuf};

use super::{print_stdout, CliError};
use crate::output::view::gif::GifPace;
use crate::output::view::{self, ViewError, Window};

#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// Folder `stickleg run --out` wrote (trace.csv, spikes.csv, run.json).
    pub run_dir: PathBuf,
    /// The page to write [default: RUN_DIR/view.html].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Start of the part shown \[ms\] (default: the trace's start).
    #[arg(long, allow_hyphen_values = true)]
    pub from_ms: Option<f64>,
    /// End of the part shown \[ms\] (default: the trace's end).
    #[arg(long, allow_hyphen_values = true)]
    pub to_ms: Option<f64>,
    /// Sample interval of the page's traces \[ms\]; spike onsets keep 0.01 ms.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub step_ms: f64,
    /// Also write the leg's two views as an animated GIF (for slides) over
    /// the same window, at most 600 frames.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Frames per second of the GIF: 10, 20, 25 or 50 (a GIF times its
    /// frames in 1/100 s, so other rates would not play at --gif-speed).
    #[arg(long, default_value_t = 25)]
    pub gif_fps: u32,
    /// Simulated time per real time in the GIF (0.25: one 500 ms step
    /// lasts 2 s).
    #[arg(long, default_value_t = 0.25, allow_hyphen_values = true)]
    pub gif_speed: f64,
}

/// Most frames a GIF may have (600 frames of 1160 × 370 px are some 10 MB).
const MAX_GIF_FRAMES: f64 = 600.0;

impl From<ViewError> for CliError {
    fn from(e: ViewError) -> Self {
        CliError::input(e.to_string())
    }
}

/// The window the flags ask for, checked before any file is read.
fn window(args: &ViewArgs) -> Result<Window, CliError> {
    Window::new(
        args.from_ms,
        args.to_ms,
        args.step_ms,
        ["--from-ms", "--to-ms", "--step-ms"],
    )
    .map_err(CliError::input)
}

/// Writes the view of `run_dir` to `out` (atomically); returns its size \[bytes\].
pub fn write_view(run_dir: &Path, out: &Path, window: Window) -> Result<usize, CliError> {
    write_page(&crate::session::view::read(run_dir, window)?, out)
}

fn write_page(data: &view::ViewData, out: &Path) -> Result<usize, CliError> {
    let page = view::render(data);
    crate::output::write_file(out, page.as_bytes()).map_err(|e| {
        CliError::input(format!(
            "--out {}: cannot write the page: {e}",
            out.display()
        ))
    })?;
    Ok(page.len())
}

/// An output path `flag` names: a regular file or a free name in an
/// existing folder (a folder, a device or a FIFO there is refused, never
/// replaced).
fn check_target(flag: &str, path: &Path) -> Result<(), CliError> {
    let bad = |rule: String| CliError::input(format!("{flag} {}: {rule}", path.display()));
    crate::output::set::check_file_target(path, &[]).map_err(|e| bad(e.to_string()))?;
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(bad(format!(
            "is {}, not a file; name a file to write",
            crate::files::kind_of(&m.file_type())
        ))),
        Ok(_) => Ok(()),
        Err(_) => {
            let parent = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if parent.is_dir() {
                Ok(())
            } else {
                Err(bad(format!(
                    "its folder {} does not exist",
                    parent.display()
                )))
            }
        }
    }
}

pub fn run(args: &ViewArgs) -> Result<(), CliError> {
    let window = window(args)?;
    if ![10, 20, 25, 50].contains(&args.gif_fps) {
        return Err(CliError::input(format!(
            "--gif-fps: must be 10, 20, 25 or 50 (a GIF times frames in 1/100 s), got {}",
            args.gif_fps
        )));
    }
    let pace = GifPace {
        fps: args.gif_fps,
        speed: super::positive("--gif-speed", args.gif_speed)?,
    };
    let (data, footfall) = crate::session::view::read_with_footfall(&args.run_dir, window)?;
    if let (Some(_), Some(gif)) = (&footfall, &args.gif) {
        return Err(CliError::input(format!(
            "--gif {}: the GIF draws one leg; a body's view is its page and its footfall diagram",
            gif.display()
        )));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join("view.html"));
    let span_ms = (data.samples - 1) as f64 * data.step_ms;
    if args.gif.is_some() && span_ms / pace.frame_ms() > MAX_GIF_FRAMES {
        return Err(CliError::input(format!(
            "--gif: {span_ms} ms at --gif-speed {} and --gif-fps {} would be {:.0} frames, \
             more than {MAX_GIF_FRAMES}; choose a shorter window with --from-ms/--to-ms",
            pace.speed,
            pace.fps,
            span_ms / pace.frame_ms()
        )));
    }
    // Both targets checked before either is written; the GIF (the one
    // more likely to fail) first, so a failure leaves no page behind.
    check_target("--out", &out)?;
    let mut gif_text = String::new();
    if let Some(path) = &args.gif {
        check_target("--gif", path)?;
        let frames = view::gif::write(&data, path, pace).map_err(|e| {
            CliError::input(format!(
                "--gif {}: cannot write the GIF: {e}",
                path.display()
            ))
        })?;
        gif_text = format!("wrote {} ({frames} frames)\n", path.display());
    }
    if let Some(f) = &footfall {
        for name in ["footfall.svg", "footfall.png"] {
            check_target("the footfall diagram", &args.run_dir.join(name))?;
        }
        gif_text.push_str(&write_footfall(&args.run_dir, f)?);
    }
    let bytes = write_page(&data, &out)?;
    print_stdout(&format!(
        "wrote {} ({:.0} kB, self-contained: open it in any browser, offline)\n{gif_text}",
        out.display(),
        bytes as f64 / 1000.0
    ))
}

/// A body's footfall diagram, written into its run folder as footfall.svg
/// and footfall.png; the line that says so.
fn write_footfall(
    run_dir: &Path,
    footfall: &crate::output::footfall::Footfall,
) -> Result<String, CliError> {
    let written = footfall
        .write(run_dir)
        .map_err(|e| CliError::Run(e.into()))?;
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    Ok(format!(
        "wrote {} (the footfall diagram of {} legs: stance as bars)\n",
        names.join(" and "),
        footfall.legs.len()
    ))
}
