//! Serves a project folder without the CLI: `cargo run -p inbetween-web --example serve DIR [FILE]`.

fn main() {
    let mut args = std::env::args().skip(1);
    let root = args.next().unwrap_or_else(|| ".".into());
    let mut cfg = inbetween_web::Config::new(root);
    cfg.open = args.next();
    match inbetween_web::start(&cfg) {
        Ok(r) => {
            println!("inbetween editor: {}", r.url);
            r.wait();
        }
        Err(e) => {
            eprintln!("serve: {e}");
            std::process::exit(2);
        }
    }
}
