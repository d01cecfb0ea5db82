//! `inbetween serve [SCENE_OR_DIR]`: the interactive editor (curve editor, live script, 3D
//! preview, morph panel) as a local web application. The server lives in the `web` crate;
//! this command only parses the arguments, starts it and prints the URL.

use std::path::PathBuf;

use clap::Args;

use crate::{Ctx, Failure};

/// `inbetween serve ...`
#[derive(Args, Debug)]
#[command(after_help = "\
The URL printed at start carries a random access token: only a browser with that URL can
use the editor. Files outside the project folder are never served or written.

Examples:
  inbetween serve scene.inb              edit scene.inb (the project is its folder)
  inbetween serve project/ --port 8080   browse and edit the files of project/
  inbetween serve scene.inb --no-open    print the URL, do not start a browser")]
pub(crate) struct ServeArgs {
    /// A scene (.inb), curve or morph JSON to open, or the project folder (default: `.`).
    pub(crate) path: Option<PathBuf>,
    /// The port (default: any free port).
    #[arg(long, default_value_t = 0)]
    pub(crate) port: u16,
    /// The address to listen on. Anything but loopback exposes the editor to the network
    /// (the token still protects it).
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDR")]
    pub(crate) bind: String,
    /// Do not start a browser.
    #[arg(long)]
    pub(crate) no_open: bool,
}

pub(crate) fn run(args: ServeArgs, ctx: &Ctx) -> Result<(), Failure> {
    let path = args.path.unwrap_or_else(|| PathBuf::from("."));
    let meta =
        std::fs::metadata(&path).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    let (root, open) = if meta.is_dir() {
        (path.clone(), None)
    } else {
        let root = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        (root, name)
    };
    if args.bind.parse::<std::net::IpAddr>().is_err() {
        return Err(Failure::input(format!("--bind: `{}` is not an IP address", args.bind)));
    }
    let mut config = web::Config::new(root);
    config.open = open;
    config.bind = args.bind.clone();
    config.port = args.port;
    let running = web::start(&config).map_err(|e| Failure::input(e.to_string()))?;
    println!("inbetween editor: {}", running.url);
    if !args.bind.starts_with("127.") && args.bind != "::1" {
        eprintln!("warning: listening on {} — reachable from other machines", args.bind);
    }
    ctx.info("press Ctrl+C to stop");
    if !args.no_open {
        for opener in ["xdg-open", "open"] {
            let ok = std::process::Command::new(opener)
                .arg(&running.url)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .is_ok();
            if ok {
                break;
            }
        }
    }
    running.wait();
    Ok(())
}
