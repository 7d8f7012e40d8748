//! The bench's CSV files, written through the `csv` crate: a field that holds a comma,
//! a quote or a line break (a failure's message) is quoted, never altered.

/// Appends one record to the CSV text `csv`.
pub(crate) fn push_row<I, T>(csv: &mut String, fields: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(fields)?;
    csv.push_str(std::str::from_utf8(&w.into_inner()?)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_with_commas_and_quotes_reads_back_whole() {
        let mut text = String::from("a,b\n");
        push_row(&mut text, ["1.5", "failed: \"x\", then y\nand z"]).unwrap();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let rec = r.records().next().unwrap().unwrap();
        assert_eq!(&rec[1], "failed: \"x\", then y\nand z");
        assert_eq!(&rec[0], "1.5");
    }
}
