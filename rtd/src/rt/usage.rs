//! Page faults and context switches of the loop thread, read from another thread.
//!
//! `getrusage(RUSAGE_THREAD)` reports only the calling thread, and calling it on the loop
//! thread would be one more syscall between deadlines. So the loop publishes its thread id once
//! (before arming) and a non-RT thread reads `/proc/self/task/<tid>/stat` (minflt, majflt:
//! fields 10 and 12) and `/proc/self/task/<tid>/status` (`nonvoluntary_ctxt_switches`,
//! `voluntary_ctxt_switches`), the same counters getrusage returns (ru_minflt, ru_majflt,
//! ru_nivcsw, ru_nvcsw).

/// The calling thread's kernel thread id.
pub fn gettid() -> i32 {
    // SAFETY: gettid has no preconditions.
    unsafe { libc::gettid() }
}

/// Counters of one thread (as `getrusage(RUSAGE_THREAD)` would return them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct ThreadUsage {
    pub minor_faults: u64,
    pub major_faults: u64,
    pub voluntary_switches: u64,
    pub involuntary_switches: u64,
}

impl ThreadUsage {
    /// The counts accumulated since `earlier`.
    pub fn since(&self, earlier: &ThreadUsage) -> ThreadUsage {
        ThreadUsage {
            minor_faults: self.minor_faults.saturating_sub(earlier.minor_faults),
            major_faults: self.major_faults.saturating_sub(earlier.major_faults),
            voluntary_switches: self
                .voluntary_switches
                .saturating_sub(earlier.voluntary_switches),
            involuntary_switches: self
                .involuntary_switches
                .saturating_sub(earlier.involuntary_switches),
        }
    }
}

/// Parses the `stat` line of a task: fields after the `(comm)` (which may hold spaces).
pub fn parse_stat(text: &str) -> Option<(u64, u64)> {
    let rest = &text[text.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // rest starts at field 3 (state): minflt is field 10 → index 7, majflt field 12 → index 9.
    Some((f.get(7)?.parse().ok()?, f.get(9)?.parse().ok()?))
}

fn status_field(text: &str, key: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':')?.trim().parse().ok())
}

/// Reads the counters of thread `tid` of this process; `None` if it has exited.
pub fn thread_usage(tid: i32) -> Option<ThreadUsage> {
    let stat = std::fs::read_to_string(format!("/proc/self/task/{tid}/stat")).ok()?;
    let status = std::fs::read_to_string(format!("/proc/self/task/{tid}/status")).ok()?;
    let (minor_faults, major_faults) = parse_stat(&stat)?;
    Some(ThreadUsage {
        minor_faults,
        major_faults,
        voluntary_switches: status_field(&status, "voluntary_ctxt_switches")?,
        involuntary_switches: status_field(&status, "nonvoluntary_ctxt_switches")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_counters_match_getrusage_of_the_same_thread() {
        // Fault in 64 fresh pages on this thread, then compare both views.
        let mut v = vec![0u8; 64 * 4096];
        for i in (0..v.len()).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: out-parameter we own.
        unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut ru) };
        let u = thread_usage(gettid()).unwrap();
        // Reading /proc itself may fault a few pages in between: allow a small difference.
        assert!(
            (u.minor_faults as i64 - ru.ru_minflt).abs() < 64,
            "{u:?} vs {}",
            ru.ru_minflt
        );
        assert!(u.minor_faults >= 64);
        assert!(u.involuntary_switches as i64 >= ru.ru_nivcsw);
    }

    #[test]
    fn stat_parsing_survives_spaces_in_the_name() {
        let line = "123 (rtd loop) S 1 2 3 4 5 6 77 8 99 10 11 12";
        assert_eq!(parse_stat(line), Some((77, 99)));
    }
}
