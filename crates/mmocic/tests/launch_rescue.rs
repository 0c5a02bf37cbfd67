//! Experiment-(b)-style end to end: `mmocic launch shoreside.moos abe1.moos` with time warp
//! 10; the vehicle community (MOOSDB, uSimMarineV22, pNodeReporter, pMOOSBridge) and the
//! shoreside (MOOSDB, uFldRescueMgr, uFldNodeComms, pMOOSBridge) are joined by bridges only
//! (no uFldShoreBroker / uFldNodeBroker / pShare). The test plays the helm and the vehicle's
//! uTimerScript (DESIRED_HEADING/SPEED, `RESCUE_REQUEST = vname=abe1` every MOOS second);
//! within 60 s of MOOS time the rescue manager must record both swimmers on the track,
//! finish the game, and the swimmer alerts must reach the vehicle through the bridge.

use std::time::Duration;

mod common;
use common::{connect, free_port, runtime, spawn_launch, temp_dir, terminate, write};

const WARP: f64 = 10.0;
const WAIT: Duration = Duration::from_secs(40);

#[test]
fn launched_missions_rescue_swimmers_through_the_bridges() {
    let dir = temp_dir("rescue");
    let (shore, abe) = (free_port(), free_port());
    write(
        &dir,
        "swim.txt",
        "// two swimmers on the vehicle's track\npoly = pts={-10,-10:80,-10:80,10:-10,10}\n\
         swimmer = name=p01, x=20, y=0.5\nswimmer = name=p02, x=40, y=-0.5\n",
    );
    let shore_text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {shore}\nCommunity = shoreside\n\
         MOOSTimeWarp = {WARP}\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = ANTLER\n{{\n  MSBetweenLaunches = 50\n  Run = MOOSDB @ NewConsole = false\n  \
         Run = uFldRescueMgr @ NewConsole = false\n  Run = uFldNodeComms @ NewConsole = false\n  \
         Run = pMOOSBridge @ NewConsole = false ~ pMOOSBridge_shore\n}}\n\n\
         ProcessConfig = uFldRescueMgr\n{{\n  AppTick = 4\n  swim_file = swim.txt\n  \
         rescue_rng_min = 3\n  rescue_rng_max = 5\n  rescue_rng_pd = 1.0\n  \
         finish_flag = RETURN_ALL = true\n  finish_upon_win = true\n}}\n\n\
         ProcessConfig = uFldNodeComms\n{{\n  AppTick = 2\n  comms_range = 500\n  \
         critical_range = 40\n}}\n\n\
         ProcessConfig = pMOOSBridge_shore\n{{\n  BridgeFrequency = 0\n  \
         SHARE = [SWIMMER_ALERT_ABE1, NODE_REPORT_ABE1, RESCUED_SWIMMER, RETURN_ALL] -> \
         abe1@127.0.0.1:{abe} [SWIMMER_ALERT, NODE_REPORT, RESCUED_SWIMMER, RETURN]\n}}\n"
    );
    let abe_text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {abe}\nCommunity = abe1\n\
         MOOSTimeWarp = {WARP}\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = ANTLER\n{{\n  MSBetweenLaunches = 50\n  Run = MOOSDB @ NewConsole = false\n  \
         Run = uSimMarineV22 @ NewConsole = false\n  Run = pNodeReporter @ NewConsole = false\n  \
         Run = pMOOSBridge @ NewConsole = false\n}}\n\n\
         ProcessConfig = uSimMarineV22\n{{\n  AppTick = 10\n  start_pos = x=0, y=0, heading=90\n  \
         prefix = NAV\n  turn_rate = 99\n  turn_spd_loss = 0.5\n  yaw_pid_kp = 1.5\n  \
         yaw_pid_kd = 0.3\n  yaw_pid_ki = 0.5\n  yaw_pid_integral_limit = 0.3\n  \
         speed_pid_kp = 1.0\n  speed_pid_integral_limit = 0.07\n  depth_control = false\n}}\n\n\
         ProcessConfig = pNodeReporter\n{{\n  AppTick = 4\n  platform_type = KAYAK\n}}\n\n\
         ProcessConfig = pMOOSBridge\n{{\n  BridgeFrequency = 0\n  \
         SHARE = [NODE_REPORT_LOCAL, RESCUE_REQUEST] -> shoreside@127.0.0.1:{shore} \
         [NODE_REPORT, RESCUE_REQUEST]\n}}\n"
    );
    let shore_moos = write(&dir, "shoreside.moos", &shore_text);
    let abe_moos = write(&dir, "abe1.moos", &abe_text);
    let mut child = spawn_launch(&[&shore_moos, &abe_moos]);

    let rt = runtime();
    let outcome = rt.block_on(async {
        let (hv, mut mv) = connect(abe, "test_helm", WARP, WAIT).await;
        let (hs, mut ms) = connect(shore, "test_shore", WARP, WAIT).await;
        hs.register("RESCUED_SWIMMER", 0.0).expect("register");
        hs.register("UFRM_FINISHED", 0.0).expect("register");
        hv.register("SWIMMER_ALERT", 0.0).expect("register");
        hv.register("RETURN", 0.0).expect("register");
        let t_start = hs.moos_time();
        let mut rescued: Vec<(String, f64)> = Vec::new();
        let mut finished = None;
        let mut alerts = 0u32;
        let mut returned = false;
        let deadline = tokio::time::Instant::now() + WAIT;
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / WARP));
        loop {
            tokio::select! {
                _ = tokio::time::sleep_until(deadline) => break,
                _ = tick.tick() => {
                    // The helm and uTimerScript of the vehicle.
                    let _ = hv.notify("DESIRED_HEADING", 90.0);
                    let _ = hv.notify("DESIRED_SPEED", 2.0);
                    let _ = hv.notify("RESCUE_REQUEST", "vname=abe1");
                }
                m = ms.recv() => {
                    let Some(m) = m else { break };
                    let v = String::from_utf8_lossy(&m.sval).into_owned();
                    match m.key.as_ref() {
                        b"RESCUED_SWIMMER" => rescued.push((v, m.time - t_start)),
                        b"UFRM_FINISHED" if v == "true" => finished = Some(m.time - t_start),
                        _ => {}
                    }
                }
                m = mv.recv() => {
                    let Some(m) = m else { break };
                    match m.key.as_ref() {
                        b"SWIMMER_ALERT" => alerts += 1,
                        b"RETURN" => returned = true,
                        _ => {}
                    }
                }
            }
            // uFldRescueMgr posts UFRM_FINISHED before the last RESCUED_SWIMMER of the same
            // iteration, so the test waits for both rather than stopping at the first.
            if finished.is_some() && returned && alerts >= 2 && rescued.len() >= 2 {
                break;
            }
        }
        hv.close(Duration::from_millis(300)).await;
        hs.close(Duration::from_millis(300)).await;
        (rescued, finished, alerts, returned)
    });

    let (_, statuses, err) = terminate(std::slice::from_mut(&mut child), WAIT);
    let status = statuses[0];
    let (rescued, finished, alerts, returned) = outcome;
    assert_eq!(rescued.len(), 2, "both swimmers rescued: {rescued:?}\n{err}");
    for (v, t) in &rescued {
        assert!(v.starts_with("id=") && v.ends_with(", finder=abe1"), "{v}");
        assert!(*t < 60.0, "rescued within 60 s of MOOS time: {t}");
    }
    let f = finished.expect("UFRM_FINISHED = true");
    assert!(f < 60.0, "game finished within 60 s of MOOS time: {f}");
    assert!(returned, "RETURN_ALL reached the vehicle as RETURN");
    assert!(alerts >= 2, "swimmer alerts bridged to the vehicle: {alerts}");
    assert!(status.success(), "{status}: {err}");
    assert_eq!(err.matches("mmocic launch: started").count(), 8, "{err}");
}
