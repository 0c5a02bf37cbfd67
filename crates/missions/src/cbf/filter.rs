//! The CBF quadratic program (mmocic.md §14.3), solved with clarabel.
//!
//! # Model
//! Ego state (x, y, θ), θ = (90° − heading) in radians (math angle, counter-clockwise).
//! Input u = (thrust, rudder) in MOOS control units; the linearisation gains of
//! `control_constraints` turn it into velocities: v = thrust / g_T, ω = σ·rudder / g_R with
//! σ = −1 when `flip_rudder` (positive rudder = starboard = clockwise), else +1.
//! Look-ahead point p = (x + γ cos θ, y + γ sin θ) moves as ṗ = T(θ)(v, ω)ᵀ with
//! T(θ) = [[cos θ, −γ sin θ], [sin θ, γ cos θ]].
//!
//! For every other vehicle j: h_j = ‖p_i − p_j‖² − R² (safe when ≥ 0; look-ahead points on
//! both sides), c_j = 2(p_i − p_j), and the CBF condition ḣ_j ≥ −δ h_j under the worst case of j
//! becomes one linear row in u:
//!
//! ```text
//!   a_jᵀ u ≥ b_j,   a_j = ( c_jᵀe_i / g_T ,  σ γ c_jᵀn_i / g_R ),   b_j = −δ h_j + w_j
//!   e = (cos θ, sin θ), n = (−sin θ, cos θ)
//!   w_j = max(0, max_{v∈[0,v̄], ω∈[−ω̄,ω̄]} c_jᵀ T(θ_j)(v, ω)ᵀ)
//!       = v̄·max(0, c_jᵀe_j) + ω̄ γ |c_jᵀn_j|            (a box LP: attained at a vertex)
//! ```
//!
//! QP: minimise ‖u − u_nom‖² subject to every row and the input box. If u_nom satisfies every
//! row it is returned unchanged without calling the solver (pass-through).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::config::{CbfConfig, CbfConfigError};

/// The own vehicle's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoState {
    /// East (m).
    pub x: f64,
    /// North (m).
    pub y: f64,
    /// Compass heading (deg, 0 = north, clockwise).
    pub heading: f64,
}

/// Another vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtherVehicle {
    /// East (m).
    pub x: f64,
    /// North (m).
    pub y: f64,
    /// Compass heading (deg).
    pub heading: f64,
    /// Its actual (forward speed m/s, math yaw rate rad/s), used only with
    /// `share_control_inputs = true`; `None` falls back to the worst case.
    pub shared_input: Option<(f64, f64)>,
}

impl OtherVehicle {
    /// A vehicle whose input is unknown (worst case applies).
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        OtherVehicle { x, y, heading, shared_input: None }
    }
}

/// A control input in MOOS units (DESIRED_THRUST %, DESIRED_RUDDER %).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlInput {
    /// Forward channel (DESIRED_THRUST).
    pub thrust: f64,
    /// Turn channel (DESIRED_RUDDER; positive = starboard with `flip_rudder`).
    pub rudder: f64,
}

/// How the output was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilterStatus {
    /// The nominal input satisfied every CBF row: output == nominal (bit for bit), no solver call.
    PassThrough,
    /// The QP was solved; `active` rows were binding (within 1e-6 of their bound).
    Filtered {
        /// Number of binding CBF rows.
        active: usize,
    },
    /// The QP was infeasible: the best-effort problem (all CBF rows softened with squared
    /// slacks, input box kept) was solved instead. `max_violation` is the largest remaining
    /// violation of a row, in control units (the row is normalised to a unit normal).
    BestEffort {
        /// Largest remaining violation (control units along the row normal).
        max_violation: f64,
    },
    /// The solver failed: zero control is output (the predecessor's rule).
    SolverFailed,
}

/// Output of [`CbfFilter::filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOutput {
    /// The input to apply.
    pub control: ControlInput,
    /// How it was obtained.
    pub status: FilterStatus,
    /// Smallest barrier value min_j h_j (m²) over the vehicles considered (∞ if none).
    pub min_barrier: f64,
}

/// One CBF row in normalised form (unit normal): `a·u ≥ b`.
#[derive(Debug, Clone, Copy, Default)]
struct Row {
    a: [f64; 2],
    b: f64,
}

/// Clarabel cones and solver for one problem size, reused across calls (data updates).
struct CachedSolver {
    solver: DefaultSolver<f64>,
}

/// Weight of the pull toward the nominal input in the best-effort problem (the slacks' weight is
/// 1): small, so that the violation is minimised first and the nominal only breaks ties.
const BEST_EFFORT_NOMINAL_WEIGHT: f64 = 1e-4;

/// The filter: configuration, the problem buffers and one cached clarabel solver per number of
/// vehicles (the sparsity of each problem size is fixed, so clarabel's data-update API applies).
/// Results are a pure function of the inputs: equilibration is off (rows are normalised here)
/// and clarabel cold-starts every solve, so a cached solver gives what a fresh one gives.
pub struct CbfFilter {
    cfg: CbfConfig,
    settings: DefaultSettings<f64>,
    /// Box rows `k·u ≤ bound` as (channel index, sign, bound) for finite bounds only.
    box_rows: Vec<(usize, f64, f64)>,
    rows: Vec<Row>,
    qp: Vec<Option<CachedSolver>>,
    best: Vec<Option<CachedSolver>>,
    // Scratch buffers for data updates.
    a_nz: Vec<f64>,
    b_vec: Vec<f64>,
    q_vec: Vec<f64>,
}

impl std::fmt::Debug for CbfFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CbfFilter").field("cfg", &self.cfg).finish_non_exhaustive()
    }
}

/// Errors of the filter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CbfError {
    /// Invalid configuration.
    #[error("invalid pCBF configuration: {0}")]
    Config(#[from] CbfConfigError),
    /// A non-finite state or input.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
}

impl CbfFilter {
    /// A filter for a validated configuration.
    pub fn new(cfg: CbfConfig) -> Result<Self, CbfError> {
        cfg.validate()?;
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .equilibrate_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(100)
            .build()
            .map_err(|_| {
                CbfError::Config(CbfConfigError {
                    field: "solver",
                    message: "clarabel settings rejected".into(),
                })
            })?;
        let cc = &cfg.control_constraints;
        let mut box_rows = Vec::new();
        for (k, b) in [&cc.thrust, &cc.rudder].into_iter().enumerate() {
            if b.max.is_finite() {
                box_rows.push((k, 1.0, b.max));
            }
            if b.min.is_finite() {
                box_rows.push((k, -1.0, -b.min));
            }
        }
        Ok(CbfFilter {
            cfg,
            settings,
            box_rows,
            rows: Vec::with_capacity(16),
            qp: Vec::new(),
            best: Vec::new(),
            a_nz: Vec::with_capacity(64),
            b_vec: Vec::with_capacity(64),
            q_vec: Vec::with_capacity(32),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CbfConfig {
        &self.cfg
    }

    /// σ: sign of the math yaw rate per unit of rudder.
    fn rudder_sign(&self) -> f64 {
        if self.cfg.flip_rudder {
            -1.0
        } else {
            1.0
        }
    }

    /// Velocities (v m/s, ω rad/s math-positive) of a control input under the linearisation.
    pub fn velocities(&self, u: ControlInput) -> (f64, f64) {
        let cc = &self.cfg.control_constraints;
        (u.thrust / cc.thrust.gain, self.rudder_sign() * u.rudder / cc.rudder.gain)
    }

    /// The look-ahead point of a pose.
    pub fn lookahead(&self, x: f64, y: f64, heading: f64) -> (f64, f64) {
        let th = heading_to_theta(heading);
        (x + self.cfg.gamma * th.cos(), y + self.cfg.gamma * th.sin())
    }

    /// Worst-case contribution w_j (see the module docs), or the shared-input / ignore variants.
    fn other_term(&self, c: [f64; 2], o: &OtherVehicle) -> f64 {
        if self.cfg.ignore_adversarial_agents {
            return 0.0;
        }
        let th = heading_to_theta(o.heading);
        let (e, n) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
        let ce = c[0] * e[0] + c[1] * e[1];
        let cn = c[0] * n[0] + c[1] * n[1];
        let g = self.cfg.gamma;
        if self.cfg.share_control_inputs {
            if let Some((v, w)) = o.shared_input {
                // The predecessor's rule: j's actual contribution, clipped at 0 from below.
                return (v * ce + g * w * cn).max(0.0);
            }
        }
        // Vertex of the box LP: v = v̄ if c·e > 0 else 0; ω = ±ω̄ by the sign of c·n.
        (self.cfg.max_adversary_speed * ce.max(0.0)
            + self.cfg.max_adversary_yaw_rate * g * cn.abs())
        .max(0.0)
    }

    /// Build the CBF rows (un-normalised) into `self.rows`; returns min h.
    fn build_rows(&mut self, ego: &EgoState, others: &[OtherVehicle]) -> f64 {
        let th = heading_to_theta(ego.heading);
        let g = self.cfg.gamma;
        let (e, n) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
        let p = [ego.x + g * e[0], ego.y + g * e[1]];
        let cc = &self.cfg.control_constraints;
        let (gt, gr, sigma) = (cc.thrust.gain, cc.rudder.gain, self.rudder_sign());
        let r2 = self.cfg.safety_radius * self.cfg.safety_radius;
        let mut min_h = f64::INFINITY;
        self.rows.clear();
        for o in others {
            let (qx, qy) = self.lookahead(o.x, o.y, o.heading);
            let d = [p[0] - qx, p[1] - qy];
            let h = d[0] * d[0] + d[1] * d[1] - r2;
            min_h = min_h.min(h);
            let c = [2.0 * d[0], 2.0 * d[1]];
            let a =
                [(c[0] * e[0] + c[1] * e[1]) / gt, sigma * g * (c[0] * n[0] + c[1] * n[1]) / gr];
            let b = -self.cfg.delta * h + self.other_term(c, o);
            self.rows.push(Row { a, b });
        }
        min_h
    }

    /// Filter `nominal` for the own vehicle `ego` against `others`.
    ///
    /// Pass-through (no allocation, no solver) when `nominal` satisfies every CBF row; the input
    /// box is not imposed on a pass-through (as in the predecessor, which checks only the CBF
    /// rows). Otherwise the QP; if it is infeasible the best-effort problem; the forward channel
    /// of a solved input is clipped to ≥ 0 (the predecessor's rule); solver failure gives 0.
    pub fn filter(
        &mut self,
        ego: &EgoState,
        nominal: ControlInput,
        others: &[OtherVehicle],
    ) -> Result<FilterOutput, CbfError> {
        if !(ego.x.is_finite() && ego.y.is_finite() && ego.heading.is_finite()) {
            return Err(CbfError::NonFinite("own state"));
        }
        if !(nominal.thrust.is_finite() && nominal.rudder.is_finite()) {
            return Err(CbfError::NonFinite("nominal input"));
        }
        if others.iter().any(|o| !(o.x.is_finite() && o.y.is_finite() && o.heading.is_finite())) {
            return Err(CbfError::NonFinite("other vehicle's state"));
        }
        let min_barrier = self.build_rows(ego, others);
        let u = [nominal.thrust, nominal.rudder];
        let safe = self.rows.iter().all(|r| r.a[0] * u[0] + r.a[1] * u[1] >= r.b);
        if safe {
            return Ok(FilterOutput {
                control: nominal,
                status: FilterStatus::PassThrough,
                min_barrier,
            });
        }
        // Normalise rows to unit normals (our own equilibration; see the type docs). A zero
        // normal (coincident look-ahead points) stays as is: 0 ≥ b > 0 is then infeasible.
        for r in &mut self.rows {
            let norm = r.a[0].hypot(r.a[1]);
            if norm > 1e-12 {
                r.a = [r.a[0] / norm, r.a[1] / norm];
                r.b /= norm;
            }
        }
        let (status, x) = self.solve_qp(u);
        let (control, status) = match status {
            QpResult::Solved => {
                let active = self
                    .rows
                    .iter()
                    .filter(|r| {
                        (r.a[0] * x[0] + r.a[1] * x[1] - r.b).abs() <= 1e-6 * (1.0 + r.b.abs())
                    })
                    .count();
                (x, FilterStatus::Filtered { active })
            }
            QpResult::Infeasible => match self.solve_best_effort(u) {
                Some(x) => {
                    let viol = self
                        .rows
                        .iter()
                        .map(|r| (r.b - r.a[0] * x[0] - r.a[1] * x[1]).max(0.0))
                        .fold(0.0, f64::max);
                    (x, FilterStatus::BestEffort { max_violation: viol })
                }
                None => ([0.0, 0.0], FilterStatus::SolverFailed),
            },
            QpResult::Failed => ([0.0, 0.0], FilterStatus::SolverFailed),
        };
        let thrust =
            if matches!(status, FilterStatus::SolverFailed) { 0.0 } else { control[0].max(0.0) };
        Ok(FilterOutput {
            control: ControlInput { thrust, rudder: control[1] },
            status,
            min_barrier,
        })
    }

    /// Fill `a_nz` (and, when `pattern` is given, the CSC pattern) of the constraint matrix:
    /// rows 0..n the CBF rows −a_jᵀu (− s_j with slacks), then the box rows ±u_k; columns u
    /// (thrust, rudder) then, with `slacks`, one column per CBF row.
    fn fill_a(&mut self, slacks: bool, mut pattern: Option<(&mut Vec<usize>, &mut Vec<usize>)>) {
        let n = self.rows.len();
        self.a_nz.clear();
        if let Some((colptr, _)) = pattern.as_mut() {
            colptr.push(0);
        }
        for k in 0..2 {
            for (j, r) in self.rows.iter().enumerate() {
                self.a_nz.push(-r.a[k]);
                if let Some((_, rowval)) = pattern.as_mut() {
                    rowval.push(j);
                }
            }
            for (i, &(ch, sign, _)) in self.box_rows.iter().enumerate() {
                if ch == k {
                    self.a_nz.push(sign);
                    if let Some((_, rowval)) = pattern.as_mut() {
                        rowval.push(n + i);
                    }
                }
            }
            if let Some((colptr, _)) = pattern.as_mut() {
                colptr.push(self.a_nz.len());
            }
        }
        if slacks {
            for j in 0..n {
                self.a_nz.push(-1.0);
                if let Some((colptr, rowval)) = pattern.as_mut() {
                    rowval.push(j);
                    colptr.push(self.a_nz.len());
                }
            }
        }
        self.b_vec.clear();
        self.b_vec.extend(self.rows.iter().map(|r| -r.b));
        self.b_vec.extend(self.box_rows.iter().map(|&(_, _, bound)| bound));
    }

    /// Solve with the cached solver for this size (data update) or a new one.
    ///
    /// Clarabel form: min ½xᵀPx + qᵀx s.t. Ax + s = b, s ≥ 0 (one nonnegative cone).
    fn run(&mut self, slacks: bool) -> Result<(SolverStatus, [f64; 2]), ()> {
        let n = self.rows.len();
        let cache = if slacks { &mut self.best } else { &mut self.qp };
        if cache.len() <= n {
            cache.resize_with(n + 1, || None);
        }
        let cached = if slacks { self.best[n].is_some() } else { self.qp[n].is_some() };
        if cached {
            self.fill_a(slacks, None);
            let slot = if slacks { &mut self.best[n] } else { &mut self.qp[n] };
            let Some(c) = slot.as_mut() else { return Err(()) };
            c.solver.update_A(&self.a_nz).map_err(|_| ())?;
            c.solver.update_b(&self.b_vec).map_err(|_| ())?;
            c.solver.update_q(&self.q_vec).map_err(|_| ())?;
            c.solver.solve();
            let x = &c.solver.solution.x;
            return Ok((c.solver.solution.status, [x[0], x[1]]));
        }
        let (mut colptr, mut rowval) = (Vec::new(), Vec::new());
        self.fill_a(slacks, Some((&mut colptr, &mut rowval)));
        let nv = if slacks { 2 + n } else { 2 };
        let m = n + self.box_rows.len();
        let mut pdiag = if slacks {
            vec![BEST_EFFORT_NOMINAL_WEIGHT, BEST_EFFORT_NOMINAL_WEIGHT]
        } else {
            vec![1.0, 1.0]
        };
        pdiag.resize(nv, 1.0);
        let p = CscMatrix::new(nv, nv, (0..=nv).collect(), (0..nv).collect(), pdiag);
        let a = CscMatrix::new(m, nv, colptr, rowval, self.a_nz.clone());
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        let mut solver =
            DefaultSolver::new(&p, &self.q_vec, &a, &self.b_vec, &cones, self.settings.clone())
                .map_err(|_| ())?;
        solver.solve();
        let out = (solver.solution.status, [solver.solution.x[0], solver.solution.x[1]]);
        let slot = if slacks { &mut self.best[n] } else { &mut self.qp[n] };
        *slot = Some(CachedSolver { solver });
        Ok(out)
    }

    /// The main QP: x = u; P = I, q = −u_nom (½‖u − u_nom‖² + const); CBF row
    /// −a_jᵀu + s = −b_j, box row ±u_k + s = bound.
    fn solve_qp(&mut self, u_nom: [f64; 2]) -> (QpResult, [f64; 2]) {
        self.q_vec.clear();
        self.q_vec.extend([-u_nom[0], -u_nom[1]]);
        match self.run(false) {
            Ok((SolverStatus::Solved | SolverStatus::AlmostSolved, x))
                if x[0].is_finite() && x[1].is_finite() =>
            {
                (QpResult::Solved, x)
            }
            // Infeasible, or anything else (iteration limit, numerical trouble): try the
            // always-feasible best-effort problem rather than giving up.
            Ok(_) => (QpResult::Infeasible, [0.0; 2]),
            Err(()) => (QpResult::Failed, [0.0; 2]),
        }
    }

    /// Best effort: x = (u, s_1..s_n); min ½ε‖u − u_nom‖² + ½Σ s_j² subject to
    /// a_jᵀu + s_j ≥ b_j and the input box. Always feasible (s large); at the optimum
    /// s_j = max(0, b_j − a_jᵀu), so it minimises the summed squared violation, ε breaking ties
    /// toward the nominal.
    fn solve_best_effort(&mut self, u_nom: [f64; 2]) -> Option<[f64; 2]> {
        let eps = BEST_EFFORT_NOMINAL_WEIGHT;
        self.q_vec.clear();
        self.q_vec.extend([-eps * u_nom[0], -eps * u_nom[1]]);
        self.q_vec.extend(std::iter::repeat_n(0.0, self.rows.len()));
        match self.run(true) {
            Ok((SolverStatus::Solved | SolverStatus::AlmostSolved, x))
                if x[0].is_finite() && x[1].is_finite() =>
            {
                Some(x)
            }
            _ => None,
        }
    }
}

enum QpResult {
    Solved,
    Infeasible,
    Failed,
}

/// Compass heading (deg) → math angle θ (rad): θ = (90° − heading)·π/180.
pub fn heading_to_theta(heading: f64) -> f64 {
    (90.0 - heading).to_radians()
}
