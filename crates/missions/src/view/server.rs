//! A tiny HTTP/1.1 server for the viewer (GET only, one request per connection).

use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

use super::replay::Replay;
use super::state::ViewState;
use super::{INDEX_HTML, VIEW_JS};

/// Where the state comes from.
#[derive(Clone)]
pub enum Source {
    /// A live DB's state, kept current by [`super::live::run`].
    Live(Arc<Mutex<ViewState>>),
    /// A replay; the page asks for times.
    Replay(Arc<Replay>),
}

/// The longest request head read (a GET with a query).
const MAX_REQUEST: usize = 8192;

/// Serves the viewer on `listener` until `shutdown`.
pub async fn serve(
    listener: TcpListener,
    source: Source,
    shutdown: impl std::future::Future<Output = ()>,
) {
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            c = listener.accept() => {
                let Ok((stream, _)) = c else { continue };
                let src = source.clone();
                tokio::spawn(async move {
                    let _ = tokio::time::timeout(Duration::from_secs(10), handle(stream, src)).await;
                });
            }
        }
    }
}

async fn handle(mut s: TcpStream, source: Source) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    while !buf.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = s.read(&mut chunk).await?;
        if n == 0 || buf.len() + n > MAX_REQUEST {
            return Ok(());
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    let head = String::from_utf8_lossy(&buf);
    let line = head.lines().next().unwrap_or("");
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let (status, ctype, body) = if method != "GET" {
        ("405 Method Not Allowed", "text/plain", "GET only\n".to_string())
    } else {
        match path {
            "/" | "/index.html" => ("200 OK", "text/html; charset=utf-8", INDEX_HTML.to_string()),
            "/view.js" => ("200 OK", "text/javascript; charset=utf-8", VIEW_JS.to_string()),
            "/info" => ("200 OK", "application/json", info(&source)),
            "/state" => {
                let t = query
                    .split('&')
                    .find_map(|kv| kv.strip_prefix("t="))
                    .and_then(|v| v.parse::<f64>().ok());
                ("200 OK", "application/json", state(&source, t))
            }
            _ => ("404 Not Found", "text/plain", "not found\n".to_string()),
        }
    };
    let resp = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(resp.as_bytes()).await?;
    s.write_all(body.as_bytes()).await?;
    s.shutdown().await
}

fn info(source: &Source) -> String {
    match source {
        Source::Live(_) => r#"{"mode":"live"}"#.to_string(),
        Source::Replay(r) => {
            let (a, b) = r.range();
            serde_json::json!({"mode": "replay", "start": a, "end": b,
                "files": r.files().iter().map(|f| f.display().to_string()).collect::<Vec<_>>()})
            .to_string()
        }
    }
}

fn state(source: &Source, t: Option<f64>) -> String {
    match source {
        Source::Live(s) => match s.lock() {
            Ok(s) => s.to_json(),
            Err(p) => p.into_inner().to_json(),
        },
        Source::Replay(r) => r.state_at(t.unwrap_or(r.range().0)).to_json(),
    }
}
