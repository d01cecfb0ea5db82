//! `inbetween`: interpolation-based animation from the command line.
//!
//! Exit codes: 0 success, 2 bad input (a one-line message on stderr naming the file, line or
//! field and the problem), 1 internal error (a bug: please report it), 130 interrupted.

mod cmd;
mod failure;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub(crate) use failure::Failure;
pub(crate) use output::Ctx;

const EXAMPLES: &str = "\
Examples:
  inbetween curve eval walk.json --sample 0:48:0.5   evaluate a key-frame curve (JSON out)
  inbetween mesh info bunny.obj              counts, bounds, closed/manifold/genus, volume
  inbetween mesh info bunny.obj --json       the same as JSON
  inbetween mesh convert bunny.obj bunny.ply convert between OBJ, PLY, STL (and read glTF)

Exit codes: 0 ok, 2 bad input, 1 internal error, 130 interrupted.";

/// Interpolation-based computer animation: key frames, scene scripts, deformers, 3D shape
/// interpolation and 2D morphing.
#[derive(Parser, Debug)]
#[command(name = "inbetween", version, about, long_about = None, after_help = EXAMPLES)]
struct Cli {
    /// Print nothing but results and errors.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Print more about what is being done (repeat for more).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    /// Worker threads (default: all cores). Results are identical for every count.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evaluate and plot key-frame curves (Blender-compatible curve JSON).
    #[command(subcommand)]
    Curve(cmd::curve::CurveCommand),
    /// Deform a mesh by a JSON spec of stages (lattice FFD, SimpleDeform, pull, Barr, ...).
    Deform(cmd::deform::DeformArgs),
    /// Inspect and convert mesh files.
    #[command(subcommand)]
    Mesh(cmd::mesh::MeshCommand),
    /// Morph two images: Beier–Neely feature lines or a two-pass mesh warp, with dissolves.
    Morph(cmd::morph::MorphArgs),
}

fn run(cli: Cli) -> Result<(), Failure> {
    if let Some(n) = cli.threads {
        if n == 0 {
            return Err(Failure::input("--threads: must be at least 1"));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Failure::internal(format!("cannot start {n} threads: {e}")))?;
    }
    let ctx = Ctx { quiet: cli.quiet, verbose: cli.verbose };
    match cli.command {
        Command::Curve(c) => cmd::curve::run(c, &ctx),
        Command::Deform(a) => cmd::deform::run(a, &ctx),
        Command::Mesh(c) => cmd::mesh::run(c, &ctx),
        Command::Morph(a) => cmd::morph::run(a, &ctx),
    }
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        eprintln!("inbetween: internal error: {info}");
        eprintln!("This is a bug; please report it with the command line that caused it.");
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            let code = match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => 0,
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => 2,
                _ => 2,
            };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match std::panic::catch_unwind(move || run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(f)) => f.report(),
        Err(_) => ExitCode::from(1),
    }
}
