//! The echo server: every request-thread and event endpoint of the contract's list
//! answered with a response of the right shape and no planning, busy-polling: the
//! floor of a request/response over iceoryx2. The rows it is measured on (plan,
//! replan, alternatives, rank, classify) and the stats a client reads at connect get
//! answers a client accepts; any other endpoint, OK and zeroed.

use inhand_cli::output::Failure;
use inhand_policies::Planner;
use inhand_schemas::services::{self, Ipc, ServiceSettings};
use inhand_schemas::*;
use std::any::Any;

type Port<E> =
    iceoryx2::port::server::Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// The answer of the queries the bench measures, by their payload types.
fn fill<E: Endpoint>(request: &E::Request, out: &mut E::Response, catalog: u64) {
    let (request, out): (&dyn Any, &mut dyn Any) = (request, out);
    if let (Some(r), Some(out)) = (
        request.downcast_ref::<WirePlanRequest>(),
        out.downcast_mut::<WirePlanResponse>(),
    ) {
        out.plan_count = if r.alternatives > 0 {
            r.alternatives.min(1)
        } else {
            1
        };
    } else if let (Some(r), Some(out)) = (
        request.downcast_ref::<WireRankRequest>(),
        out.downcast_mut::<WireRankResponse>(),
    ) {
        out.count = r.candidate_count.min(MAX_CANDIDATES as u32);
        for (i, slot) in out.ranked.iter_mut().take(out.count as usize).enumerate() {
            slot.request_index = i as u32;
        }
    } else if let Some(out) = out.downcast_mut::<WireClassifyResponse>() {
        out.class_count = 9;
    } else if let Some(out) = out.downcast_mut::<WireStatsResponse>() {
        out.serving_mode = serving_mode::SPIN;
        out.catalog_fingerprint = catalog;
    } else if let Some(out) = out.downcast_mut::<WirePosedPlanResponse>() {
        out.pose_classes = 1;
        out.from_pose = 1;
    }
}

fn echo<E: Endpoint>(port: &Port<E>, catalog: u64) -> bool {
    let mut any = false;
    while let Ok(Some(active)) = port.receive() {
        let request = *active.payload();
        let _ = sample::respond(&active, |out: &mut E::Response| {
            out.header_mut().sequence = request.header().sequence;
            out.header_mut().generation = 1;
            fill::<E>(&request, out, catalog);
        });
        any = true;
    }
    any
}

fn open<E: Endpoint>(node: &iceoryx2::node::Node<Ipc>, prefix: &str) -> Result<Port<E>, Failure> {
    services::open_or_create::<E>(node, prefix, ServiceSettings::default())
        .map_err(|e| Failure::other(e.to_string()))?
        .server_builder()
        .create()
        .map_err(|e| Failure::other(format!("{e:?}")))
}

macro_rules! echo_ports {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        /// The endpoints a client opens at connect.
        struct Ports {
            $($r: Port<$rt>,)*
            $($e: Port<$et>,)*
        }

        impl Ports {
            fn open(node: &iceoryx2::node::Node<Ipc>, prefix: &str) -> Result<Ports, Failure> {
                Ok(Ports {
                    $($r: open::<$rt>(node, prefix)?,)*
                    $($e: open::<$et>(node, prefix)?,)*
                })
            }

            fn serve(&self, catalog: u64) -> bool {
                let mut any = false;
                $(any |= echo::<$rt>(&self.$r, catalog);)*
                $(any |= echo::<$et>(&self.$e, catalog);)*
                any
            }
        }
    };
}
inhand_schemas::for_each_endpoint!(echo_ports);

/// Serves every endpoint at `prefix` with answers of the right shape and no planning,
/// busy-polling (it reports serving mode spin, so clients do not wake it).
pub fn serve_echo(prefix: &str) -> Result<(), Failure> {
    let node = services::create_node("inhand-echo").map_err(|e| Failure::other(e.to_string()))?;
    let settings = ServiceSettings::default();
    let ports = Ports::open(&node, prefix)?;
    let _wake = services::wake_service(&node, prefix, services::Wake::Server, settings);
    let _wake_client = services::wake_service(&node, prefix, services::Wake::Client, settings);
    let catalog = Planner::shipped().catalog_fingerprint();
    // SIGTERM or SIGINT ends the loop, so the ports and services are dropped.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, std::sync::Arc::clone(&stop))
            .map_err(|e| Failure::other(format!("installing the signal handler: {e}")))?;
    }
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        if !ports.serve(catalog) {
            std::hint::spin_loop();
        }
    }
    Ok(())
}
