//! Work split over the machine's cores, for the loaders: a clip's frames are independent of each other,
//! and reading and retargeting a long take is most of `mimesis run`'s time outside the simulation.
//! The result is the same whatever the number of cores: each item is computed alone, in order.

/// `f(0), f(1), …, f(n − 1)`, the range cut into one contiguous run per core (none shorter than
/// `least`, so a short clip is not worth a thread).
pub fn map<T: Send>(n: usize, least: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let runs = cores.min(n / least.max(1)).max(1);
    if runs == 1 {
        return (0..n).map(f).collect();
    }
    let per = n.div_ceil(runs);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..runs)
            .map(|k| s.spawn(move || (k * per..((k + 1) * per).min(n)).map(f).collect::<Vec<T>>()))
            .collect();
        let mut out = Vec::with_capacity(n);
        for h in handles {
            match h.join() {
                Ok(part) => out.extend(part),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_items_come_in_order_whatever_the_split() {
        for n in [0, 1, 5, 100, 1001] {
            for least in [1, 7, 2000] {
                let v = map(n, least, |i| i * i);
                assert_eq!(v, (0..n).map(|i| i * i).collect::<Vec<_>>(), "{n} {least}");
            }
        }
    }
}
