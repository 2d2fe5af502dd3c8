//! CSV text through the csv crate, which quotes a cell that holds a comma, a quote or a line break.

/// The rows (the header first) as CSV, one line each.
pub fn csv_text<R, C>(rows: impl IntoIterator<Item = R>) -> String
where
    R: IntoIterator<Item = C>,
    C: AsRef<[u8]>,
{
    let mut writer = csv::WriterBuilder::new().flexible(true).from_writer(Vec::new());
    for row in rows {
        // A csv::Writer fails only on an I/O error, and a Vec<u8> never gives one; `flexible` lets
        // the caller own the rows' lengths.
        writer.write_record(row).expect("CSV into memory cannot fail");
    }
    let bytes = writer.into_inner().expect("CSV into memory cannot fail");
    String::from_utf8(bytes).expect("CSV of UTF-8 cells is UTF-8")
}
