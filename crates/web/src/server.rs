//! The HTTP server on `tiny_http`: a few worker threads that read each request (with the
//! body limit), hand it to [`App::handle`] and write the answer with the security headers.

use std::sync::Arc;
use std::thread::JoinHandle;

use crate::app::{App, Request, Response, SECURITY_HEADERS};
use crate::security::{MAX_BODY, new_token, read_body};

/// How to start the editor.
#[derive(Clone, Debug)]
pub struct Config {
    /// The project folder (everything served and written stays inside it).
    pub root: std::path::PathBuf,
    /// A file to open first, relative to `root`.
    pub open: Option<String>,
    /// The address to bind (default `127.0.0.1`).
    pub bind: String,
    /// The port (0: any free port).
    pub port: u16,
    /// Worker threads.
    pub workers: usize,
}

impl Config {
    /// Serves `root` on `127.0.0.1`, any free port, four workers.
    pub fn new(root: impl Into<std::path::PathBuf>) -> Config {
        Config { root: root.into(), open: None, bind: "127.0.0.1".into(), port: 0, workers: 4 }
    }
}

/// Why the server could not start.
#[derive(Debug)]
pub enum StartError {
    /// The project folder is missing or not a folder.
    Root(std::io::Error),
    /// The address could not be bound.
    Bind(String),
}

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartError::Root(e) => write!(f, "project folder: {e}"),
            StartError::Bind(e) => write!(f, "cannot listen: {e}"),
        }
    }
}

impl std::error::Error for StartError {}

/// A running server.
pub struct Running {
    /// The URL to open (with the token).
    pub url: String,
    /// The port.
    pub port: u16,
    /// The access token.
    pub token: String,
    server: Arc<tiny_http::Server>,
    workers: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Running {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running").field("url", &self.url).finish_non_exhaustive()
    }
}

impl Running {
    /// Blocks until the server stops.
    pub fn wait(self) {
        for w in self.workers {
            let _ = w.join();
        }
    }

    /// Stops the server.
    pub fn stop(self) {
        self.server.unblock();
        for _ in 1..self.workers.len() {
            self.server.unblock();
        }
        for w in self.workers {
            let _ = w.join();
        }
    }
}

fn respond(req: tiny_http::Request, r: Response) {
    let mut resp = tiny_http::Response::from_data(r.body).with_status_code(r.status);
    let mut headers = vec![("Content-Type", r.content_type)];
    headers.extend_from_slice(SECURITY_HEADERS);
    for (k, v) in headers {
        if let Ok(h) = tiny_http::Header::from_bytes(k.as_bytes(), v.as_bytes()) {
            resp.add_header(h);
        }
    }
    let _ = req.respond(resp);
}

fn serve_one(app: &App, mut req: tiny_http::Request) {
    let headers: Vec<(String, String)> = req
        .headers()
        .iter()
        .map(|h| (h.field.as_str().as_str().to_string(), h.value.as_str().to_string()))
        .collect();
    let declared = req.body_length();
    let body = match read_body(req.as_reader(), declared, MAX_BODY) {
        Ok(b) => b,
        Err(r) => {
            let e = Response {
                status: r.status(),
                content_type: "application/json",
                body: serde_json::json!({"error": r.to_string()}).to_string().into_bytes(),
            };
            return respond(req, e);
        }
    };
    let request = Request {
        method: req.method().as_str().to_string(),
        target: req.url().to_string(),
        headers,
        body,
    };
    // A bug in a handler answers 500 and keeps the worker alive.
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| app.handle(&request)))
        .unwrap_or_else(|_| Response {
            status: 500,
            content_type: "application/json",
            body: br#"{"error": "internal error (a bug): see the server's output"}"#.to_vec(),
        });
    respond(req, r);
}

/// Turns Nagle's algorithm off on the listening socket; Linux copies the option to every
/// accepted connection. Without it, a keep-alive connection waits for the client's delayed
/// ACK (40 ms) between the response's header and body segments — longer than the whole
/// evaluation of a drag step.
#[cfg(target_os = "linux")]
fn no_delay(listener: &std::net::TcpListener) {
    use std::os::fd::AsRawFd;
    unsafe extern "C" {
        fn setsockopt(
            fd: i32,
            level: i32,
            name: i32,
            value: *const core::ffi::c_void,
            len: u32,
        ) -> i32;
    }
    const IPPROTO_TCP: i32 = 6;
    const TCP_NODELAY: i32 = 1;
    let one: i32 = 1;
    // SAFETY: a valid socket descriptor owned by `listener`, a pointer to a live i32 and its
    // size; setsockopt does not keep the pointer.
    let _ = unsafe {
        setsockopt(
            listener.as_raw_fd(),
            IPPROTO_TCP,
            TCP_NODELAY,
            (&raw const one).cast(),
            size_of::<i32>() as u32,
        )
    };
}

#[cfg(not(target_os = "linux"))]
fn no_delay(_listener: &std::net::TcpListener) {}

/// Starts the server; the answer carries the URL to print.
pub fn start(config: &Config) -> Result<Running, StartError> {
    let bind_err = |e: &dyn std::fmt::Display| {
        StartError::Bind(format!("{}:{}: {e}", config.bind, config.port))
    };
    let listener = std::net::TcpListener::bind((config.bind.as_str(), config.port))
        .map_err(|e| bind_err(&e))?;
    no_delay(&listener);
    let server = tiny_http::Server::from_listener(listener, None).map_err(|e| bind_err(&e))?;
    let port = server.server_addr().to_ip().map_or(config.port, |a| a.port());
    let token = new_token();
    let app = Arc::new(
        App::new(&config.root, token.clone(), &config.bind, port, config.open.clone())
            .map_err(StartError::Root)?,
    );
    let host =
        if config.bind.contains(':') { format!("[{}]", config.bind) } else { config.bind.clone() };
    let host = if host == "0.0.0.0" || host == "[::]" { "127.0.0.1".to_string() } else { host };
    let url = format!("http://{host}:{port}/?token={token}");
    let server = Arc::new(server);
    let workers = (0..config.workers.max(1))
        .map(|_| {
            let (s, a) = (Arc::clone(&server), Arc::clone(&app));
            std::thread::spawn(move || {
                while let Ok(req) = s.recv() {
                    serve_one(&a, req);
                }
            })
        })
        .collect();
    Ok(Running { url, port, token, server, workers })
}
