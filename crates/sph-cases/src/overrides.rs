//! Command-line overrides of case fields: `--set dp=0.003`, `--set boundary=Dynamic`,
//! `--set geometry.closed_top=true`, `--set 'viscosity=Artificial(alpha: 0.1, beta: 0.0)'`.
//!
//! An override replaces the RON text of one field (found by its dotted path through nested
//! structs) before the case is parsed, so every override goes through the same schema and
//! range checks as the file itself. A field that the file omits (one with a default) is
//! inserted.

use crate::CaseError;

/// Splits `FIELD=VALUE`.
pub fn parse_assignment(s: &str) -> Result<(String, String), CaseError> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => {
            Ok((k.trim().to_string(), v.trim().to_string()))
        }
        _ => Err(CaseError::invalid("--set", s, "FIELD=VALUE, e.g. dp=0.005 or geometry.closed_top=true")),
    }
}

/// Applies the overrides in order to the RON text of a case.
pub fn apply(text: &str, sets: &[(String, String)]) -> Result<String, CaseError> {
    let mut out = text.to_string();
    for (path, value) in sets {
        out = apply_one(&out, path, value)?;
    }
    Ok(out)
}

fn apply_one(text: &str, path: &str, value: &str) -> Result<String, CaseError> {
    let bytes = text.as_bytes();
    // The root struct's parentheses.
    let open = first_code_byte(text, b'(')
        .ok_or_else(|| CaseError::invalid("--set", path, "a case file whose root is a struct `Case(...)`"))?;
    let mut body = (open + 1, matching_close(bytes, open).ok_or_else(unbalanced)?);
    let parts: Vec<&str> = path.split('.').collect();
    for (depth, name) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        match find_field(text, body, name) {
            Some((vs, ve)) => {
                if last {
                    return Ok(format!("{}{}{}", &text[..vs], value, &text[ve..]));
                }
                let open = (vs..ve).find(|&k| bytes[k] == b'(').ok_or_else(|| {
                    CaseError::invalid(
                        "--set",
                        path,
                        "a path through nested structs (each part a struct field)",
                    )
                })?;
                body = (open + 1, matching_close(bytes, open).ok_or_else(unbalanced)?);
            }
            None if last => {
                // Insert the field at the start of the struct body.
                return Ok(format!("{}\n    {name}: {value},{}", &text[..body.0], &text[body.0..]));
            }
            None => return Err(CaseError::invalid("--set", path, "an existing struct field on the path")),
        }
    }
    unreachable!("the loop returns on the last path element")
}

fn unbalanced() -> CaseError {
    CaseError::Parse("unbalanced brackets in the case file".into())
}

/// Byte index of the first `b` outside comments and strings.
fn first_code_byte(text: &str, b: u8) -> Option<usize> {
    let mut found = None;
    scan(text.as_bytes(), 0, text.len(), |k, c, _| {
        if c == b && found.is_none() {
            found = Some(k);
        }
    });
    found
}

/// Calls `f(index, byte, depth)` for every byte of `bytes[from..to]` outside comments and
/// strings; depth counts open brackets from `from`.
fn scan(bytes: &[u8], from: usize, to: usize, mut f: impl FnMut(usize, u8, i32)) {
    let mut k = from;
    let mut depth = 0;
    while k < to {
        let c = bytes[k];
        if c == b'/' && bytes.get(k + 1) == Some(&b'/') {
            while k < to && bytes[k] != b'\n' {
                k += 1;
            }
            continue;
        }
        if c == b'"' {
            k += 1;
            while k < to && bytes[k] != b'"' {
                k += if bytes[k] == b'\\' { 2 } else { 1 };
            }
            k += 1;
            continue;
        }
        if matches!(c, b')' | b']' | b'}') {
            depth -= 1;
        }
        f(k, c, depth);
        if matches!(c, b'(' | b'[' | b'{') {
            depth += 1;
        }
        k += 1;
    }
}

fn matching_close(bytes: &[u8], open: usize) -> Option<usize> {
    let mut close = None;
    scan(bytes, open, bytes.len(), |k, c, depth| {
        if close.is_none() && depth == 0 && c == b')' {
            close = Some(k);
        }
    });
    close
}

/// The value span of field `name` at the top level of the struct body `(start, end)`.
fn find_field(text: &str, (start, end): (usize, usize), name: &str) -> Option<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut value_start = None;
    let mut value_end = None;
    let mut token_start = None;
    scan(bytes, start, end, |k, c, depth| {
        if value_end.is_some() || depth != 0 {
            return;
        }
        if let Some(vs) = value_start {
            if c == b',' && k >= vs {
                value_end = Some(k);
            }
            return;
        }
        if c.is_ascii_alphanumeric() || c == b'_' {
            token_start.get_or_insert(k);
        } else if c == b':' {
            if let Some(ts) = token_start {
                if text[ts..k].trim() == name {
                    value_start = Some(k + 1);
                }
            }
            token_start = None;
        } else if !c.is_ascii_whitespace() {
            token_start = None;
        }
    });
    let vs = value_start?;
    let ve = value_end.unwrap_or(end);
    // Trim whitespace (and comments) around the value.
    let raw = &text[vs..ve];
    let lead = raw.len() - raw.trim_start().len();
    let trail = raw.trim_end().len();
    Some((vs + lead, vs + trail))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "// c: (not, a, field)\nCase(\n    name: \"a, b\",\n    dp: 0.01,\n    geometry: Geometry(\n        closed_top: false,\n        fluid: [FluidBlock(min: [0.0], max: [1.0])],\n    ),\n    viscosity: Artificial(alpha: 0.1, beta: 0.0)\n)\n";

    #[test]
    fn replaces_top_level_and_nested_fields() {
        let t = apply(TEXT, &[("dp".into(), "0.003".into())]).unwrap();
        assert!(t.contains("dp: 0.003,") && !t.contains("0.01"));
        let t = apply(TEXT, &[("geometry.closed_top".into(), "true".into())]).unwrap();
        assert!(t.contains("closed_top: true,"));
        let t = apply(TEXT, &[("viscosity".into(), "LoShao(nu: 1e-6)".into())]).unwrap();
        assert!(t.contains("viscosity: LoShao(nu: 1e-6)\n)"), "{t}");
        let t = apply(TEXT, &[("name".into(), "\"x\"".into())]).unwrap();
        assert!(t.contains("name: \"x\","));
    }

    #[test]
    fn inserts_a_missing_field_and_refuses_bad_paths() {
        let t = apply(TEXT, &[("reorder_every".into(), "5".into())]).unwrap();
        assert!(t.contains("reorder_every: 5,"));
        assert!(apply(TEXT, &[("nothing.here".into(), "1".into())]).is_err());
        assert!(apply(TEXT, &[("dp.x".into(), "1".into())]).is_err());
        assert!(parse_assignment("dp").is_err());
        assert_eq!(parse_assignment(" dp = 0.5 ").unwrap(), ("dp".to_string(), "0.5".to_string()));
    }
}
