//! The app harness: a scripted app through the sans-IO core, then end to end against our DB.

mod client_support;

use std::path::Path;
use std::time::Duration;

use client_support::*;
use moos_bridge::app::{
    run_app, AppCore, AppError, AppSettings, Launch, MoosApp, MoosFile, Posting, ProcessConfig,
    ProcessFigures, Subscription,
};
use moos_bridge::client::{Client, ClientConfig, Value};
use moos_bridge::codec::Message;
use tokio::time::timeout;

/// Reads `gain` from its block, subscribes to IN, posts OUT = gain × IN on the next iterate,
/// counts connects; `IN = -1` asks for an app error, `IN = -2` to quit.
#[derive(Default)]
struct Scripted {
    gain: f64,
    pending: Vec<f64>,
    connects: u32,
    iterations: u64,
    mail_times: Vec<f64>,
}

impl MoosApp for Scripted {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let e = cfg.get("gain").ok_or_else(|| AppError::config_plain("gain is required"))?;
        self.gain = e.value.parse().map_err(|_| AppError::config(e, "gain must be a number"))?;
        Ok(())
    }
    fn registrations(&self) -> Vec<Subscription> {
        vec![Subscription::var("IN", 0.0)]
    }
    fn on_connect(&mut self, _now: f64) -> Vec<Posting> {
        self.connects += 1;
        vec![Posting::notify("CONNECTS", self.connects as f64)]
    }
    fn on_new_mail(&mut self, mail: &[Message], _now: f64) -> Vec<Posting> {
        let mut out = Vec::new();
        for m in mail {
            self.mail_times.push(m.time);
            if m.key.as_ref() == b"IN" {
                if m.dval == -1.0 {
                    out.push(Posting::SetAppError(Some("told to fail".into())));
                } else if m.dval == -2.0 {
                    out.push(Posting::Quit);
                } else {
                    self.pending.push(m.dval);
                }
            }
        }
        out
    }
    fn iterate(&mut self, _now: f64) -> Vec<Posting> {
        self.iterations += 1;
        self.pending.drain(..).map(|v| Posting::notify("OUT", v * self.gain)).collect()
    }
}

fn block(text: &str) -> (MoosFile, ProcessConfig) {
    let f = MoosFile::parse(text, Path::new("test.moos")).expect("mission parses");
    let b = f.process_config("pScripted").expect("block").clone();
    (f, b)
}

#[test]
fn core_without_sockets() {
    let (_, b) = block("ProcessConfig = pScripted\n{\n  gain = 3\n}\n");
    let mut core = AppCore::new(Scripted::default(), AppSettings::new("pScripted"));
    let subs = core.startup(&b, 100.0).expect("startup");
    assert_eq!(subs, vec![Posting::Subscribe(Subscription::var("IN", 0.0))]);

    // Mail is sorted by time stamp before the app sees it.
    let mail = vec![
        Message::notify_double("x", "IN", 2.0, 100.3),
        Message::notify_double("x", "IN", 1.0, 100.1),
        Message::register("x", "NOT_MAIL", 0.0, 100.0),
    ];
    assert!(core.mail(mail, 100.4).is_empty());
    assert_eq!(core.app().mail_times, vec![100.1, 100.3], "sorted, non-mail dropped");

    // First tick: status first, then the app's postings.
    let p = core.tick(100.5, None);
    assert_eq!(p.len(), 3);
    match &p[0] {
        Posting::Notify { var, value: Value::String(s), .. } => {
            assert_eq!(var, "PSCRIPTED_STATUS");
            assert_eq!(
                s,
                "AppErrorFlag=false,Uptime=0.5,MOOSName=pScripted,Publishing=\"PSCRIPTED_STATUS,\",Subscribing=\"IN,\""
            );
        }
        other => panic!("status expected, got {other:?}"),
    }
    assert_eq!(p[1], Posting::notify("OUT", 3.0));
    assert_eq!(p[2], Posting::notify("OUT", 6.0));
    // No status until 2 s of MOOS time have passed.
    assert!(core.tick(101.5, None).is_empty());
    assert!(core.tick(102.4, None).is_empty());
    let p = core.tick(102.6, None);
    match &p[..] {
        [Posting::Notify { var, value: Value::String(s), .. }] => {
            assert_eq!(var, "PSCRIPTED_STATUS");
            assert!(s.contains("Publishing=\"OUT,PSCRIPTED_STATUS,\""), "{s}");
            assert!(s.starts_with("AppErrorFlag=false,Uptime=2.6,"), "{s}");
        }
        other => panic!("status expected, got {other:?}"),
    }
    // App error and quit.
    core.mail(vec![Message::notify_double("x", "IN", -1.0, 103.0)], 103.0);
    let s = core.status_string(103.0, None);
    assert!(s.starts_with("AppErrorFlag=true,AppErrorReason=told to fail,Uptime=3,"), "{s}");
    // cpuload is CMOOSApp's setprecision(4) default-float text (the exponent after rounding).
    for (load, want) in [(0.31166, "0.3117"), (99999.5, "1e+05"), (0.0000999996, "0.0001")] {
        let figures = ProcessFigures { cpuload: load, memory_kb: 10, memory_max_kb: 12 };
        let s = core.status_string(103.0, Some(figures));
        assert!(s.contains(&format!(",cpuload={want},memory_kb=10,memory_max_kb=12,")), "{s}");
    }
    assert!(!core.quit_requested());
    core.mail(vec![Message::notify_double("x", "IN", -2.0, 103.1)], 103.1);
    assert!(core.quit_requested());
    assert_eq!(core.iterations(), 4);

    // A missing or bad parameter is a clean error.
    let (_, bad) = block("ProcessConfig = pScripted\n{\n  gain = lots\n}\n");
    let mut core = AppCore::new(Scripted::default(), AppSettings::new("pScripted"));
    let e = core.startup(&bad, 0.0).unwrap_err().to_string();
    assert!(e.contains("test.moos:3:") && e.contains("gain must be a number"), "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scripted_app_end_to_end_with_reconnect() {
    let mut db = OurDb::start(0).await;
    let port = db.port;
    let mission = format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nMOOSTimeWarp = 2\n\n\
         ProcessConfig = pScripted\n{{\n  AppTick = 10\n  gain = 3\n}}\n"
    );
    let dir = std::env::temp_dir().join(format!("mmocic_app_harness_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("scripted.moos");
    std::fs::write(&path, mission).expect("write temp mission");
    let launch = Launch::from_args("pScripted", &[path.display().to_string()]).expect("args");
    let (settings, blk) = launch.load().expect("mission loads");
    assert_eq!(settings.server_port, port);
    assert_eq!(settings.time_warp, 2.0);

    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let app_task = tokio::spawn(run_app(Scripted::default(), settings, blk, async move {
        let _ = stop_rx.await;
    }));

    let cfg = ClientConfig::new("127.0.0.1", port, "tester").with_time_warp(2.0);
    let (t, mut mt) = timeout(WAIT, Client::connect(cfg)).await.unwrap().unwrap();
    t.register("OUT", 0.0).unwrap();
    t.register("PSCRIPTED_STATUS", 0.0).unwrap();
    t.register("CONNECTS", 0.0).unwrap();
    // The app's IN registration must have reached the DB before we post: wait for its status.
    let mut status = String::new();
    assert!(
        recv_until(&mut mt, |m| {
            if m.key.as_ref() == b"PSCRIPTED_STATUS" {
                status = m.sval_str().into_owned();
                true
            } else {
                false
            }
        })
        .await
    );
    assert!(status.contains("MOOSName=pScripted"), "{status}");
    assert!(status.contains("Subscribing=\"IN,\""), "{status}");
    assert!((t.moos_time() / moos_bridge::client::unix_now() - 2.0).abs() < 0.01, "warp 2");

    t.notify("IN", 2.0).unwrap();
    assert!(recv_until(&mut mt, |m| m.key.as_ref() == b"OUT" && m.dval == 6.0).await, "OUT = 6");

    // DB restart on the same port: the app reconnects, re-registers and keeps working.
    db.stop().await;
    let _db2 = OurDb::start(port).await;
    assert!(
        recv_until(&mut mt, |m| m.key.as_ref() == b"CONNECTS" && m.dval == 2.0).await,
        "the app saw its second connection"
    );
    t.notify("IN", 5.0).unwrap();
    assert!(recv_until(&mut mt, |m| m.key.as_ref() == b"OUT" && m.dval == 15.0).await, "OUT = 15");

    let _ = stop_tx.send(());
    let app =
        timeout(WAIT, app_task).await.expect("app stops").expect("no panic").expect("clean stop");
    assert_eq!(app.connects, 2);
    assert!(app.iterations > 0);
    t.close(WAIT).await;
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn app_quits_on_request_and_reports_bad_config() {
    let db = OurDb::start(0).await;
    let mut s = AppSettings::new("pScripted");
    s.server_host = "127.0.0.1".into();
    s.server_port = db.port;
    s.app_tick = 20.0;
    let (_, good) = block("ProcessConfig = pScripted\n{\n  gain = 1\n}\n");
    let task = tokio::spawn(run_app(Scripted::default(), s.clone(), good, std::future::pending()));
    let (t, _mt) =
        timeout(WAIT, Client::connect(ClientConfig::new("127.0.0.1", db.port, "quitter")))
            .await
            .unwrap()
            .unwrap();
    // Keep posting IN = -2 until the app has subscribed and quits.
    let app = timeout(WAIT, async {
        loop {
            t.notify("IN", -2.0).unwrap();
            tokio::time::sleep(Duration::from_millis(100)).await;
            if task.is_finished() {
                return task.await;
            }
        }
    })
    .await
    .expect("app quits in time")
    .expect("no panic")
    .expect("clean quit");
    assert!(app.connects >= 1);

    let (_, bad) = block("ProcessConfig = pScripted\n{\n  speed = 1\n}\n");
    let r = timeout(WAIT, run_app(Scripted::default(), s, bad, std::future::pending()))
        .await
        .expect("in time");
    assert!(matches!(r, Err(AppError::Config { .. })), "missing gain is a config error");
    t.close(WAIT).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn comms_driven_mode_iterates_on_mail() {
    // AppTick 0.01: one regular tick per 100 s. Only IterateMode 1 (comms driven) can answer
    // within the test's wait.
    let db = OurDb::start(0).await;
    let text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {}\nProcessConfig = pScripted\n{{\n  \
         AppTick = 0.01\n  MaxAppTick = 50\n  IterateMode = 1\n  gain = 10\n}}\n",
        db.port
    );
    let f = MoosFile::parse(&text, Path::new("mode1.moos")).unwrap();
    let (settings, blk) =
        Launch::from_args("pScripted", &[]).unwrap().settings_from(Some(&f)).unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(run_app(Scripted::default(), settings, blk, async move {
        let _ = stop_rx.await;
    }));
    let (t, mut mt) = timeout(WAIT, Client::connect(ClientConfig::new("127.0.0.1", db.port, "m1")))
        .await
        .unwrap()
        .unwrap();
    t.register("OUT", 0.0).unwrap();
    t.register("CONNECTS", 0.0).unwrap();
    assert!(recv_until(&mut mt, |m| m.key.as_ref() == b"CONNECTS").await, "app connected");
    // Its IN registration went out with its first packet; post until an answer comes.
    let got = timeout(WAIT, async {
        loop {
            t.notify("IN", 4.0).unwrap();
            if let Ok(Some(m)) = timeout(Duration::from_millis(300), mt.recv()).await {
                if m.key.as_ref() == b"OUT" {
                    return m.dval;
                }
            }
        }
    })
    .await
    .expect("OUT arrives although AppTick is 0.01");
    assert_eq!(got, 40.0);
    let _ = stop_tx.send(());
    timeout(WAIT, task).await.unwrap().unwrap().unwrap();
    t.close(WAIT).await;
}
