//! End to end over loopback: our MOOSDB (in-process, 127.0.0.1 port 0), the `mmocic helm` app
//! (pHelmIvP) and the `mmocic sense` app (pSectorSense) on the app harness, and a scripted
//! client publishing NAV_*, SECTOR_SENSOR_READING, NODE_REPORT, swimmer alerts and contact
//! alerts. The helm's DESIRED_HEADING / DESIRED_SPEED must equal the in-process `Helm`'s
//! decision for the same inputs; the sensor's reading must equal the in-process
//! `SectorSense`; a contact alert must spawn a COLREGs behavior (the helm side of the
//! pContactMgrV20 protocol). Every wait has a timeout.

use std::path::{Path, PathBuf};
use std::time::Duration;

use behaviors::helm::{Helm, Mail};
use behaviors::info_buffer::Value as HelmValue;
use behaviors::sensor::{SectorSense, SectorSenseConfig};
use mission_files::moos::MoosFile;
use missions::geodesy::Geodesy;
use missions::helm_app::{self, HelmApp, HelmAppOptions};
use missions::sense_app::SenseApp;
use moos_bridge::app::{run_app, Launch};
use moos_bridge::client::{Client, ClientConfig, ClientHandle, MailReceiver};
use moos_bridge::codec::Message;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::time::timeout;

/// Every wait is bounded by this.
const WAIT: Duration = Duration::from_secs(30);

use mmocic_tests::data_dir;

/// The authors' 4-vehicle hardware network (16 inputs: 8 swimmer + 8 vehicle sectors).
fn network_file() -> PathBuf {
    let p = data_dir()
        .join("moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_04/neural_network_abe1.csv");
    assert!(p.is_file(), "network file {} must exist", p.display());
    p
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("mmocic_helm_e2e_{tag}_{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        TempDir(d)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).expect("write temp file");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

struct Db {
    port: u16,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<Result<(), moos_bridge::db::DbError>>,
}

impl Db {
    async fn start(community: &str) -> Db {
        let listener = TcpListener::bind(("127.0.0.1", 0)).await.expect("bind 127.0.0.1:0");
        let port = listener.local_addr().expect("local addr").port();
        let cfg = moos_bridge::db::DbConfig { community: community.into(), ..Default::default() };
        let (tx, rx) = oneshot::channel::<()>();
        let task = tokio::spawn(moos_bridge::db::run(listener, cfg, async move {
            let _ = rx.await;
        }));
        Db { port, stop: Some(tx), task }
    }
    async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        let r = timeout(WAIT, self.task).await.expect("DB stops in time").expect("DB task");
        r.expect("DB ran cleanly");
    }
}

async fn connect(port: u16, name: &str) -> (ClientHandle, MailReceiver) {
    let cfg = ClientConfig::new("127.0.0.1", port, name);
    timeout(WAIT, Client::connect(cfg)).await.expect("connect in time").expect("connect")
}

fn mission_text(port: u16, block: &str) -> String {
    format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nCommunity = abe\nMOOSTimeWarp = 1\n\
         LatOrigin = 43.825300\nLongOrigin = -70.330400\n\n{block}"
    )
}

/// The vehicle's inputs, as the scripted publisher posts them.
const NAV: [(&str, f64); 4] =
    [("NAV_X", 10.0), ("NAV_Y", -40.0), ("NAV_HEADING", 37.0), ("NAV_SPEED", 0.8)];
const READING: &str = "0,0.421053,0,0,0.2,0,0,0.105263,0,0,0.631579,0,0,0,0,0";

fn node_report(t: f64) -> String {
    format!("NAME=ben,X=40,Y=-35,SPD=1.2,HDG=250,DEP=0,LAT=0,LON=0,TYPE=kayak,GROUP=,TIME={t:.3}")
}

/// The authors' mode structure, the network behavior, the op region and the COLREGs template.
fn bhv_text(net: &Path) -> String {
    format!(
        "initialize DEPLOY = true\ninitialize RETURN = false\ninitialize SURVEY = true\n\
         initialize AVOID = true\ninitialize STATION_KEEP = false\n\n\
         set MODE = ACTIVE {{\n  DEPLOY = true\n}} INACTIVE\n\n\
         set MODE = STATION-KEEPING {{\n  MODE = ACTIVE\n  STATION_KEEP = true\n}}\n\n\
         set MODE = SURVEYING {{\n  MODE = ACTIVE\n  RETURN != true\n  SURVEY = true\n}} RETURNING\n\n\
         Behavior = BHV_Neural_Network\n{{\n  name = neural_network_bhv1\n  pwt = 100\n  \
         updates = SURVEY_UPDATE\n  condition = MODE==SURVEYING\n  perpetual = true\n  \
         endflag = RETURN = true\n  csv_directory = {}\n  swimmer_sectors = 8\n  \
         vehicle_sectors = 8\n  sense_vehicles = true\n}}\n\n\
         Behavior = BHV_AvdColregsV22\n{{\n  name = avdcol_\n  pwt = 200\n  \
         condition = AVOID = true\n  condition = MODE==ACTIVE\n  \
         condition = MODE!=ACTIVE:STATION-KEEPING\n  updates = CONTACT_INFO\n  \
         endflag = CONTACT_RESOLVED = $[CONTACT]\n  templating = spawn\n  contact = to-be-set\n  \
         on_no_contact_ok = true\n  extrapolate = true\n  decay = 30,60\n  headon_only = true\n  \
         pwt_outer_dist = 20\n  pwt_inner_dist = 10\n  completed_dist = 30\n  \
         min_util_cpa_dist = 10\n  max_util_cpa_dist = 13\n  pwt_grade = linear\n}}\n\n\
         Behavior = BHV_OpRegionV24\n{{\n  name = opreg\n  pwt = 300\n  updates = RECOVER_UPDATES\n  \
         condition = MODE==ACTIVE\n  condition = RETURN!=true\n  \
         core_poly = pts={{60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}}\n  \
         save_dist = 2\n  halt_dist = 15\n}}\n",
        net.display()
    )
}

fn helm_block(extra: &str) -> String {
    format!(
        "ProcessConfig = pHelmIvP\n{{\n  AppTick = 10\n  CommsTick = 10\n  ok_skew = any\n  \
         app_logging = true\n  behaviors = vehicle.bhv\n  verbose = false\n  \
         domain = course:0:359:360\n  domain = speed:0:3:31\n{extra}}}\n"
    )
}

/// Start `mmocic helm`'s app on the mission at `path`; returns its stop switch and task.
fn spawn_helm(
    path: &Path,
) -> (oneshot::Sender<()>, tokio::task::JoinHandle<Result<HelmApp, moos_bridge::app::AppError>>) {
    let launch =
        Launch::from_args(helm_app::APP_NAME, &[path.display().to_string()]).expect("args");
    let (settings, block) = launch.load().expect("mission loads");
    let mission = MoosFile::read(path).expect("mission reads");
    let app =
        HelmApp::new(mission, &settings.app_name, &settings.moos_name, HelmAppOptions::default());
    let (tx, rx) = oneshot::channel::<()>();
    let task = tokio::spawn(run_app(app, settings, block, async move {
        let _ = rx.await;
    }));
    (tx, task)
}

fn publish_inputs(t: &ClientHandle) {
    for (var, v) in NAV {
        t.notify(var, v).expect("notify NAV");
    }
    t.notify("SECTOR_SENSOR_READING", READING).expect("notify reading");
    t.notify("NODE_REPORT", node_report(t.moos_time())).expect("notify node report");
}

/// What the in-process helm decides for the same mission and inputs.
fn in_process_decision(path: &Path) -> (f64, f64, Vec<String>) {
    let mission = MoosFile::read(path).expect("mission reads");
    let built = helm_app::build_helm(
        &mission,
        helm_app::APP_NAME,
        helm_app::APP_NAME,
        &HelmAppOptions::default(),
        helm_app::standard_registry(path.parent().map(Path::to_path_buf)),
    )
    .expect("helm builds");
    assert!(built.warnings.is_empty(), "no configuration warnings: {:?}", built.warnings);
    let mut helm: Helm = built.helm;
    let t0 = 1000.0;
    let start = helm.start(t0);
    helm.echo(&start, t0);
    let mut mails: Vec<Mail> = NAV.iter().map(|(v, x)| Mail::new(v, *x, t0 + 0.5)).collect();
    mails.push(Mail::new("SECTOR_SENSOR_READING", READING, t0 + 0.5));
    mails.push(Mail::new("NODE_REPORT", node_report(t0 + 0.5).as_str(), t0 + 0.5));
    mails.push(Mail::new("MOOS_MANUAL_OVERRIDE", "false", t0 + 0.5));
    helm.on_mail(&mails, t0 + 0.5);
    let mut heading = None;
    let mut speed = None;
    let mut allstops = Vec::new();
    for k in 0..8 {
        let now = t0 + 0.6 + 0.1 * k as f64;
        let out = helm.iterate(now);
        for p in &out {
            match (p.var.as_str(), &p.value) {
                ("DESIRED_HEADING", HelmValue::Num(d)) => heading = Some(*d),
                ("DESIRED_SPEED", HelmValue::Num(d)) => speed = Some(*d),
                ("IVPHELM_ALLSTOP", HelmValue::Str(s)) => allstops.push(s.clone()),
                _ => {}
            }
        }
        helm.echo(&out, now);
    }
    let report = helm.report();
    assert!(report.ofnum >= 1, "the in-process helm produced functions: {report:?}");
    assert!(
        report.active.iter().any(|(n, _, _)| n == "neural_network_bhv1"),
        "the network behavior is active: {report:?}"
    );
    (heading.expect("a heading decision"), speed.expect("a speed decision"), allstops)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn helm_app_decisions_equal_the_in_process_helm() {
    let dir = TempDir::new("decide");
    dir.write("vehicle.bhv", &bhv_text(&network_file()));
    let db = Db::start("abe").await;
    let path = dir.write("vehicle.moos", &mission_text(db.port, &helm_block("")));
    let (want_hdg, want_spd, allstops) = in_process_decision(&path);
    assert_eq!(allstops.last().map(String::as_str), Some("clear"), "{allstops:?}");

    let (t, mut rx) = connect(db.port, "uScript").await;
    for v in ["DESIRED_HEADING", "DESIRED_SPEED", "IVPHELM_STATE", "IVPHELM_ALLSTOP"] {
        t.register(v, 0.0).expect("register");
    }
    t.register("IVPHELM_DOMAIN", 0.0).expect("register");
    t.register("BHV_IPF", 0.0).expect("register");
    t.register("PHELMIVP_PID", 0.0).expect("register");
    let (stop, task) = spawn_helm(&path);

    // Publish the inputs until the helm drives, then collect a few decisions.
    let mut got: Vec<(f64, f64)> = Vec::new();
    let mut cur_hdg: Option<f64> = None;
    let mut cur_spd: Option<f64> = None;
    let mut saw_clear = false;
    let mut saw_drive = false;
    let mut domain = String::new();
    let mut ipf_from_nn = false;
    let mut pid: Option<f64> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(100));
    let collected = timeout(WAIT, async {
        loop {
            tokio::select! {
                _ = tick.tick() => {
                    publish_inputs(&t);
                    if !saw_drive {
                        t.notify("MOOS_MANUAL_OVERRIDE", "false").expect("override");
                    }
                }
                m = rx.recv() => {
                    let Some(m) = m else { break };
                    if m.source.as_ref() != b"pHelmIvP" {
                        continue;
                    }
                    match m.key.as_ref() {
                        // Posted in helm-domain order (speed first), once per iteration.
                        b"DESIRED_HEADING" => cur_hdg = Some(m.dval),
                        b"DESIRED_SPEED" => cur_spd = Some(m.dval),
                        b"IVPHELM_STATE" => saw_drive |= m.sval.as_ref() == b"DRIVE",
                        b"IVPHELM_ALLSTOP" => saw_clear |= m.sval.as_ref() == b"clear",
                        b"IVPHELM_DOMAIN" => domain = String::from_utf8_lossy(&m.sval).into(),
                        b"PHELMIVP_PID" => pid = Some(m.dval),
                        b"BHV_IPF" => ipf_from_nn |= m.source_aux.as_ref().ends_with(b"neural_network_bhv1"),
                        _ => {}
                    }
                    if let (Some(h), Some(s)) = (cur_hdg, cur_spd) {
                        got.push((h, s));
                        (cur_hdg, cur_spd) = (None, None);
                    }
                    if got.len() >= 5 {
                        break;
                    }
                }
            }
        }
    })
    .await;
    assert!(collected.is_ok(), "decisions within {WAIT:?}: got {got:?}");
    assert!(saw_drive && saw_clear, "DRIVE {saw_drive}, ALLSTOP clear {saw_clear}");
    // pHelmIvP's reversed domain order (helm.md §2).
    assert_eq!(domain, "speed,0,3,31:course,0,359,360");
    assert!(ipf_from_nn, "BHV_IPF packets of the network behavior, aux naming it");
    assert_eq!(pid, Some(f64::from(std::process::id())), "PHELMIVP_PID at start-up");
    for (h, s) in &got {
        assert_eq!((*h, *s), (want_hdg, want_spd), "app decision vs in-process helm: {got:?}");
    }
    // The network's own wish, for orientation: the decision is not a trivial all-stop.
    assert!(want_spd > 0.0, "a moving decision (speed {want_spd})");

    let _ = stop.send(());
    let app = timeout(WAIT, task).await.expect("helm stops").expect("no panic").expect("clean");
    let helm = app.helm().expect("helm built");
    assert!(helm.iteration() >= 5, "helm iterations: {}", helm.iteration());
    assert!(app.warnings().is_empty());
    t.close(WAIT).await;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn helm_app_spawns_a_colregs_behavior_on_a_contact_alert() {
    let dir = TempDir::new("spawn");
    dir.write("vehicle.bhv", &bhv_text(&network_file()));
    let db = Db::start("abe").await;
    // Helm-start postings (the alert request) wait for the contact manager.
    let path = dir.write(
        "vehicle.moos",
        &mission_text(
            db.port,
            &helm_block("  hold_on_app = pContactMgrV20\n  start_in_drive = true\n"),
        ),
    );
    let (t, mut rx) = connect(db.port, "uScript").await;
    for v in ["BCM_ALERT_REQUEST", "IVPHELM_LIFE_EVENT", "IVPHELM_REGISTER", "IVPHELM_STATE"] {
        t.register(v, 0.0).expect("register");
    }
    let (stop, task) = spawn_helm(&path);
    let mut request = String::new();
    // No alert request before pContactMgrV20 is in DB_CLIENTS; the helm is running meanwhile.
    let early = recv_until(&mut rx, Duration::from_millis(1500), |m| {
        m.key.as_ref() == b"BCM_ALERT_REQUEST"
    })
    .await;
    assert!(!early, "the alert request is held until pContactMgrV20 connects");
    let (cm, _cm_rx) = connect(db.port, "pContactMgrV20").await;
    assert!(
        recv_until(&mut rx, WAIT, |m| {
            if m.key.as_ref() == b"BCM_ALERT_REQUEST" && m.source.as_ref() == b"pHelmIvP" {
                request = String::from_utf8_lossy(&m.sval).into();
                true
            } else {
                false
            }
        })
        .await,
        "the COLREGs template's alert request once pContactMgrV20 is in DB_CLIENTS"
    );
    assert!(
        request.starts_with("id=avdcol_, on_flag=CONTACT_INFO=name=$[VNAME] # contact=$[VNAME]"),
        "{request}"
    );
    assert!(request.contains("alert_range=20") && request.contains("cpa_range=30"), "{request}");

    // The contact manager raises the alert for ben: the helm spawns avdcol_ben.
    let mut life = String::new();
    let spawned = timeout(WAIT, async {
        let mut tick = tokio::time::interval(Duration::from_millis(200));
        loop {
            tokio::select! {
                _ = tick.tick() => {
                    publish_inputs(&t);
                    cm.notify("CONTACT_INFO", "name=ben # contact=ben").expect("alert");
                }
                m = rx.recv() => {
                    let Some(m) = m else { return false };
                    if m.key.as_ref() == b"IVPHELM_LIFE_EVENT" {
                        let s = String::from_utf8_lossy(&m.sval).into_owned();
                        if s.contains("bname=avdcol_ben") && s.contains("event=spawn") {
                            life = s;
                            return true;
                        }
                    }
                }
            }
        }
    })
    .await;
    assert_eq!(spawned, Ok(true), "spawn life event");
    assert!(life.contains("btype=BHV_AvdColregsV22"), "{life}");

    let _ = stop.send(());
    let app = timeout(WAIT, task).await.expect("helm stops").expect("no panic").expect("clean");
    let names = app.helm().expect("helm").behaviors().names();
    assert!(names.iter().any(|n| n == "avdcol_ben"), "{names:?}");
    cm.close(WAIT).await;
    t.close(WAIT).await;
    db.stop().await;
}

async fn recv_until(
    rx: &mut MailReceiver,
    wait: Duration,
    mut pred: impl FnMut(&Message) -> bool,
) -> bool {
    timeout(wait, async {
        while let Some(m) = rx.recv().await {
            if pred(&m) {
                return true;
            }
        }
        false
    })
    .await
    .unwrap_or(false)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sense_app_reading_equals_the_in_process_sensor() {
    let dir = TempDir::new("sense");
    let db = Db::start("abe").await;
    let block = "ProcessConfig = pSectorSense\n{\n  AppTick = 10\n  sensor_rad = 100\n  \
                 saturation_rad = 5\n  num_swimmer_sectors = 8\n  num_vehicle_sectors = 8\n  \
                 sense_vehicles = true\n  visualize_swim_sectors = true\n}\n";
    let path = dir.write("vehicle.moos", &mission_text(db.port, block));
    let launch = Launch::from_args("pSectorSense", &[path.display().to_string()]).expect("args");
    let (settings, blk) = launch.load().expect("mission loads");
    let (stop, task) = {
        let (tx, rx) = oneshot::channel::<()>();
        let app = SenseApp::new(Geodesy::new(43.8253, -70.3304));
        (
            tx,
            tokio::spawn(run_app(app, settings, blk, async move {
                let _ = rx.await;
            })),
        )
    };
    let (t, mut rx) = connect(db.port, "uScript").await;
    t.register("SECTOR_SENSOR_READING", 0.0).expect("register");
    t.register("VIEW_POLYGON", 0.0).expect("register");

    let alerts = ["x=20, y=-30, id=0", "x=-5.5, y=60, id=1", "x=0, y=-2, id=2", "x=300, y=0, id=3"];
    let found = "id=1, finder=cal";
    // The expected reading, from the in-process sensor.
    let mut sense = SectorSense::new(SectorSenseConfig::default()).expect("sensor");
    for a in alerts {
        sense.on_swimmer_alert(a).expect("alert");
    }
    sense.on_found_swimmer(found).expect("found");
    let want = sense.reading_string(10.0, -40.0, 37.0, &[(40.0, -35.0)]);

    let mut got = String::new();
    let mut polygons = 0;
    let ok = timeout(WAIT, async {
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        loop {
            tokio::select! {
                _ = tick.tick() => {
                    publish_inputs(&t);
                    for a in alerts {
                        t.notify("SWIMMER_ALERT", a).expect("alert");
                    }
                    t.notify("FOUND_SWIMMER", found).expect("found");
                }
                m = rx.recv() => {
                    let Some(m) = m else { return false };
                    if m.key.as_ref() == b"VIEW_POLYGON" {
                        polygons += 1;
                    }
                    if m.key.as_ref() == b"SECTOR_SENSOR_READING" && m.source.as_ref() == b"pSectorSense" {
                        got = String::from_utf8_lossy(&m.sval).into_owned();
                        if got == want && polygons >= 8 {
                            return true;
                        }
                    }
                }
            }
        }
    })
    .await;
    assert_eq!(ok, Ok(true), "reading {got:?} vs in-process {want:?}, {polygons} polygons");
    assert_eq!(want.split(',').count(), 16);
    assert_ne!(want, "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0", "a non-trivial reading");

    let _ = stop.send(());
    let app = timeout(WAIT, task).await.expect("sense stops").expect("no panic").expect("clean");
    assert_eq!(app.last_reading(), want);
    t.close(WAIT).await;
    db.stop().await;
}
