//! Reading stickleg's CSV files back: traces (a time column `t_ms` and any
//! number of numeric columns) and spike files (`neuron,t_ms`).
//!
//! The format is deliberately plain so that other simulators can write it:
//! lines starting with `#` are comments (golden files keep their provenance
//! there), the first other line is the header, every further line holds one
//! number per column in Rust's or C's usual notation (`1e-3`, `-0.5`, `NaN`
//! is refused).

use std::collections::BTreeMap;
use std::path::Path;

/// A malformed file, with the place (file, line, column) and the rule.
#[derive(Debug, thiserror::Error)]
#[error("{place}: {rule}")]
pub struct TableError {
    pub place: String,
    pub rule: String,
}

fn err(place: impl Into<String>, rule: impl Into<String>) -> TableError {
    TableError {
        place: place.into(),
        rule: rule.into(),
    }
}

/// Name of the time column every trace starts with \[ms\].
pub const TIME_COLUMN: &str = "t_ms";
/// Header of a spike file.
pub const SPIKE_HEADER: &str = "neuron,t_ms";

/// A trace: columns of numbers, the first of them `t_ms`, strictly increasing.
#[derive(Debug, Clone)]
pub struct Table {
    pub label: String,
    /// The `#` lines, without the `#`.
    pub comments: Vec<String>,
    pub header: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

/// A CSV text taken apart: the comments, the header, and the data lines as
/// (line number, fields).
type Split = (Vec<String>, Vec<String>, Vec<(usize, Vec<String>)>);

fn split(text: &str, label: &str) -> Result<Split, TableError> {
    let mut comments = Vec::new();
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if let Some(c) = line.strip_prefix('#') {
            comments.push(c.trim().to_string());
        } else if line.trim().is_empty() {
            continue;
        } else if header.is_none() {
            header = Some(line.split(',').map(|s| s.trim().to_string()).collect());
        } else {
            rows.push((
                i + 1,
                line.split(',').map(|s| s.trim().to_string()).collect(),
            ));
        }
    }
    let header =
        header.ok_or_else(|| err(label, "no header line (every line is empty or a # comment)"))?;
    Ok((comments, header, rows))
}

/// A file's text and the label its errors carry (its path).
fn read_text(path: &Path) -> Result<(String, String), TableError> {
    let label = path.display().to_string();
    let text = crate::files::read_text_bounded(path, MAX_TABLE_BYTES)
        .map_err(|e| err(&label, format!("cannot read: {e}")))?;
    Ok((text, label))
}

/// Largest table read whole \[bytes\] (traces are streamed, never read whole).
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// A `# format NAME` comment, if the file has one, must be `expected`
/// (`stickleg-trace/1`): a tagged file of another kind or version is
/// refused; a file without a tag (another program's) is read as it is.
pub fn check_format_tag(
    comments: &[String],
    expected: &str,
    label: &str,
) -> Result<(), TableError> {
    match comments.iter().find_map(|c| c.strip_prefix("format ")) {
        Some(tag) if tag.trim() != expected => Err(err(
            label,
            format!("its `# format {}` is not {expected}", tag.trim()),
        )),
        _ => Ok(()),
    }
}

/// A trace read row by row from any reader (a file is never loaded whole):
/// the header is read on creation, then [`TraceReader::next_row`] gives one
/// validated row at a time. [`Table::parse`] is this reader collected.
pub struct TraceReader<R> {
    lines: std::io::Lines<R>,
    line: usize,
    label: String,
    pub comments: Vec<String>,
    pub header: Vec<String>,
    last_t: Option<f64>,
    rows: usize,
}

impl TraceReader<std::io::BufReader<std::fs::File>> {
    pub fn open(path: &Path) -> Result<Self, TableError> {
        let label = path.display().to_string();
        crate::files::check_regular(path).map_err(|e| err(&label, format!("cannot read: {e}")))?;
        let f = std::fs::File::open(path).map_err(|e| err(&label, format!("cannot read: {e}")))?;
        Self::new(std::io::BufReader::with_capacity(1 << 16, f), &label)
    }
}

impl<R: std::io::BufRead> TraceReader<R> {
    /// Reads the comments and the header, and checks the header.
    pub fn new(reader: R, label: &str) -> Result<Self, TableError> {
        let mut r = TraceReader {
            lines: reader.lines(),
            line: 0,
            label: label.to_string(),
            comments: Vec::new(),
            header: Vec::new(),
            last_t: None,
            rows: 0,
        };
        let header = r
            .next_fields()?
            .ok_or_else(|| err(label, "no header line (every line is empty or a # comment)"))?;
        if header.first().map(String::as_str) != Some(TIME_COLUMN) {
            return Err(err(
                format!("{label}: header"),
                format!(
                    "the first column must be `{TIME_COLUMN}`, got `{}`",
                    header[0]
                ),
            ));
        }
        let mut seen = std::collections::HashSet::new();
        for name in &header {
            if name.is_empty() || !seen.insert(name.as_str()) {
                return Err(err(
                    format!("{label}: header"),
                    format!("column names must be unique and non-empty, `{name}` is not"),
                ));
            }
        }
        r.header = header;
        Ok(r)
    }

    pub fn label(&self) -> &str {
        &self.label
    }

    /// The fields of the next line that is neither empty nor a comment
    /// (comments are collected on the way).
    fn next_fields(&mut self) -> Result<Option<Vec<String>>, TableError> {
        for line in self.lines.by_ref() {
            self.line += 1;
            let line = line.map_err(|e| {
                err(
                    format!("{}:{}", self.label, self.line),
                    format!("cannot read: {e}"),
                )
            })?;
            let line = line.trim_end_matches('\r');
            if let Some(c) = line.strip_prefix('#') {
                self.comments.push(c.trim().to_string());
            } else if !line.trim().is_empty() {
                return Ok(Some(
                    line.split(',').map(|s| s.trim().to_string()).collect(),
                ));
            }
        }
        Ok(None)
    }

    /// Reads the next row into `row` (one number per column); `false` at
    /// the end of the file. A file without any row is an error.
    pub fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, TableError> {
        let Some(fields) = self.next_fields()? else {
            if self.rows == 0 {
                return Err(err(&self.label, "no data rows"));
            }
            return Ok(false);
        };
        let (label, line) = (&self.label, self.line);
        if fields.len() != self.header.len() {
            return Err(err(
                format!("{label}:{line}"),
                format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    self.header.len()
                ),
            ));
        }
        row.clear();
        for (j, f) in fields.iter().enumerate() {
            let v: f64 = f
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    err(
                        format!("{label}:{line}, column {}", self.header[j]),
                        format!("must be a finite number, got `{f}`"),
                    )
                })?;
            row.push(v);
        }
        if let Some(last) = self.last_t.filter(|&last| row[0] <= last) {
            return Err(err(
                format!("{label}:{line}, column {TIME_COLUMN}"),
                format!("times must increase strictly, {} follows {last}", row[0]),
            ));
        }
        self.last_t = Some(row[0]);
        self.rows += 1;
        Ok(true)
    }
}

impl Table {
    pub fn read(path: &Path) -> Result<Table, TableError> {
        Self::collect(TraceReader::open(path)?)
    }

    pub fn parse(text: &str, label: &str) -> Result<Table, TableError> {
        Self::collect(TraceReader::new(text.as_bytes(), label)?)
    }

    fn collect<R: std::io::BufRead>(mut r: TraceReader<R>) -> Result<Table, TableError> {
        let mut columns = vec![Vec::new(); r.header.len()];
        let mut row = Vec::new();
        while r.next_row(&mut row)? {
            for (c, &v) in columns.iter_mut().zip(&row) {
                c.push(v);
            }
        }
        Ok(Table {
            label: r.label,
            comments: r.comments,
            header: r.header,
            columns,
        })
    }

    pub fn time(&self) -> &[f64] {
        &self.columns[0]
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.header
            .iter()
            .position(|h| h == name)
            .map(|j| self.columns[j].as_slice())
    }

    pub fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// The value of column `j` at time `t` by linear interpolation; `None`
    /// outside the sampled time range.
    pub fn interpolate(&self, j: usize, t: f64) -> Option<f64> {
        let ts = self.time();
        if t < ts[0] || t > ts[ts.len() - 1] {
            return None;
        }
        let i = ts.partition_point(|&x| x <= t);
        if i == 0 {
            return Some(self.columns[j][0]);
        }
        let i0 = i - 1;
        if ts[i0] == t || i == ts.len() {
            return Some(self.columns[j][i0]);
        }
        let w = (t - ts[i0]) / (ts[i] - ts[i0]);
        Some(self.columns[j][i0] + w * (self.columns[j][i] - self.columns[j][i0]))
    }
}

/// A spike file: the onset times per neuron, in file order (which must be
/// increasing per neuron).
#[derive(Debug, Clone, Default)]
pub struct SpikeTable {
    pub label: String,
    pub comments: Vec<String>,
    pub onsets: BTreeMap<String, Vec<f64>>,
}

impl SpikeTable {
    pub fn read(path: &Path) -> Result<SpikeTable, TableError> {
        let (text, label) = read_text(path)?;
        Self::parse(&text, &label)
    }

    pub fn parse(text: &str, label: &str) -> Result<SpikeTable, TableError> {
        let (comments, header, rows) = split(text, label)?;
        if header.join(",") != SPIKE_HEADER {
            return Err(err(
                format!("{label}: header"),
                format!(
                    "a spike file's header is `{SPIKE_HEADER}`, got `{}`",
                    header.join(",")
                ),
            ));
        }
        let mut onsets: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for (line, fields) in rows {
            if fields.len() != 2 || fields[0].is_empty() {
                return Err(err(format!("{label}:{line}"), "must be `neuron,t_ms`"));
            }
            let t: f64 = fields[1]
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    err(
                        format!("{label}:{line}, column t_ms"),
                        format!("must be a finite number, got `{}`", fields[1]),
                    )
                })?;
            let list = onsets.entry(fields[0].clone()).or_default();
            if list.last().is_some_and(|&last| t < last) {
                return Err(err(
                    format!("{label}:{line}"),
                    format!(
                        "onsets of {} must not decrease, {t} follows {}",
                        fields[0],
                        list[list.len() - 1]
                    ),
                ));
            }
            list.push(t);
        }
        Ok(SpikeTable {
            label: label.to_string(),
            comments,
            onsets,
        })
    }
}

/// Whether the file at `path` is a spike file, by its first non-comment
/// line (read alone, not the whole file).
pub fn is_spike_path(path: &Path) -> std::io::Result<bool> {
    use std::io::{BufRead, Read};
    crate::files::check_regular(path)?;
    // The header is within the first MiB of any table (a file of one
    // endless line, /dev/zero-like, is not read to its end).
    let f = std::io::BufReader::new(std::fs::File::open(path)?.take(1 << 20));
    for line in f.lines() {
        let line = line?;
        if !line.starts_with('#') && !line.trim().is_empty() {
            return Ok(line.trim() == SPIKE_HEADER);
        }
    }
    Ok(false)
}

/// Whether a file's first non-comment line is a spike file's header.
pub fn is_spike_file(text: &str) -> bool {
    text.lines()
        .find(|l| !l.starts_with('#') && !l.trim().is_empty())
        .is_some_and(|l| l.trim() == SPIKE_HEADER)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_comments_header_and_rows() {
        let t = Table::parse("# made by hand\nt_ms,a,b\n0,1,2\n0.5,3,-4e-1\n", "x.csv").unwrap();
        assert_eq!(t.comments, ["made by hand"]);
        assert_eq!(t.header, ["t_ms", "a", "b"]);
        assert_eq!(t.column("b").unwrap(), [2.0, -0.4]);
        assert_eq!(t.interpolate(1, 0.25), Some(2.0));
        assert_eq!(t.interpolate(1, 0.5), Some(3.0));
        assert_eq!(t.interpolate(1, 0.6), None);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = Table::parse("t_ms,a\n0,1\n1,x\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.csv:3, column a: must be a finite number, got `x`");
        let e = Table::parse("t_ms,a\n0,1\n0,2\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("x.csv:3, column t_ms: times must increase"),
            "{e}"
        );
        let e = Table::parse("time,a\n0,1\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("first column must be `t_ms`"), "{e}");
        let e = Table::parse("t_ms,a\n0,1,2\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.csv:2: 3 fields, the header has 2");
        assert!(Table::parse("t_ms,a\n0,NaN\n", "x").is_err());
    }

    #[test]
    fn spike_files() {
        let text = "neuron,t_ms\nMN_pro,1.5\nMN_ret,2\nMN_pro,3\n";
        assert!(is_spike_file(text));
        let s = SpikeTable::parse(text, "s.csv").unwrap();
        assert_eq!(s.onsets["MN_pro"], [1.5, 3.0]);
        let e = SpikeTable::parse("neuron,t_ms\nMN_pro,3\nMN_pro,1\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.csv:3: onsets of MN_pro must not decrease"),
            "{e}"
        );
    }
}
