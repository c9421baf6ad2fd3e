//! A sequence of weights cut into contiguous runs of about equal sum.

/// The boundaries b_0 = 0 < b_1 < ... < b_n = `weights.len()` of `n` runs
/// of at least `min_width` items each: b_i is the item edge whose prefix
/// sum lies nearest i / n of the total, within what the neighbours' widths
/// leave. Unconstrained, each boundary is at most half an item's weight
/// from its target, so every run's sum lies within the heaviest item of
/// the mean.
///
/// Needs `n >= 1` and `n * min_width <= weights.len()`.
pub(crate) fn balanced(weights: &[f64], n: usize, min_width: usize) -> Vec<usize> {
    let k = weights.len();
    debug_assert!(n >= 1 && n * min_width.max(1) <= k);
    let width = min_width.max(1);
    let mut prefix = Vec::with_capacity(k + 1);
    prefix.push(0.0);
    for w in weights {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + w);
    }
    let total = prefix[k];
    let mut bounds = vec![0];
    for i in 1..n {
        let lo = bounds[i - 1] + width;
        let hi = k - (n - i) * width;
        let target = total * i as f64 / n as f64;
        // the first edge at or past the target, and the one before it
        let at = prefix.partition_point(|&p| p < target).clamp(lo, hi);
        let before = at.saturating_sub(1).max(lo);
        let pick = if (prefix[before] - target).abs() <= (prefix[at] - target).abs() {
            before
        } else {
            at
        };
        bounds.push(pick);
    }
    bounds.push(k);
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_weights_split_evenly() {
        assert_eq!(balanced(&[1.0; 12], 4, 2), vec![0, 3, 6, 9, 12]);
        assert_eq!(balanced(&[1.0; 12], 1, 2), vec![0, 12]);
    }

    #[test]
    fn the_minimum_width_holds_against_a_heavy_end() {
        let mut w = vec![1.0; 10];
        w[0] = 100.0;
        let b = balanced(&w, 5, 2);
        assert_eq!(b, vec![0, 2, 4, 6, 8, 10]);
    }

    #[test]
    fn each_run_lies_within_the_heaviest_item_of_the_mean() {
        let w: Vec<f64> = (0..101).map(|i| 1.0 + (i % 7) as f64 * 0.3).collect();
        let total: f64 = w.iter().sum();
        let heaviest = w.iter().copied().fold(0.0, f64::max);
        for n in [2, 3, 7, 16, 33] {
            let b = balanced(&w, n, 2);
            for r in b.windows(2) {
                let sum: f64 = w[r[0]..r[1]].iter().sum();
                assert!(
                    (sum - total / n as f64).abs() <= heaviest + 1e-9,
                    "n {n}: run {r:?} sums to {sum}, mean {}",
                    total / n as f64
                );
            }
        }
    }
}
