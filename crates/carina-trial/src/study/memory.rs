//! The process's memory, from `/proc/self/status` (Linux; `None` elsewhere).

/// Resident set size now and its peak so far (MiB).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Memory {
    /// `VmRSS`: resident now (MiB).
    pub rss_mib: f64,
    /// `VmHWM`: the peak resident size of the process so far (MiB).
    pub peak_rss_mib: f64,
}

/// The process's memory now.
pub fn now() -> Option<Memory> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse(&status)
}

fn parse(status: &str) -> Option<Memory> {
    let kib = |key: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(key))?;
        line[key.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()
    };
    Some(Memory {
        rss_mib: kib("VmRSS:")? / 1024.0,
        peak_rss_mib: kib("VmHWM:")? / 1024.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_status_fields() {
        let m = parse("Name:\tx\nVmHWM:\t  204800 kB\nVmRSS:\t  102400 kB\n").unwrap();
        assert_eq!(m.rss_mib, 100.0);
        assert_eq!(m.peak_rss_mib, 200.0);
        assert!(parse("Name: x\n").is_none());
        if cfg!(target_os = "linux") {
            let m = now().unwrap();
            assert!(m.rss_mib > 0.0 && m.peak_rss_mib >= m.rss_mib);
        }
    }
}
