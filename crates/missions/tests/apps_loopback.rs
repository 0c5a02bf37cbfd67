//! The world apps and the bridge over loopback: our MOOSDB in-process (127.0.0.1, port 0),
//! the apps on the real harness, a test client scripting mail. Every wait has a timeout.

use std::path::PathBuf;
use std::time::Duration;

use missions::apps::bridge::{run_bridge, BridgeConfig};
use missions::apps::report::ReportApp;
use missions::apps::sim::SimMoosApp;
use missions::apps::MissionContext;
use moos_bridge::app::{run_app, Launch, MoosFile};
use moos_bridge::client::{Client, ClientConfig, ClientHandle, MailReceiver};
use moos_bridge::codec::Message;
use moos_bridge::db::DbConfig;
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::time::{timeout, Instant};

const WAIT: Duration = Duration::from_secs(30);

struct Db {
    port: u16,
    stop: Option<oneshot::Sender<()>>,
}

impl Db {
    async fn start(community: &str, warp: f64) -> Db {
        let listener = TcpListener::bind(("127.0.0.1", 0)).await.expect("bind 127.0.0.1:0");
        let port = listener.local_addr().expect("addr").port();
        let (tx, rx) = oneshot::channel::<()>();
        let cfg = DbConfig { community: community.into(), time_warp: warp, ..Default::default() };
        tokio::spawn(moos_bridge::db::run(listener, cfg, async move {
            let _ = rx.await;
        }));
        Db { port, stop: Some(tx) }
    }
}

impl Drop for Db {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

fn temp_mission(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mmocic_apps_loopback_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write mission");
    p
}

async fn client(port: u16, name: &str, warp: f64) -> (ClientHandle, MailReceiver) {
    let cfg = ClientConfig::new("127.0.0.1", port, name).with_time_warp(warp);
    let (h, m) = Client::start(cfg).expect("client start");
    timeout(WAIT, h.wait_connected()).await.expect("connect in time").expect("connected");
    (h, m)
}

/// Waits for a mail message satisfying `pred`, calling `poke` every 100 ms meanwhile.
async fn wait_for(
    mail: &mut MailReceiver,
    mut pred: impl FnMut(&Message) -> bool,
    mut poke: impl FnMut(),
) -> Message {
    let deadline = Instant::now() + WAIT;
    loop {
        poke();
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(!left.is_zero(), "timed out waiting for mail");
        if let Ok(Some(m)) = timeout(Duration::from_millis(100).min(left), mail.recv()).await {
            if pred(&m) {
                return m;
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sim_and_reporter_drive_a_vehicle_over_the_db() {
    let warp = 4.0;
    let db = Db::start("abe1", warp).await;
    let text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {}\nCommunity = abe1\nMOOSTimeWarp = {warp}\n\
         LatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = uSimMarineV22\n{{\n  AppTick = 10\n  start_pos = x=13, y=-20, heading=181\n  \
         prefix = NAV\n  turn_rate = 99\n  turn_spd_loss = 0.5\n  yaw_pid_kp = 1.5\n  \
         yaw_pid_kd = 0.3\n  yaw_pid_ki = 0.5\n  yaw_pid_integral_limit = 0.3\n  \
         speed_pid_kp = 1.0\n  speed_pid_integral_limit = 0.07\n  depth_control = false\n}}\n\n\
         ProcessConfig = pNodeReporter\n{{\n  AppTick = 4\n  platform_type = KAYAK\n  \
         platform_color = yellow\n}}\n",
        db.port
    );
    let path = temp_mission("vehicle.moos", &text);
    let file = MoosFile::read(&path).expect("mission");
    let ctx = MissionContext::from_file(Some(&file)).expect("ctx");

    let mut stops = Vec::new();
    let mut tasks = Vec::new();
    for (name, is_sim) in [("uSimMarineV22", true), ("pNodeReporter", false)] {
        let launch = Launch::from_args(name, &[path.display().to_string()]).expect("args");
        let (settings, block) = launch.settings_from(Some(&file)).expect("settings");
        let (tx, rx) = oneshot::channel::<()>();
        stops.push(tx);
        let stop = async move {
            let _ = rx.await;
        };
        let ctx = ctx.clone();
        tasks.push(tokio::spawn(async move {
            if is_sim {
                run_app(SimMoosApp::new(ctx), settings, block, stop).await.map(|_| ())
            } else {
                run_app(ReportApp::new(ctx), settings, block, stop).await.map(|_| ())
            }
        }));
    }

    let (h, mut mail) = client(db.port, "test_helm", warp).await;
    h.register("NODE_REPORT_LOCAL", 0.0).expect("register");
    h.register("NAV_X", 0.0).expect("register");
    // The first report carries the start pose.
    let first = wait_for(&mut mail, |m| m.key.as_ref() == b"NODE_REPORT_LOCAL", || {}).await;
    let s = String::from_utf8_lossy(&first.sval).to_string();
    assert!(s.starts_with("NAME=abe1,X=13,Y=-20,SPD=0,HDG=181"), "{s}");
    assert!(s.contains("TYPE=KAYAK,COLOR=yellow"), "{s}");
    assert!(s.contains("MODE=NOHELM-EVER"), "no helm yet: {s}");

    // Act as the helm: the simulator's embedded PID drives the vehicle east.
    let mut last_poke = Instant::now() - Duration::from_secs(1);
    let moved = wait_for(
        &mut mail,
        |m| {
            m.key.as_ref() == b"NODE_REPORT_LOCAL" && {
                let s = String::from_utf8_lossy(&m.sval);
                let x = s
                    .split(',')
                    .find_map(|kv| kv.strip_prefix("X="))
                    .and_then(|v| v.parse::<f64>().ok());
                x.is_some_and(|x| x > 13.5)
            }
        },
        || {
            if last_poke.elapsed() >= Duration::from_millis(60) {
                last_poke = Instant::now();
                let _ = h.notify("DESIRED_HEADING", 90.0);
                let _ = h.notify("DESIRED_SPEED", 1.2);
            }
        },
    )
    .await;
    let s = String::from_utf8_lossy(&moved.sval).to_string();
    assert!(s.contains("LAT=42.35") && s.contains("LON=-71.08"), "geodesy filled: {s}");

    for tx in stops {
        let _ = tx.send(());
    }
    for t in tasks {
        timeout(WAIT, t).await.expect("app stops in time").expect("join").expect("clean stop");
    }
    h.close(Duration::from_millis(500)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bridge_forwards_between_three_communities() {
    let abe = Db::start("abe1", 1.0).await;
    let ben = Db::start("abe2", 1.0).await;
    let shore = Db::start("shoreside", 1.0).await;
    let text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {a}\nCommunity = abe1\n\n\
         ProcessConfig = pMOOSBridge\n{{\n  BridgeFrequency = 0\n  \
         SHARE = [NODE_REPORT_LOCAL, RESCUE_REQUEST] -> shoreside@127.0.0.1:{s} [NODE_REPORT]\n  \
         SHARE = shoreside@127.0.0.1:{s} [NODE_REPORT_ABE1, RETURN_ALL] -> abe1@127.0.0.1:{a} \
         [NODE_REPORT, RETURN]\n  \
         SHARE = shoreside@127.0.0.1:{s} [NODE_REPORT_ABE2] -> abe2@127.0.0.1:{b} [NODE_REPORT]\n  \
         SHARE = [LOOP] -> abe1@127.0.0.1:{a} [LOOP2]\n}}\n",
        a = abe.port,
        b = ben.port,
        s = shore.port
    );
    let path = temp_mission("bridge.moos", &text);
    let file = MoosFile::read(&path).expect("mission");
    let block = file.process_config("pMOOSBridge").expect("block").clone();
    let cfg = BridgeConfig::from_mission(Some(&file), &block).expect("config");
    assert_eq!(cfg.endpoints.len(), 3);
    assert_eq!(cfg.routes.len(), 5, "the loop-back share is ignored: {:?}", cfg.routes);
    let (tx, rx) = oneshot::channel::<()>();
    let bridge = tokio::spawn(async move {
        run_bridge(cfg, "pMOOSBridge", 1.0, async move {
            let _ = rx.await;
        })
        .await
    });

    let (ha, mut ma) = client(abe.port, "test_abe1", 1.0).await;
    let (hb, mut mb) = client(ben.port, "test_abe2", 1.0).await;
    let (hs, mut ms) = client(shore.port, "test_shore", 1.0).await;
    ha.register("NODE_REPORT", 0.0).expect("register");
    ha.register("RETURN", 0.0).expect("register");
    hb.register("NODE_REPORT", 0.0).expect("register");
    hs.register("NODE_REPORT", 0.0).expect("register");

    // Vehicle → shore under the alias; the source's time stamp is kept.
    let m = wait_for(
        &mut ms,
        |m| m.key.as_ref() == b"NODE_REPORT" && m.sval.as_ref() == b"NAME=abe1,X=1",
        || {
            let _ = ha.notify_at("NODE_REPORT_LOCAL", "NAME=abe1,X=1", 1234.5);
        },
    )
    .await;
    assert_eq!(m.time, 1234.5);
    // Shore → each vehicle, renamed.
    wait_for(
        &mut ma,
        |m| m.key.as_ref() == b"NODE_REPORT" && m.sval.as_ref() == b"NAME=abe2,X=2",
        || {
            let _ = hs.notify("NODE_REPORT_ABE1", "NAME=abe2,X=2");
        },
    )
    .await;
    wait_for(
        &mut mb,
        |m| m.key.as_ref() == b"NODE_REPORT" && m.sval.as_ref() == b"NAME=abe1,X=3",
        || {
            let _ = hs.notify("NODE_REPORT_ABE2", "NAME=abe1,X=3");
        },
    )
    .await;
    // A double keeps its type; the second variable of a share takes the second alias.
    let m = wait_for(
        &mut ma,
        |m| m.key.as_ref() == b"RETURN",
        || {
            let _ = hs.notify("RETURN_ALL", 1.0);
        },
    )
    .await;
    assert_eq!(m.dval, 1.0);

    // PMB_REGISTER adds a route at run time.
    hs.register("DYN_OUT", 0.0).expect("register");
    let req = format!(
        "SrcVarName=DYN_IN,DestCommunity=shoreside,DestCommunityHost=127.0.0.1,\
         DestCommunityPort={},DestVarName=DYN_OUT",
        shore.port
    );
    let mut asked = false;
    wait_for(
        &mut ms,
        |m| m.key.as_ref() == b"DYN_OUT" && m.sval.as_ref() == b"hello",
        || {
            if !asked {
                asked = true;
                let _ = ha.notify("PMB_REGISTER", req.as_str());
            }
            let _ = ha.notify("DYN_IN", "hello");
        },
    )
    .await;

    let _ = tx.send(());
    let report = timeout(WAIT, bridge).await.expect("bridge stops").expect("join").expect("ok");
    assert!(report.forwarded >= 5, "{report:?}");
    assert_eq!(report.routes, 6);
    for h in [ha, hb, hs] {
        h.close(Duration::from_millis(500)).await;
    }
}

/// Starts `app` on the harness against `path`'s DB; returns its stop switch and task.
fn start_app<A: moos_bridge::app::MoosApp + 'static>(
    app: A,
    path: &std::path::Path,
    name: &str,
) -> (oneshot::Sender<()>, tokio::task::JoinHandle<Result<(), moos_bridge::app::AppError>>) {
    let launch = Launch::from_args(name, &[path.display().to_string()]).expect("args");
    let (settings, block) = launch.load().expect("settings");
    let (tx, rx) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        run_app(app, settings, block, async move {
            let _ = rx.await;
        })
        .await
        .map(|_| ())
    });
    (tx, task)
}

async fn stop_app(
    stop: oneshot::Sender<()>,
    task: tokio::task::JoinHandle<Result<(), moos_bridge::app::AppError>>,
) {
    let _ = stop.send(());
    timeout(WAIT, task).await.expect("app stops in time").expect("join").expect("clean stop");
}

fn text_of(m: &Message) -> String {
    String::from_utf8_lossy(&m.sval).into_owned()
}

fn header(port: u16, community: &str) -> String {
    format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nCommunity = {community}\n\
         LatOrigin = 42.358436\nLongOrigin = -71.087448\n\n"
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shoreside_apps_over_the_db() {
    use missions::apps::collisions::CollisionsApp;
    use missions::apps::comms::CommsApp;
    use missions::apps::rescue::RescueApp;
    let db = Db::start("shoreside", 1.0).await;
    let swim = mmocic_tests::data_path("moos-ivp-learn/missions/alpha_learn/mit_00.txt");
    let text = format!(
        "{}ProcessConfig = uFldNodeComms\n{{\n  AppTick = 10\n  comms_range = 500\n}}\n\n\
         ProcessConfig = uFldRescueMgr\n{{\n  AppTick = 10\n  swim_file = {}\n  \
         rescue_rng_min = 3\n  rescue_rng_max = 5\n  rescue_rng_pd = 1.0\n}}\n\n\
         ProcessConfig = uFldCollisionDetect\n{{\n  AppTick = 20\n  collision_range = 4\n  \
         near_miss_range = 8\n  collision_flag = COLLISION = $CPA\n}}\n",
        header(db.port, "shoreside"),
        swim.display()
    );
    let path = temp_mission("shoreside.moos", &text);
    let ctx = MissionContext::from_file(Some(&MoosFile::read(&path).expect("m"))).expect("ctx");
    let (s1, t1) = start_app(CommsApp::new(ctx.clone()), &path, "uFldNodeComms");
    let (s2, t2) = start_app(RescueApp::new(ctx), &path, "uFldRescueMgr");
    let (s3, t3) = start_app(CollisionsApp::new(), &path, "uFldCollisionDetect");
    let (h, mut mail) = client(db.port, "test_vehicles", 1.0).await;
    for v in ["NODE_REPORT_ABE2", "RESCUED_SWIMMER", "COLLISION", "COLLISION_TOTAL"] {
        h.register(v, 0.0).expect("register");
    }

    // uFldNodeComms relays abe1's report to abe2.
    let report = |name: &str, x: f64, y: f64| {
        format!("NAME={name},X={x},Y={y},SPD=1,HDG=90,TYPE=KAYAK,TIME={}", h.moos_time())
    };
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"NODE_REPORT_ABE2",
        || {
            let _ = h.notify("NODE_REPORT", report("abe1", 10.0, 0.0).as_str());
            let _ = h.notify("NODE_REPORT", report("abe2", 30.0, 0.0).as_str());
        },
    )
    .await;
    assert!(text_of(&m).starts_with("NAME=abe1,X=10,Y=0"), "{}", text_of(&m));

    // uFldRescueMgr: abe1 next to p01 (64.7, -39.7) asks for a rescue.
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"RESCUED_SWIMMER",
        || {
            let _ = h.notify("NODE_REPORT", report("abe1", 63.0, -38.0).as_str());
            let _ = h.notify("RESCUE_REQUEST", "vname=abe1");
        },
    )
    .await;
    assert!(text_of(&m).ends_with(", finder=abe1"), "{}", text_of(&m));

    // uFldCollisionDetect: abe3 passes 2 m from a stationary abe4 (after a 2 m opening swing).
    let mut step = 0usize;
    let mut last = Instant::now() - Duration::from_secs(1);
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"COLLISION_TOTAL" && m.dval >= 1.0,
        || {
            if last.elapsed() < Duration::from_millis(60) {
                return;
            }
            last = Instant::now();
            let k = step.min(80);
            step += 1;
            let x = if k < 5 { 25.0 + 0.5 * k as f64 } else { 27.0 - 0.8 * (k - 5) as f64 };
            let _ = h.notify("NODE_REPORT", report("abe4", 200.0, 200.0).as_str());
            let _ = h.notify("NODE_REPORT", report("abe3", 200.0 + x, 202.0).as_str());
        },
    )
    .await;
    assert_eq!(m.dval, 1.0);

    stop_app(s1, t1).await;
    stop_app(s2, t2).await;
    stop_app(s3, t3).await;
    h.close(Duration::from_millis(300)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vehicle_apps_over_the_db() {
    use missions::apps::contacts::ContactsApp;
    use missions::apps::pid::PidApp;
    use missions::CbfApp;
    let db = Db::start("abe1", 1.0).await;
    let text = format!(
        "{}ProcessConfig = pContactMgrV20\n{{\n  AppTick = 10\n  hold_alerts_for_helm = true\n}}\n\n\
         ProcessConfig = pMarinePIDV22\n{{\n  AppTick = 10\n  active_start = true\n  \
         simulation = true\n  depth_control = false\n  yaw_pid_kp = 0.9\n  speed_pid_kp = 1.0\n  \
         speed_pid_integral_limit = 0.07\n}}\n\n\
         ProcessConfig = pCBF\n{{\n  AppTick = 10\n  stale_thresh = 100\n  \
         own_control_stale_thresh = 100\n  state_window_size = 100\n  input_window_size = 100\n}}\n",
        header(db.port, "abe1")
    );
    let path = temp_mission("vehicle_apps.moos", &text);
    let ctx = MissionContext::from_file(Some(&MoosFile::read(&path).expect("m"))).expect("ctx");
    let (s1, t1) = start_app(ContactsApp::new(ctx.clone()), &path, "pContactMgrV20");
    let (s2, t2) = start_app(PidApp::new(), &path, "pMarinePIDV22");
    let (s3, t3) = start_app(CbfApp::new(ctx.community.clone()), &path, "pCBF");
    let (h, mut mail) = client(db.port, "test_helm", 1.0).await;
    for v in ["CONTACT_INFO", "DESIRED_THRUST", "DESIRED_RUDDER", "VIEW_CIRCLE"] {
        h.register(v, 0.0).expect("register");
    }
    let own = |h: &ClientHandle| {
        let _ = h.notify("NAV_X", 0.0);
        let _ = h.notify("NAV_Y", 0.0);
        let _ = h.notify("NAV_HEADING", 0.0);
        let _ = h.notify("NAV_SPEED", 0.0);
    };

    // pContactMgrV20: ben 25 m ahead, head-on → the alert's on-flag.
    let req = "id=avd, var=CONTACT_INFO, val=\"name=$[VNAME] # contact=$[VNAME]\", \
               alert_range=20, cpa_range=30";
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"CONTACT_INFO",
        || {
            own(&h);
            let _ = h.notify("IVPHELM_STATE", "DRIVE");
            let _ = h.notify("BCM_ALERT_REQUEST", req);
            let rpt =
                format!("NAME=ben,X=0,Y=25,SPD=1.2,HDG=180,TYPE=KAYAK,TIME={}", h.moos_time());
            let _ = h.notify("NODE_REPORT", rpt.as_str());
        },
    )
    .await;
    assert_eq!(text_of(&m), "name=ben # contact=ben");

    // pMarinePIDV22: desired 90° and 1.2 m/s from rest at heading 0 → thrust up, rudder to
    // starboard.
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"DESIRED_RUDDER" && m.dval > 0.0,
        || {
            own(&h);
            let _ = h.notify("DESIRED_HEADING", 90.0);
            let _ = h.notify("DESIRED_SPEED", 1.2);
        },
    )
    .await;
    assert!(m.dval <= 100.0);

    // pCBF: a nominal input is published as DESIRED_* with its safety circle.
    let m = wait_for(
        &mut mail,
        |m| m.key.as_ref() == b"VIEW_CIRCLE",
        || {
            own(&h);
            let _ = h.notify("DESIRED_THRUST_PRECBF", 40.0);
            let _ = h.notify("DESIRED_RUDDER_PRECBF", 0.0);
        },
    )
    .await;
    assert!(text_of(&m).contains("label=cbf_abe1"), "{}", text_of(&m));

    stop_app(s1, t1).await;
    stop_app(s2, t2).await;
    stop_app(s3, t3).await;
    h.close(Duration::from_millis(300)).await;
}
