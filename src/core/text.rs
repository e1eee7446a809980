//! Plain-text helpers for messages and summaries.

/// "1 target", "2 targets"; "1 more warning", "2 more warnings".
pub fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

/// `x` with `digits` significant digits, no exponent: 0.0431, 23.1, 230.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i64;
    let decimals = (digits as i64 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// `"; did you mean `X`?"` for the one of `names` nearest to `name` (edits, case
/// ignored) when it is near enough to be a typo (a quarter of the name's letters, at least
/// 2), else `""`.
pub fn did_you_mean(name: &str, names: &[String]) -> String {
    let lower = |s: &str| s.to_lowercase().chars().collect::<Vec<char>>();
    let want = lower(name);
    let near = names
        .iter()
        .map(|n| (edits(&want, &lower(n)), n))
        .min_by_key(|&(d, _)| d)
        .filter(|&(d, _)| d <= (want.len() / 4).max(2));
    near.map_or(String::new(), |(_, n)| format!("; did you mean `{n}`?"))
}

/// Levenshtein distance.
fn edits(a: &[char], b: &[char]) -> usize {
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(diag + usize::from(ca != cb));
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_the_nearest_name_only_when_it_could_be_a_typo() {
        let names: Vec<String> = ["ForeHead_M", "ForeHead_L", "Chin", "Chin_R1"]
            .map(String::from)
            .to_vec();
        assert_eq!(
            did_you_mean("ForeHead_X", &names),
            "; did you mean `ForeHead_M`?"
        );
        assert_eq!(
            did_you_mean("forehead_l", &names),
            "; did you mean `ForeHead_L`?"
        );
        assert_eq!(did_you_mean("XChin", &names), "; did you mean `Chin`?");
        assert_eq!(did_you_mean("LFHD", &names), "");
        assert_eq!(did_you_mean("Chin", &[]), "");
        assert_eq!(edits(&['a', 'b', 'c'], &['a', 'c']), 1);
        assert_eq!(edits(&[], &['x', 'y']), 2);
    }
}
