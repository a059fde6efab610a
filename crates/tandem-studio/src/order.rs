//! The order of the conditions for each participant: as listed, a seeded random
//! permutation, or a row of a balanced Latin square (Williams, 1949), so that across
//! participants every condition comes first equally often and follows every other equally
//! often (with an odd number of conditions, over pairs of rows).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::uniform_index;

/// How the conditions are ordered for a participant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// As listed.
    Fixed,
    /// A permutation per participant, drawn from the study's seed.
    Random,
    /// A balanced Latin square (Williams): participant n plays row n of it, so that every
    /// condition comes first, and follows every other, equally often.
    LatinSquare,
}

impl Order {
    /// The study file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Order::Fixed => "fixed",
            Order::Random => "random",
            Order::LatinSquare => "latin-square",
        }
    }
}

/// The order of `n` conditions for participant `number` (from 0, in order of arrival).
pub fn blocks(order: Order, n: usize, number: u64, seed: u64) -> Vec<usize> {
    match order {
        Order::Fixed => (0..n).collect(),
        Order::Random => random(n, number, seed),
        Order::LatinSquare => williams_row(n, number),
    }
}

/// A uniform permutation from the study's seed and the participant's number. The stream is
/// not one of the episodes' (those are seeded from the seed itself), so the order and what
/// happens in the episodes are independent.
fn random(n: usize, number: u64, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6f72_6465_725f_7371);
    rng.set_stream(number);
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = uniform_index(&mut rng, i + 1);
        p.swap(i, j);
    }
    p
}

/// Row `number` of Williams' balanced Latin square of order `n`: the first row is
/// 0, 1, n−1, 2, n−2, ..., row r adds r to each entry (mod n); for odd n the square has 2n
/// rows, the last n being the first n reversed.
fn williams_row(n: usize, number: u64) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let rows = if n.is_multiple_of(2) { n } else { 2 * n } as u64;
    let r = (number % rows) as usize;
    let first: Vec<usize> = (0..n)
        .map(|j| {
            if j == 0 {
                0
            } else if j % 2 == 1 {
                j.div_ceil(2)
            } else {
                n - j / 2
            }
        })
        .collect();
    let mut row: Vec<usize> = first.iter().map(|&c| (c + r % n) % n).collect();
    if r >= n {
        row.reverse();
    }
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn williams_square_of_4_is_the_textbook_one() {
        let square: Vec<Vec<usize>> = (0..4).map(|r| williams_row(4, r)).collect();
        assert_eq!(
            square,
            vec![
                vec![0, 1, 3, 2],
                vec![1, 2, 0, 3],
                vec![2, 3, 1, 0],
                vec![3, 0, 2, 1]
            ]
        );
    }

    /// Every condition first equally often, and every ordered pair adjacent equally often,
    /// over a whole square (n rows for even n, 2n for odd).
    #[test]
    fn a_williams_square_is_balanced_for_first_place_and_for_carry_over() {
        for n in 1..=7usize {
            let rows = if n.is_multiple_of(2) { n } else { 2 * n };
            let mut first = vec![0; n];
            let mut pairs = vec![vec![0; n]; n];
            for r in 0..rows as u64 {
                let row = williams_row(n, r);
                let mut sorted = row.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "a permutation");
                first[row[0]] += 1;
                for w in row.windows(2) {
                    pairs[w[0]][w[1]] += 1;
                }
            }
            assert!(first.iter().all(|&c| c == rows / n), "n {n}: {first:?}");
            for (a, row) in pairs.iter().enumerate() {
                for (b, &c) in row.iter().enumerate() {
                    let expected = if a == b { 0 } else { rows / n };
                    assert_eq!(c, expected, "n {n}: {a} before {b}");
                }
            }
        }
    }

    #[test]
    fn a_random_order_is_a_permutation_fixed_by_the_seed_and_the_participant() {
        let a = random(6, 3, 9);
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..6).collect::<Vec<_>>());
        assert_eq!(a, random(6, 3, 9));
        let others: Vec<Vec<usize>> = (0..20).map(|p| random(6, p, 9)).collect();
        assert!(
            others.iter().any(|o| *o != a),
            "participants get other orders"
        );
    }
}
