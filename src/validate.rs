//! Field checks shared by the `validate` of every config section: each returns a message
//! that names the field (its dotted scene path) and what was expected.

/// `v` is a finite number.
pub fn finite(field: &str, v: f64) -> std::result::Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{field}: must be a finite number, got {v}"))
    }
}

/// `v` is a finite number > 0.
pub fn positive(field: &str, v: f64) -> std::result::Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{field}: must be a finite number > 0, got {v}"))
    }
}

/// `v` is a finite number >= 0.
pub fn non_negative(field: &str, v: f64) -> std::result::Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{field}: must be a finite number >= 0, got {v}"))
    }
}

/// `v` is in `lo..=hi`.
pub fn in_range(field: &str, v: u64, lo: u64, hi: u64) -> Result<(), String> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!("{field}: must be {lo}..={hi}, got {v}"))
    }
}

/// `v` is at most `max`, the documented upper bound of a count a user can set (a bound keeps
/// one trial from allocating or running without limit).
pub fn at_most(field: &str, v: u64, max: u64) -> Result<(), String> {
    if v <= max {
        Ok(())
    } else {
        Err(format!("{field}: must be at most {max}, got {v}"))
    }
}
