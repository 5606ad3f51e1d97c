//! `tomteach study export`: a study's data as a Frictionless *Tabular Data Package* — one
//! CSV per table, each described by its Table Schema in `datapackage.json` (every field's
//! name, type, description, unit and allowed values, the missing value, primary and
//! foreign keys), and a `README.md` codebook written from the same schemas.
//!
//! A [`Table`] holds its schema and its rows together, and [`Table::push`] refuses a row
//! whose cells are not of its fields' types, so the types the schema states are the types
//! in the file. The tables are built from the study directory alone ([`tables`]); `study
//! report` reads the same tables, so nothing in the package is computed twice in two
//! ways. Names never appear: the data holds participants' codes (`T03-P1`), and the key
//! of names (`names.json`) is never read.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::persist::{ledger, protocol};

pub mod block_rows;
pub mod tables;

/// A study directory whose data cannot be read: the file, and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("{0}")]
    Protocol(#[from] protocol::ProtocolError),
    #[error("{0}")]
    Ledger(#[from] ledger::LedgerError),
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}{}: {problem}", path.display(), line.map_or_else(String::new, |l| format!(", line {l}")))]
    Damaged {
        path: PathBuf,
        line: Option<usize>,
        problem: String,
    },
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The version of the package's layout (its tables and their columns), `version` in
/// `datapackage.json`: raised when a table or a column changes meaning.
pub const PACKAGE_VERSION: &str = "1.0.0";

/// A field's type, as the Table Schema names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Integer,
    Number,
    Boolean,
    String,
    /// UTC, ISO 8601 with milliseconds (`2026-12-21T07:25:36.137Z`).
    Datetime,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Integer => "integer",
            Kind::Number => "number",
            Kind::Boolean => "boolean",
            Kind::String => "string",
            Kind::Datetime => "datetime",
        }
    }
}

/// One column of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub kind: Kind,
    pub description: String,
    /// The unit of a quantity (`ms`, `radians`), where it has one.
    pub unit: Option<&'static str>,
    /// The values a string may take, where they are few.
    pub values: Option<Vec<String>>,
    /// Never missing (every key field is).
    pub required: bool,
}

impl Field {
    pub fn new(name: impl Into<String>, kind: Kind, description: impl Into<String>) -> Field {
        Field {
            name: name.into(),
            kind,
            description: description.into(),
            unit: None,
            values: None,
            required: false,
        }
    }

    pub fn unit(mut self, unit: &'static str) -> Field {
        self.unit = Some(unit);
        self
    }

    pub fn values<S: ToString>(mut self, values: impl IntoIterator<Item = S>) -> Field {
        self.values = Some(values.into_iter().map(|v| v.to_string()).collect());
        self
    }

    pub fn required(mut self) -> Field {
        self.required = true;
        self
    }

    fn descriptor(&self) -> Value {
        let mut f = json!({
            "name": self.name,
            "type": self.kind.name(),
            "description": self.description,
        });
        if self.kind == Kind::Datetime {
            f["format"] = json!("%Y-%m-%dT%H:%M:%S.%fZ");
        }
        if let Some(unit) = self.unit {
            f["unit"] = json!(unit);
        }
        let mut constraints = serde_json::Map::new();
        if self.required {
            constraints.insert("required".into(), json!(true));
        }
        if let Some(values) = &self.values {
            constraints.insert("enum".into(), json!(values));
        }
        if !constraints.is_empty() {
            f["constraints"] = Value::Object(constraints);
        }
        f
    }
}

/// One cell of a row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Does not apply, or was not recorded: an empty cell.
    Missing,
    Int(i64),
    Num(f64),
    Bool(bool),
    Text(String),
    /// Unix time in milliseconds, written as a UTC datetime.
    Time(u64),
}

impl Cell {
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    pub fn int(n: impl TryInto<i64>) -> Cell {
        n.try_into().map_or(Cell::Missing, Cell::Int)
    }

    /// A number, missing where it is not finite (the CSV has no word for it).
    pub fn num(x: f64) -> Cell {
        if x.is_finite() {
            Cell::Num(x)
        } else {
            Cell::Missing
        }
    }

    pub fn opt<T>(v: Option<T>, f: impl FnOnce(T) -> Cell) -> Cell {
        v.map_or(Cell::Missing, f)
    }

    fn fits(&self, kind: Kind) -> bool {
        matches!(
            (self, kind),
            (Cell::Missing, _)
                | (Cell::Int(_), Kind::Integer)
                | (Cell::Num(_), Kind::Number)
                | (Cell::Bool(_), Kind::Boolean)
                | (Cell::Text(_), Kind::String)
                | (Cell::Time(_), Kind::Datetime)
        )
    }

    fn written(&self) -> String {
        match self {
            Cell::Missing => String::new(),
            Cell::Int(n) => n.to_string(),
            // Rust writes the shortest decimal that reads back as the same number.
            Cell::Num(x) => format!("{x:?}"),
            Cell::Bool(b) => b.to_string(),
            Cell::Text(s) => s.clone(),
            Cell::Time(ms) => utc(*ms),
        }
    }

    /// The number in an integer or number cell.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Int(n) => Some(*n as f64),
            Cell::Num(x) => Some(*x),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Cell::Text(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Cell::Bool(b) => Some(*b),
            _ => None,
        }
    }
}

/// `YYYY-MM-DDTHH:MM:SS.mmmZ` of a Unix time in milliseconds (the proleptic Gregorian
/// calendar, from the days since 1970-01-01: H. Hinnant's `civil_from_days`).
pub fn utc(ms: u64) -> String {
    let (days, rest) = ((ms / 86_400_000) as i64, ms % 86_400_000);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (s, milli) = (rest / 1000, rest % 1000);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{milli:03}Z",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// A foreign key: `fields` of this table name a row of `table` by its `references`.
#[derive(Debug, Clone, PartialEq)]
pub struct ForeignKey {
    pub fields: Vec<&'static str>,
    pub table: &'static str,
    pub references: Vec<&'static str>,
}

/// A table: its schema and its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub name: &'static str,
    pub description: String,
    pub fields: Vec<Field>,
    pub primary_key: Vec<&'static str>,
    pub foreign_keys: Vec<ForeignKey>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table. Every field of the primary key is required.
    pub fn new(
        name: &'static str,
        description: impl Into<String>,
        mut fields: Vec<Field>,
        primary_key: Vec<&'static str>,
        foreign_keys: Vec<ForeignKey>,
    ) -> Table {
        for f in &mut fields {
            if primary_key.contains(&f.name.as_str()) {
                f.required = true;
            }
        }
        Table {
            name,
            description: description.into(),
            fields,
            primary_key,
            foreign_keys,
            rows: Vec::new(),
        }
    }

    /// Adds a row. Its cells must be the fields' types, and present where a field is
    /// required: a row that is not is a defect of the table's builder.
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(row.len(), self.fields.len(), "a row of {}", self.name);
        for (cell, field) in row.iter().zip(&self.fields) {
            assert!(
                cell.fits(field.kind) && !(field.required && *cell == Cell::Missing),
                "{}.{}: {cell:?} is not a {}{}",
                self.name,
                field.name,
                field.kind.name(),
                if field.required { " (required)" } else { "" }
            );
        }
        self.rows.push(row);
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.fields.iter().position(|f| f.name == name)
    }

    /// Column `name` of every row.
    pub fn cells<'a>(&'a self, name: &str) -> impl Iterator<Item = &'a Cell> + 'a {
        let c = self.column(name).unwrap_or_else(|| {
            panic!("{} has no column {name}", self.name);
        });
        self.rows.iter().map(move |r| &r[c])
    }

    /// The table as CSV: a header of the fields' names, then the rows.
    pub fn csv(&self) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let write = |w: &mut csv::Writer<Vec<u8>>| -> csv::Result<()> {
            w.write_record(self.fields.iter().map(|f| f.name.as_str()))?;
            for row in &self.rows {
                w.write_record(row.iter().map(Cell::written))?;
            }
            w.flush()?;
            Ok(())
        };
        write(&mut w).expect("writing to memory");
        w.into_inner().expect("writing to memory")
    }

    fn resource(&self) -> Value {
        let mut schema = json!({
            "fields": self.fields.iter().map(Field::descriptor).collect::<Vec<_>>(),
            "missingValues": [""],
        });
        if !self.primary_key.is_empty() {
            schema["primaryKey"] = json!(self.primary_key);
        }
        if !self.foreign_keys.is_empty() {
            schema["foreignKeys"] = (self.foreign_keys.iter())
                .map(|k| {
                    json!({
                        "fields": k.fields,
                        "reference": {"resource": k.table, "fields": k.references},
                    })
                })
                .collect();
        }
        json!({
            "name": self.name,
            "path": format!("{}.csv", self.name),
            "profile": "tabular-data-resource",
            "format": "csv",
            "mediatype": "text/csv",
            "encoding": "utf-8",
            "description": self.description,
            "schema": schema,
        })
    }
}

/// What the package says of where its data came from, in `datapackage.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// The study's name (the protocol's `name`).
    pub study: String,
    /// SHA-256 of `protocol.toml`, in hex.
    pub protocol_sha256: String,
    /// The protocol's seed, from which every block's target and seed derive.
    pub seed: u64,
    /// When the package was written (Unix ms).
    pub created_ms: u64,
}

/// A study's data package: its provenance and its tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Package {
    pub provenance: Provenance,
    pub tables: Vec<Table>,
}

/// A package name as the standard allows it: lower-case letters, digits, `-`, `_` and `.`.
fn package_name(study: &str) -> String {
    let name: String = (study.chars())
        .map(|c| match c.to_ascii_lowercase() {
            c @ ('a'..='z' | '0'..='9' | '-' | '_' | '.') => c,
            _ => '-',
        })
        .collect();
    if name.is_empty() {
        "study".into()
    } else {
        name
    }
}

impl Package {
    /// The table named `name`.
    pub fn table(&self, name: &str) -> &Table {
        (self.tables.iter())
            .find(|t| t.name == name)
            .unwrap_or_else(|| panic!("the package has no table {name}"))
    }

    /// `datapackage.json`.
    pub fn descriptor(&self) -> Value {
        let p = &self.provenance;
        json!({
            "profile": "tabular-data-package",
            "name": package_name(&p.study),
            "title": format!("{}: the data of a tomteach study", p.study),
            "version": PACKAGE_VERSION,
            "created": utc(p.created_ms),
            "tomteach": {
                "version": env!("CARGO_PKG_VERSION"),
                "study": p.study,
                "protocol_sha256": p.protocol_sha256,
                "seed": p.seed,
                "seeds": "each block's session seed is the protocol's seed; its trial (which draws the block's target) is 1000 × (the team's slot − 1) + the block's number",
            },
            "resources": self.tables.iter().map(Table::resource).collect::<Vec<_>>(),
        })
    }

    /// The codebook, `README.md`: each table, its keys and its fields, from the schemas.
    pub fn codebook(&self) -> String {
        let p = &self.provenance;
        let mut s = format!(
            "# {}: the study's data\n\n\
             Written by tomteach {} on {} from the study directory (protocol SHA-256 `{}`, \
             seed {}). `datapackage.json` describes every table for a machine (a Frictionless \
             Tabular Data Package: `frictionless validate datapackage.json`); this file \
             describes the same for a reader. An empty cell is a missing value: it does not \
             apply, or was not recorded. Times are UTC. Seats count from 0, as in the event \
             logs; a participant's code is the team's and the seat's (`T03-P1`). No name of \
             a participant appears in the package.\n\n\
             Each table loads with one call (with `numpy_nullable`, an integer column with empty cells stays integers; a column whose every cell is empty takes its type from the schema):\n\n\
             ```python\nimport pandas as pd\nanswers = pd.read_csv(\"answers.csv\", dtype_backend=\"numpy_nullable\")\n```\n\n\
             ```r\nanswers <- readr::read_csv(\"answers.csv\")\n```\n\n",
            p.study,
            env!("CARGO_PKG_VERSION"),
            utc(p.created_ms),
            p.protocol_sha256,
            p.seed
        );
        for t in &self.tables {
            let _ = writeln!(
                s,
                "## `{}.csv` ({} rows)\n\n{}\n",
                t.name,
                t.rows.len(),
                t.description
            );
            if !t.primary_key.is_empty() {
                let _ = writeln!(s, "One row per {}.\n", t.primary_key.join(" × "));
            }
            for k in &t.foreign_keys {
                let _ = writeln!(
                    s,
                    "`{}` names a row of `{}.csv` (its `{}`).\n",
                    k.fields.join("`, `"),
                    k.table,
                    k.references.join("`, `")
                );
            }
            s.push_str("| field | type | unit | description |\n|---|---|---|---|\n");
            for f in &t.fields {
                let mut d = f.description.clone();
                if let Some(v) = &f.values {
                    let _ = write!(d, " One of `{}`.", v.join("`, `"));
                }
                if f.required {
                    d.push_str(" Never empty.");
                }
                let _ = writeln!(
                    s,
                    "| `{}` | {} | {} | {} |",
                    f.name,
                    f.kind.name(),
                    f.unit.unwrap_or(""),
                    d.replace('|', "\\|")
                );
            }
            s.push('\n');
        }
        s
    }

    /// Writes the package into `out` (made if missing): `datapackage.json`, `README.md` and
    /// one CSV per table, each file atomically.
    pub fn write(&self, out: &Path) -> Result<Vec<PathBuf>, PackageError> {
        std::fs::create_dir_all(out).map_err(|source| PackageError::Write {
            path: out.to_path_buf(),
            source,
        })?;
        let mut files: Vec<(PathBuf, Vec<u8>)> = (self.tables.iter())
            .map(|t| (out.join(format!("{}.csv", t.name)), t.csv()))
            .collect();
        let descriptor =
            serde_json::to_vec_pretty(&self.descriptor()).expect("a descriptor serializes");
        files.push((out.join("datapackage.json"), descriptor));
        files.push((out.join("README.md"), self.codebook().into_bytes()));
        for (path, bytes) in &files {
            crate::atomic::write_atomic(path, bytes).map_err(|source| PackageError::Write {
                path: path.clone(),
                source,
            })?;
        }
        Ok(files.into_iter().map(|(p, _)| p).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_writes_the_calendar() {
        assert_eq!(utc(0), "1970-01-01T00:00:00.000Z");
        // 2000-02-29 (a leap day of a century year) 12:34:56.789.
        assert_eq!(utc(951_827_696_789), "2000-02-29T12:34:56.789Z");
        assert_eq!(utc(1_797_836_736_137), "2026-12-21T07:05:36.137Z");
    }

    #[test]
    #[should_panic(expected = "t.n: Text")]
    fn a_cell_of_another_type_is_refused() {
        let mut t = Table::new(
            "t",
            "",
            vec![Field::new("n", Kind::Integer, "")],
            vec![],
            vec![],
        );
        t.push(vec![Cell::Int(1)]);
        t.push(vec![Cell::text("one")]);
    }

    #[test]
    fn numbers_are_written_to_read_back_exactly() {
        let x = 0.1 + 0.2;
        assert_eq!(Cell::Num(x).written().parse::<f64>().unwrap(), x);
        assert_eq!(Cell::num(f64::NAN), Cell::Missing);
        assert_eq!(package_name("Tom2 Table!"), "tom2-table-");
    }
}
