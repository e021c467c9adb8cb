//! `P/imports`: the other robots whose counts this daemon holds, with the last
//! sequence number imported from each and when (its request carries nothing but a
//! header, as the stats' does).

use crate::endpoint::stats::WireInfoRequest;
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::codes::{MAX_ORIGINS};
use crate::header::{ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::CatalogSize;

/// One robot imported from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ImportedOrigin.v1")]
#[repr(C)]
pub struct WireImportedOrigin {
    /// Its origin id, high 64 bits.
    pub origin_hi: u64,
    /// Low 64 bits.
    pub origin_lo: u64,
    /// The last sequence number of its log imported.
    pub last: u64,
    /// When it was last imported, ns since the Unix epoch; 0 when before this start of
    /// the daemon (recovered from the log, which keeps no times).
    pub imported_unix_ns: u64,
    /// Its trials counted in this model, in total.
    pub attempts: u64,
    /// Transitions it has counts for.
    pub transitions: u32,
    /// 0.
    pub _reserved: u32,
}

/// The robots imported from, by origin id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ImportsResponse.v1")]
#[repr(C)]
pub struct WireImportsResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Entries used.
    pub count: u32,
    /// Robots imported from in all (more than `count` when beyond [`MAX_ORIGINS`]).
    pub total: u32,
    /// The first `count`, by origin id.
    pub origins: [WireImportedOrigin; MAX_ORIGINS],
}

headed!(WireResponse, ResponseHeader: WireImportsResponse);

/// The robots imported from.
#[derive(Debug, Clone, Copy)]
pub struct ImportsEndpoint;

impl Endpoint for ImportsEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireImportedOrigin { origin_hi, origin_lo, last, imported_unix_ns, attempts, transitions, _reserved }),
            crate::wire_layout!(WireImportsResponse { header, count, total, origins }),
        ]
    }
    type Request = WireInfoRequest;
    type Response = WireImportsResponse;
    const SUFFIX: &'static str = "imports";
    const KIND: u32 = 10;
    const NAME: &'static str = "imports";
}

/// One robot imported from, as read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImportedOrigin {
    /// Its origin id.
    pub origin: u128,
    /// The last sequence number imported.
    pub last: u64,
    /// When last imported (ns since the epoch), `None` before this start of the daemon.
    pub imported_unix_ns: Option<u64>,
    /// Its trials counted.
    pub attempts: u64,
    /// Transitions it has counts for.
    pub transitions: u32,
}

/// The robots imported from, by origin id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Imports {
    count: usize,
    total: usize,
    origins: [ImportedOrigin; MAX_ORIGINS],
}

impl Imports {
    /// The robots listed, by origin id.
    pub fn origins(&self) -> &[ImportedOrigin] {
        &self.origins[..self.count]
    }

    /// Robots imported from in all (more than listed when beyond [`MAX_ORIGINS`]).
    pub fn total(&self) -> usize {
        self.total
    }
}

/// Writes the list (the first [`MAX_ORIGINS`] of `origins`, which is sorted by id).
///
/// # Real-time
/// No allocation.
pub fn write_imports(origins: &[WireImportedOrigin], out: &mut WireImportsResponse) {
    let n = origins.len().min(MAX_ORIGINS);
    out.origins[..n].copy_from_slice(&origins[..n]);
    out.count = n as u32;
    out.total = u32::try_from(origins.len()).unwrap_or(u32::MAX);
}

impl Call for ImportsEndpoint {
    type Args<'a> = ();
    type Output = Imports;

    fn fill(_: &(), _: &mut WireInfoRequest) {}

    fn read(_: &(), r: &WireImportsResponse) -> Result<Imports, BadResponse> {
        let count = r.count as usize;
        if count > MAX_ORIGINS || (r.total as usize) < count {
            return Err(BadResponse("imports list out of range"));
        }
        let mut out = Imports {
            count,
            total: r.total as usize,
            origins: [ImportedOrigin {
                origin: 0,
                last: 0,
                imported_unix_ns: None,
                attempts: 0,
                transitions: 0,
            }; MAX_ORIGINS],
        };
        for (slot, w) in out.origins.iter_mut().zip(&r.origins[..count]) {
            let origin = (u128::from(w.origin_hi) << 64) | u128::from(w.origin_lo);
            if origin == 0 {
                return Err(BadResponse("imports list names origin 0"));
            }
            *slot = ImportedOrigin {
                origin,
                last: w.last,
                imported_unix_ns: (w.imported_unix_ns > 0).then_some(w.imported_unix_ns),
                attempts: w.attempts,
                transitions: w.transitions,
            };
        }
        Ok(out)
    }

    fn refusal(_: &(), rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::Contract(rejection)
    }
}
