//! `mmocic view [--replay PATH...] [--moos_port P] [--moos_host H] [--http ADDR:PORT]`
//! (cli.md "Mission logs"): a pMarineViewer-like viewer in the browser ([`missions::view`]),
//! on loopback by default (127.0.0.1:8080).

use crate::setup::{self, Threads};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};

use anyhow::{bail, Context};
use missions::view::{self, Replay, Source, ViewState};

const HELP: &str = "mmocic view: a pMarineViewer-like viewer in the browser\n\n\
usage:\n  mmocic view --moos_port P [--moos_host H] [--http ADDR:PORT]\n  \
mmocic view --replay DIR|FILE.alog [...] [--http ADDR:PORT]\n\n\
Serves the page on ADDR:PORT (default 127.0.0.1:8080; the page and script are in the binary).\n\
Live: vehicles from NODE_REPORT, VIEW_POLYGON/POINT/SEGLIST/CIRCLE/MARKER, swimmers\n\
(SWIMMER_ALERT_*, RESCUED_SWIMMER), the op region (RESCUE_REGION), MOOS time and warp.\n\
Replay: the .alog files under DIR (e.g. what `mmocic run --alog DIR` or pLogger wrote), with\n\
play/pause, speed and a time slider. Zoom with the wheel, pan by dragging, click a vehicle\n\
for its latest report.\n";

/// Entry point; `args[0]` is "view".
pub(crate) fn view(args: &[String]) -> anyhow::Result<ExitCode> {
    let mut http = "127.0.0.1:8080".to_string();
    let mut port: Option<u16> = None;
    let mut host = "localhost".to_string();
    let mut replay: Vec<PathBuf> = Vec::new();
    let mut it = args.iter().skip(1);
    while let Some(a) = it.next() {
        let (k, inline) = match a.split_once('=') {
            Some((k, v)) if k.starts_with("--") => (k, Some(v.to_string())),
            _ => (a.as_str(), None),
        };
        let mut val = |what: &str| -> anyhow::Result<String> {
            match &inline {
                Some(v) => Ok(v.clone()),
                None => it.next().cloned().with_context(|| format!("{what} needs a value")),
            }
        };
        match k {
            "--help" | "-h" => {
                print!("{HELP}");
                return Ok(ExitCode::SUCCESS);
            }
            "--http" => http = val("--http")?,
            "--moos_port" => {
                let v = val("--moos_port")?;
                port = Some(v.parse().with_context(|| format!("--moos_port {v:?}: not a port"))?)
            }
            "--moos_host" => host = val("--moos_host")?,
            "--replay" => replay.push(PathBuf::from(val("--replay")?)),
            x if x.starts_with('-') => bail!("unknown option {x} (see mmocic view --help)"),
            x if !replay.is_empty() => replay.push(PathBuf::from(x)),
            x => bail!("unexpected argument {x} (see mmocic view --help)"),
        }
    }
    setup::logging(setup::APPS);
    let rt = setup::runtime(Threads::Two)?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&http)
            .await
            .with_context(|| format!("--http {http}: cannot listen"))?;
        let addr = listener.local_addr()?;
        let source = match (port, replay.is_empty()) {
            (Some(_), false) => bail!("give --moos_port or --replay, not both"),
            (None, true) => bail!("give --moos_port P (live) or --replay DIR (see --help)"),
            (None, false) => {
                let r = Replay::load(&replay)?;
                let (a, b) = r.range();
                println!(
                    "mmocic view: replay of {} files, t = {a:.1} .. {b:.1} s",
                    r.files().len()
                );
                Source::Replay(Arc::new(r))
            }
            (Some(p), true) => {
                let state = Arc::new(Mutex::new(ViewState::default()));
                let s2 = state.clone();
                tokio::spawn(async move {
                    let stop = tokio::signal::ctrl_c();
                    if let Err(e) = view::live::run(&host, p, "mmocic_view", s2, async {
                        let _ = stop.await;
                    })
                    .await
                    {
                        tracing::error!("live: {e}");
                    }
                });
                println!("mmocic view: live from the MOOSDB on port {p}");
                Source::Live(state)
            }
        };
        println!("mmocic view: open http://{addr}/");
        view::serve(listener, source, async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await;
        Ok(ExitCode::SUCCESS)
    })
}
