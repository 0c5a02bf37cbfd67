//! The charts of a run directory (`mmocic train --curve`, `mmocic plot`, `mmocic sweep`): the
//! FollowCOM baseline file it keeps, the training curve (CSV and plot), the best team's
//! trajectories and the sweep's Pareto fronts. [`report`](crate::report) reads the numbers;
//! this module writes the files.

use crate::config::TrainConfig;
use crate::exec::Executor;
use crate::fitness::{team_fitness, Scoring, CAPTURE_RADIUS};
use crate::kinematic::KinematicRollouts;
use crate::mission::MissionRollouts;
use crate::model::{run_dir_scenario, ModelError};
use crate::report::{baseline_fitness_with, training_curve, BaselineError, CurveError};
use crate::rollout::{spawn_swimmers, RolloutError, RolloutSpec, Rollouts, SpawnError};
use crate::run::{baseline_lines, read_baseline, read_seeds, RunDirError};
use crate::sweep::{mean_se, SweepCsvError, SweepPoint};
use missions::plot::{Chart, Color, Figure, Marker, PlotError, Style};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A chart or a file of a run directory that cannot be made. Each variant keeps its cause
/// (and the file it names): `{:#}` prints the same chain of texts as the binary's contexts did.
#[derive(Debug, Error)]
pub enum ChartError {
    /// A file of the run directory (seeds.csv, baseline.csv, config.json) is unreadable.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// A file cannot be read.
    #[error("reading {path}")]
    Read {
        /// File.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file cannot be written.
    #[error("writing {path}")]
    Write {
        /// File.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A trial's fitness.csv is not the trainer's.
    #[error("{path}")]
    Curve {
        /// The fitness.csv file.
        path: String,
        /// What is wrong in it.
        #[source]
        source: CurveError,
    },
    /// A sweep.csv is not the sweep's.
    #[error("{path}")]
    SweepCsv {
        /// The sweep.csv file.
        path: String,
        /// What is wrong in it.
        #[source]
        source: SweepCsvError,
    },
    /// The FollowCOM baseline of a generation failed.
    #[error("baseline gen {generation}: {error}")]
    Baseline {
        /// Generation.
        generation: usize,
        /// Why (in the text, not chained: the binary's context gave it so).
        error: BaselineError,
    },
    /// The run's mission cannot be read.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A network of the best team cannot be read.
    #[error(transparent)]
    Network(#[from] behaviors::NetworkFileError),
    /// The swimmers of the rollout cannot be placed.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// The rollout drawn cannot run.
    #[error(transparent)]
    Rollout(#[from] RolloutError),
    /// The chart cannot be drawn or saved.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl From<missions::runner::ScenarioError> for ChartError {
    fn from(e: missions::runner::ScenarioError) -> Self {
        ChartError::Model(ModelError::Scenario(e))
    }
}

/// FollowCOM (`model`, the run's model running FollowCOM) on each generation's rollout seeds
/// (trial_<t>/seeds.csv), in `tdir/baseline.csv` (`generation,mean,se`): the generations it
/// already holds are kept as they are, only the missing ones run (a resumed run's new
/// generations), so the file is the same as when computed in one go. `on_generation(g, mean,
/// se)` is told of each generation that ran.
pub fn update_baseline(
    cfg: &TrainConfig,
    tdir: &Path,
    model: &dyn Rollouts,
    exec: &Executor<'_>,
    on_generation: &mut dyn FnMut(usize, f64, f64),
) -> Result<(), ChartError> {
    let path = tdir.join("baseline.csv");
    let have = baseline_lines(&path)?;
    let mut s = String::from("generation,mean,se\n");
    let mut ran = 0;
    for (g, seeds) in read_seeds(tdir)? {
        let line = match have.get(&g) {
            Some(l) => l.clone(),
            None => {
                let label = format!("the baseline of generation {g} in {}", tdir.display());
                let gs = baseline_fitness_with(exec, cfg, model, &seeds, label)
                    .map_err(|error| ChartError::Baseline { generation: g, error })?;
                let (mean, se) = mean_se(&gs);
                on_generation(g, mean, se);
                ran += 1;
                format!("{g},{mean},{se}")
            }
        };
        s.push_str(&line);
        s.push('\n');
    }
    if ran > 0 || !path.exists() {
        let tmp = path.with_extension("csv.tmp");
        std::fs::write(&tmp, s).map_err(|e| write_error(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| write_error(&path, e))?;
    }
    Ok(())
}

fn write_error(path: &Path, source: std::io::Error) -> ChartError {
    ChartError::Write { path: path.display().to_string(), source }
}

/// The files of one chart: its CSV where it has one, its SVG and its PNG.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CurveFiles {
    /// The curve's numbers.
    pub csv: PathBuf,
    /// The plot as SVG.
    pub svg: PathBuf,
    /// The plot as PNG.
    pub png: PathBuf,
}

/// The training curve of trial `t` (its directory `tdir`) of the run directory `dir`:
/// `dir/training_curve.csv` (per generation: missions so far, the best team's mean G and
/// standard error over its rollouts, the mean over all teams, FollowCOM's mean G and standard
/// error on the same rollouts when `with_baseline` and `tdir/baseline.csv` has them, else
/// empty) and its plot; `_trial_<t>` in the names of trials after the first.
pub fn write_curve(
    cfg: &TrainConfig,
    dir: &Path,
    tdir: &Path,
    t: usize,
    with_baseline: bool,
) -> Result<CurveFiles, ChartError> {
    let fpath = tdir.join("fitness.csv");
    let ftext = std::fs::read_to_string(&fpath)
        .map_err(|source| ChartError::Read { path: fpath.display().to_string(), source })?;
    let curve = training_curve(&ftext)
        .map_err(|source| ChartError::Curve { path: fpath.display().to_string(), source })?;
    let base_path = tdir.join("baseline.csv");
    let base = if with_baseline { Some(read_baseline(&base_path)?) } else { None };
    let per_gen = cfg.population_size * cfg.rollouts_per_team;
    let mut csv = String::from(
        "generation,missions,best_team_G,best_team_se,mean_team_G,baseline_G,baseline_se\n",
    );
    for p in &curve {
        let b = base
            .as_ref()
            .and_then(|b| b.iter().find(|x| x.0 == p.generation as f64))
            .map_or(",".to_string(), |x| format!("{:.4},{:.4}", x.1, x.2));
        csv.push_str(&format!(
            "{},{},{:.4},{:.4},{:.4},{b}\n",
            p.generation,
            (p.generation + 1) * per_gen,
            p.mean,
            p.se,
            p.population_mean
        ));
    }
    let stem = if t == 0 {
        dir.join("training_curve")
    } else {
        dir.join(format!("training_curve_trial_{t}"))
    };
    let csv_path = stem.with_extension("csv");
    std::fs::write(&csv_path, csv).map_err(|e| write_error(&csv_path, e))?;
    let mut c = Chart::new(format!("Training curve (trial {t})"));
    c.x_label("generation").y_label("G of the best team (mean ± s.e.)").integer_x(true);
    let gens: Vec<f64> = curve.iter().map(|p| p.generation as f64).collect();
    let mean: Vec<f64> = curve.iter().map(|p| p.mean).collect();
    let se: Vec<f64> = curve.iter().map(|p| p.se).collect();
    c.line_band(&gens, &mean, &se, Style::new(Color::palette(0)).width(2.0).label("best team"))?;
    let pm: Vec<(f64, f64)> =
        curve.iter().map(|p| (p.generation as f64, p.population_mean)).collect();
    c.line(&pm, Style::new(Color::palette(1)).dashed().label("mean of all teams"));
    if let Some(b) = base {
        let bx: Vec<f64> = b.iter().map(|p| p.0).collect();
        let bm: Vec<f64> = b.iter().map(|p| p.1).collect();
        let bs: Vec<f64> = b.iter().map(|p| p.2).collect();
        c.line_band(
            &bx,
            &bm,
            &bs,
            Style::new(Color::palette(2)).width(2.0).label("FollowCOM baseline"),
        )?;
    }
    let (svg, png) = c.save(stem)?;
    Ok(CurveFiles { csv: csv_path, svg, png })
}

/// The map of the best team of trial `trial`'s newest generation on that generation's first
/// rollout (re-run in the full mission, or in the kinematic model for a kinematic run), as
/// `dir/trajectories.svg/.png` (`_trial_<t>` after the first trial); `None` when the trial
/// has no generation yet. Returns the SVG and the PNG.
pub fn trajectory_map(
    cfg: &TrainConfig,
    dir: &Path,
    tdir: &Path,
    trial: usize,
) -> Result<Option<[PathBuf; 2]>, ChartError> {
    let Some((g, seeds)) = read_seeds(tdir)?.into_iter().last() else {
        return Ok(None);
    };
    let Some(&seed) = seeds.first() else { return Ok(None) };
    let nets: Vec<behaviors::Network> = (1..=cfg.team_size())
        .map(|k| behaviors::Network::load(tdir.join(format!("gen_{g}/neural_network_abe{k}.csv"))))
        .collect::<Result<_, _>>()?;
    let swimmers = spawn_swimmers(&cfg.swimmers, 0, seed)?;
    let spec = RolloutSpec::for_config(cfg, &nets, &swimmers, seed);
    let (traj, region) = if cfg.rollout_model == "kinematic" {
        (KinematicRollouts::default().rollout(&spec)?, None)
    } else {
        let sc = run_dir_scenario(cfg, dir)?;
        let region = sc.region.vertices();
        (MissionRollouts::new(sc).rollout(&spec)?, Some(region))
    };
    let g_val = team_fitness(
        &traj,
        &swimmers,
        Scoring { time_bonus: cfg.time_bonus, max_time: cfg.max_db_uptime },
    );
    // Said in the title: a dynamic-model run is shown in the full mission (helm, COLREGs,
    // op region), so its G here differs from the G the run recorded for this rollout.
    let shown_in = match cfg.rollout_model.as_str() {
        "kinematic" => "kinematic model".to_string(),
        "mission" => "full mission".to_string(),
        other => format!("full mission; trained on the {other} model"),
    };
    let mut c = Chart::new(format!(
        "Best team of generation {g}, rollout 0 (seed {seed}), {shown_in}: G = {g_val:.3}"
    ));
    c.x_label("x (m)").y_label("y (m)").equal_aspect(true);
    if let Some(r) = region {
        c.polygon(&r, Style::new(Color::GRAY).fill(Color::rgba(128, 128, 128, 30)).label("region"));
    }
    for (k, v) in traj.vehicles.iter().enumerate() {
        let pts: Vec<(f64, f64)> = v.iter().map(|s| (s.x, s.y)).collect();
        c.line(&pts, Style::new(Color::palette(k)).width(1.5).label(format!("abe{}", k + 1)));
        if let Some(&last) = pts.last() {
            c.scatter(&[last], Style::new(Color::palette(k)).marker(Marker::Triangle).size(8.0));
        }
    }
    for (j, &s) in swimmers.iter().enumerate() {
        let st = Style::new(Color::RED).fill(Color::rgba(214, 39, 40, 90));
        c.circle(s, CAPTURE_RADIUS, if j == 0 { st.label("swimmer (5 m)") } else { st });
    }
    let stem = if trial == 0 {
        dir.join("trajectories")
    } else {
        dir.join(format!("trajectories_trial_{trial}"))
    };
    let (svg, png) = c.save(stem)?;
    Ok(Some([svg, png]))
}

/// The Pareto fronts of a sweep's points, one chart per evaluation time.
pub fn pareto_figure(points: &[SweepPoint]) -> Figure {
    let mut times: Vec<f64> = points.iter().map(|p| p.time).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut policies: Vec<&str> = points.iter().map(|p| p.policy.as_str()).collect();
    policies.dedup();
    let mut fig = Figure::new(
        "Zero-shot weight sweep: Pareto fronts (labels: COLREGs share of the priority weight)",
    );
    fig.columns(times.len().max(1));
    for &t in &times {
        let mut c = Chart::new(format!("t = {t} s"));
        c.x_label("near misses (< 4 m), mean ± 1 s.e.").y_label("swimmers rescued");
        for (i, pol) in policies.iter().enumerate() {
            let at: Vec<_> = points.iter().filter(|p| p.time == t && p.policy == *pol).collect();
            let all: Vec<(f64, f64)> =
                at.iter().map(|p| (p.near_misses_mean, p.rescued_mean)).collect();
            let mut front: Vec<(f64, f64)> = at
                .iter()
                .filter(|p| p.pareto)
                .map(|p| (p.near_misses_mean, p.rescued_mean))
                .collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            let color = Color::palette(i);
            // One standard error either way, on both axes.
            for p in &at {
                let (x, y) = (p.near_misses_mean, p.rescued_mean);
                let bar = Style::new(color).width(1.0);
                c.line(&[(x - p.near_misses_se, y), (x + p.near_misses_se, y)], bar.clone());
                c.line(&[(x, y - p.rescued_se), (x, y + p.rescued_se)], bar);
            }
            c.scatter(
                &all,
                Style::new(color).marker(Marker::Circle).size(6.0).label(format!("{pol} settings")),
            );
            c.line(&front, Style::new(color).width(2.0).label(format!("{pol} Pareto front")));
            // The front's settings by their COLREGs share.
            // Placed so that they overprint neither each other nor the points.
            for p in at.iter().filter(|p| p.pareto) {
                let pct = format!("{:.0}%", 100.0 * p.colregs_fraction);
                c.point_label((p.near_misses_mean, p.rescued_mean), pct, Style::new(color));
            }
        }
        fig.push(c);
    }
    fig
}

/// The Pareto fronts of `points` as `stem.svg` and `stem.png`.
pub fn save_pareto(points: &[SweepPoint], stem: &Path) -> Result<(PathBuf, PathBuf), ChartError> {
    Ok(pareto_figure(points).save(stem)?)
}

/// The Pareto fronts of a sweep's output directory (`dir/sweep.csv`) as `dir/pareto.svg` and
/// `dir/pareto.png`.
pub fn plot_sweep_dir(dir: &Path) -> Result<(PathBuf, PathBuf), ChartError> {
    let path = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|source| ChartError::Read { path: path.display().to_string(), source })?;
    let points = crate::sweep::from_csv(&text)
        .map_err(|source| ChartError::SweepCsv { path: path.display().to_string(), source })?;
    save_pareto(&points, &dir.join("pareto"))
}

/// The table `mmocic sweep` prints: a header and one line per point; `missions` per setting
/// (with one, the standard errors are `n/a`, not 0).
pub fn sweep_table(points: &[SweepPoint], missions: usize) -> String {
    let mut s = String::from(
        "policy     colregs%  nn_w    col_w   time  rescued(se)      near_misses(se)  pareto\n",
    );
    let se = |v: f64| if missions > 1 { format!("{v:>5.2}") } else { "  n/a".into() };
    for p in points {
        s.push_str(&format!(
            "{:<10} {:>7.1}  {:>6.1}  {:>6.1}  {:>4}  {:>6.2} ({})  {:>6.2} ({})   {}\n",
            p.policy,
            100.0 * p.colregs_fraction,
            p.nn_weight,
            p.colregs_weight,
            p.time,
            p.rescued_mean,
            se(p.rescued_se),
            p.near_misses_mean,
            se(p.near_misses_se),
            if p.pareto { "*" } else { "" }
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error and its causes as the binary prints them (`{:#}` of an anyhow error).
    fn chain(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut cause = e.source();
        while let Some(c) = cause {
            s.push_str(&format!(": {c}"));
            cause = c.source();
        }
        s
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("trainer-charts-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("trial_0")).unwrap();
        d
    }

    const FITNESS: &str = "generation,team_0_team_fitness,team_0_rollout_0_team_fitness,\
team_0_rollout_1_team_fitness,team_1_team_fitness,team_1_rollout_0_team_fitness,\
team_1_rollout_1_team_fitness\n0,0.5,0.25,0.75,0.25,0.25,0.25\n1,0.25,0.25,0.25,0.5,1.0,0.0\n";

    #[test]
    fn issue_17_training_curve_is_written_by_the_trainer() {
        let d = scratch("curve");
        let t = d.join("trial_0");
        std::fs::write(t.join("fitness.csv"), FITNESS).unwrap();
        std::fs::write(t.join("baseline.csv"), "generation,mean,se\n1,0.125,0.0625\n").unwrap();
        let cfg = TrainConfig { population_size: 2, rollouts_per_team: 2, ..Default::default() };
        let files = write_curve(&cfg, &d, &t, 0, true).unwrap();
        assert_eq!(files.csv, d.join("training_curve.csv"));
        assert_eq!(
            std::fs::read_to_string(&files.csv).unwrap(),
            "generation,missions,best_team_G,best_team_se,mean_team_G,baseline_G,baseline_se\n\
             0,4,0.5000,0.2500,0.3750,,\n1,8,0.5000,0.5000,0.3750,0.1250,0.0625\n"
        );
        assert!(files.svg.exists() && files.png.exists());
        // A later trial's files carry its number.
        let files = write_curve(&cfg, &d, &t, 1, false).unwrap();
        assert_eq!(files.csv, d.join("training_curve_trial_1.csv"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn issue_17_chart_errors_keep_the_binarys_texts() {
        let d = scratch("errors");
        let t = d.join("trial_0");
        let cfg = TrainConfig::default();
        let e = write_curve(&cfg, &d, &t, 0, false).unwrap_err();
        let f = t.join("fitness.csv").display().to_string();
        assert!(chain(&e).starts_with(&format!("reading {f}: ")), "{}", chain(&e));
        std::fs::write(t.join("fitness.csv"), format!("{FITNESS}2,x\n")).unwrap();
        let e = write_curve(&cfg, &d, &t, 0, false).unwrap_err();
        assert_eq!(chain(&e), format!("{f}: fitness.csv line 4: column 2 is not a number"));
        std::fs::write(t.join("fitness.csv"), "").unwrap();
        let e = write_curve(&cfg, &d, &t, 0, false).unwrap_err();
        assert_eq!(chain(&e), format!("{f}: fitness.csv is empty"));
        std::fs::write(t.join("fitness.csv"), FITNESS).unwrap();
        std::fs::create_dir_all(d.join("training_curve.csv")).unwrap();
        let e = write_curve(&cfg, &d, &t, 0, false).unwrap_err();
        let c = d.join("training_curve.csv").display().to_string();
        assert!(chain(&e).starts_with(&format!("writing {c}: ")), "{}", chain(&e));
        // A sweep directory with a torn line.
        std::fs::write(d.join("sweep.csv"), "header\njunk\n").unwrap();
        let e = plot_sweep_dir(&d).unwrap_err();
        let s = d.join("sweep.csv").display().to_string();
        assert_eq!(chain(&e), format!("{s}: line 2: expected 11 fields, got 1"));
        // The kinematic model has no FollowCOM.
        let cfg = TrainConfig { rollout_model: "kinematic".into(), ..Default::default() };
        let e = crate::model::run_dir_follow_com(&cfg, &d).err().unwrap();
        assert_eq!(
            chain(&e),
            "the FollowCOM baseline needs the mission or dynamic model (this run used \
             rollout_model: kinematic)"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn issue_17_sweep_table_says_n_a_for_one_mission() {
        let p = SweepPoint {
            policy: "baseline".into(),
            colregs_fraction: 0.5,
            nn_weight: 225.0,
            colregs_weight: 225.0,
            time: 100.0,
            missions: 1,
            rescued_mean: 3.0,
            rescued_se: 0.0,
            near_misses_mean: 1.0,
            near_misses_se: 0.0,
            pareto: true,
        };
        let one = sweep_table(std::slice::from_ref(&p), 1);
        assert_eq!(
            one.lines().nth(1),
            Some("baseline      50.0   225.0   225.0   100    3.00 (  n/a)    1.00 (  n/a)   *")
        );
        let two = sweep_table(&[p], 2);
        assert!(two.lines().nth(1).unwrap().contains("3.00 ( 0.00)"), "{two}");
    }
}
