//! `mimesis drama`: the DRAMA kernel on any time series, from CSV to CSV.
//!
//! IN.csv: a header line, then one row per step: the learning gate (`1` or `0`), then `x_i(t)` for each
//! unit. TRACE.csv: `t,y0,y1,…`, one row per step with y(t) after the step. CONN.csv:
//! `from,to,tau,weight`, one row per learned connection sorted by `from` then `to`. Numbers are printed
//! in their shortest round-trip form. On any error nothing is written.

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::kernel::{DramaParams, Network};
use crate::fsutil::{AtomicFile, fmt_f64};

/// A problem with an input file, located.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvError {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file.display(),
            self.line,
            self.column,
            self.message
        )
    }
}

impl std::error::Error for CsvError {}

/// The steps of an input series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub units: usize,
    pub gates: Vec<bool>,
    /// Row-major: step t, unit i at `t * units + i`.
    pub inputs: Vec<f64>,
}

/// Parse IN.csv text. Columns are numbered from 1 (the gate is column 1).
pub fn parse_series(file: &Path, text: &str) -> Result<Series, CsvError> {
    let err = |line: usize, column: usize, message: String| CsvError {
        file: file.to_path_buf(),
        line,
        column,
        message,
    };
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or_else(|| {
        err(
            1,
            1,
            "empty file: expected a header line `gate,x0,x1,…`".into(),
        )
    })?;
    let columns = header.split(',').count();
    if columns < 2 {
        return Err(err(
            1,
            1,
            format!("the header has {columns} column(s); expected the gate and at least one unit"),
        ));
    }
    let units = columns - 1;
    let mut gates = Vec::new();
    let mut inputs = Vec::new();
    let mut blank_at: Option<usize> = None;
    for (k, raw) in lines {
        let line = k + 1;
        let row = raw.trim_end_matches('\r');
        if row.trim().is_empty() {
            blank_at.get_or_insert(line);
            continue;
        }
        if let Some(b) = blank_at {
            return Err(err(b, 1, "blank line inside the data".into()));
        }
        let fields: Vec<&str> = row.split(',').collect();
        if fields.len() != columns {
            return Err(err(
                line,
                fields.len().min(columns) + 1,
                format!("{} field(s); the header has {columns}", fields.len()),
            ));
        }
        let gate = fields[0].trim();
        match gate {
            "1" | "1.0" => gates.push(true),
            "0" | "0.0" => gates.push(false),
            other => {
                return Err(err(
                    line,
                    1,
                    format!("learning gate `{other}` must be 1 or 0"),
                ));
            }
        }
        for (c, field) in fields[1..].iter().enumerate() {
            let text = field.trim();
            let v: f64 = text
                .parse()
                .map_err(|_| err(line, c + 2, format!("`{text}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(line, c + 2, format!("input `{text}` is not finite")));
            }
            if v < 0.0 {
                return Err(err(
                    line,
                    c + 2,
                    format!("input {v} is negative; DRAMA inputs are ≥ 0"),
                ));
            }
            inputs.push(v);
        }
    }
    Ok(Series {
        units,
        gates,
        inputs,
    })
}

/// Run a network over a series; returns the trace (row-major y(t)) and the final network.
pub fn run_series(series: &Series, params: DramaParams) -> (Vec<f64>, Network) {
    let mut network = Network::new(series.units, params);
    let mut trace = Vec::with_capacity(series.inputs.len());
    for (t, &gate) in series.gates.iter().enumerate() {
        let x = &series.inputs[t * series.units..(t + 1) * series.units];
        network.step(x, gate);
        trace.extend_from_slice(network.activity());
    }
    (trace, network)
}

/// Everything `mimesis drama` does; errors are messages for the terminal.
pub fn drama_command(
    input: &Path,
    trace_path: &Path,
    conn_path: &Path,
    params: DramaParams,
) -> Result<String, String> {
    params
        .validate()
        .map_err(|e| format!("invalid parameter: {e}"))?;
    let text = std::fs::read_to_string(input)
        .map_err(|e| format!("{}: cannot read: {e}", input.display()))?;
    let series = parse_series(input, &text).map_err(|e| e.to_string())?;
    let (trace, network) = run_series(&series, params);

    let io_err = |p: &Path, e: std::io::Error| format!("{}: cannot write: {e}", p.display());
    let mut trace_file = AtomicFile::create(trace_path).map_err(|e| io_err(trace_path, e))?;
    let mut conn_file = AtomicFile::create(conn_path).map_err(|e| io_err(conn_path, e))?;
    {
        let w = trace_file.writer();
        let mut header = String::from("t");
        for i in 0..series.units {
            header.push_str(&format!(",y{i}"));
        }
        writeln!(w, "{header}").map_err(|e| io_err(trace_path, e))?;
        for t in 0..series.gates.len() {
            let mut row = t.to_string();
            for y in &trace[t * series.units..(t + 1) * series.units] {
                row.push(',');
                row.push_str(&fmt_f64(*y));
            }
            writeln!(w, "{row}").map_err(|e| io_err(trace_path, e))?;
        }
    }
    let links = network.connections.sorted();
    {
        let w = conn_file.writer();
        writeln!(w, "from,to,tau,weight").map_err(|e| io_err(conn_path, e))?;
        for (from, to, link) in &links {
            writeln!(
                w,
                "{from},{to},{},{}",
                fmt_f64(link.tau),
                fmt_f64(link.weight)
            )
            .map_err(|e| io_err(conn_path, e))?;
        }
    }
    trace_file.commit().map_err(|e| io_err(trace_path, e))?;
    conn_file.commit().map_err(|e| io_err(conn_path, e))?;
    Ok(format!(
        "{} steps of {} units; {} learned connections",
        series.gates.len(),
        series.units,
        links.len()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Series, CsvError> {
        parse_series(Path::new("in.csv"), text)
    }

    #[test]
    fn parses_rows() {
        let s = parse("gate,a,b\n1,1,0\n0,0,0.5\n").unwrap();
        assert_eq!(s.units, 2);
        assert_eq!(s.gates, vec![true, false]);
        assert_eq!(s.inputs, vec![1.0, 0.0, 0.0, 0.5]);
    }

    #[test]
    fn locates_errors() {
        let e = parse("gate,a,b\n1,1,0\n1,1\n").unwrap_err();
        assert_eq!((e.line, e.column), (3, 3));
        let e = parse("gate,a,b\n1,1,x\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
        assert!(e.to_string().starts_with("in.csv:2:3:"), "{e}");
        let e = parse("gate,a\n1,-1\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 2));
        assert!(e.message.contains("negative"));
        let e = parse("gate,a\n1,NaN\n").unwrap_err();
        assert!(e.message.contains("not finite"));
        let e = parse("gate,a\n2,0\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 1));
        let e = parse("").unwrap_err();
        assert_eq!(e.line, 1);
        let e = parse("gate,a\n1,0\n\n1,0\n").unwrap_err();
        assert_eq!(e.line, 3);
    }

    #[test]
    fn trailing_blank_lines_and_crlf_are_fine() {
        let s = parse("gate,a\r\n1,0.5\r\n\n").unwrap();
        assert_eq!(s.inputs, vec![0.5]);
    }
}
