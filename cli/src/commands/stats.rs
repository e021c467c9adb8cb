//! `inhand stats`: the daemon's counters, latencies, learner and model.

use crate::backend::Backend;
use crate::output::Failure;
use indexmap::IndexMap;
use inhand_schemas::{ImportedOrigin, WirePercentiles, WireStatsResponse, kind, serving_mode, status};
use serde::Serialize;
use std::fmt;

/// The daemon's statistics, its current generation and the robots it imported from.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    generation: u64,
    stats: WireStatsResponse,
    imports: Vec<ImportedOrigin>,
}

/// One robot imported from, as printed.
#[derive(Serialize)]
struct ImportRow {
    origin: String,
    last_sequence: u64,
    /// ns since the epoch; null when imported before this start of the daemon.
    imported_unix_ns: Option<u64>,
    attempts: u64,
    transitions: u32,
}

impl From<&ImportedOrigin> for ImportRow {
    fn from(o: &ImportedOrigin) -> ImportRow {
        ImportRow {
            origin: format!("{:032x}", o.origin),
            last_sequence: o.last,
            imported_unix_ns: o.imported_unix_ns,
            attempts: o.attempts,
            transitions: o.transitions,
        }
    }
}

/// How long ago `unix_ns` was, for people: "12.3 s ago".
pub fn ago(unix_ns: u64) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    format!("{:.1} s ago", now.saturating_sub(unix_ns) as f64 / 1e9)
}

#[derive(Serialize)]
struct Latency {
    p50_us: f64,
    p90_us: f64,
    p99_us: f64,
    p999_us: f64,
    max_us: f64,
}

impl From<&WirePercentiles> for Latency {
    fn from(l: &WirePercentiles) -> Latency {
        let us = |ns: u64| ns as f64 / 1000.0;
        Latency {
            p50_us: us(l.p50_ns),
            p90_us: us(l.p90_ns),
            p99_us: us(l.p99_ns),
            p999_us: us(l.p999_ns),
            max_us: us(l.max_ns),
        }
    }
}

#[derive(Serialize)]
struct StatsDocument {
    generation: u64,
    uptime_s: f64,
    pid: u32,
    serving_mode: &'static str,
    requests: IndexMap<&'static str, IndexMap<&'static str, u64>>,
    latency: IndexMap<&'static str, Latency>,
    events_folded: u64,
    last_sequence: u64,
    queue_depth: u32,
    queue_capacity: u32,
    model_fingerprint: String,
    horizon: u32,
    objects: u32,
    prior_weight: f64,
    hot_path_allocations: u64,
    transport_allocations: u64,
    imports: Vec<ImportRow>,
}

impl Stats {
    fn mode(&self) -> &'static str {
        match self.stats.serving_mode {
            serving_mode::SPIN => "spin",
            serving_mode::EVENT => "event",
            _ => "adaptive",
        }
    }

    /// (kind, requests per status) in kind order.
    fn kinds(&self) -> impl Iterator<Item = (u32, &[u64; status::COUNT])> + '_ {
        (0..kind::COUNT as u32).zip(self.stats.requests.iter())
    }
}

impl Serialize for Stats {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let s = &self.stats;
        StatsDocument {
            generation: self.generation,
            uptime_s: s.uptime_ns as f64 / 1e9,
            pid: s.pid,
            serving_mode: self.mode(),
            requests: self
                .kinds()
                .map(|(k, by_status)| {
                    let counts = (0..status::COUNT as u32)
                        .zip(by_status.iter())
                        .map(|(code, &n)| (status::name(code), n))
                        .collect();
                    (kind::name(k), counts)
                })
                .collect(),
            latency: (0..kind::COUNT as u32)
                .zip(s.latency.iter())
                .map(|(k, l)| (kind::name(k), Latency::from(l)))
                .collect(),
            events_folded: s.events_folded,
            last_sequence: s.last_sequence,
            queue_depth: s.queue_depth,
            queue_capacity: s.queue_capacity,
            model_fingerprint: format!("{:016x}", s.model_fingerprint),
            horizon: s.horizon,
            objects: s.object_count,
            prior_weight: s.prior_weight,
            hot_path_allocations: s.hot_path_allocations,
            transport_allocations: s.transport_allocations,
            imports: self.imports.iter().map(ImportRow::from).collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.stats;
        writeln!(
            f,
            "inhandd pid {} ({}), up {:.1} s, model generation {}, fingerprint {:016x}",
            s.pid,
            self.mode(),
            s.uptime_ns as f64 / 1e9,
            self.generation,
            s.model_fingerprint
        )?;
        writeln!(
            f,
            "events folded {}, learner queue {}/{}",
            s.events_folded, s.queue_depth, s.queue_capacity
        )?;
        writeln!(
            f,
            "{:<14} {:>8} {:>8} {:>9} {:>9} {:>9}",
            "kind", "ok", "errors", "p50 us", "p99 us", "max us"
        )?;
        for (k, by_status) in self.kinds() {
            let ok = by_status[status::OK as usize];
            let all: u64 = by_status.iter().sum();
            let l = Latency::from(&s.latency[k as usize]);
            writeln!(
                f,
                "{:<14} {:>8} {:>8} {:>9.1} {:>9.1} {:>9.1}",
                kind::name(k),
                ok,
                all - ok,
                l.p50_us,
                l.p99_us,
                l.max_us
            )?;
        }
        if self.imports.is_empty() {
            return writeln!(f, "imported from no other robot");
        }
        writeln!(f, "imported from {} robots:", self.imports.len())?;
        writeln!(
            f,
            "{:<32} {:>10} {:>10} {:>11}  when",
            "origin", "last seq", "attempts", "transitions"
        )?;
        for o in &self.imports {
            let when = o
                .imported_unix_ns
                .map_or_else(|| "before this start".to_string(), ago);
            writeln!(
                f,
                "{:032x} {:>10} {:>10} {:>11}  {when}",
                o.origin, o.last, o.attempts, o.transitions
            )?;
        }
        Ok(())
    }
}

impl Stats {
    /// The model generation the daemon served.
    pub fn generation(&self) -> u64 {
        self.generation
    }
}

/// `inhand stats`: the daemon's statistics and imports.
pub fn run(backend: &mut Backend) -> Result<Stats, Failure> {
    let (generation, stats) = backend.stats()?;
    let imports = backend.imports()?;
    Ok(Stats {
        generation,
        stats,
        imports,
    })
}
