//! `mmocic log` (pLogger) against our MOOSDB over loopback (127.0.0.1, port 0): the files of a
//! session, read back with the alog reader. Every wait has a timeout.

use std::path::{Path, PathBuf};
use std::time::Duration;

use bytes::Bytes;
use mission_files::alog::{AlogItem, AlogReader, ValueKind};
use missions::apps::logger::LoggerApp;
use moos_bridge::app::{run_app, Launch, MoosFile};
use moos_bridge::client::{Client, ClientConfig, Value};
use moos_bridge::db::DbConfig;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::time::{timeout, Instant};

const WAIT: Duration = Duration::from_secs(30);

fn read_alog(p: &Path) -> Vec<mission_files::alog::AlogEntry> {
    let Ok(f) = std::fs::File::open(p) else { return Vec::new() };
    let r = AlogReader::new(std::io::BufReader::new(f)).expect("header");
    r.map(|i| match i.expect("read") {
        AlogItem::Entry(e) => e,
        AlogItem::Problem(p) => panic!("{}: {p}", p.line),
    })
    .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_16_plogger_writes_one_session_folder_with_alog_and_mission_copy() {
    let listener = TcpListener::bind(("127.0.0.1", 0)).await.expect("bind 127.0.0.1:0");
    let port = listener.local_addr().expect("addr").port();
    let (dbtx, dbrx) = oneshot::channel::<()>();
    let cfg = DbConfig { community: "shoreside".into(), ..Default::default() };
    tokio::spawn(moos_bridge::db::run(listener, cfg, async move {
        let _ = dbrx.await;
    }));

    let dir = std::env::temp_dir().join(format!("mmocic_logger_loopback_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nCommunity = shoreside\n\n\
         ProcessConfig = pLogger\n{{\n  AppTick = 20\n  CommsTick = 20\n  AsyncLog = true\n  \
         File = XLOG_SHORESIDE\n  PATH = {}/\n  FileTimeStamp = true\n  LogAuxSrc = true\n  \
         WildCardLogging = true\n  WildCardOmitPattern = *_STATUS\n  \
         LoggingDirectorySummaryFile = {}/last_dir\n  Log = NAV_X @ 0\n}}\n",
        dir.display(),
        dir.display()
    );
    let mission = dir.join("shoreside.moos");
    std::fs::write(&mission, &text).expect("write mission");
    let file = MoosFile::read(&mission).expect("mission");
    let launch = Launch::from_args("pLogger", &[mission.display().to_string()]).expect("args");
    let (settings, block) = launch.settings_from(Some(&file)).expect("settings");
    let (tx, rx) = oneshot::channel::<()>();
    let app = LoggerApp::new(Some(mission.clone()), None);
    let task = tokio::spawn(async move {
        run_app(app, settings, block, async move {
            let _ = rx.await;
        })
        .await
    });

    let (h, _mail) =
        Client::start(ClientConfig::new("127.0.0.1", port, "uTester")).expect("client");
    timeout(WAIT, h.wait_connected()).await.expect("connect in time").expect("connected");

    // The session folder: PATH/XLOG_SHORESIDE_D_M_YYYY_____HH_MM_SS/.
    let deadline = Instant::now() + WAIT;
    let session: PathBuf = loop {
        assert!(Instant::now() < deadline, "no session folder under {}", dir.display());
        let found = std::fs::read_dir(&dir)
            .expect("list")
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .find(|p| p.is_dir());
        if let Some(p) = found {
            break p;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let root = session.file_name().unwrap().to_string_lossy().into_owned();
    let parts: Vec<&str> = root.strip_prefix("XLOG_SHORESIDE_").expect("stem").split('_').collect();
    // D_M_YYYY_____HH_MM_SS: three date fields, four empty ones, three time fields.
    assert_eq!(parts.len(), 10, "{root}");
    assert!(parts[4..7].iter().all(|p| p.is_empty()), "{root}");
    assert!(parts[7..].iter().all(|p| p.len() == 2), "{root}");
    assert_eq!(parts[2].len(), 4, "{root}");

    // Post a double, a string with an aux source, a binary string, and an omitted variable,
    // until all reached the log.
    let alog = session.join(format!("{root}.alog"));
    let deadline = Instant::now() + WAIT;
    let entries = loop {
        assert!(Instant::now() < deadline, "postings never reached {}", alog.display());
        h.notify("NAV_X", 12.5).expect("notify");
        h.notify_aux("DEPLOY_ALL", "true", "via_test").expect("notify");
        h.notify("BIN_DATA", Value::Binary(Bytes::from_static(b"\x00\x01\xffxyz")))
            .expect("notify");
        h.notify("UTESTER_STATUS", "omitted").expect("notify");
        tokio::time::sleep(Duration::from_millis(150)).await;
        let e = read_alog(&alog);
        if ["NAV_X", "DEPLOY_ALL", "BIN_DATA"].iter().all(|v| e.iter().any(|x| x.var == *v)) {
            break e;
        }
    };
    let _ = tx.send(());
    let app = timeout(WAIT, task).await.expect("stops in time").expect("join").expect("clean");
    assert!(app.logged() >= 3);
    drop(app);

    let nav = entries.iter().find(|e| e.var == "NAV_X").unwrap();
    assert_eq!(nav.src, "uTester");
    assert_eq!(nav.value_f64(), Some(12.5));
    // pLogger's columns: time (15), variable (20), source (15), value in 12.
    let raw = String::from_utf8_lossy(&nav.raw).into_owned();
    assert_eq!(&raw[15..37], " NAV_X                ", "{raw:?}");
    assert_eq!(&raw[37..53], "uTester         ", "{raw:?}");
    assert_eq!(&raw[53..], "12.50000     ", "{raw:?}");
    assert!(nav.time >= 0.0 && nav.time < 60.0, "time since LOGSTART: {}", nav.time);
    let dep = entries.iter().find(|e| e.var == "DEPLOY_ALL").unwrap();
    assert_eq!(dep.src, "uTester:via_test", "LogAuxSrc");
    assert_eq!(dep.value_str(), "true");
    let bin = entries.iter().find(|e| e.var == "BIN_DATA").unwrap();
    assert_eq!(bin.kind, ValueKind::BinaryRef);
    let r = bin.binary_ref().unwrap();
    assert_eq!(r.file, format!("{root}.blog"));
    let blog = std::fs::read(session.join(&r.file)).expect("blog");
    assert_eq!(&blog[r.offset as usize..r.offset as usize + 6], b"\x00\x01\xffxyz");
    assert!(!entries.iter().any(|e| e.var == "UTESTER_STATUS"), "omitted by pattern");
    assert!(!entries.iter().any(|e| e.var == "MISSION_FILE"));

    // The header and the mission copy.
    let f = std::fs::File::open(&alog).unwrap();
    let hdr = AlogReader::new(std::io::BufReader::new(f)).unwrap().header().clone();
    assert_eq!(hdr.log_file, alog.display().to_string());
    assert!(hdr.logstart.unwrap() > 1.0e9);
    let copy = std::fs::read_to_string(session.join(format!("{root}._moos"))).expect("._moos");
    assert!(copy.starts_with(mission_files::alog::BANNER_RULE));
    assert!(copy.ends_with(&text), "mission copied after the banner");
    assert!(session.join(format!("{root}.ylog")).is_file());
    let last = std::fs::read_to_string(dir.join("last_dir")).expect("summary file");
    assert_eq!(last, format!("LastOpenedLoggingDirectory={}\n", session.display()));

    h.close(Duration::from_millis(300)).await;
    let _ = dbtx.send(());
    let _ = std::fs::remove_dir_all(&dir);
}
