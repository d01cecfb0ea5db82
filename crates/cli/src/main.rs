//! `inbetween`: interpolation-based animation from the command line.
//!
//! Exit codes: 0 success, 2 bad input (a one-line message on stderr naming the file, line or
//! field and the problem), 1 internal error (a bug: please report it), 130 interrupted.

mod cmd;
mod failure;
mod frames;
mod loader;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub(crate) use failure::Failure;
pub(crate) use output::Ctx;

const EXAMPLES: &str = "\
Examples:
  inbetween demo -o out/                             the showcase: every technique, index.html
  inbetween mesh info bunny.obj                      counts, bounds, closed/manifold/genus, volume
  inbetween mesh convert bunny.obj bunny.ply         OBJ / PLY / STL (and glTF/GLB in)
  inbetween curve eval curve.json --sample 1:48:1    key-frame curves (Blender-compatible JSON)
  inbetween eval scene.inb --frames 1-100            channel values of a scene script
  inbetween check scene.inb                          validate a scene script
  inbetween deform bunny.obj --spec twist.json -o twisted.obj
  inbetween shape a.obj b.obj --method sphere --frames 30 -o out/
  inbetween morph a.png b.png --lines lines.json --frames 30 -o out/
  inbetween blend head.obj --target smile=smile.obj --weights w.json -o out/
  inbetween tween2d keys.json --frames 24 -o out/   2D key drawings in-betweened (SVG/PNG/GIF)

Run `inbetween COMMAND --help` for each command's options and more examples.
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
    /// Deform a mesh by a JSON spec of stages (lattice FFD, `SimpleDeform`, pull, Barr, ...).
    Deform(cmd::deform::DeformArgs),
    /// Blend shapes: a base mesh and weighted targets, with in-betweens and correctives.
    Blend(cmd::blend::BlendArgs),
    /// Inspect and convert mesh files.
    #[command(subcommand)]
    Mesh(cmd::mesh::MeshCommand),
    /// Morph two images: Beier–Neely feature lines or a two-pass mesh warp, with dissolves.
    Morph(cmd::morph::MorphArgs),
    /// Render the showcase (every technique) from built-in scenes into a folder with index.html.
    Demo(cmd::demo::DemoArgs),
    /// Render a .inb scene to frames (PNG, OBJ), animations (GIF, APNG, MP4, `WebM`), glTF, USDA.
    Render(cmd::render::RenderArgs),
    /// Evaluate a .inb scene: channel values per frame as JSON or CSV.
    Eval(cmd::eval::EvalArgs),
    /// Interpolate between two 3D shapes (§4.4): matching, star, axial, sphere, recursive, remesh.
    Shape(cmd::shape::ShapeCommand),
    /// In-between 2D key drawings (§4.1): correspondence, moving point constraints, SVG/PNG/GIF.
    Tween2d(cmd::tween2d::Tween2dArgs),
    /// Validate a .inb scene (errors with file, line, column and a caret; exit 2).
    Check(cmd::eval::CheckArgs),
    /// The interactive editor in the browser: curves, live script, 3D preview, morph lines.
    Serve(cmd::serve::ServeArgs),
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
        Command::Blend(a) => cmd::blend::run(a, &ctx),
        Command::Mesh(c) => cmd::mesh::run(c, &ctx),
        Command::Morph(a) => cmd::morph::run(a, &ctx),
        Command::Demo(a) => cmd::demo::run(a, &ctx),
        Command::Render(a) => cmd::render::run(a, &ctx),
        Command::Eval(a) => cmd::eval::eval(a, &ctx),
        Command::Shape(c) => cmd::shape::run(c, &ctx),
        Command::Tween2d(a) => cmd::tween2d::run(a, &ctx),
        Command::Check(a) => cmd::eval::check(a, &ctx),
        Command::Serve(a) => cmd::serve::run(a, &ctx),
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
