//! uFldCollisionDetect (`CollisionDetector` + `CPAMonitor`), sans IO, and a continuous
//! variant for training metrics (sim.md §6, mmocic.md §8.6).
//!
//! Paper mapping: the paper's "near miss (< 4 m)" is this app's **collision** (CPA ≤ 4 m) and
//! its "close encounter (< 8 m)" is this app's **near miss** (4 < CPA ≤ 8 m); counts are
//! exclusive.

use std::collections::BTreeMap;

use behaviors::geom::rel_bearing;
use behaviors::node_record::{double_to_string_x, NodeRecord, NodeRecordError};
use thiserror::Error;

use crate::posting::{Flag, PostValue, Posting};

/// A node report the monitor cannot use.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CollisionReportError {
    /// Unparseable report.
    #[error("collision detector: unparseable NODE_REPORT: {0}")]
    Parse(#[from] NodeRecordError),
    /// Missing name/speed/heading/position.
    #[error(
        "collision detector: invalid NODE_REPORT from {0:?} (needs name, speed, heading, position)"
    )]
    Invalid(String),
    /// Only LAT/LON given (deviation: the original cross-fills x/y from its geodesy; this
    /// model needs local coordinates).
    #[error("collision detector: NODE_REPORT from {0:?} has no X/Y")]
    NoLocalCoords(String),
}

/// Configuration (`Default` = app defaults 3 / 6 / 20).
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionConfig {
    /// `collision_range`.
    pub collision_range: f64,
    /// `near_miss_range`.
    pub near_miss_range: f64,
    /// `encounter_range` (= the monitor's report range; ignore range = 1.5×).
    pub encounter_range: f64,
    /// `collision_flag`s.
    pub collision_flags: Vec<Flag>,
    /// `near_miss_flag`s.
    pub near_miss_flags: Vec<Flag>,
    /// `encounter_flag`s.
    pub encounter_flags: Vec<Flag>,
    /// `report_all_encounters`: also post UCD_REPORT for clear encounters.
    pub report_all_encounters: bool,
    /// Pairs whose groups are *both* listed are not examined (lower-case).
    pub ignore_groups: Vec<String>,
    /// Reports from these groups are dropped (lower-case).
    pub reject_groups: Vec<String>,
    /// Hysteresis of the closing/opening detector (1 m).
    pub swing_range: f64,
}

impl Default for CollisionConfig {
    fn default() -> Self {
        Self {
            collision_range: 3.0,
            near_miss_range: 6.0,
            encounter_range: 20.0,
            collision_flags: Vec::new(),
            near_miss_flags: Vec::new(),
            encounter_flags: Vec::new(),
            report_all_encounters: false,
            ignore_groups: Vec::new(),
            reject_groups: Vec::new(),
            swing_range: 1.0,
        }
    }
}

fn flag(var: &str, val: &str) -> Flag {
    Flag { var: var.into(), value: PostValue::Str(val.into()) }
}

impl CollisionConfig {
    /// The alpha_learn shoreside: collision 4, near miss 8, encounter 20, flags
    /// `ENCOUNTER=$CPA`, `COLLISION=$CPA`, `NEAR_MISS=vname1=$V1,vname2=$V2,cpa=$CPA`.
    pub fn mission() -> Self {
        Self {
            collision_range: 4.0,
            near_miss_range: 8.0,
            encounter_range: 20.0,
            collision_flags: vec![flag("COLLISION", "$CPA")],
            near_miss_flags: vec![flag("NEAR_MISS", "vname1=$V1,vname2=$V2,cpa=$CPA")],
            encounter_flags: vec![flag("ENCOUNTER", "$CPA")],
            ..Self::default()
        }
    }

    fn normalized(mut self) -> Self {
        self.collision_range = self.collision_range.max(0.0);
        if self.near_miss_range < self.collision_range {
            self.near_miss_range = self.collision_range;
        }
        if self.encounter_range < self.near_miss_range {
            self.encounter_range = self.near_miss_range;
        }
        self.swing_range = self.swing_range.max(0.0);
        self
    }

    /// Rank of an event with closest range `cpa`.
    pub fn rank(&self, cpa: f64) -> Rank {
        if cpa <= self.collision_range {
            Rank::Collision
        } else if cpa <= self.near_miss_range {
            Rank::NearMiss
        } else {
            Rank::Clear
        }
    }
}

/// Classification of an encounter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rank {
    /// CPA ≤ collision range (paper: "near miss < 4 m").
    Collision,
    /// CPA ≤ near-miss range (paper: "close encounter < 8 m").
    NearMiss,
    /// Other encounter within the encounter range.
    Clear,
}

impl Rank {
    /// `collision` / `near_miss` / `clear`.
    pub fn as_str(self) -> &'static str {
        match self {
            Rank::Collision => "collision",
            Rank::NearMiss => "near_miss",
            Rank::Clear => "clear",
        }
    }
}

/// A closest-point-of-approach event between two vehicles.
#[derive(Debug, Clone, PartialEq)]
pub struct CpaEvent {
    /// First vehicle (the one being examined).
    pub v1: String,
    /// Second vehicle.
    pub v2: String,
    /// Closest range seen (the monitor's running minimum).
    pub cpa: f64,
    /// Midpoint x at the last update.
    pub x: f64,
    /// Midpoint y.
    pub y: f64,
    /// Relative bearing of v1 seen from v2.
    pub alpha: f64,
    /// Relative bearing of v2 seen from v1.
    pub beta: f64,
    /// Rank.
    pub rank: Rank,
}

#[derive(Debug, Clone, Default)]
struct PairState {
    dist: Option<f64>,
    closing: bool,
    valid: bool,
    min_running: f64,
    max_running: f64,
    midx: f64,
    midy: f64,
    examined: bool,
}

#[derive(Debug, Clone)]
struct VehicleEntry {
    rec: NodeRecord,
    group: String,
    updated: bool,
}

/// Per-vehicle counts (each event counts for both vehicles).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VehicleCounts {
    /// Encounters.
    pub encounters: u32,
    /// Near misses.
    pub near_misses: u32,
    /// Collisions.
    pub collisions: u32,
}

/// Totals (exclusive ranks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CollisionTotals {
    /// All events within the encounter range.
    pub encounters: u32,
    /// Near misses (4 < CPA ≤ 8 in the mission).
    pub near_misses: u32,
    /// Collisions (CPA ≤ 4 in the mission).
    pub collisions: u32,
}

/// The shoreside collision detector.
#[derive(Debug, Clone)]
pub struct CollisionDetector {
    cfg: CollisionConfig,
    report_range: f64,
    ignore_range: f64,
    vehicles: BTreeMap<String, VehicleEntry>,
    pairs: BTreeMap<(String, String), PairState>,
    totals: CollisionTotals,
    per_vehicle: BTreeMap<String, VehicleCounts>,
    closest_range: Option<f64>,
    closest_range_ever: Option<f64>,
    events: Vec<CpaEvent>,
    out: Vec<Posting>,
}

impl CollisionDetector {
    /// A detector; posts `COLLISION_DETECT_PARAMS` at start-up.
    pub fn new(cfg: CollisionConfig) -> Self {
        let cfg = cfg.normalized();
        let summary = format!(
            "collision_range={}, near_miss_range={}, encounter_range={}",
            double_to_string_x(cfg.collision_range, 5),
            double_to_string_x(cfg.near_miss_range, 5),
            double_to_string_x(cfg.encounter_range, 5)
        );
        Self {
            report_range: cfg.encounter_range,
            ignore_range: cfg.encounter_range * 1.5,
            cfg,
            vehicles: BTreeMap::new(),
            pairs: BTreeMap::new(),
            totals: CollisionTotals::default(),
            per_vehicle: BTreeMap::new(),
            closest_range: None,
            closest_range_ever: None,
            events: Vec::new(),
            out: vec![Posting::str("COLLISION_DETECT_PARAMS", summary)],
        }
    }

    /// Configuration.
    pub fn config(&self) -> &CollisionConfig {
        &self.cfg
    }

    /// Totals so far.
    pub fn totals(&self) -> CollisionTotals {
        self.totals
    }

    /// Per-vehicle counts.
    pub fn per_vehicle(&self) -> &BTreeMap<String, VehicleCounts> {
        &self.per_vehicle
    }

    /// Closest pair range examined in the last iteration.
    pub fn closest_range(&self) -> Option<f64> {
        self.closest_range
    }

    /// Closest pair range ever examined.
    pub fn closest_range_ever(&self) -> Option<f64> {
        self.closest_range_ever
    }

    /// Drains postings.
    pub fn take_postings(&mut self) -> Vec<Posting> {
        std::mem::take(&mut self.out)
    }

    /// NODE_REPORT mail.
    pub fn handle_node_report(&mut self, report: &str) -> Result<(), CollisionReportError> {
        let rec = NodeRecord::parse(report)?;
        self.handle_node_record(rec)
    }

    /// Same for a parsed record.
    pub fn handle_node_record(&mut self, rec: NodeRecord) -> Result<(), CollisionReportError> {
        if !rec.is_valid() {
            return Err(CollisionReportError::Invalid(rec.name));
        }
        if !rec.has_xy() {
            return Err(CollisionReportError::NoLocalCoords(rec.name));
        }
        let group = rec.group.to_ascii_lowercase();
        if self.cfg.reject_groups.contains(&group) {
            return Ok(());
        }
        let name = rec.name.clone();
        self.vehicles.insert(name, VehicleEntry { rec, group, updated: true });
        Ok(())
    }

    /// One app iteration: examine every pair involving an updated vehicle (once), rank the
    /// events, post flags/totals/UCD_REPORT, clear the round. `conditions_ok` is the app's
    /// `condition` gate (true when none is configured). Returns the events of this round.
    pub fn iterate(&mut self, conditions_ok: bool) -> Vec<CpaEvent> {
        self.closest_range = None;
        let names: Vec<String> = self.vehicles.keys().cloned().collect();
        for v in &names {
            if !self.vehicles[v].updated {
                continue;
            }
            for c in &names {
                if v != c {
                    self.examine(v, c);
                }
            }
        }
        let events = std::mem::take(&mut self.events);
        if conditions_ok {
            for e in &events {
                self.handle_event(e);
            }
        }
        for e in self.vehicles.values_mut() {
            e.updated = false;
        }
        for p in self.pairs.values_mut() {
            p.examined = false;
        }
        events
    }

    fn examine(&mut self, v: &str, c: &str) {
        let (vg, cg) = (&self.vehicles[v].group, &self.vehicles[c].group);
        if self.cfg.ignore_groups.contains(vg) && self.cfg.ignore_groups.contains(cg) {
            return;
        }
        let key =
            if v < c { (v.to_string(), c.to_string()) } else { (c.to_string(), v.to_string()) };
        let os = &self.vehicles[v].rec;
        let cn = &self.vehicles[c].rec;
        let (osx, osy) = (os.x.unwrap_or(0.0), os.y.unwrap_or(0.0));
        let (cnx, cny) = (cn.x.unwrap_or(0.0), cn.y.unwrap_or(0.0));
        let beta = rel_bearing(osx, osy, os.heading.unwrap_or(0.0), cnx, cny);
        let alpha = rel_bearing(cnx, cny, cn.heading.unwrap_or(0.0), osx, osy);
        let pair = self.pairs.entry(key).or_default();
        if pair.examined {
            return;
        }
        let prev_closing = pair.closing;
        let prev_valid = pair.valid;
        // updatePairRangeAndRate
        let midx = osx + ((cnx - osx) / 2.0);
        let midy = osy + ((cny - osy) / 2.0);
        let dist = (osx - cnx).hypot(osy - cny);
        if self.closest_range.is_none_or(|r| dist < r) {
            self.closest_range = Some(dist);
        }
        if self.closest_range_ever.is_none_or(|r| dist < r) {
            self.closest_range_ever = Some(dist);
        }
        pair.examined = true;
        if dist > self.ignore_range {
            // max_running survives on purpose (original quirk).
            pair.dist = None;
            pair.closing = false;
            pair.valid = false;
            pair.midx = 0.0;
            pair.midy = 0.0;
        } else if let Some(prev) = pair.dist {
            if prev != dist {
                if prev > dist {
                    if !pair.closing && (pair.max_running - dist) > self.cfg.swing_range {
                        pair.closing = true;
                    }
                    // Quirk kept: the running "minimum" is the latest decreasing range.
                    pair.min_running = dist;
                } else {
                    if pair.closing && (dist - pair.min_running) > self.cfg.swing_range {
                        pair.closing = false;
                    }
                    pair.max_running = dist;
                }
                pair.dist = Some(dist);
                pair.valid = true;
                pair.midx = midx;
                pair.midy = midy;
            }
        } else {
            pair.dist = Some(dist);
            pair.closing = false;
            pair.valid = false;
        }
        if !prev_valid || !pair.valid {
            return;
        }
        if prev_closing && !pair.closing {
            let cpa = pair.min_running;
            if cpa <= self.report_range {
                self.events.push(CpaEvent {
                    v1: v.to_string(),
                    v2: c.to_string(),
                    cpa,
                    x: pair.midx,
                    y: pair.midy,
                    alpha,
                    beta,
                    rank: self.cfg.rank(cpa),
                });
            }
        }
    }

    fn post_flags(&mut self, which: Rank, encounter: bool, e: &CpaEvent) {
        let flags = if encounter {
            &self.cfg.encounter_flags
        } else {
            match which {
                Rank::Collision => &self.cfg.collision_flags,
                Rank::NearMiss => &self.cfg.near_miss_flags,
                Rank::Clear => return,
            }
        };
        let idx = self.totals.encounters.to_string();
        let expand = |s: &str| {
            s.replace("$UP_V1", &e.v1.to_ascii_uppercase())
                .replace("$UP_V2", &e.v2.to_ascii_uppercase())
                .replace("$V1", &e.v1)
                .replace("$V2", &e.v2)
                .replace("$IDX", &idx)
        };
        for f in flags {
            let var = expand(&f.var);
            let p = match &f.value {
                PostValue::Num(v) => Posting::num(var, *v),
                PostValue::Str(s) if s == "$CPA" => Posting::num(var, e.cpa),
                PostValue::Str(s) if s == "$IDX" => {
                    Posting::num(var, f64::from(self.totals.encounters))
                }
                PostValue::Str(s) => {
                    Posting::str(var, expand(s).replace("$CPA", &double_to_string_x(e.cpa, 4)))
                }
            };
            self.out.push(p);
        }
    }

    fn handle_event(&mut self, e: &CpaEvent) {
        self.totals.encounters += 1;
        for v in [&e.v1, &e.v2] {
            self.per_vehicle.entry(v.clone()).or_default().encounters += 1;
        }
        self.post_flags(e.rank, true, e);
        self.out.push(Posting::num("ENCOUNTER_TOTAL", f64::from(self.totals.encounters)));
        match e.rank {
            Rank::Collision => {
                self.totals.collisions += 1;
                for v in [&e.v1, &e.v2] {
                    self.per_vehicle.entry(v.clone()).or_default().collisions += 1;
                }
                self.post_flags(e.rank, false, e);
                self.out.push(Posting::num("COLLISION_TOTAL", f64::from(self.totals.collisions)));
            }
            Rank::NearMiss => {
                self.totals.near_misses += 1;
                for v in [&e.v1, &e.v2] {
                    self.per_vehicle.entry(v.clone()).or_default().near_misses += 1;
                }
                self.post_flags(e.rank, false, e);
                self.out.push(Posting::num("NEAR_MISS_TOTAL", f64::from(self.totals.near_misses)));
            }
            Rank::Clear => {}
        }
        if e.rank == Rank::Clear && !self.cfg.report_all_encounters {
            return;
        }
        self.out.push(Posting::str("UCD_REPORT", ucd_report(e)));
    }
}

/// The `UCD_REPORT` value of an event (alpha/beta omitted when exactly 0, as in the original).
pub fn ucd_report(e: &CpaEvent) -> String {
    let mut r = format!(
        "cpa={},vname1={},vname2={},rank={}",
        double_to_string_x(e.cpa, 2),
        e.v1,
        e.v2,
        e.rank.as_str()
    );
    if e.alpha > 0.0 {
        r.push_str(&format!(", alpha={}", double_to_string_x(e.alpha, 3)));
    }
    if e.beta > 0.0 {
        r.push_str(&format!(", beta={}", double_to_string_x(e.beta, 3)));
    }
    if e.alpha > 0.0 && e.beta > 0.0 {
        let p_os = if e.beta > 180.0 { "port" } else { "star" };
        let p_cn = if e.alpha > 180.0 { "port" } else { "star" };
        let x_os = if e.beta <= 90.0 || e.beta >= 270.0 { "fore" } else { "aft" };
        let x_cn = if e.alpha <= 90.0 || e.alpha >= 270.0 { "fore" } else { "aft" };
        r.push_str(&format!(", ptype={p_os}:{p_cn}, xtype={x_os}:{x_cn}"));
    }
    r
}

/// Continuous encounter metric for training (sim.md §6 recommendation): fed with exact
/// positions at every simulator step; per pair, an episode starts when the range drops more
/// than `swing` below the largest range since the last episode (initialised with the first
/// range seen, so there is no first-approach blind spot) and ends when it rises more than
/// `swing` above the **true** minimum of the episode; episodes with minimum ≤ encounter range
/// are ranked with the same thresholds. [`ContinuousCpa::finish`] closes open episodes.
#[derive(Debug, Clone)]
pub struct ContinuousCpa {
    cfg: CollisionConfig,
    n: usize,
    /// Per pair (i < j, row-major upper triangle): (max since last episode, episode min, in episode).
    state: Vec<(f64, f64, bool)>,
    seen: Vec<bool>,
    totals: CollisionTotals,
    per_vehicle: Vec<VehicleCounts>,
    min_range_ever: f64,
}

impl ContinuousCpa {
    /// For `n` vehicles (indices 0..n).
    pub fn new(cfg: CollisionConfig, n: usize) -> Self {
        let pairs = n * n.saturating_sub(1) / 2;
        Self {
            cfg: cfg.normalized(),
            n,
            state: vec![(0.0, f64::INFINITY, false); pairs],
            seen: vec![false; pairs],
            totals: CollisionTotals::default(),
            per_vehicle: vec![VehicleCounts::default(); n],
            min_range_ever: f64::INFINITY,
        }
    }

    fn idx(&self, i: usize, j: usize) -> usize {
        // index of (i, j), i < j, in the upper triangle
        i * (2 * self.n - i - 1) / 2 + (j - i - 1)
    }

    /// Feeds the positions of all vehicles at one step (allocation-free).
    pub fn update(&mut self, positions: &[(f64, f64)]) {
        let n = self.n.min(positions.len());
        for i in 0..n {
            for j in (i + 1)..n {
                let d = (positions[i].0 - positions[j].0).hypot(positions[i].1 - positions[j].1);
                self.min_range_ever = self.min_range_ever.min(d);
                let k = self.idx(i, j);
                let swing = self.cfg.swing_range;
                if !self.seen[k] {
                    self.seen[k] = true;
                    self.state[k] = (d, f64::INFINITY, false);
                    continue;
                }
                let (max, min, inside) = self.state[k];
                if inside {
                    let min = min.min(d);
                    if d - min > swing {
                        self.close(i, j, min);
                        self.state[k] = (d, f64::INFINITY, false);
                    } else {
                        self.state[k] = (max, min, true);
                    }
                } else if max - d > swing {
                    self.state[k] = (max, d, true);
                } else {
                    self.state[k] = (max.max(d), min, false);
                }
            }
        }
    }

    fn close(&mut self, i: usize, j: usize, min: f64) {
        if min > self.cfg.encounter_range {
            return;
        }
        self.totals.encounters += 1;
        let rank = self.cfg.rank(min);
        for v in [i, j] {
            let c = &mut self.per_vehicle[v];
            c.encounters += 1;
            match rank {
                Rank::Collision => c.collisions += 1,
                Rank::NearMiss => c.near_misses += 1,
                Rank::Clear => {}
            }
        }
        match rank {
            Rank::Collision => self.totals.collisions += 1,
            Rank::NearMiss => self.totals.near_misses += 1,
            Rank::Clear => {}
        }
    }

    /// Closes episodes still open (end of mission).
    pub fn finish(&mut self) {
        for i in 0..self.n {
            for j in (i + 1)..self.n {
                let k = self.idx(i, j);
                let (_, min, inside) = self.state[k];
                if inside {
                    self.close(i, j, min);
                    self.state[k].2 = false;
                }
            }
        }
    }

    /// Totals.
    pub fn totals(&self) -> CollisionTotals {
        self.totals
    }

    /// Per-vehicle counts (by index).
    pub fn per_vehicle(&self) -> &[VehicleCounts] {
        &self.per_vehicle
    }

    /// Smallest pair range ever seen (∞ before two vehicles were seen).
    pub fn min_range_ever(&self) -> f64 {
        self.min_range_ever
    }
}
