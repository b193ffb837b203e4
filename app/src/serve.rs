//! `quadflat serve`: the built site (`dist/`: the browser playground, and the book under
//! `dist/docs/` once built) over HTTP on 127.0.0.1 only, for people who build from source.
//!
//! A static server and no more: GET and HEAD, one file a request, `index.html` for a
//! directory, the MIME types the page needs (`application/wasm` lets the browser compile
//! the module as it streams), no path outside the directory (a `..` or a link out is
//! refused), and each connection closed after its answer.

use anyhow::{Context, bail};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};

/// Serves `dir` on 127.0.0.1:`port` (0: a free port) until the process is stopped. The
/// first line on `out` is the address, so a script can read the port it got.
pub fn serve(dir: &Path, port: u16, out: &mut dyn Write) -> anyhow::Result<i32> {
    if !dir.join("index.html").is_file() {
        bail!("`{}` holds no built site (no index.html): build it with `bash web/build.sh`", dir.display());
    }
    let root = dir.canonicalize().with_context(|| format!("cannot open `{}`", dir.display()))?;
    let listener =
        TcpListener::bind(("127.0.0.1", port)).with_context(|| format!("cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener.local_addr()?;
    writeln!(out, "serving {} at http://{addr}/ (Ctrl-C stops)", root.display())?;
    out.flush()?;
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let root = root.clone();
        std::thread::spawn(move || {
            let _ = answer(&root, stream);
        });
    }
    Ok(0)
}

/// Reads one request from `stream` and answers it.
fn answer(root: &Path, mut stream: TcpStream) -> std::io::Result<()> {
    stream.set_read_timeout(Some(std::time::Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut line = String::new();
    reader.by_ref().take(8192).read_line(&mut line)?;
    // The headers are read and dropped (up to 64 KiB).
    let mut header = String::new();
    let mut left = 65536usize;
    while left > 0 {
        header.clear();
        let n = reader.by_ref().take(8192).read_line(&mut header)?;
        if n == 0 || header == "\r\n" || header == "\n" {
            break;
        }
        left = left.saturating_sub(n);
    }
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    if method != "GET" && method != "HEAD" {
        return reply(&mut stream, "405 Method Not Allowed", "text/plain", b"GET or HEAD only\n", method == "HEAD");
    }
    match resolve(root, target) {
        Some(file) => match std::fs::read(&file) {
            Ok(body) => reply(&mut stream, "200 OK", mime(&file), &body, method == "HEAD"),
            Err(_) => reply(&mut stream, "404 Not Found", "text/plain", b"not found\n", method == "HEAD"),
        },
        None => reply(&mut stream, "404 Not Found", "text/plain", b"not found\n", method == "HEAD"),
    }
}

/// The file a request target names under `root`: the path decoded, its query dropped,
/// `index.html` for a directory; `None` for a path that leaves `root` or names nothing.
pub fn resolve(root: &Path, target: &str) -> Option<PathBuf> {
    let path = target.split(['?', '#']).next()?;
    let decoded = crate::percent::percent_decode(path)?;
    let mut file = root.to_path_buf();
    for c in Path::new(decoded.trim_start_matches('/')).components() {
        match c {
            Component::Normal(part) => file.push(part),
            Component::CurDir => {}
            _ => return None,
        }
    }
    if file.is_dir() {
        file.push("index.html");
    }
    // A link may not lead out of the directory either.
    let real = file.canonicalize().ok()?;
    (real.starts_with(root) && real.is_file()).then_some(real)
}

/// The content type of the site's files, by extension.
fn mime(file: &Path) -> &'static str {
    match file.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "wasm" => "application/wasm",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        "woff2" => "font/woff2",
        "txt" | "md" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

fn reply(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8], head: bool) -> std::io::Result<()> {
    let header = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(header.as_bytes())?;
    if !head {
        stream.write_all(body)?;
    }
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_resolve_inside_the_directory_only() {
        let dir = std::env::temp_dir().join(format!("quadflat-serve-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("docs")).unwrap();
        std::fs::write(dir.join("index.html"), "<p>page</p>").unwrap();
        std::fs::write(dir.join("docs/index.html"), "<p>book</p>").unwrap();
        std::fs::write(dir.join("a b.js"), "x").unwrap();
        let root = dir.canonicalize().unwrap();
        assert_eq!(resolve(&root, "/"), Some(root.join("index.html")));
        assert_eq!(resolve(&root, "/?backend=webgl#preset=x"), Some(root.join("index.html")));
        assert_eq!(resolve(&root, "/docs/"), Some(root.join("docs/index.html")));
        assert_eq!(resolve(&root, "/a%20b.js"), Some(root.join("a b.js")));
        assert_eq!(resolve(&root, "/../etc/passwd"), None);
        assert_eq!(resolve(&root, "/docs/../../x"), None);
        assert_eq!(resolve(&root, "/%2e%2e/x"), None);
        assert_eq!(resolve(&root, "/missing.wasm"), None);
        assert_eq!(resolve(&root, "/%zz"), None);
        assert_eq!(mime(Path::new("m.wasm")), "application/wasm");
        std::fs::remove_dir_all(&dir).ok();
    }
}
