//! CSV as RFC 4180 defines it: a field holding a comma, a double quote or a line break is
//! quoted, its quotes doubled, so a gait file named `g,1.json` stays one field.
//!
//! (Written here rather than with the `csv` crate: that crate turns on `serde_core` features
//! that rebuild every crate depending on serde, Bevy included; what a shard needs is these
//! two functions.)

/// Appends one record (with its `\n`) to `out`.
pub fn write_record<S: AsRef<str>>(out: &mut String, cells: &[S]) {
    for (i, cell) in cells.iter().enumerate() {
        let cell = cell.as_ref();
        if i > 0 {
            out.push(',');
        }
        if cell.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&cell.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(cell);
        }
    }
    out.push('\n');
}

/// The records of `text` (the header first), each of the same length; an unterminated quote
/// or a ragged row is an error naming its record (1 is the header).
pub fn parse(text: &str) -> Result<Vec<Vec<String>>, String> {
    let mut records = Vec::new();
    let (mut record, mut field) = (Vec::new(), String::new());
    let mut chars = text.chars().peekable();
    let (mut quoted, mut any) = (false, false);
    while let Some(c) = chars.next() {
        any = true;
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.is_empty() => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut field)),
            (false, '\r') if chars.peek() == Some(&'\n') => {}
            (false, '\n') => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
                any = false;
            }
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err(format!(
            "record {}: a quoted field is not closed",
            records.len() + 1
        ));
    }
    if any {
        record.push(field);
        records.push(record);
    }
    if let Some((k, r)) = records
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != records[0].len())
    {
        return Err(format!(
            "record {}: {} fields, the header has {}",
            k + 1,
            r.len(),
            records[0].len()
        ));
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_round_trip() {
        let rows = [
            vec!["run", "gait", "outcome"],
            vec!["0", "g,1.json", "walked"],
            vec!["1", "say \"hi\"\nthere", ""],
        ];
        let mut text = String::new();
        rows.iter().for_each(|r| write_record(&mut text, r));
        assert_eq!(
            text,
            "run,gait,outcome\n0,\"g,1.json\",walked\n1,\"say \"\"hi\"\"\nthere\",\n"
        );
        assert_eq!(parse(&text).unwrap(), rows);
        assert!(parse("a,b\n\"c,d\n").unwrap_err().contains("not closed"));
        assert!(
            parse("a,b\nc\n")
                .unwrap_err()
                .contains("record 2: 1 fields")
        );
    }
}
