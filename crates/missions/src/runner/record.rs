//! Mission logs: what each community of an in-process mission would have logged with pLogger.
//!
//! The runner shows every posting to an optional [`MissionRecorder`] (the vehicle index, or
//! `None` for the shoreside; the MOOS time; variable, source app and value). [`AlogRecorder`]
//! streams them into one `.alog` per community (`LOG_<VNAME>.alog` per vehicle,
//! `XLOG_SHORESIDE.alog`), in pLogger's format ([`mission_files::alog`]), through buffered
//! writers: memory stays bounded whatever the mission length. With no recorder the runner does
//! nothing more than test an `Option` at each site.
//!
//! Deviation: LOGSTART is 0 (the in-process mission's MOOS time starts at 0, not at the
//! epoch), the date in the banner is the Unix epoch, and the postings are those the runner
//! models (NAV_*, helm and behavior postings with DESIRED_*, node reports, sensor readings,
//! contact manager, comms relay, collision detector, rescue manager), not the DB's own
//! DB_* variables or app status strings.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use mission_files::alog::{AlogValue, AlogWriter, CivilTime};

/// A value as the runner posts it.
#[derive(Debug, Clone, Copy)]
pub enum RecValue<'a> {
    /// A string posting.
    Str(&'a str),
    /// A double posting.
    Num(f64),
}

/// Sees every posting of a mission (see the module docs).
pub trait MissionRecorder {
    /// One posting in vehicle `community`'s MOOSDB (`None`: the shoreside) at MOOS time `t`.
    fn post(&mut self, community: Option<usize>, t: f64, var: &str, src: &str, value: RecValue<'_>);
}

/// One `.alog` per community under a folder.
pub struct AlogRecorder {
    vehicles: Vec<AlogWriter<BufWriter<File>>>,
    shore: AlogWriter<BufWriter<File>>,
    files: Vec<PathBuf>,
    error: Option<io::Error>,
    count: u64,
}

impl AlogRecorder {
    /// Creates `dir` and the files `LOG_<VNAME>.alog` (one per name) and `XLOG_SHORESIDE.alog`.
    pub fn create(dir: &Path, names: &[String]) -> io::Result<AlogRecorder> {
        std::fs::create_dir_all(dir)?;
        let date = CivilTime::from_unix_utc(0).ctime();
        let open = |stem: &str| -> io::Result<(PathBuf, AlogWriter<BufWriter<File>>)> {
            let p = dir.join(format!("{stem}.alog"));
            let f = File::create(&p)?;
            let mut w = AlogWriter::new(BufWriter::with_capacity(1 << 16, f));
            w.write_header(&format!("./{stem}.alog"), &date, 0.0)?;
            Ok((p, w))
        };
        let mut files = Vec::new();
        let mut vehicles = Vec::new();
        for n in names {
            let (p, w) = open(&format!("LOG_{}", n.to_ascii_uppercase()))?;
            files.push(p);
            vehicles.push(w);
        }
        let (p, shore) = open("XLOG_SHORESIDE")?;
        files.push(p);
        Ok(AlogRecorder { vehicles, shore, files, error: None, count: 0 })
    }

    /// The files written (vehicles in order, then the shoreside).
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Postings written.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Flushes every file; the first write error met (none is dropped silently).
    pub fn finish(mut self) -> io::Result<Vec<PathBuf>> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        for w in self.vehicles.iter_mut().chain(std::iter::once(&mut self.shore)) {
            w.flush()?;
        }
        Ok(self.files)
    }
}

impl MissionRecorder for AlogRecorder {
    fn post(
        &mut self,
        community: Option<usize>,
        t: f64,
        var: &str,
        src: &str,
        value: RecValue<'_>,
    ) {
        if self.error.is_some() {
            return;
        }
        let w = match community {
            Some(i) => match self.vehicles.get_mut(i) {
                Some(w) => w,
                None => return,
            },
            None => &mut self.shore,
        };
        let v = match value {
            RecValue::Str(s) => AlogValue::Str(s),
            RecValue::Num(x) => AlogValue::Double(x),
        };
        match w.write_entry(t, var, src, v) {
            Ok(()) => self.count += 1,
            Err(e) => self.error = Some(e),
        }
    }
}
