//! Result files: probes.csv and run.json, written atomically (temporary file, then rename) so
//! that a crash or Ctrl-C never leaves a half-written file behind.

use crate::run::{ProbeSeries, RunSummary};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// `t` then one column per probe; values in SI units, printed with round-trip precision.
pub fn probes_csv(series: &ProbeSeries) -> String {
    let mut out = String::from("t");
    for name in &series.names {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for (t, values) in series.times.iter().zip(&series.values) {
        write!(out, "{t}").unwrap();
        for v in values {
            write!(out, ",{v}").unwrap();
        }
        out.push('\n');
    }
    out
}

/// Writes probes.csv and run.json into `dir` (created if needed).
pub fn write_results(
    dir: &Path,
    series: &ProbeSeries,
    summary: &RunSummary,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("probes.csv"), probes_csv(series).as_bytes())?;
    let json = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("run.json"), json.as_bytes())
}
