//! The echo server: every endpoint answered with a response of the right shape and no
//! planning, busy-polling: the floor of a request/response over iceoryx2.

use inhand_cli::output::Failure;
use inhand_policies::Planner;
use inhand_schemas::services::{self, Ipc, ServiceSettings};
use inhand_schemas::*;

type Port<E> =
    iceoryx2::port::server::Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

fn echo<E: Endpoint>(port: &Port<E>, mut fill: impl FnMut(&E::Request, &mut E::Response)) -> bool {
    let mut any = false;
    while let Ok(Some(active)) = port.receive() {
        let request = *active.payload();
        let _ = sample::respond(&active, |out: &mut E::Response| {
            out.header_mut().sequence = request.header().sequence;
            out.header_mut().generation = 1;
            fill(&request, out);
        });
        any = true;
    }
    any
}

/// Serves every endpoint at `prefix` with answers of the right shape and no planning,
/// busy-polling (it reports serving mode spin, so clients do not wake it).
pub fn serve_echo(prefix: &str) -> Result<(), Failure> {
    let node = services::create_node("inhand-echo").map_err(|e| Failure::other(e.to_string()))?;
    let settings = ServiceSettings::default();
    macro_rules! port {
        ($e:ty) => {
            services::open_or_create::<$e>(&node, prefix, settings)
                .map_err(|e| Failure::other(e.to_string()))?
                .server_builder()
                .create()
                .map_err(|e| Failure::other(format!("{e:?}")))?
        };
    }
    let (plan, rank, classify, stats) = (
        port!(PlanEndpoint),
        port!(RankEndpoint),
        port!(ClassifyEndpoint),
        port!(StatsEndpoint),
    );
    // Clients open every endpoint at connect, so all must exist.
    let (outcome, model) = (port!(OutcomeEndpoint), port!(ModelEndpoint));
    let (demonstration, demonstrations) = (port!(DemonstrationEndpoint), port!(DemonstrationsEndpoint));
    let imports = port!(ImportsEndpoint);
    let posed = port!(PosedPlanEndpoint);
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
        let mut any = echo::<PlanEndpoint>(&plan, |r, out| {
            out.plan_count = if r.alternatives > 0 {
                r.alternatives.min(1)
            } else {
                1
            }
        });
        any |= echo::<RankEndpoint>(&rank, |r, out| {
            out.count = r.candidate_count.min(MAX_CANDIDATES as u32);
            for (i, slot) in out.ranked.iter_mut().take(out.count as usize).enumerate() {
                slot.request_index = i as u32;
            }
        });
        any |= echo::<ClassifyEndpoint>(&classify, |_, out| out.class_count = 9);
        any |= echo::<OutcomeEndpoint>(&outcome, |_, _| {});
        any |= echo::<ModelEndpoint>(&model, |_, out| out.grasp_count = GRASPS as u32);
        any |= echo::<DemonstrationEndpoint>(&demonstration, |r, out| {
            out.transitions = r.grasp_count.saturating_sub(1)
        });
        any |= echo::<DemonstrationsEndpoint>(&demonstrations, |r, out| {
            out.object = r.object;
            out.grasp_count = GRASPS as u32;
            out.policy_prior_weight = inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT;
        });
        any |= echo::<ImportsEndpoint>(&imports, |_, _| {});
        any |= echo::<PosedPlanEndpoint>(&posed, |_, out| {
            out.pose_classes = 1;
            out.from_pose = 1;
        });
        any |= echo::<StatsEndpoint>(&stats, |_, out| {
            out.serving_mode = serving_mode::SPIN;
            out.catalog_fingerprint = catalog;
        });
        if !any {
            std::hint::spin_loop();
        }
    }
    Ok(())
}
