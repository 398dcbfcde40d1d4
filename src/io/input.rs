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
            .trim(csv::Trim::Headers)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| ModelError::invalid(source_name, "header", e.to_string()))?
            .clone();
        let rows = records(source_name, &mut reader, false)?;
        Ok(Self {
            source_name,
            headers,
            rows,
        })
    }

    /// A table without a header line of its own: `headers` name its columns; with
    /// `skip_first`, the first record (a header the names replace) is dropped.
    pub fn parse_headerless(
        source_name: &'a str,
        headers: &[&str],
        text: &str,
        skip_first: bool,
    ) -> Result<Self, ModelError> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::Headers)
            .has_headers(false)
            .flexible(true)
            .from_reader(text.as_bytes());
        let rows = records(source_name, &mut reader, skip_first)?;
        Ok(Self {
            source_name,
            headers: csv::StringRecord::from(headers.to_vec()),
            rows,
        })
    }

    /// One record read on its own under `header` (a stream of lines, each its own
    /// message); the row is numbered `line_no`.
    pub fn parse_line(
        source_name: &'a str,
        header: &str,
        line: &str,
        line_no: u64,
    ) -> Result<Self, ModelError> {
        let mut t = Self::parse(source_name, &format!("{header}\n{line}\n")).map_err(|e| {
            // The record is the text's line 2.
            match e {
                ModelError::Invalid {
                    source_name,
                    place,
                    message,
                } if place == "line 2" => ModelError::Invalid {
                    source_name,
                    place: format!("line {line_no}"),
                    message,
                },
                other => other,
            }
        })?;
        for (n, _) in &mut t.rows {
            *n = line_no;
        }
        Ok(t)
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

/// The records of `reader` with their line numbers (the first dropped with
/// `skip_first`); a malformed one is reported with its line.
fn records(
    source_name: &str,
    reader: &mut csv::Reader<&[u8]>,
    skip_first: bool,
) -> Result<Vec<(u64, csv::StringRecord)>, ModelError> {
    let mut rows = Vec::new();
    for record in reader.records().skip(usize::from(skip_first)) {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            ModelError::invalid(source_name, format!("line {line}"), e.to_string())
        })?;
        rows.push((record.position().map_or(0, |p| p.line()), record));
    }
    Ok(rows)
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

    /// The raw text of a cell, without the spaces around it ("" when the record
    /// is short). (Trimmed here rather than by the reader, which would rebuild
    /// every record: a fifth of reading a track.)
    pub fn raw(&self, col: usize) -> &str {
        self.record.get(col).unwrap_or("").trim()
    }

    /// A cell as a time, s: a number (seconds, or seconds since 1970), or an
    /// ISO-8601 date and time (with an offset, or UTC without one), as seconds
    /// since 1970.
    pub fn time(&self, col: usize, column_name: &str) -> Result<f64, ModelError> {
        let raw = self.raw(col);
        if let Ok(x) = raw.parse::<f64>()
            && x.is_finite()
        {
            return Ok(x);
        }
        iso_8601_s(raw).ok_or_else(|| {
            ModelError::invalid(
                self.source_name,
                self.place(column_name),
                format!(
                    "expected a time in s or an ISO-8601 date and time (2026-06-12T10:15:03.2Z), found '{raw}'"
                ),
            )
        })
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

/// An ISO-8601 date and time as seconds since 1970 (UTC where no offset is given;
/// a space may stand for the `T`).
pub fn iso_8601_s(raw: &str) -> Option<f64> {
    use time::format_description::well_known::Iso8601;
    let text = raw.trim().replacen(' ', "T", 1);
    let at = time::OffsetDateTime::parse(&text, &Iso8601::DEFAULT)
        .or_else(|_| {
            time::PrimitiveDateTime::parse(&text, &Iso8601::DEFAULT).map(|t| t.assume_utc())
        })
        .ok()?;
    Some(at.unix_timestamp_nanos() as f64 * 1e-9)
}
