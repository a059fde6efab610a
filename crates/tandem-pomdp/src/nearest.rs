//! The nearest known name to a mistyped one, for messages that suggest it (`did you mean
//! `paper`?`): scenario, human, solver names.

/// The candidate nearest to `name` by edit distance, if it is within a third of the
/// name's length (at least 2 edits allowed).
pub fn nearest<'a>(name: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(2);
    candidates
        .iter()
        .map(|c| (edit_distance(name, c), *c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (prev + (ca != cb) as usize)
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::nearest;

    #[test]
    fn a_typo_within_a_third_of_the_name_finds_its_word() {
        assert_eq!(nearest("papr", &["paper", "grid-3"]), Some("paper"));
        assert_eq!(nearest("qmdpp", &["qmdp", "mmdp"]), Some("qmdp"));
        assert_eq!(nearest("zzzzzzz", &["qmdp", "mmdp"]), None);
    }
}
