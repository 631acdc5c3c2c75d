//! CSV text of a table: a header and rows of already formatted cells, written by the `csv`
//! crate (RFC 4180: a cell holding a comma, a quote or a line break is quoted, a quote in it
//! doubled), so that labels with commas stay one cell.

/// A table being written as CSV text.
pub struct CsvTable {
    writer: csv::Writer<Vec<u8>>,
}

impl CsvTable {
    /// A table with the column names `header`.
    pub fn new<I, S>(header: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        let mut table = CsvTable {
            writer: csv::WriterBuilder::new()
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(Vec::new()),
        };
        table.row(header);
        table
    }

    /// Append one row of formatted cells.
    pub fn row<I, S>(&mut self, cells: I)
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        // Writing into memory cannot fail.
        self.writer.write_record(cells).expect("CSV into memory");
    }

    /// The CSV text.
    pub fn finish(self) -> String {
        let bytes = self.writer.into_inner().expect("CSV into memory");
        String::from_utf8(bytes).expect("CSV of UTF-8 cells")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain cells are written as they are; a cell with a comma or a quote is quoted, its
    /// quotes doubled (RFC 4180), so the row keeps its column count.
    #[test]
    fn quotes_only_what_needs_it() {
        let mut t = CsvTable::new(["label", "value"]);
        t.row(["plain", "1.5e0"]);
        t.row(["rigid, single-phase", "say \"hi\""]);
        assert_eq!(
            t.finish(),
            "label,value\nplain,1.5e0\n\"rigid, single-phase\",\"say \"\"hi\"\"\"\n"
        );
    }
}
