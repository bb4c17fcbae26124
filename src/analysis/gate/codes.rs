//! Each trial's outcome as one letter, for the baseline file: `S` success, `N` no_candidate,
//! `U` unreached, `K` knocked, `M` missed, `D` dropped, `X` unstable.
//!
//! A run's outcomes are written as lines of [`PER_LINE`] letters in groups of [`PER_GROUP`]
//! separated by a space, so line i holds trials 50·i … 50·i + 49 and a changed trial shows
//! as one changed line in a diff:
//!
//! ```text
//! "SSNSSSSSSS SSSSSSNSSS SSSSSSSSSS SNSSSSSSSS SSSSSSSSSS",
//! ```

use crate::outcome::Outcome;

/// The letter of each outcome, in [`Outcome::ALL`] order.
pub const CODES: [(Outcome, char); 7] = [
    (Outcome::Success, 'S'),
    (Outcome::NoCandidate, 'N'),
    (Outcome::Unreached, 'U'),
    (Outcome::Knocked, 'K'),
    (Outcome::Missed, 'M'),
    (Outcome::Dropped, 'D'),
    (Outcome::Unstable, 'X'),
];

/// Trials per line.
pub const PER_LINE: usize = 50;
/// Trials per space-separated group within a line.
pub const PER_GROUP: usize = 10;

/// The letter of `o`.
pub fn code(o: Outcome) -> char {
    CODES
        .iter()
        .find(|(x, _)| *x == o)
        .map(|&(_, c)| c)
        .expect("every outcome has a code")
}

/// The legend stored in the baseline file: `"S success, N no_candidate, …, X unstable"`.
pub fn legend() -> String {
    CODES
        .iter()
        .map(|(o, c)| format!("{c} {}", o.as_str()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The outcomes as lines of letters (see the module doc); no outcomes give no lines.
pub fn encode(outcomes: &[Outcome]) -> Vec<String> {
    outcomes
        .chunks(PER_LINE)
        .map(|line| {
            line.chunks(PER_GROUP)
                .map(|g| g.iter().map(|&o| code(o)).collect::<String>())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

/// The outcomes of lines written by [`encode`]: spaces are ignored, every line but the last
/// holds exactly [`PER_LINE`] letters. The error names the line (0-based, as in the JSON
/// list) and the trial.
pub fn decode(lines: &[String]) -> Result<Vec<Outcome>, String> {
    let mut out = Vec::with_capacity(lines.len() * PER_LINE);
    for (i, line) in lines.iter().enumerate() {
        let before = out.len();
        for ch in line.chars().filter(|&c| c != ' ') {
            let o = CODES.iter().find(|&&(_, c)| c == ch).ok_or_else(|| {
                format!(
                    "line {i}: `{ch}` (trial {}) is not an outcome code ({})",
                    out.len(),
                    legend()
                )
            })?;
            out.push(o.0);
        }
        let n = out.len() - before;
        let last = i + 1 == lines.len();
        if n > PER_LINE || (!last && n != PER_LINE) || n == 0 {
            return Err(format!(
                "line {i}: {n} outcome codes; every line holds {PER_LINE} (the last 1 to {PER_LINE})"
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_in_lines_of_fifty() {
        let all: Vec<Outcome> = (0..123).map(|i| Outcome::ALL[i % 7]).collect();
        let lines = encode(&all);
        assert_eq!(lines.len(), 3);
        assert_eq!(&lines[0][..23], "SNUKMDXSNU KMDXSNUKMD X", "groups of ten");
        assert_eq!(lines[2].replace(' ', "").len(), 23);
        assert_eq!(decode(&lines).unwrap(), all);
        assert!(encode(&[]).is_empty());
        assert_eq!(decode(&[]).unwrap(), Vec::<Outcome>::new());
        assert_eq!(
            legend(),
            "S success, N no_candidate, U unreached, K knocked, M missed, D dropped, X unstable"
        );
    }

    #[test]
    fn bad_lines_name_the_line_and_trial() {
        let mut lines = encode(&[Outcome::Success; 60]);
        lines[1] = "SSSQS".into();
        let e = decode(&lines).unwrap_err();
        assert!(
            e.starts_with("line 1: `Q` (trial 53) is not an outcome code"),
            "{e}"
        );
        let short = vec!["SSS".to_string(), "SS".to_string()];
        let e = decode(&short).unwrap_err();
        assert!(e.starts_with("line 0: 3 outcome codes"), "{e}");
        assert!(decode(&["S".repeat(51)]).is_err());
        assert!(decode(&["  ".to_string()]).is_err());
    }
}
