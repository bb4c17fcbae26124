//! `--vary SECTION.FIELD=VALUES`: the scene field a sweep varies (by the dotted path `--set`
//! takes) and its values, as `START:STOP:COUNT` (inclusive, evenly spaced) or a list
//! `a,b,c` of values as `--set` accepts them (numbers, strings, booleans, `[..]` arrays).
//!
//! Values are kept as the text a `--set` override gets, so a sweep value means exactly
//! what the same `--set` means; whether a value fits the field (type, range) is checked by
//! loading the scene with it, before any run starts.

use serde::{Deserialize, Serialize};

use crate::error::{HarnessError, Result};

/// The most values one `--vary` may give, and the most points a grid of several may have.
pub const MAX_VALUES: usize = 10_000;

/// One `--vary` argument, parsed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Vary {
    /// The scene field's dotted path, e.g. `physics.grip_force`.
    pub field: String,
    /// Its values, each the text of a `--set` value, in sweep order.
    pub values: Vec<String>,
}

impl Vary {
    /// The `--set` override giving the field its value `v`.
    pub fn set(&self, v: &str) -> String {
        format!("{}={v}", self.field)
    }
}

/// Parses `SECTION.FIELD=START:STOP:COUNT` or `SECTION.FIELD=a,b,c`; errors name `--vary`,
/// the argument and what was expected.
pub fn parse_vary(arg: &str) -> Result<Vary> {
    let bad = |m: String| HarnessError::arg("--vary", format!("`{arg}`: {m}"));
    let (field, spec) = arg.split_once('=').ok_or_else(|| {
        bad("expected SECTION.FIELD=START:STOP:COUNT or SECTION.FIELD=a,b,c".into())
    })?;
    let field = field.trim();
    if field.is_empty() || field.split('.').any(|p| p.trim().is_empty()) {
        return Err(bad(
            "expected a dotted scene field before `=`, e.g. physics.grip_force".into(),
        ));
    }
    let spec = spec.trim();
    let values = if is_range(spec) {
        linspace(spec).map_err(bad)?
    } else {
        list(spec).map_err(bad)?
    };
    if values.len() > MAX_VALUES {
        return Err(bad(format!(
            "{} values; at most {MAX_VALUES}",
            values.len()
        )));
    }
    if let Some(d) = first_duplicate(&values) {
        return Err(bad(format!("{d}; give each value once")));
    }
    Ok(Vary {
        field: field.to_string(),
        values,
    })
}

/// Whether `spec` has the shape START:STOP:COUNT (three colon-separated parts, no list).
fn is_range(spec: &str) -> bool {
    !spec.contains(',') && !spec.starts_with('[') && spec.split(':').count() == 3
}

/// `START:STOP:COUNT`: COUNT ≥ 1 values from START to STOP inclusive, evenly spaced
/// (`start + (stop − start)·i/(count − 1)`, numpy's `linspace`); one value is START.
fn linspace(spec: &str) -> std::result::Result<Vec<String>, String> {
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let num = |what: &str, s: &str| -> std::result::Result<f64, String> {
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!(
                "{what} `{s}`: expected a finite number in START:STOP:COUNT"
            )),
        }
    };
    let (start, stop) = (num("START", parts[0])?, num("STOP", parts[1])?);
    let count: usize = match parts[2].parse::<usize>() {
        Ok(n) if n >= 1 => n,
        _ => {
            return Err(format!(
                "COUNT `{}`: expected a whole number >= 1 in START:STOP:COUNT",
                parts[2]
            ))
        }
    };
    if count > MAX_VALUES {
        return Err(format!("COUNT {count}: at most {MAX_VALUES}"));
    }
    if count == 1 {
        return Ok(vec![number_text(start)]);
    }
    let step = (stop - start) / (count - 1) as f64;
    let at = |i: usize| {
        if i + 1 == count {
            stop
        } else if step.is_finite() {
            start + step * i as f64
        } else {
            // STOP - START overflows (e.g. -1e308:1e308): the same point as a weighted
            // mean of the ends, which stays finite.
            let t = i as f64 / (count - 1) as f64;
            start * (1.0 - t) + stop * t
        }
    };
    let values: Vec<String> = (0..count).map(|i| number_text(at(i))).collect();
    Ok(values)
}

/// A number as a `--set` value: the shortest text that reads back as the same f64, with
/// whole numbers written without a fraction (`2`, so that integer fields accept them).
/// A value within 1e-12 (relative) of a rounder one is snapped to it, so `0:1:11` gives
/// `0.3`, not `0.30000000000000004`.
pub fn number_text(x: f64) -> String {
    if x.abs() >= 1e15 {
        // `1e308`, not 309 digits (which TOML cannot read as a number).
        return format!("{x:?}");
    }
    for digits in 0..=15 {
        let s = format!("{x:.digits$}");
        if let Ok(y) = s.parse::<f64>() {
            if (y - x).abs() <= 1e-12 * x.abs().max(1e-300) || y == x {
                return trim_number(&s);
            }
        }
    }
    format!("{x}")
}

/// `2.500` → `2.5`, `3.` → `3`, `-0` → `0`.
fn trim_number(s: &str) -> String {
    let t = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    };
    if t == "-0" {
        "0".into()
    } else {
        t.to_string()
    }
}

/// `a,b,c`: comma-separated values, commas inside `[..]`, `{..}` or quotes not splitting.
fn list(spec: &str) -> std::result::Result<Vec<String>, String> {
    let mut items = Vec::new();
    let (mut depth, mut quote, mut cur) = (0i32, None::<char>, String::new());
    for ch in spec.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(ch),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                items.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    items.push(cur);
    let items: Vec<String> = items.into_iter().map(|s| s.trim().to_string()).collect();
    if let Some(i) = items.iter().position(String::is_empty) {
        return Err(format!(
            "value {} of the list is empty; expected a,b,c or START:STOP:COUNT",
            i + 1
        ));
    }
    Ok(items)
}

/// The first value that repeats an earlier one as parsed (`0.01`, `1e-2` and `0.010`
/// are one value; [`crate::scene::value_key`]), as the message `value `1e-2` is given
/// twice (the same as `0.01`)`.
pub fn first_duplicate(values: &[String]) -> Option<String> {
    let mut seen: std::collections::HashMap<String, &str> = std::collections::HashMap::new();
    for v in values {
        match seen.insert(crate::scene::value_key(v), v) {
            Some(first) if first == v => return Some(format!("value `{v}` is given twice")),
            Some(first) => {
                return Some(format!(
                    "value `{v}` is given twice (the same as `{first}`)"
                ))
            }
            None => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(arg: &str) -> Vec<String> {
        parse_vary(arg).expect(arg).values
    }

    #[test]
    fn ranges_are_inclusive_and_round() {
        let v = values("physics.grip_force=2:30:15");
        assert_eq!(v.len(), 15);
        assert_eq!(
            (v[0].as_str(), v[1].as_str(), v[14].as_str()),
            ("2", "4", "30")
        );
        assert_eq!(values("a.b=0:1:11")[3], "0.3");
        assert_eq!(values("a.b=5:5:1"), ["5"]);
        assert_eq!(values("a.b=1:0:3"), ["1", "0.5", "0"]);
        assert_eq!(values("a.b=-1:1:3"), ["-1", "0", "1"]);
        let wide = values("a.b=-1e308:1e308:3");
        assert_eq!(wide[1], "0", "{wide:?}");
        assert!(wide.iter().all(|v| v.parse::<f64>().unwrap().is_finite()));
    }

    #[test]
    fn lists_keep_values_as_set_takes_them() {
        assert_eq!(values("a.b=5, 10,20"), ["5", "10", "20"]);
        assert_eq!(
            values("acceptance.self_collision=true,false"),
            ["true", "false"]
        );
        assert_eq!(
            values("sweep.radii=[0.3,0.2],[0.25]"),
            ["[0.3,0.2]", "[0.25]"]
        );
        assert_eq!(values("a.b=\"x,y\",z"), ["\"x,y\"", "z"]);
        assert_eq!(values("a.b=7"), ["7"]);
    }

    #[test]
    fn bad_specs_name_the_argument() {
        for (arg, needle) in [
            ("physics.grip_force", "expected SECTION.FIELD="),
            ("=1,2", "dotted scene field"),
            ("a..b=1,2", "dotted scene field"),
            ("a.b=1:2:0", "COUNT `0`"),
            ("a.b=1:2:x", "COUNT `x`"),
            ("a.b=1:nan:3", "STOP `nan`"),
            ("a.b=q:2:3", "START `q`"),
            ("a.b=1,,2", "value 2 of the list is empty"),
            ("a.b=1,2,1", "value `1` is given twice"),
            (
                "a.b=0.01,1e-2,0.010",
                "value `1e-2` is given twice (the same as `0.01`)",
            ),
            ("a.b=0:1:10001", "at most 10000"),
        ] {
            let e = parse_vary(arg).expect_err(arg).to_string();
            assert!(e.starts_with("argument --vary: "), "{e}");
            assert!(e.contains(needle), "{arg}: {e}");
        }
    }
}
