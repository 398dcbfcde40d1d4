//! Reading user input files: CSV tables (with `#` comment lines) and JSON, with
//! every error naming the file, the line and column or field, and what was expected.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::model::ModelError;

/// Reads a whole text file.
pub fn read_text(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses JSON, reporting syntax and type errors with their line and column.
pub fn parse_json<T: DeserializeOwned>(source_name: &str, text: &str) -> Result<T, ModelError> {
    serde_json::from_str(text).map_err(|e| {
        ModelError::invalid(
            source_name,
            format!("line {}, column {}", e.line(), e.column()),
            e.to_string(),
        )
    })
}

/// A CSV table read in full: the header and each record with its line number.
pub struct Table<'a> {
    source_name: &'a str,
    headers: csv::StringRecord,
    rows: Vec<(u64, csv::StringRecord)>,
}

/// One record of a [`Table`], able to read its cells as numbers.
pub struct Row<'t> {
    source_name: &'t str,
    /// Line number in the file (1-based).
    pub line: u64,
    record: &'t csv::StringRecord,
}

impl<'a> Table<'a> {
    /// Parses the whole text; a malformed record is reported with its line.
    pub fn parse(source_name: &'a str, text: &str) -> Result<Self, ModelError> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| ModelError::invalid(source_name, "header", e.to_string()))?
            .clone();
        let mut rows = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                ModelError::invalid(source_name, format!("line {line}"), e.to_string())
            })?;
            rows.push((record.position().map_or(0, |p| p.line()), record));
        }
        Ok(Self {
            source_name,
            headers,
            rows,
        })
    }

    /// The name the table was read under (for messages).
    pub fn source_name(&self) -> &'a str {
        self.source_name
    }

    /// The index of a required column; `expected` lists the format's columns.
    pub fn column(&self, wanted: &str, expected: &str) -> Result<usize, ModelError> {
        self.optional_column(wanted).ok_or_else(|| {
            ModelError::invalid(
                self.source_name,
                "header",
                format!("missing column '{wanted}' (expected {expected})"),
            )
        })
    }

    /// The header's column names, in order.
    pub fn headers(&self) -> Vec<&str> {
        self.headers.iter().collect()
    }

    /// The first column whose name, lower-cased and without a unit in brackets
    /// ("Elevation (m)" → "elevation"), is one of `aliases` (lower case).
    pub fn column_named(&self, aliases: &[&str]) -> Option<usize> {
        self.headers
            .iter()
            .position(|h| aliases.contains(&normal_name(h).as_str()))
    }

    /// The index of an optional column.
    pub fn optional_column(&self, wanted: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == wanted)
    }

    /// Two optional columns that only mean something together (latitude and
    /// longitude): both, neither, or an error naming the one found alone.
    pub fn optional_pair(&self, a: &str, b: &str) -> Result<Option<(usize, usize)>, ModelError> {
        match (self.optional_column(a), self.optional_column(b)) {
            (Some(i), Some(j)) => Ok(Some((i, j))),
            (None, None) => Ok(None),
            _ => Err(ModelError::invalid(
                self.source_name,
                "header",
                format!("{a} and {b} come together: found only one"),
            )),
        }
    }

    /// The records in file order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        self.rows.iter().map(|(line, record)| Row {
            source_name: self.source_name,
            line: *line,
            record,
        })
    }
}

/// A column name as [`Table::column_named`] compares it: lower case, a trailing
/// unit in brackets dropped, spaces as underscores.
pub fn normal_name(header: &str) -> String {
    let h = header.trim().trim_start_matches('\u{feff}');
    let h = match h.find(['(', '[']) {
        Some(i) => &h[..i],
        None => h,
    };
    h.trim().to_lowercase().replace([' ', '-'], "_")
}

impl Row<'_> {
    /// "line N, column NAME", for messages.
    pub fn place(&self, column_name: &str) -> String {
        format!("line {}, column {column_name}", self.line)
    }

    /// The raw text of a cell ("" when the record is short).
    pub fn raw(&self, col: usize) -> &str {
        self.record.get(col).unwrap_or("")
    }

    /// A cell as a finite number.
    pub fn number(&self, col: usize, column_name: &str) -> Result<f64, ModelError> {
        let raw = self.raw(col);
        raw.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                ModelError::invalid(
                    self.source_name,
                    self.place(column_name),
                    format!("expected a finite number, found '{raw}'"),
                )
            })
    }
}
