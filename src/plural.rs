//! Counts in messages: `1 warning`, `2 warnings`, `0 warnings`.

use std::fmt::Display;

/// `n` and `noun`, with an `s` unless `n` is 1: `count(1, "frame")` is `1 frame`.
pub fn count<N: Copy + Display + PartialEq + From<u8>>(n: N, noun: &str) -> String {
    format!("{n} {}", self::noun(n, noun))
}

/// `noun`, with an `s` unless `n` is 1 (for a count written elsewhere).
pub fn noun<N: PartialEq + From<u8>>(n: N, noun: &str) -> String {
    match n == N::from(1) {
        true => noun.to_string(),
        false => format!("{noun}s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(count(0, "warning"), "0 warnings");
        assert_eq!(count(1, "warning"), "1 warning");
        assert_eq!(count(2, "free DOF"), "2 free DOFs");
        assert_eq!(noun(1, "step"), "step");
        assert_eq!(noun(3, "step"), "steps");
    }
}
