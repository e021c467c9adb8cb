//! `P/fleet` beside the daemon: the fleet as this bridge sees it, for `inhand fleet`
//! (served on its own thread and iceoryx2 node; answered from the shared view).

use crate::fleet::SharedView;
use inhand_schemas::services::{self, ServiceSettings};
use inhand_schemas::{
    FleetEndpoint, MAX_ORIGINS, ResponseHeader, WireFleetPeer, WireFleetResponse, WireResponse as _,
    endpoint::stats, sample, write_robot_name,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Starts serving `P/fleet` until `stop` is set.
pub fn spawn(
    prefix: String,
    view: SharedView,
    stop: Arc<AtomicBool>,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new().name("bridge-fleet".into()).spawn(move || {
        let node = match services::create_node(&format!("inhand-bridge-{}", std::process::id())) {
            Ok(n) => n,
            Err(e) => return tracing::error!(error = %e, "cannot serve P/fleet: no iceoryx2 node"),
        };
        let port = match services::open_or_create::<FleetEndpoint>(&node, &prefix, ServiceSettings::default())
            .map_err(|e| e.to_string())
            .and_then(|s| s.server_builder().create().map_err(|e| format!("{e:?}")))
        {
            Ok(p) => p,
            Err(e) => return tracing::error!(error = %e, prefix, "cannot serve P/fleet (another bridge on this prefix?)"),
        };
        while !stop.load(Ordering::Relaxed) {
            while let Ok(Some(active)) = port.receive() {
                let request = *active.payload();
                let _ = sample::respond(&active, |out| fill(&request, &view, out));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    })
}

fn fill(request: &inhand_schemas::WireInfoRequest, view: &SharedView, out: &mut WireFleetResponse) {
    let view = view.lock().unwrap_or_else(|p| p.into_inner());
    *out.header_mut() = ResponseHeader::ok(request.header.sequence, view.generation);
    if let Err(rejection) = stats::decode(request) {
        return rejection.write(out.header_mut());
    }
    let own = view.own.iter().map(|(o, p)| (*o, p, true));
    let rows: Vec<_> = own
        .chain(view.peers.iter().map(|(o, p)| (*o, p, false)))
        .collect();
    out.total = rows.len() as u32;
    out.count = rows.len().min(MAX_ORIGINS) as u32;
    for (slot, (origin, peer, is_own)) in out.peers.iter_mut().zip(rows) {
        *slot = WireFleetPeer {
            origin_hi: (origin >> 64) as u64,
            origin_lo: origin as u64,
            published_last: peer.published_last,
            seen_unix_ns: peer.seen_unix_ns,
            present: u32::from(peer.present),
            own: u32::from(is_own),
            name: [0; inhand_schemas::NAME_BYTES],
        };
        write_robot_name(&mut slot.name, &peer.name);
    }
}
