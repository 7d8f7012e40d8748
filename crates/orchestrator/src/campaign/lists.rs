//! Checks of a campaign file's lists: not empty, no value twice, each value parsed.

pub(super) fn non_empty<T>(field: &str, values: &[T], allowed: &str) -> Result<(), String> {
    if values.is_empty() {
        return Err(format!(
            "{field} = []: allowed: a non-empty list of {allowed}"
        ));
    }
    Ok(())
}

pub(super) fn distinct<T: PartialEq + std::fmt::Debug>(
    field: &str,
    values: &[T],
) -> Result<(), String> {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(format!(
                "{field} = {values:?}: values must be distinct ({v:?} appears twice)"
            ));
        }
    }
    Ok(())
}

pub(super) fn parse_list<T: std::str::FromStr<Err = String> + PartialEq + std::fmt::Debug>(
    field: &str,
    values: &[String],
    allowed: &str,
) -> Result<Vec<T>, String> {
    non_empty(field, values, allowed)?;
    let parsed = values
        .iter()
        .enumerate()
        .map(|(i, v)| v.parse::<T>().map_err(|e| format!("{field}[{i}]: {e}")))
        .collect::<Result<Vec<T>, String>>()?;
    distinct(field, &parsed)?;
    Ok(parsed)
}
