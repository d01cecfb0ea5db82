//! The server's defences: the access token, Host and Origin checks against DNS rebinding,
//! confinement of every path to the project folder, and request size limits.
//!
//! The threat model is a local single-user server: other web pages open in the user's browser
//! (cross-site requests, DNS rebinding) and other local users must not read or write files
//! through it. Every API request needs the random token printed at start; every request's
//! `Host` must name the loopback or bind address with the server's port; a request carrying
//! an `Origin` (browsers add one to every cross-origin and every non-GET request) must come
//! from the server's own origin; paths are relative, have no `..`, and must resolve (after
//! following symlinks) inside the canonical project folder.

use std::fmt;
use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// The largest request body the API accepts (4 MiB: a scene, a curve file or a morph
/// project; images are never uploaded).
pub const MAX_BODY: usize = 4 << 20;

/// Why a request was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// No token, or the wrong one (401).
    Token,
    /// The `Host` header is missing or names another host (403; DNS rebinding).
    Host(String),
    /// The `Origin` header names another origin (403; cross-site request).
    Origin(String),
    /// A path is absolute, has `..`, or resolves outside the project folder (403).
    Path(String),
    /// The body is larger than the limit (413).
    TooLarge {
        /// The limit in bytes.
        limit: usize,
    },
}

impl Refusal {
    /// The HTTP status code.
    pub fn status(&self) -> u16 {
        match self {
            Refusal::Token => 401,
            Refusal::Host(_) | Refusal::Origin(_) | Refusal::Path(_) => 403,
            Refusal::TooLarge { .. } => 413,
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Token => write!(f, "missing or wrong access token"),
            Refusal::Host(h) => write!(f, "Host `{h}` is not this server (DNS rebinding?)"),
            Refusal::Origin(o) => write!(f, "Origin `{o}` is not this server"),
            Refusal::Path(p) => write!(f, "path `{p}` is outside the project folder"),
            Refusal::TooLarge { limit } => write!(f, "request body larger than {limit} bytes"),
        }
    }
}

impl std::error::Error for Refusal {}

/// A fresh random access token: 32 hexadecimal digits (128 bits) from the operating system's
/// random source (`/dev/urandom`), mixed with the clock and process id where that is missing.
pub fn new_token() -> String {
    let mut bytes = [0u8; 16];
    let ok = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if ok.is_err() {
        // No urandom (not Linux): the std hasher's per-process random keys, clock and pid.
        use std::hash::{BuildHasher, Hasher};
        for (i, chunk) in bytes.chunks_mut(8).enumerate() {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u128(
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos()),
            );
            h.write_u32(std::process::id());
            h.write_usize(i);
            chunk.copy_from_slice(&h.finish().to_le_bytes());
        }
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Compares two tokens in time independent of where they differ.
pub fn token_matches(given: &str, expected: &str) -> bool {
    let (a, b) = (given.as_bytes(), expected.as_bytes());
    if a.len() != b.len() || b.is_empty() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The hosts a request may name: `127.0.0.1`, `localhost`, `[::1]` and the bind address,
/// each with the server's port. A server bound to every interface (`0.0.0.0`, `::`) also
/// accepts any IP address literal with its port (`192.168.1.20:8080`, `[fe80::1]:8080`):
/// DNS rebinding needs a host *name* that the attacker's DNS resolves to this machine, and a
/// page can send an IP-literal `Host` only when it was itself loaded from that address, that
/// is from this server. Names other than `localhost` stay refused.
#[derive(Clone, Debug)]
pub struct HostPolicy {
    allowed: Vec<String>,
    /// `Some(port)` for a wildcard bind: IP literals with this port are allowed (IPv6 ones
    /// only for `::`).
    any_ip: Option<(u16, bool)>,
}

impl HostPolicy {
    /// The policy of a server bound to `bind` (an IP address text) on `port`.
    pub fn new(bind: &str, port: u16) -> HostPolicy {
        let mut allowed: Vec<String> =
            ["127.0.0.1", "localhost", "[::1]"].iter().map(|h| format!("{h}:{port}")).collect();
        let b = if bind.contains(':') && !bind.starts_with('[') {
            format!("[{bind}]")
        } else {
            bind.to_string()
        };
        let any_ip = match b.as_str() {
            "0.0.0.0" => Some((port, false)),
            "[::]" => Some((port, true)),
            _ => {
                let own = format!("{b}:{port}");
                if !allowed.contains(&own) {
                    allowed.push(own);
                }
                None
            }
        };
        HostPolicy { allowed, any_ip }
    }

    fn allows(&self, h: &str) -> bool {
        if self.allowed.iter().any(|a| a.eq_ignore_ascii_case(h)) {
            return true;
        }
        let Some((port, v6)) = self.any_ip else { return false };
        let Some((addr, p)) = h.rsplit_once(':') else { return false };
        if p.parse::<u16>() != Ok(port) {
            return false;
        }
        match addr.strip_prefix('[').and_then(|a| a.strip_suffix(']')) {
            Some(a) => v6 && a.parse::<std::net::Ipv6Addr>().is_ok(),
            None => addr.parse::<std::net::Ipv4Addr>().is_ok(),
        }
    }

    /// Checks the `Host` header (required).
    pub fn check_host(&self, host: Option<&str>) -> Result<(), Refusal> {
        match host {
            Some(h) if self.allows(h.trim()) => Ok(()),
            Some(h) => Err(Refusal::Host(h.to_string())),
            None => Err(Refusal::Host(String::new())),
        }
    }

    /// Checks the `Origin` header: absent is fine (same-origin GETs and non-browser
    /// clients); present, it must be `http://` and an allowed host.
    pub fn check_origin(&self, origin: Option<&str>) -> Result<(), Refusal> {
        let Some(o) = origin else { return Ok(()) };
        let o = o.trim();
        match o.strip_prefix("http://") {
            Some(h) if self.allows(h) => Ok(()),
            _ => Err(Refusal::Origin(o.to_string())),
        }
    }
}

/// Decodes `%XX` escapes and `+` (as a space) of a query-string value, once. Invalid
/// escapes are kept as written; bytes that are not UTF-8 make the value invalid (`None`).
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' if i + 2 < b.len() => {
                let hex = |c: u8| (c as char).to_digit(16);
                match (hex(b[i + 1]), hex(b[i + 2])) {
                    (Some(h), Some(l)) => {
                        out.push((h * 16 + l) as u8);
                        i += 3;
                        continue;
                    }
                    _ => out.push(b'%'),
                }
            }
            b'+' => out.push(b' '),
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8(out).ok()
}

/// The project folder, canonical, and the confinement of paths to it.
#[derive(Clone, Debug)]
pub struct Jail {
    root: PathBuf,
}

impl Jail {
    /// A jail at `root` (canonicalized; it must exist and be a folder).
    pub fn new(root: &Path) -> std::io::Result<Jail> {
        let root = root.canonicalize()?;
        if !root.is_dir() {
            return Err(std::io::Error::other(format!("{} is not a folder", root.display())));
        }
        Ok(Jail { root })
    }

    /// The canonical project folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Checks the form of a relative path: not empty, not absolute, no `..`, no NUL, no
    /// backslash (a Windows separator) and no drive prefix.
    fn lexical(rel: &str) -> Result<&Path, Refusal> {
        let bad = || Refusal::Path(rel.to_string());
        if rel.is_empty() || rel.contains('\0') || rel.contains('\\') {
            return Err(bad());
        }
        let p = Path::new(rel);
        for c in p.components() {
            match c {
                Component::Normal(_) | Component::CurDir => {}
                _ => return Err(bad()),
            }
        }
        Ok(p)
    }

    /// The real path of an existing file `rel` (relative to the root), refused when it
    /// leaves the root, also through a symlink.
    pub fn existing(&self, rel: &str) -> Result<PathBuf, Refusal> {
        let p = Self::lexical(rel)?;
        let full = self.root.join(p);
        let real = full.canonicalize().map_err(|_| Refusal::Path(rel.to_string()))?;
        if real.starts_with(&self.root) && real != self.root {
            Ok(real)
        } else {
            Err(Refusal::Path(rel.to_string()))
        }
    }

    /// The path to write `rel` to: its folder must exist inside the root (symlinks
    /// followed); the file itself, if it exists, must resolve inside the root too.
    pub fn writable(&self, rel: &str) -> Result<PathBuf, Refusal> {
        let p = Self::lexical(rel)?;
        let full = self.root.join(p);
        let bad = || Refusal::Path(rel.to_string());
        let name = full.file_name().ok_or_else(bad)?.to_os_string();
        let parent = full.parent().ok_or_else(bad)?;
        let real_parent = parent.canonicalize().map_err(|_| bad())?;
        if !real_parent.starts_with(&self.root) {
            return Err(bad());
        }
        let target = real_parent.join(&name);
        if std::fs::symlink_metadata(&target).is_ok() {
            let real = target.canonicalize().map_err(|_| bad())?;
            if !real.starts_with(&self.root) {
                return Err(bad());
            }
            return Ok(real);
        }
        Ok(target)
    }

    /// `real` (a path inside the root) relative to the root, with `/` separators.
    pub fn relative(&self, real: &Path) -> Option<String> {
        let r = real.strip_prefix(&self.root).ok()?;
        let parts: Vec<String> =
            r.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
        Some(parts.join("/"))
    }
}

/// Reads at most `limit` bytes of a body; more is [`Refusal::TooLarge`]. `declared` is the
/// `Content-Length`, refused early when it is over the limit.
pub fn read_body(
    reader: &mut dyn Read,
    declared: Option<usize>,
    limit: usize,
) -> Result<Vec<u8>, Refusal> {
    if declared.is_some_and(|n| n > limit) {
        return Err(Refusal::TooLarge { limit });
    }
    let mut buf = Vec::new();
    let n = reader
        .take(limit as u64 + 1)
        .read_to_end(&mut buf)
        .map_err(|_| Refusal::TooLarge { limit })?;
    if n > limit {
        return Err(Refusal::TooLarge { limit });
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_random_hex() {
        let a = new_token();
        let b = new_token();
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
        assert!(token_matches(&a, &a));
        assert!(!token_matches(&a, &b));
        assert!(!token_matches("", ""));
        assert!(!token_matches(&a[..31], &a));
    }

    #[test]
    fn decoding() {
        assert_eq!(percent_decode("a%2Fb").unwrap(), "a/b");
        assert_eq!(percent_decode("..%2f..%2fetc").unwrap(), "../../etc");
        assert_eq!(percent_decode("a+b%20c").unwrap(), "a b c");
        assert_eq!(percent_decode("100%").unwrap(), "100%");
        assert_eq!(percent_decode("%zz").unwrap(), "%zz");
        assert_eq!(percent_decode("%252e").unwrap(), "%2e");
        assert!(percent_decode("%ff").is_none());
    }

    #[test]
    fn hosts_and_origins() {
        let p = HostPolicy::new("127.0.0.1", 8080);
        assert!(p.check_host(Some("127.0.0.1:8080")).is_ok());
        assert!(p.check_host(Some("localhost:8080")).is_ok());
        assert!(p.check_host(Some("evil.example:8080")).is_err());
        assert!(p.check_host(Some("127.0.0.1:8081")).is_err());
        assert!(p.check_host(None).is_err());
        assert!(p.check_origin(None).is_ok());
        assert!(p.check_origin(Some("http://127.0.0.1:8080")).is_ok());
        assert!(p.check_origin(Some("https://127.0.0.1:8080")).is_err());
        assert!(p.check_origin(Some("http://evil.example")).is_err());
        assert!(p.check_origin(Some("null")).is_err());
        assert!(p.check_host(Some("192.168.1.20:8080")).is_err(), "a loopback bind");
        // Every interface: IP literals with the port, never names (DNS rebinding).
        let p = HostPolicy::new("0.0.0.0", 8080);
        assert!(p.check_host(Some("192.168.1.20:8080")).is_ok());
        assert!(p.check_host(Some("localhost:8080")).is_ok());
        assert!(p.check_origin(Some("http://10.0.0.7:8080")).is_ok());
        for bad in [
            "192.168.1.20:8081",
            "192.168.1.20",
            "evil.example:8080",
            "1.2.3.4.evil:8080",
            "[::1]x:8080",
            "[fe80::1]:8080",
            "999.1.1.1:8080",
        ] {
            assert!(p.check_host(Some(bad)).is_err(), "{bad}");
        }
        assert!(p.check_origin(Some("http://rebind.example:8080")).is_err());
        let p = HostPolicy::new("::", 8080);
        assert!(p.check_host(Some("[fe80::1]:8080")).is_ok());
        assert!(p.check_host(Some("10.0.0.7:8080")).is_ok());
        assert!(p.check_host(Some("[fe80::1]:80")).is_err());
    }

    #[test]
    fn body_limits() {
        let mut r: &[u8] = b"0123456789";
        assert_eq!(read_body(&mut r, None, 10).unwrap().len(), 10);
        let mut r: &[u8] = b"0123456789x";
        assert_eq!(read_body(&mut r, None, 10), Err(Refusal::TooLarge { limit: 10 }));
        let mut r: &[u8] = b"";
        assert_eq!(read_body(&mut r, Some(11), 10), Err(Refusal::TooLarge { limit: 10 }));
    }
}
