//! uFldRescueMgr (mit2680/moos-ivp-2680), sans IO: swimmers, the range-dependent rescue
//! roll with a seeded RNG, and the SWIMMER_ALERT / RESCUED_SWIMMER / FOUND_SWIMMER /
//! RESCUE_REGION / UFRM_* postings (sim.md §7, mmocic.md §8.1).
//!
//! Deviations (all deliberate): the RNG is seeded (original: `srand(time)`), swimmer ids come
//! from a shuffle with that RNG (original: unseeded `random_shuffle`), `rand() % 10000` is an
//! unbiased draw in [0, 10000), viewer-only postings (VIEW_*, PLOGGER_CMD, appcasts) are not
//! produced, and malformed mail is reported as a typed error instead of a run warning.

use std::collections::{BTreeMap, BTreeSet};

use behaviors::node_record::{double_to_string_x, NodeRecord};
use rand::seq::SliceRandom;
use rand::Rng;
use thiserror::Error;

use crate::posting::{tok_string_parse, Flag, PostValue, Posting};
use crate::sim::snap_to_step;
use crate::swim_file::{Polygon, SwimFile, SwimmerKind};

/// Rejected rescue-manager mail.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RescueMailError {
    /// NODE_REPORT that does not parse or lacks name/speed/heading/position.
    #[error("invalid node report for the rescue manager: {0}")]
    InvalidNodeReport(String),
    /// RESCUE_REQUEST / SCOUT_REQUEST without `vname=`.
    #[error("{var} without vname: {value:?}")]
    NoVname {
        /// Variable.
        var: &'static str,
        /// Value.
        value: String,
    },
    /// SCOUT_REQUEST without `tmate=`.
    #[error("SCOUT_REQUEST without tmate: {0:?}")]
    NoTeammate(String),
    /// A vehicle asked for the role it was not first given.
    #[error("{vname} is {role} double-agent")]
    DoubleAgent {
        /// Vehicle.
        vname: String,
        /// The refused role.
        role: &'static str,
    },
    /// A scout changed teammate.
    #[error("{0} is disloyal scout")]
    DisloyalScout(String),
    /// XSWIMMER_ALERT with a bad type/duplicate name/missing coordinates.
    #[error("bad XSWIMMER_ALERT {value:?}: {reason}")]
    BadSwimmerAlert {
        /// Value.
        value: String,
        /// Why.
        reason: String,
    },
    /// XFOUND_SWIMMER without x/y.
    #[error("bad XFOUND_SWIMMER {0:?}: needs x= and y=")]
    BadFoundSwimmer(String),
}

/// uFldRescueMgr configuration (`Default` = the app's defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct RescueConfig {
    rescue_rng_min: f64,
    rescue_rng_max: f64,
    rescue_rng_pd: f64,
    /// `finish_flag`s.
    pub finish_flags: Vec<Flag>,
    /// `winner_flag`s.
    pub winner_flags: Vec<Flag>,
    /// `leader_flag`s.
    pub leader_flags: Vec<Flag>,
    /// `finish_upon_win` (false).
    pub finish_upon_win: bool,
    /// `max_game_duration` (−1 = none), seconds after DEPLOY_ALL.
    pub max_game_duration: f64,
}

impl Default for RescueConfig {
    fn default() -> Self {
        Self {
            rescue_rng_min: 25.0,
            rescue_rng_max: 40.0,
            rescue_rng_pd: 0.5,
            finish_flags: Vec::new(),
            winner_flags: Vec::new(),
            leader_flags: Vec::new(),
            finish_upon_win: false,
            max_game_duration: -1.0,
        }
    }
}

impl RescueConfig {
    /// The alpha_learn shoreside (`meta_shoreside.moos`): min 3, max 5, pd 1.0,
    /// finish_flag RETURN_ALL=true, finish_upon_win true.
    pub fn mission() -> Self {
        let mut c = Self::default();
        c.set_rescue_rng_min(3.0);
        c.set_rescue_rng_max(5.0);
        c.set_rescue_rng_pd(1.0);
        c.finish_flags
            .push(Flag { var: "RETURN_ALL".into(), value: PostValue::Str("true".into()) });
        c.finish_upon_win = true;
        c
    }

    /// `rescue_rng_min` (≥ 0); raises max to min + 1 if max ≤ min.
    pub fn set_rescue_rng_min(&mut self, v: f64) {
        self.rescue_rng_min = v.max(0.0);
        if self.rescue_rng_max <= self.rescue_rng_min {
            self.rescue_rng_max = self.rescue_rng_min + 1.0;
        }
    }

    /// `rescue_rng_max` (≥ 0); lowers min to 0.9·max if min ≥ max.
    pub fn set_rescue_rng_max(&mut self, v: f64) {
        self.rescue_rng_max = v.max(0.0);
        if self.rescue_rng_min >= self.rescue_rng_max {
            self.rescue_rng_min = self.rescue_rng_max * 0.9;
        }
    }

    /// `rescue_rng_pd`, clipped to [0, 1].
    pub fn set_rescue_rng_pd(&mut self, v: f64) {
        self.rescue_rng_pd = v.clamp(0.0, 1.0);
    }

    /// Range inside which a roll is certain (times pd).
    pub fn rescue_rng_min(&self) -> f64 {
        self.rescue_rng_min
    }

    /// Range at and beyond which a roll never succeeds.
    pub fn rescue_rng_max(&self) -> f64 {
        self.rescue_rng_max
    }

    /// Probability scale.
    pub fn rescue_rng_pd(&self) -> f64 {
        self.rescue_rng_pd
    }

    /// One roll at `range` (MOOS `rollDice`): u = (draw in [0, 10000)) / 10000, success iff
    /// u < [`RescueConfig::probability`]. Exactly one draw per call.
    pub fn roll<R: Rng>(&self, rng: &mut R, range: f64) -> bool {
        let dice = f64::from(rng.gen_range(0u32..10000)) / 10000.0;
        dice < self.probability(range)
    }

    /// Success probability of one roll at `range` (sim.md §7.2), with the original's quirk
    /// that inside [min, max) the probability *rises* with range: pd·(r − min)/(max − min).
    pub fn probability(&self, range: f64) -> f64 {
        let pd = self.rescue_rng_pd;
        if range >= self.rescue_rng_max {
            0.0
        } else if range >= self.rescue_rng_min {
            ((range - self.rescue_rng_min) / (self.rescue_rng_max - self.rescue_rng_min)) * pd
        } else {
            pd
        }
    }
}

/// A swimmer during the game.
#[derive(Debug, Clone, PartialEq)]
pub struct Swimmer {
    /// Name (`p01`, `x03`, …).
    pub name: String,
    /// Id digits as posted (`07`), i.e. the `idNN` tag without `id`.
    pub id: String,
    /// reg / unreg.
    pub kind: SwimmerKind,
    /// Current x.
    pub x: f64,
    /// Current y.
    pub y: f64,
    /// Rescued?
    pub rescued: bool,
    /// Who rescued it (vehicle name or `nature`).
    pub savior: String,
    /// Time it entered the game.
    pub time_enter: f64,
    /// Rolls made within the maximum rescue range.
    pub rescue_tries: u32,
    /// Scout rolls within range.
    pub scout_tries: u32,
    /// Vehicles that scouted it.
    pub scouted_by: BTreeSet<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Rescue,
    Scout,
}

#[derive(Debug, Clone, Default)]
struct VehicleStats {
    role: Option<Role>,
    last_rescue_req: f64,
    last_rescue_try: f64,
    last_scout_req: f64,
    last_scout_try: f64,
    rescue_reqs: u32,
    rescue_tries: u32,
    scout_reqs: u32,
    scout_tries: u32,
    scouts: u32,
    tmate: Option<String>,
}

/// The rescue manager. `R` is the (seeded) random generator, e.g. `ChaCha8Rng`.
#[derive(Debug, Clone)]
pub struct RescueMgr<R> {
    cfg: RescueConfig,
    rng: R,
    swimmers: BTreeMap<String, Swimmer>,
    region: Option<Polygon>,
    shuffled_ids: Vec<u32>,
    total_reg: u32,
    total_unreg: u32,
    records: BTreeMap<String, NodeRecord>,
    stats: BTreeMap<String, VehicleStats>,
    rescues: BTreeMap<String, u32>,
    last_rescue_utc: BTreeMap<String, f64>,
    finished: bool,
    scouts_inplay: bool,
    last_broadcast: f64,
    leader: String,
    winner: String,
    loser: String,
    start_time: f64,
    duration: f64,
    known_unrescued: u32,
    game_status: String,
    out: Vec<Posting>,
}

impl<R: Rng> RescueMgr<R> {
    /// Builds the manager at MOOS time `now`, loading `swim` if given. The start-up postings
    /// (RESCUE_REGION) are queued for [`RescueMgr::take_postings`].
    pub fn new(cfg: RescueConfig, swim: Option<&SwimFile>, now: f64, mut rng: R) -> Self {
        let mut shuffled_ids: Vec<u32> = (0..99).collect();
        shuffled_ids.shuffle(&mut rng);
        let mut m = Self {
            cfg,
            rng,
            swimmers: BTreeMap::new(),
            region: None,
            shuffled_ids,
            total_reg: 0,
            total_unreg: 0,
            records: BTreeMap::new(),
            stats: BTreeMap::new(),
            rescues: BTreeMap::new(),
            last_rescue_utc: BTreeMap::new(),
            finished: false,
            scouts_inplay: false,
            last_broadcast: 0.0,
            leader: "tie".into(),
            winner: String::new(),
            loser: String::new(),
            start_time: 0.0,
            duration: 0.0,
            known_unrescued: 0,
            game_status: String::new(),
            out: Vec::new(),
        };
        if let Some(sf) = swim {
            for s in &sf.swimmers {
                match s.kind {
                    SwimmerKind::Reg => m.total_reg += 1,
                    SwimmerKind::Unreg => m.total_unreg += 1,
                }
                let id = m.next_id();
                let sw = Swimmer {
                    name: s.name.clone(),
                    id,
                    kind: s.kind,
                    x: s.curr_x,
                    y: s.curr_y,
                    rescued: s.rescued,
                    savior: s.savior.clone().unwrap_or_default(),
                    time_enter: now,
                    rescue_tries: s.rescue_tries,
                    scout_tries: s.scout_tries,
                    scouted_by: BTreeSet::new(),
                };
                m.swimmers.insert(s.name.clone(), sw);
            }
            m.region = sf.region.clone();
            m.update_finish_status();
        }
        m.post_region();
        m
    }

    /// The configuration.
    pub fn config(&self) -> &RescueConfig {
        &self.cfg
    }

    /// Swimmers by name.
    pub fn swimmers(&self) -> &BTreeMap<String, Swimmer> {
        &self.swimmers
    }

    /// The rescue region.
    pub fn region(&self) -> Option<&Polygon> {
        self.region.as_ref()
    }

    /// True once the game has finished (all known swimmers rescued, or time up).
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// Rescues per vehicle (includes `nature` for XFOUND_SWIMMER rescues).
    pub fn rescues(&self) -> &BTreeMap<String, u32> {
        &self.rescues
    }

    /// Current leader (`tie` when tied or nobody).
    pub fn leader(&self) -> &str {
        &self.leader
    }

    /// Winner (empty until decided at finish).
    pub fn winner(&self) -> &str {
        &self.winner
    }

    /// Game duration since DEPLOY_ALL (snapped to 0.1 s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Known (registered or scouted) swimmers not yet rescued, as of the last check.
    pub fn known_unrescued(&self) -> u32 {
        self.known_unrescued
    }

    /// Drains the postings produced since the last call.
    pub fn take_postings(&mut self) -> Vec<Posting> {
        std::mem::take(&mut self.out)
    }

    fn next_id(&mut self) -> String {
        let n = self.swimmers.len();
        let v = if n >= self.shuffled_ids.len() { n as u32 } else { self.shuffled_ids[n] };
        format!("{v:02}")
    }

    /// The RESCUE_REGION value: `XYPolygon::get_spec()` of the swim-file region, i.e. the
    /// vertices at the default precision 1 plus the drawing hints the swimmer set applies
    /// (edge gray90, vertex dodger_blue, vertex size 5). Read from the source, not verified
    /// by running it.
    pub fn region_spec(&self) -> Option<String> {
        let p = self.region.as_ref()?;
        p.is_convex().then(|| {
            format!("{},edge_color=gray90,vertex_color=dodger_blue,vertex_size=5", p.spec_x(1))
        })
    }

    fn post_region(&mut self) {
        if let Some(s) = self.region_spec() {
            self.out.push(Posting::str("RESCUE_REGION", s));
        }
    }

    /// NODE_REPORT / NODE_REPORT_LOCAL mail. A vehicle seen for the first time triggers a
    /// swimmer broadcast *before* it is added (so it is not itself included — as in the
    /// original; it gets the alerts at the next 15 s broadcast).
    pub fn handle_node_report(&mut self, report: &str) -> Result<(), RescueMailError> {
        let rec = NodeRecord::parse(report)
            .map_err(|e| RescueMailError::InvalidNodeReport(e.to_string()))?;
        self.handle_node_record(rec)
    }

    /// Same as [`RescueMgr::handle_node_report`] for an already parsed record.
    pub fn handle_node_record(&mut self, rec: NodeRecord) -> Result<(), RescueMailError> {
        if !rec.is_valid() {
            self.out.push(Posting::str("SWM_DEBUG", "Invalid incoming node report"));
            return Err(RescueMailError::InvalidNodeReport(format!(
                "record of {:?} lacks name/speed/heading/position",
                rec.name
            )));
        }
        if !self.records.contains_key(&rec.name) {
            self.broadcast_swimmers();
        }
        self.records.insert(rec.name.clone(), rec);
        Ok(())
    }

    /// RESCUE_REQUEST = `vname=<v>` received at `now`.
    pub fn handle_rescue_request(&mut self, value: &str, now: f64) -> Result<(), RescueMailError> {
        let vname = tok_string_parse(value, "vname")
            .filter(|v| !v.is_empty())
            .ok_or_else(|| RescueMailError::NoVname {
                var: "RESCUE_REQUEST",
                value: value.to_string(),
            })?
            .to_string();
        let st = self.stats.entry(vname.clone()).or_default();
        match st.role {
            Some(Role::Rescue) => {}
            Some(Role::Scout) => {
                return Err(RescueMailError::DoubleAgent { vname, role: "rescue" })
            }
            None => st.role = Some(Role::Rescue),
        }
        st.rescue_reqs += 1;
        st.last_rescue_req = now;
        Ok(())
    }

    /// SCOUT_REQUEST = `vname=<v>,tmate=<w>` received at `now`.
    pub fn handle_scout_request(&mut self, value: &str, now: f64) -> Result<(), RescueMailError> {
        let vname = tok_string_parse(value, "vname")
            .filter(|v| !v.is_empty())
            .ok_or_else(|| RescueMailError::NoVname {
                var: "SCOUT_REQUEST",
                value: value.to_string(),
            })?
            .to_string();
        let tmate = tok_string_parse(value, "tmate")
            .filter(|v| !v.is_empty())
            .ok_or_else(|| RescueMailError::NoTeammate(value.to_string()))?
            .to_string();
        self.scouts_inplay = true;
        self.cfg.finish_upon_win = true;
        let st = self.stats.entry(vname.clone()).or_default();
        match st.role {
            Some(Role::Scout) => {}
            Some(Role::Rescue) => {
                return Err(RescueMailError::DoubleAgent { vname, role: "scout" })
            }
            None => st.role = Some(Role::Scout),
        }
        match &st.tmate {
            Some(t) if *t != tmate => return Err(RescueMailError::DisloyalScout(vname)),
            Some(_) => {}
            None => st.tmate = Some(tmate),
        }
        st.scout_reqs += 1;
        st.last_scout_req = now;
        Ok(())
    }

    /// DEPLOY_ALL: starts the game clock.
    pub fn deploy_all(&mut self, now: f64) {
        self.start_time = now;
    }

    /// XSWIMMER_ALERT = `type=reg|unreg, x=, y=[, name=]` (adds a swimmer).
    pub fn handle_xswimmer_alert(&mut self, value: &str, now: f64) -> Result<(), RescueMailError> {
        let bad = |reason: &str| RescueMailError::BadSwimmerAlert {
            value: value.to_string(),
            reason: reason.to_string(),
        };
        let kind = match tok_string_parse(value, "type") {
            Some("reg") => SwimmerKind::Reg,
            Some("unreg") => SwimmerKind::Unreg,
            _ => return Err(bad("type must be reg or unreg")),
        };
        let num = |k: &str| {
            tok_string_parse(value, k).and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite())
        };
        // Deviation: the original reads a missing x/y as 0; we reject the alert.
        let (Some(x), Some(y)) = (num("x"), num("y")) else {
            return Err(bad("x= and y= must be numbers"));
        };
        let mut name = tok_string_parse(value, "name").unwrap_or("").to_string();
        if !name.is_empty() && self.swimmers.contains_key(&name) {
            return Err(bad("duplicate name"));
        }
        if name.is_empty() {
            name = match kind {
                SwimmerKind::Reg => {
                    self.total_reg += 1;
                    format!("p{:02}", self.total_reg)
                }
                SwimmerKind::Unreg => {
                    self.total_unreg += 1;
                    format!("x{:02}", self.total_unreg)
                }
            };
        }
        let id = self.next_id();
        self.swimmers.insert(
            name.clone(),
            Swimmer {
                name,
                id,
                kind,
                x,
                y,
                rescued: false,
                savior: String::new(),
                time_enter: now,
                rescue_tries: 0,
                scout_tries: 0,
                scouted_by: BTreeSet::new(),
            },
        );
        self.update_finish_status();
        self.post_region();
        Ok(())
    }

    /// XFOUND_SWIMMER = `x=, y=`: the nearest unrescued swimmer is rescued by `nature`.
    pub fn handle_xfound_swimmer(&mut self, value: &str, now: f64) -> Result<(), RescueMailError> {
        let num = |k: &str| tok_string_parse(value, k).and_then(|v| v.parse::<f64>().ok());
        let (Some(x), Some(y)) = (num("x"), num("y")) else {
            return Err(RescueMailError::BadFoundSwimmer(value.to_string()));
        };
        let mut best: Option<(&str, f64)> = None;
        for (n, s) in &self.swimmers {
            if s.rescued {
                continue;
            }
            let r = (x - s.x).hypot(y - s.y);
            if best.is_none_or(|(_, br)| r < br) {
                best = Some((n, r));
            }
        }
        if let Some((n, _)) = best {
            let n = n.to_string();
            self.declare_rescued("nature", &n, now);
        }
        self.post_region();
        Ok(())
    }

    /// One app iteration at `now` (4 Hz in the mission): game clock, rescue and scout tries,
    /// game status, the 15 s swimmer broadcast, the duration limit.
    pub fn iterate(&mut self, now: f64) {
        if self.start_time > 0.0 {
            self.duration = snap_to_step(now - self.start_time, 0.1);
        }
        if !self.finished {
            self.try_rescues(now);
            self.try_scouts(now);
        }
        self.post_game_status();
        if now - self.last_broadcast > 15.0 {
            self.broadcast_swimmers();
            self.apply_tmate_colors();
            self.last_broadcast = now;
        }
        if self.cfg.max_game_duration > 0.0 && self.duration > self.cfg.max_game_duration {
            self.update_finish_status();
        }
    }

    fn try_rescues(&mut self, now: f64) {
        let vnames: Vec<String> = self.records.keys().cloned().collect();
        for v in vnames {
            let st = self.stats.entry(v.clone()).or_default();
            if now - st.last_rescue_req > 5.0 {
                continue;
            }
            if now - st.last_rescue_try < 1.0 {
                continue;
            }
            if st.role != Some(Role::Rescue) {
                continue;
            }
            st.last_rescue_try = now;
            st.rescue_tries += 1;
            let snames: Vec<String> = self.swimmers.keys().cloned().collect();
            for s in snames {
                if self.swimmers.get(&s).is_none_or(|sw| sw.rescued) {
                    continue;
                }
                if self.roll_dice(&v, &s, Role::Rescue) {
                    self.declare_rescued(&v, &s, now);
                }
            }
        }
    }

    fn try_scouts(&mut self, now: f64) {
        let vnames: Vec<String> = self.records.keys().cloned().collect();
        for v in vnames {
            let st = self.stats.entry(v.clone()).or_default();
            if now - st.last_scout_req > 5.0 {
                continue;
            }
            if now - st.last_scout_try < 1.5 {
                continue;
            }
            if st.role != Some(Role::Scout) {
                continue;
            }
            st.last_scout_try = now;
            st.scout_tries += 1;
            let snames: Vec<String> = self.swimmers.keys().cloned().collect();
            for s in snames {
                if self.swimmers.get(&s).is_none_or(|sw| sw.rescued) {
                    continue;
                }
                if self.roll_dice(&v, &s, Role::Scout) {
                    self.declare_scouted(&v, &s);
                }
            }
        }
    }

    /// One roll (MOOS `rollDice`): uses the vehicle's latest reported x/y (no extrapolation).
    fn roll_dice(&mut self, vname: &str, sname: &str, kind: Role) -> bool {
        let Some(rec) = self.records.get(vname) else {
            return false;
        };
        let (vx, vy) = (rec.x.unwrap_or(0.0), rec.y.unwrap_or(0.0));
        let Some(sw) = self.swimmers.get_mut(sname) else {
            return false;
        };
        let range = (vx - sw.x).hypot(vy - sw.y);
        let success = self.cfg.roll(&mut self.rng, range);
        if range <= self.cfg.rescue_rng_max {
            match kind {
                Role::Rescue => sw.rescue_tries += 1,
                Role::Scout => sw.scout_tries += 1,
            }
        }
        success
    }

    fn declare_rescued(&mut self, vname: &str, sname: &str, now: f64) {
        let Some(sw) = self.swimmers.get_mut(sname) else {
            return;
        };
        sw.rescued = true;
        sw.savior = vname.to_string();
        let id = sw.id.clone();
        *self.rescues.entry(vname.to_string()).or_insert(0) += 1;
        self.last_rescue_utc.insert(vname.to_string(), now);
        self.update_leader_status();
        self.update_winner_status(false);
        self.update_finish_status();
        self.post_region();
        let msg = format!("id={id}, finder={vname}");
        self.out.push(Posting::str("RESCUED_SWIMMER", msg.clone()));
        self.out.push(Posting::str("FOUND_SWIMMER", msg));
    }

    fn declare_scouted(&mut self, vname: &str, sname: &str) {
        let Some(sw) = self.swimmers.get_mut(sname) else {
            return;
        };
        if sw.kind != SwimmerKind::Unreg || sw.scouted_by.contains(vname) {
            return;
        }
        sw.scouted_by.insert(vname.to_string());
        let msg = format!("id={}, x={:.2}, y={:.2}", sw.id, sw.x, sw.y);
        self.stats.entry(vname.to_string()).or_default().scouts += 1;
        self.post_region();
        self.out.push(Posting::str(format!("SCOUTED_SWIMMER_{}", vname.to_ascii_uppercase()), msg));
    }

    fn post_flags(&mut self, which: FlagSet) {
        let flags = match which {
            FlagSet::Finish => &self.cfg.finish_flags,
            FlagSet::Winner => &self.cfg.winner_flags,
            FlagSet::Leader => &self.cfg.leader_flags,
        };
        for f in flags {
            let p = match &f.value {
                PostValue::Num(v) => Posting::num(f.var.clone(), *v),
                PostValue::Str(s) => Posting::str(
                    f.var.clone(),
                    s.replace("$[LEADER]", &self.leader).replace("$[WINNER]", &self.winner),
                ),
            };
            self.out.push(p);
        }
    }

    fn update_leader_status(&mut self) {
        let prev = self.leader.clone();
        let high = self.rescues.values().copied().max().unwrap_or(0);
        let leaders: Vec<&String> =
            self.rescues.iter().filter(|(_, &n)| n == high).map(|(v, _)| v).collect();
        self.leader = if leaders.len() == 1 { leaders[0].clone() } else { "tie".to_string() };
        if self.leader == prev {
            return;
        }
        self.out.push(Posting::str("UFRM_LEADER", self.leader.clone()));
        self.post_flags(FlagSet::Leader);
    }

    fn known_count(&self) -> u32 {
        self.swimmers
            .values()
            .filter(|s| s.kind == SwimmerKind::Reg || !s.scouted_by.is_empty())
            .count() as u32
    }

    fn winner_by_rescues(&self) -> String {
        let mut winner = String::new();
        let mut w_rescues = 0u32;
        let mut w_utc = 0.0;
        for (v, &n) in &self.rescues {
            let utc = self.last_rescue_utc.get(v).copied().unwrap_or(0.0);
            let new = winner.is_empty()
                || w_rescues == 0
                || n > w_rescues
                || (n == w_rescues && utc < w_utc);
            if new {
                winner = v.clone();
                w_rescues = n;
                w_utc = utc;
            }
        }
        winner
    }

    fn update_winner_status(&mut self, finished: bool) {
        if !self.winner.is_empty() {
            return;
        }
        let thresh = f64::from(self.known_count()) / 2.0;
        let mut winners: Vec<String> = self
            .rescues
            .iter()
            .filter(|(_, &n)| f64::from(n) >= thresh && finished)
            .map(|(v, _)| v.clone())
            .collect();
        if winners.is_empty() && !finished {
            self.out.push(Posting::str("UFRM_WINNER", "pending"));
            return;
        }
        if finished {
            winners = vec![self.winner_by_rescues()];
        }
        let would_be = winners.first().cloned().unwrap_or_default();
        if self.scouts_inplay && !finished && !self.cfg.finish_upon_win {
            return;
        }
        self.winner = would_be;
        self.loser = "unknown".to_string();
        let mut high = 0u32;
        for (v, &n) in &self.rescues {
            if *v != self.winner && n >= high {
                self.loser = v.clone();
                high = n;
            }
        }
        let group_of = |v: &str| {
            self.records
                .get(v)
                .map(|r| r.group.clone())
                .filter(|g| !g.is_empty())
                .unwrap_or_else(|| v.to_string())
        };
        let score = |v: &str| f64::from(self.rescues.get(v).copied().unwrap_or(0));
        let posts = [
            Posting::str("UFRM_WINNER", self.winner.clone()),
            Posting::str("UFRM_LOSER", self.loser.clone()),
            Posting::str("UFRM_WINNER_GROUP", group_of(&self.winner)),
            Posting::num("UFRM_WINNER_SCORE", score(&self.winner)),
            Posting::str("UFRM_LOSER_GROUP", group_of(&self.loser)),
            Posting::num("UFRM_LOSER_SCORE", score(&self.loser)),
            Posting::num("UFRM_DUR", self.duration),
        ];
        self.out.extend(posts);
        self.post_flags(FlagSet::Winner);
    }

    fn update_finish_status(&mut self) {
        if self.finished || self.swimmers.is_empty() {
            return;
        }
        self.known_unrescued = self
            .swimmers
            .values()
            .filter(|s| (s.kind == SwimmerKind::Reg || !s.scouted_by.is_empty()) && !s.rescued)
            .count() as u32;
        let mut finished = self.known_unrescued == 0;
        if self.cfg.finish_upon_win && !self.winner.is_empty() && !self.scouts_inplay {
            finished = true;
        }
        if self.cfg.max_game_duration > 0.0 && self.duration > self.cfg.max_game_duration {
            finished = true;
        }
        if !finished {
            return;
        }
        self.finished = true;
        self.out.push(Posting::str("UFRM_FINISHED", "true"));
        self.post_flags(FlagSet::Finish);
        self.update_winner_status(true);
    }

    fn post_game_status(&mut self) {
        if self.rescues.len() != 2 {
            return;
        }
        let mut status = String::new();
        for (v, n) in &self.rescues {
            let team = self
                .records
                .get(v)
                .map(|r| r.group.clone())
                .filter(|g| !g.is_empty())
                .unwrap_or_else(|| v.clone());
            if !status.is_empty() {
                status.push_str(", ");
            }
            status.push_str(&format!("{team}={n}"));
        }
        if !status.is_empty() && status != self.game_status {
            self.out.push(Posting::str("UFRM_GAME_STATUS", status.clone()));
            self.game_status = status;
        }
    }

    /// Posts `SWIMMER_ALERT_<V> = x=<1 dec>, y=<1 dec>, id=<NN>` for every known vehicle and
    /// every registered swimmer (rescued or not).
    fn broadcast_swimmers(&mut self) {
        for v in self.records.keys() {
            let var = format!("SWIMMER_ALERT_{}", v.to_ascii_uppercase());
            for s in self.swimmers.values() {
                if s.kind != SwimmerKind::Reg {
                    continue;
                }
                let msg = format!(
                    "x={}, y={}, id={}",
                    double_to_string_x(s.x, 1),
                    double_to_string_x(s.y, 1),
                    s.id
                );
                self.out.push(Posting::str(var.clone(), msg));
            }
        }
    }

    fn apply_tmate_colors(&mut self) {
        for (scout, st) in &self.stats {
            if let Some(t) = &st.tmate {
                if let Some(r) = self.records.get(t) {
                    self.out.push(Posting::str(
                        format!("NODE_COLOR_CHANGE_{}", scout.to_ascii_uppercase()),
                        r.color.clone(),
                    ));
                }
            }
        }
    }
}

#[derive(Clone, Copy)]
enum FlagSet {
    Finish,
    Winner,
    Leader,
}

/// The trainer's deterministic rescue count (sim.md §7.3, mmocic.md §9): a swimmer counts as
/// rescued if any logged vehicle position is strictly within `radius` (5.0 m) of it.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainerRescueCounter {
    radius: f64,
    swimmers: Vec<(f64, f64)>,
    rescued: Vec<bool>,
}

impl TrainerRescueCounter {
    /// Counter for the given swimmer positions (radius 5 m in the trainer).
    pub fn new(swimmers: Vec<(f64, f64)>, radius: f64) -> Self {
        let n = swimmers.len();
        Self { radius, swimmers, rescued: vec![false; n] }
    }

    /// Feeds one logged vehicle position.
    pub fn observe(&mut self, x: f64, y: f64) {
        for (i, &(sx, sy)) in self.swimmers.iter().enumerate() {
            if !self.rescued[i] && (x - sx).hypot(y - sy) < self.radius {
                self.rescued[i] = true;
            }
        }
    }

    /// Per-swimmer rescued flags.
    pub fn rescued(&self) -> &[bool] {
        &self.rescued
    }

    /// Number rescued.
    pub fn count(&self) -> usize {
        self.rescued.iter().filter(|&&b| b).count()
    }
}
