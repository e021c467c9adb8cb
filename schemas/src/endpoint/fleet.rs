//! `P/fleet`: the robots a fleet bridge sees, served by `inhand-bridge` (not the
//! daemon) beside the daemon at prefix P, for `inhand fleet`.

use crate::endpoint::stats::WireInfoRequest;
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::codes::{MAX_ORIGINS};
use crate::endpoint::model::{NAME_BYTES, WireName, read_name};
use crate::header::{ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::CatalogSize;

/// One robot of the fleet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.FleetPeer.v1")]
#[repr(C)]
pub struct WireFleetPeer {
    /// Its origin id, high 64 bits.
    pub origin_hi: u64,
    /// Low 64 bits.
    pub origin_lo: u64,
    /// The last sequence number of its latest export the bridge received.
    pub published_last: u64,
    /// When the bridge last heard from it, ns since the Unix epoch.
    pub seen_unix_ns: u64,
    /// 1 while its liveliness token is present, else 0.
    pub present: u32,
    /// 1 for this robot itself, else 0.
    pub own: u32,
    /// Its robot name, UTF-8, zero-padded.
    pub name: WireName,
}

/// The robots a bridge sees, by origin id (this robot first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.FleetResponse.v1")]
#[repr(C)]
pub struct WireFleetResponse {
    /// Sequence, generation (the daemon's, as the bridge last read it), status.
    pub header: ResponseHeader,
    /// Entries used.
    pub count: u32,
    /// Robots seen in all (more than `count` when beyond [`MAX_ORIGINS`]).
    pub total: u32,
    /// The first `count`.
    pub peers: [WireFleetPeer; MAX_ORIGINS],
}

headed!(WireResponse, ResponseHeader: WireFleetResponse);

/// The fleet as a bridge sees it.
#[derive(Debug, Clone, Copy)]
pub struct FleetEndpoint;

impl Endpoint for FleetEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireFleetPeer { origin_hi, origin_lo, published_last, seen_unix_ns, present, own, name }),
            crate::wire_layout!(WireFleetResponse { header, count, total, peers }),
        ]
    }
    type Request = WireInfoRequest;
    type Response = WireFleetResponse;
    const SUFFIX: &'static str = "fleet";
    const KIND: u32 = 12;
    const NAME: &'static str = "fleet";
    fn max_clients(_: ServiceSettings) -> usize {
        8
    }
}

/// One robot of the fleet, as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FleetPeer {
    /// Its origin id.
    pub origin: u128,
    /// Its robot name.
    pub name: String,
    /// The last sequence number of its latest export received.
    pub published_last: u64,
    /// When last heard from, ns since the epoch (0: never).
    pub seen_unix_ns: u64,
    /// Its liveliness token is present.
    pub present: bool,
    /// This robot itself.
    pub own: bool,
}

/// Writes a robot name, cut at a character boundary to fit.
pub fn write_robot_name(out: &mut WireName, name: &str) {
    let mut end = name.len().min(NAME_BYTES);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    out[..end].copy_from_slice(&name.as_bytes()[..end]);
}

impl Call for FleetEndpoint {
    type Args<'a> = ();
    type Output = Vec<FleetPeer>;

    fn fill(_: &(), _: &mut WireInfoRequest) {}

    fn read(_: &(), r: &WireFleetResponse) -> Result<Vec<FleetPeer>, BadResponse> {
        let count = r.count as usize;
        if count > MAX_ORIGINS || (r.total as usize) < count {
            return Err(BadResponse("fleet list out of range"));
        }
        r.peers[..count]
            .iter()
            .map(|p| {
                if p.present > 1 || p.own > 1 {
                    return Err(BadResponse("fleet flag not 0 or 1"));
                }
                let name = read_name(&p.name)?;
                Ok(FleetPeer {
                    origin: (u128::from(p.origin_hi) << 64) | u128::from(p.origin_lo),
                    name,
                    published_last: p.published_last,
                    seen_unix_ns: p.seen_unix_ns,
                    present: p.present == 1,
                    own: p.own == 1,
                })
            })
            .collect()
    }

    fn refusal(_: &(), rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::Contract(rejection)
    }
}
