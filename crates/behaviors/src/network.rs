//! The authors' policy network (`src/neural_network/network.h`,
//! mmocic.md §4, §4.1, verified) and its CSV file format.
//!
//! * Fully connected MLP, **tanh on every layer including the output**.
//! * Flat weight order ("CSV weight order", also the genome order of the
//!   trainer): layer by layer, node by node; per node one weight per input in
//!   input order, then the node's bias weight.
//! * Output scaling with bounds `[lo, hi]` per output: `y·hi` if `y > 0`,
//!   else `y·(−lo)`. Output 0 = desired speed (m/s), output 1 = desired
//!   heading change (deg, positive = starboard).
//!
//! CSV file: line 1 weights, line 2 structure (integers), line 3 bounds
//! flattened `lo0,hi0,lo1,hi1`; further lines are ignored.

use crate::geom::angle360;
use std::fmt::Write as _;
use std::path::Path;
use thiserror::Error;

/// The default output bounds of every network in the mission: speed
/// `[0, 1]` m/s, relative heading `[-180, 180]` deg.
pub const DEFAULT_BOUNDS: [[f64; 2]; 2] = [[0.0, 1.0], [-180.0, 180.0]];

/// Errors building or running a network (independent of any file).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NetworkError {
    /// Fewer than three layer sizes (input, hidden, output).
    #[error(
        "network structure must have at least an input, hidden, and output layer (got {0} entries)"
    )]
    StructureTooShort(usize),
    /// A layer of size 0.
    #[error("layer {layer} of the structure has size 0")]
    EmptyLayer {
        /// Index of the offending layer.
        layer: usize,
    },
    /// Wrong number of weights for the structure.
    #[error("structure {structure:?} needs {expected} weights, but {got} were provided")]
    WeightCount {
        /// The structure.
        structure: Vec<usize>,
        /// Required number of weights.
        expected: usize,
        /// Provided number.
        got: usize,
    },
    /// Bounds count differs from the number of outputs.
    #[error("bounds size must match the number of outputs: {outputs} outputs need {} values, got {got}", 2 * outputs)]
    BoundsCount {
        /// Number of network outputs.
        outputs: usize,
        /// Number of bound values provided (flattened).
        got: usize,
    },
    /// A weight or bound is NaN or infinite.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite {
        /// "weight" or "bound".
        what: &'static str,
        /// Index in the flat list.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Input vector of the wrong length.
    #[error("network expects {expected} inputs, got {got}")]
    InputSize {
        /// Network input size.
        expected: usize,
        /// Provided input count.
        got: usize,
    },
}

/// Problems in a network CSV file; the message names `file:line` and why.
#[derive(Debug, Error)]
pub enum NetworkFileError {
    /// The file could not be read.
    #[error("{file}: cannot read network file: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A syntactic problem on one line.
    #[error("{file}:{line}: {reason}")]
    Syntax {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file parsed but does not describe a valid network.
    #[error("{file}:{line}: {source}")]
    Invalid {
        /// File name.
        file: String,
        /// 1-based line most related to the problem.
        line: usize,
        /// Why.
        #[source]
        source: NetworkError,
    },
}

/// Number of weights of a structure: `Σ (n_i + 1)·n_{i+1}` (saturating at `usize::MAX`, so an
/// absurd structure read from a file is a weight-count mismatch, not an overflow).
pub fn weight_count(structure: &[usize]) -> usize {
    structure
        .windows(2)
        .map(|w| w[0].saturating_add(1).saturating_mul(w[1]))
        .fold(0usize, usize::saturating_add)
}

/// How weights are printed when writing a CSV file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightFormat {
    /// `%.3f`, as the authors' trainer writes them (the deployed phenotype
    /// is the genome rounded to 3 decimals).
    Fixed3,
    /// Fixed with the given number of decimals.
    Fixed(usize),
    /// Shortest representation that round-trips exactly.
    Full,
}

fn fmt_num(v: f64, f: WeightFormat) -> String {
    match f {
        WeightFormat::Fixed3 => format!("{v:.3}"),
        WeightFormat::Fixed(d) => format!("{v:.d$}"),
        WeightFormat::Full => format!("{v:?}"),
    }
}

/// Network outputs mapped to the policy's meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyOutput {
    /// Desired speed (m/s): scaled output 0.
    pub speed: f64,
    /// Desired heading change (deg, positive = starboard): scaled output 1.
    pub delta_heading: f64,
}

impl PolicyOutput {
    /// Desired course for current heading `nav_heading`:
    /// `angle360(delta_heading + nav_heading)` (the course ZAIC summit).
    pub fn desired_course(&self, nav_heading: f64) -> f64 {
        angle360(self.delta_heading + nav_heading)
    }
}

/// A loaded / constructed policy network.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    structure: Vec<usize>,
    weights: Vec<f64>,
    bounds: Vec<[f64; 2]>,
    /// Extra trailing lines of the source file (e.g. `# Source: ...`), kept
    /// for round-tripping; ignored by the network.
    comments: Vec<String>,
}

/// Networks whose widest layer has at most this many nodes run on stack buffers.
const STACK_WIDTH: usize = 64;

impl Network {
    /// Builds a network from its structure, flat weights (CSV order) and
    /// per-output bounds, with the loader's checks.
    pub fn new(
        structure: &[usize],
        weights: Vec<f64>,
        bounds: Vec<[f64; 2]>,
    ) -> Result<Self, NetworkError> {
        if structure.len() < 3 {
            return Err(NetworkError::StructureTooShort(structure.len()));
        }
        if let Some(layer) = structure.iter().position(|&n| n == 0) {
            return Err(NetworkError::EmptyLayer { layer });
        }
        let expected = weight_count(structure);
        if weights.len() != expected {
            return Err(NetworkError::WeightCount {
                structure: structure.to_vec(),
                expected,
                got: weights.len(),
            });
        }
        if let Some((index, &value)) = weights.iter().enumerate().find(|(_, w)| !w.is_finite()) {
            return Err(NetworkError::NonFinite { what: "weight", index, value });
        }
        let outputs = structure[structure.len() - 1];
        if bounds.len() != outputs {
            return Err(NetworkError::BoundsCount { outputs, got: 2 * bounds.len() });
        }
        if let Some((index, &value)) =
            bounds.iter().flatten().enumerate().find(|(_, b)| !b.is_finite())
        {
            return Err(NetworkError::NonFinite { what: "bound", index, value });
        }
        Ok(Network { structure: structure.to_vec(), weights, bounds, comments: Vec::new() })
    }

    /// Genome → network in CSV weight order, with [`DEFAULT_BOUNDS`]
    /// (the structure must have 2 outputs for those bounds).
    pub fn from_genome(structure: &[usize], genome: &[f64]) -> Result<Self, NetworkError> {
        let outputs = structure.last().copied().unwrap_or(0);
        let bounds = if outputs == 2 {
            DEFAULT_BOUNDS.to_vec()
        } else {
            // Let `new` report the mismatch (or a too-short structure first).
            vec![[0.0, 1.0]; 2]
        };
        Self::new(structure, genome.to_vec(), bounds)
    }

    /// The flat weights in CSV order (= the genome).
    pub fn genome(&self) -> &[f64] {
        &self.weights
    }

    /// Layer sizes.
    pub fn structure(&self) -> &[usize] {
        &self.structure
    }

    /// Output bounds `[lo, hi]` per output.
    pub fn bounds(&self) -> &[[f64; 2]] {
        &self.bounds
    }

    /// Number of inputs.
    pub fn input_size(&self) -> usize {
        self.structure[0]
    }

    /// Number of outputs.
    pub fn output_size(&self) -> usize {
        self.structure[self.structure.len() - 1]
    }

    /// Trailing lines after the third line of the source file.
    pub fn comments(&self) -> &[String] {
        &self.comments
    }

    /// Sets the trailing comment lines written after the three data lines.
    pub fn set_comments(&mut self, comments: Vec<String>) {
        self.comments = comments;
    }

    /// Raw tanh outputs (before bounds scaling).
    pub fn forward_raw(&self, inputs: &[f64]) -> Result<Vec<f64>, NetworkError> {
        if inputs.len() != self.input_size() {
            return Err(NetworkError::InputSize { expected: self.input_size(), got: inputs.len() });
        }
        let widest = self.structure.iter().copied().max().unwrap_or(0);
        if widest <= STACK_WIDTH {
            // The rollouts' hot path: layers on the stack, one allocation for the result.
            let mut a = [0.0; STACK_WIDTH];
            let mut b = [0.0; STACK_WIDTH];
            a[..inputs.len()].copy_from_slice(inputs);
            let n = self.layers(&mut a, &mut b);
            return Ok(a[..n].to_vec());
        }
        let mut a = vec![0.0; widest];
        let mut b = vec![0.0; widest];
        a[..inputs.len()].copy_from_slice(inputs);
        let n = self.layers(&mut a, &mut b);
        a.truncate(n);
        Ok(a)
    }

    /// Runs every layer on `cur` (holding the inputs), leaving the outputs at the front
    /// of `cur` and returning their count; `next` is scratch. Both hold the widest layer.
    fn layers(&self, cur: &mut [f64], next: &mut [f64]) -> usize {
        let mut cur = cur;
        let mut next = next;
        let mut wi = 0;
        let mut width = self.structure.first().copied().unwrap_or(0);
        for w in self.structure.windows(2) {
            let (n_in, n_out) = (w[0], w[1]);
            for out in next.iter_mut().take(n_out) {
                let node = &self.weights[wi..wi + n_in + 1];
                let mut sum = 0.0;
                for (x, wt) in cur[..n_in].iter().zip(node) {
                    sum += x * wt;
                }
                sum += 1.0 * node[n_in];
                *out = sum.tanh();
                wi += n_in + 1;
            }
            std::mem::swap(&mut cur, &mut next);
            width = n_out;
        }
        // After an odd number of layers the outputs sit in the caller's `next`.
        if (self.structure.len().saturating_sub(1)) % 2 == 1 {
            next[..width].copy_from_slice(&cur[..width]);
        }
        width
    }

    /// Scaled outputs: `y·hi` if `y > 0`, else `y·(−lo)`.
    pub fn forward(&self, inputs: &[f64]) -> Result<Vec<f64>, NetworkError> {
        let mut y = self.forward_raw(inputs)?;
        for (v, b) in y.iter_mut().zip(&self.bounds) {
            if *v > 0.0 {
                *v *= b[1];
            } else {
                *v *= -b[0];
            }
        }
        Ok(y)
    }

    /// Forward pass interpreted as (speed, heading change); requires ≥ 2 outputs.
    pub fn policy(&self, inputs: &[f64]) -> Result<PolicyOutput, NetworkError> {
        let y = self.forward(inputs)?;
        if y.len() < 2 {
            return Err(NetworkError::BoundsCount { outputs: y.len(), got: 2 * self.bounds.len() });
        }
        Ok(PolicyOutput { speed: y[0], delta_heading: y[1] })
    }

    /// Checks the input size against the behavior configuration:
    /// `swimmer_sectors (+ vehicle_sectors if sense_vehicles)`.
    pub fn check_input_size(&self, expected: usize) -> Result<(), NetworkError> {
        if self.input_size() != expected {
            return Err(NetworkError::InputSize { expected: self.input_size(), got: expected });
        }
        Ok(())
    }

    /// Parses the CSV text of a network file; `file` names it in errors.
    pub fn parse_csv(text: &str, file: &str) -> Result<Self, NetworkFileError> {
        let lines: Vec<&str> = text.lines().collect();
        let syntax = |line: usize, reason: String| NetworkFileError::Syntax {
            file: file.to_string(),
            line,
            reason,
        };
        if lines.iter().all(|l| l.trim().is_empty()) {
            return Err(syntax(1, "file is empty".into()));
        }
        let names = ["weights", "structure", "bounds"];
        for (i, name) in names.iter().enumerate() {
            if lines.len() <= i {
                return Err(syntax(
                    i + 1,
                    format!("missing line {} ({name}); a network file needs weights, structure and bounds lines", i + 1),
                ));
            }
        }
        let weights = parse_f64_line(lines[0], "weight").map_err(|r| syntax(1, r))?;
        let structure = parse_usize_line(lines[1]).map_err(|r| syntax(2, r))?;
        let flat_bounds = parse_f64_line(lines[2], "bound").map_err(|r| syntax(3, r))?;
        let invalid = |line: usize, source: NetworkError| NetworkFileError::Invalid {
            file: file.to_string(),
            line,
            source,
        };
        if structure.len() < 3 {
            return Err(invalid(2, NetworkError::StructureTooShort(structure.len())));
        }
        let outputs = structure[structure.len() - 1];
        if flat_bounds.len() != 2 * outputs {
            return Err(invalid(3, NetworkError::BoundsCount { outputs, got: flat_bounds.len() }));
        }
        let bounds: Vec<[f64; 2]> = flat_bounds.chunks(2).map(|c| [c[0], c[1]]).collect();
        let mut net = Network::new(&structure, weights, bounds).map_err(|e| {
            let line = match e {
                NetworkError::WeightCount { .. } => 1,
                NetworkError::NonFinite { what: "weight", .. } => 1,
                NetworkError::NonFinite { .. } | NetworkError::BoundsCount { .. } => 3,
                _ => 2,
            };
            invalid(line, e)
        })?;
        net.comments = lines[3..]
            .iter()
            .map(|l| l.trim_end_matches('\r').to_string())
            .filter(|l| !l.is_empty())
            .collect();
        Ok(net)
    }

    /// Loads a network file (`neural_network_config.csv`, `neural_network_<vname>.csv`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, NetworkFileError> {
        let p = path.as_ref();
        let file = p.display().to_string();
        let text = std::fs::read_to_string(p)
            .map_err(|source| NetworkFileError::Io { file: file.clone(), source })?;
        Self::parse_csv(&text, &file)
    }

    /// The CSV text: weights, structure, bounds (each `\n`-terminated), then
    /// any comment lines. Bounds use the same number format as the weights
    /// (`%.3f` gives `0.000,1.000,-180.000,180.000` like the trainer).
    pub fn to_csv_string(&self, format: WeightFormat) -> String {
        let mut s = String::new();
        let w: Vec<String> = self.weights.iter().map(|v| fmt_num(*v, format)).collect();
        s.push_str(&w.join(","));
        s.push('\n');
        let st: Vec<String> = self.structure.iter().map(|n| n.to_string()).collect();
        s.push_str(&st.join(","));
        s.push('\n');
        let b: Vec<String> = self.bounds.iter().flatten().map(|v| fmt_num(*v, format)).collect();
        s.push_str(&b.join(","));
        s.push('\n');
        for c in &self.comments {
            let _ = writeln!(s, "{c}");
        }
        s
    }

    /// Writes the CSV file (see [`Self::to_csv_string`]).
    pub fn write(
        &self,
        path: impl AsRef<Path>,
        format: WeightFormat,
    ) -> Result<(), NetworkFileError> {
        let p = path.as_ref();
        std::fs::write(p, self.to_csv_string(format))
            .map_err(|source| NetworkFileError::Io { file: p.display().to_string(), source })
    }
}

/// Splits a line at commas; fields may carry surrounding blanks or a
/// trailing `\r` (CRLF files are accepted, as by MOOS's file buffer).
fn fields(line: &str) -> impl Iterator<Item = (usize, &str)> {
    line.trim_end_matches(['\r', '\n']).split(',').map(str::trim).enumerate()
}

fn parse_f64_line(line: &str, what: &str) -> Result<Vec<f64>, String> {
    fields(line)
        .map(|(i, f)| match f.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(format!("{what} {} (field {}) is not finite: {v}", i, i + 1)),
            Err(_) => Err(format!("bad {what} in field {}: {f:?} is not a number", i + 1)),
        })
        .collect()
}

fn parse_usize_line(line: &str) -> Result<Vec<usize>, String> {
    // Deviation: the original's setIntOnString would also take "16.0" or
    // "-3"; we accept only non-negative integers.
    fields(line)
        .map(|(i, f)| {
            f.parse::<usize>().map_err(|_| {
                format!(
                    "bad structure entry in field {}: {f:?} is not a non-negative integer",
                    i + 1
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_counts() {
        assert_eq!(weight_count(&[16, 10, 5, 2]), 237);
        assert_eq!(weight_count(&[8, 10, 5, 2]), 157);
        assert_eq!(weight_count(&[8, 10, 2]), 112);
    }

    #[test]
    fn genome_roundtrip_and_forward() {
        let g: Vec<f64> = (0..112).map(|i| (i as f64 * 0.37).sin()).collect();
        let n = Network::from_genome(&[8, 10, 2], &g).expect("net");
        assert_eq!(n.genome(), &g[..]);
        let y = n.forward(&[0.1; 8]).expect("fwd");
        assert!(y[0] >= 0.0 && y[0] < 1.0 && y[1].abs() < 180.0);
        let back = Network::parse_csv(&n.to_csv_string(WeightFormat::Full), "mem").expect("parse");
        assert_eq!(back, n);
        assert!(matches!(
            Network::from_genome(&[8, 10, 2], &g[..111]),
            Err(NetworkError::WeightCount { expected: 112, got: 111, .. })
        ));
        assert!(n.forward(&[0.0; 7]).is_err());
    }
}
