//! Measurement and pose files: whitespace-separated columns, `#` starts a comment.
//!
//! Owns the file formats of issue 8 and their located errors (line, column, byte span; every
//! bad line, not only the first — notes-style.md §2.5):
//!
//! - pose:       `q1 … q6 x y z a b c [L]`  joints (mm), measured TCP pose (mm, degrees)
//! - position:   `q1 … q6 x y z [L]`        joints, TCP position in the instrument frame
//! - constraint: `q1 … q6 F [L]`            joints, fixture `c<k>` (cup k) or `p<k>` (plane k)
//! - poses (plan output, simulate input): `x y z a b c [L]`, TCP poses in the machine frame
//!
//! L is the tool length of the row (mm); without it the caller's default applies (the
//! `--tool-length` of `hexaglide ik`). Degrees become radians through `kinematics::units`
//! (architecture invariant 8). Tests: `tests/files.rs`.

use std::fmt::Write as _;
use std::ops::Range;

use kinematics::{Joints, Pose, Vec3};

use crate::model::{Fixture, Measurement, Model, Observed};

/// What is wrong with one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseErrorKind {
    /// Wrong number of columns.
    #[error("{found} columns, expected {expected}")]
    Columns {
        /// Columns found.
        found: usize,
        /// What the format wants.
        expected: &'static str,
    },
    /// A column that must be a number is not one.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A number that is NaN or infinite.
    #[error("`{0}` is not a finite number")]
    NotFinite(String),
    /// A constraint row's fixture column is not `c<k>` or `p<k>`.
    #[error("`{0}` is not a fixture (expected c1, c2, … for cups or p1, p2, … for planes)")]
    Fixture(String),
    /// The file has no data lines.
    #[error("no measurement rows (only comments or blank lines)")]
    Empty,
}

/// A located problem in a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}, column {column}: {kind}")]
pub struct ParseError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters) of the offending field, 1 for whole-line problems.
    pub column: usize,
    /// Byte range in the text (for diagnostics).
    pub span: Range<usize>,
    /// What is wrong.
    pub kind: ParseErrorKind,
}

/// Every problem found in a file (at least one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{} bad line(s); first: {}", .0.len(), .0[0])]
pub struct ParseErrors(pub Vec<ParseError>);

/// A data line split into fields: (field text, byte start in the file, char column).
struct Line<'a> {
    number: usize,
    start: usize,
    len: usize,
    fields: Vec<(&'a str, usize, usize)>,
}

fn lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut offset = 0;
    for (k, raw) in text.split_inclusive('\n').enumerate() {
        let body = raw.split('#').next().unwrap_or("");
        let mut fields = Vec::new();
        let mut chars = 0;
        let mut cur: Option<(usize, usize)> = None; // (byte, column) of the field start
        for (b, ch) in body.char_indices() {
            chars += 1;
            if ch.is_whitespace() {
                if let Some((s, c)) = cur.take() {
                    fields.push((&body[s..b], offset + s, c));
                }
            } else if cur.is_none() {
                cur = Some((b, chars));
            }
        }
        if let Some((s, c)) = cur {
            fields.push((&body[s..], offset + s, c));
        }
        if !fields.is_empty() {
            out.push(Line {
                number: k + 1,
                start: offset,
                len: raw.trim_end().len(),
                fields,
            });
        }
        offset += raw.len();
    }
    out
}

fn number(f: &(&str, usize, usize), line: usize) -> Result<f64, ParseError> {
    let (s, start, column) = *f;
    let err = |kind| ParseError {
        line,
        column,
        span: start..start + s.len(),
        kind,
    };
    let v: f64 = s
        .parse()
        .map_err(|_| err(ParseErrorKind::NotANumber(s.to_string())))?;
    if !v.is_finite() {
        return Err(err(ParseErrorKind::NotFinite(s.to_string())));
    }
    Ok(v)
}

fn fixture(f: &(&str, usize, usize), line: usize) -> Result<Fixture, ParseError> {
    let (s, start, column) = *f;
    let bad = || ParseError {
        line,
        column,
        span: start..start + s.len(),
        kind: ParseErrorKind::Fixture(s.to_string()),
    };
    let (kind, num) = s.split_at_checked(1).ok_or_else(bad)?;
    let k: u32 = num.parse().map_err(|_| bad())?;
    match kind {
        "c" | "C" => Ok(Fixture::Cup(k)),
        "p" | "P" => Ok(Fixture::Plane(k)),
        _ => Err(bad()),
    }
}

/// The column counts a model's rows may have, and their description.
fn columns(model: Model) -> (usize, &'static str) {
    match model {
        Model::Pose => (12, "12 (q1 … q6 x y z a b c) or 13 (… tool length)"),
        Model::Position => (9, "9 (q1 … q6 x y z) or 10 (… tool length)"),
        Model::Constraint => (7, "7 (q1 … q6 fixture) or 8 (… tool length)"),
    }
}

/// Parses a measurement file of `model`; rows without a tool-length column get `tool`.
pub fn parse(text: &str, model: Model, tool: f64) -> Result<Vec<Measurement>, ParseErrors> {
    let (base, expected) = columns(model);
    let mut rows = Vec::new();
    let mut errors = Vec::new();
    for l in lines(text) {
        let n = l.fields.len();
        if n != base && n != base + 1 {
            errors.push(ParseError {
                line: l.number,
                column: 1,
                span: l.start..l.start + l.len,
                kind: ParseErrorKind::Columns { found: n, expected },
            });
            continue;
        }
        let row = (|| -> Result<Measurement, ParseError> {
            let mut v = [0.0; 13];
            for (k, f) in l.fields.iter().enumerate() {
                if !(model == Model::Constraint && k == 6) {
                    v[k] = number(f, l.number)?;
                }
            }
            let q = Joints::from_fn(|i, _| v[i]);
            let observed = match model {
                Model::Pose => {
                    Observed::Pose(Pose::from_mm_deg([v[6], v[7], v[8], v[9], v[10], v[11]]))
                }
                Model::Position => Observed::Point(Vec3::new(v[6], v[7], v[8])),
                Model::Constraint => Observed::Fixture(fixture(&l.fields[6], l.number)?),
            };
            Ok(Measurement {
                q,
                observed,
                tool: if n == base + 1 { v[base] } else { tool },
                line: l.number,
            })
        })();
        match row {
            Ok(r) => rows.push(r),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() && rows.is_empty() {
        errors.push(ParseError {
            line: 1,
            column: 1,
            span: 0..0,
            kind: ParseErrorKind::Empty,
        });
    }
    if errors.is_empty() {
        Ok(rows)
    } else {
        Err(ParseErrors(errors))
    }
}

/// Writes rows in the format `parse` reads, with the tool-length column, after `header`
/// (each header line is written as a `#` comment).
pub fn write(rows: &[Measurement], header: &str) -> String {
    let mut s = String::new();
    for h in header.lines() {
        let _ = writeln!(s, "# {h}");
    }
    for r in rows {
        for v in r.q.iter() {
            let _ = write!(s, "{v:.6}\t");
        }
        match r.observed {
            Observed::Pose(p) => {
                let v = p.to_mm_deg();
                let _ = write!(
                    s,
                    "{:.6}\t{:.6}\t{:.6}\t{:.8}\t{:.8}\t{:.8}\t",
                    v[0], v[1], v[2], v[3], v[4], v[5]
                );
            }
            Observed::Point(p) => {
                let _ = write!(s, "{:.6}\t{:.6}\t{:.6}\t", p.x, p.y, p.z);
            }
            Observed::Fixture(f) => {
                let _ = write!(s, "{f}\t");
            }
        }
        let _ = writeln!(s, "{:.6}", r.tool);
    }
    s
}

/// Parses a pose file (`x y z a b c [L]`, TCP poses in mm and degrees); rows without the
/// tool-length column get `tool`.
pub fn parse_poses(text: &str, tool: f64) -> Result<Vec<(Pose, f64)>, ParseErrors> {
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for l in lines(text) {
        let n = l.fields.len();
        if n != 6 && n != 7 {
            errors.push(ParseError {
                line: l.number,
                column: 1,
                span: l.start..l.start + l.len,
                kind: ParseErrorKind::Columns {
                    found: n,
                    expected: "6 (x y z a b c) or 7 (… tool length)",
                },
            });
            continue;
        }
        let mut v = [0.0; 7];
        let mut ok = true;
        for (k, f) in l.fields.iter().enumerate() {
            match number(f, l.number) {
                Ok(x) => v[k] = x,
                Err(e) => {
                    errors.push(e);
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            let t = if n == 7 { v[6] } else { tool };
            out.push((Pose::from_mm_deg([v[0], v[1], v[2], v[3], v[4], v[5]]), t));
        }
    }
    if errors.is_empty() && out.is_empty() {
        errors.push(ParseError {
            line: 1,
            column: 1,
            span: 0..0,
            kind: ParseErrorKind::Empty,
        });
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(ParseErrors(errors))
    }
}

/// Writes TCP poses (`x y z a b c L`) after `header`.
pub fn write_poses(poses: &[(Pose, f64)], header: &str) -> String {
    let mut s = String::new();
    for h in header.lines() {
        let _ = writeln!(s, "# {h}");
    }
    let _ = writeln!(s, "# x_mm\ty_mm\tz_mm\ta_deg\tb_deg\tc_deg\ttool_mm");
    for (p, l) in poses {
        let v = p.to_mm_deg();
        let _ = writeln!(
            s,
            "{:.4}\t{:.4}\t{:.4}\t{:.6}\t{:.6}\t{:.6}\t{:.3}",
            v[0], v[1], v[2], v[3], v[4], v[5], l
        );
    }
    s
}
