//! The explorer's per-frame and per-plan lists are bounded (issue 25.8: a long session stays
//! bounded): each keeps its newest entries only.

/// Appends `value` to `list` and, once `list` holds `2 · max` entries, drops all but the newest
/// `max` (so `list` holds at most `2 · max` and always the newest `max`; the drop is amortized
/// over `max` pushes).
pub fn push<T>(list: &mut Vec<T>, value: T, max: usize) {
    list.push(value);
    trim(list, max);
}

/// Drops all but the newest `max` entries of `list` once it holds `2 · max` or more.
pub fn trim<T>(list: &mut Vec<T>, max: usize) {
    let max = max.max(1);
    if list.len() >= 2 * max {
        list.drain(..list.len() - max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bounded_list_keeps_the_newest_and_never_twice_its_bound() {
        let mut v = Vec::new();
        for i in 0..1000_usize {
            push(&mut v, i, 10);
            assert!(v.len() < 20, "{} entries after {i}", v.len());
            assert_eq!(v.last(), Some(&i));
            // The newest ten are always there, in order.
            let from = (i + 1).saturating_sub(10);
            assert!(v.ends_with(&(from..=i).collect::<Vec<_>>()), "{v:?}");
        }
    }
}
