//! The Unix-socket baseline: what one would otherwise write. A stream socket with
//! blocking reads and a thread per connection, answering with the daemon's own
//! handlers, so the difference to shared memory is the transport.

use crate::measure::{candidates, measure, mix};
use hdrhistogram::Histogram;
use inhand_cli::output::Failure;
use inhand_daemon::Generation;
use inhand_daemon::handlers::{Workspace, answer_classify, answer_plan, answer_rank};
use inhand_policies::Planner;
use inhand_schemas::{
    RequestHeader, ResponseHeader, WireCandidate, WireClassifyRequest, WireClassifyResponse, WirePlanRequest,
    WirePlanResponse, WireRankRequest, WireRankResponse, status,
};
use inhand_state::Ledger;
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::sync::Arc;

const UDS_PLAN: u8 = 0;
const UDS_RANK: u8 = 1;
const UDS_CLASSIFY: u8 = 2;

/// Serves plan, rank and classify over a Unix stream socket with blocking reads, a
/// thread per connection, answering with the daemon's own handlers.
pub fn serve_uds(path: &str) -> Result<(), Failure> {
    let _ = std::fs::remove_file(path);
    let listener = UnixListener::bind(path).map_err(|e| Failure::other(format!("binding {path}: {e}")))?;
    let planner = Planner::shipped();
    let posed = inhand_policies::PosedModels::build(
        &planner,
        inhand_policies::PoseCatalog::shipped(planner.objects()),
        inhand_policies::HandProfile::default_hand(planner.taxonomy()),
    );
    let generation = Arc::new(Generation::new(
        1,
        planner,
        posed,
        &Ledger::default(),
        &Default::default(),
    ));
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        let generation = generation.clone();
        std::thread::spawn(move || {
            let mut work = Workspace::new();
            let (mut plan_rq, mut plan_rs) = (
                bytemuck::zeroed_box::<WirePlanRequest>(),
                bytemuck::zeroed_box::<WirePlanResponse>(),
            );
            let (mut rank_rq, mut rank_rs) = (
                bytemuck::zeroed_box::<WireRankRequest>(),
                bytemuck::zeroed_box::<WireRankResponse>(),
            );
            let (mut cls_rq, mut cls_rs) = (
                bytemuck::zeroed_box::<WireClassifyRequest>(),
                bytemuck::zeroed_box::<WireClassifyResponse>(),
            );
            let mut kind = [0u8; 1];
            while stream.read_exact(&mut kind).is_ok() {
                let ok = match kind[0] {
                    UDS_PLAN => {
                        stream.read_exact(bytemuck::bytes_of_mut(&mut *plan_rq)).is_ok() && {
                            *plan_rs = bytemuck::Zeroable::zeroed();
                            plan_rs.header = ResponseHeader::ok(plan_rq.header.sequence, 1);
                            answer_plan(&plan_rq, &generation, &mut work, &mut plan_rs);
                            stream.write_all(bytemuck::bytes_of(&*plan_rs)).is_ok()
                        }
                    }
                    UDS_RANK => {
                        stream.read_exact(bytemuck::bytes_of_mut(&mut *rank_rq)).is_ok() && {
                            *rank_rs = bytemuck::Zeroable::zeroed();
                            rank_rs.header = ResponseHeader::ok(rank_rq.header.sequence, 1);
                            answer_rank(&rank_rq, &generation, &mut work, &mut rank_rs);
                            stream.write_all(bytemuck::bytes_of(&*rank_rs)).is_ok()
                        }
                    }
                    UDS_CLASSIFY => {
                        stream.read_exact(bytemuck::bytes_of_mut(&mut *cls_rq)).is_ok() && {
                            *cls_rs = bytemuck::Zeroable::zeroed();
                            cls_rs.header = ResponseHeader::ok(cls_rq.header.sequence, 1);
                            answer_classify(&cls_rq, &generation, &mut cls_rs);
                            stream.write_all(bytemuck::bytes_of(&*cls_rs)).is_ok()
                        }
                    }
                    _ => false,
                };
                if !ok {
                    break;
                }
            }
        });
    }
    Ok(())
}

/// Runs one query kind over the Unix socket at `path`.
pub fn measure_uds(path: &str, query: &str, warmup: u64, iterations: u64) -> Result<Histogram<u64>, Failure> {
    let mut stream =
        UnixStream::connect(path).map_err(|e| Failure::other(format!("connecting {path}: {e}")))?;
    let queries = mix(256);
    let (mut plan_rq, mut plan_rs) = (
        bytemuck::zeroed_box::<WirePlanRequest>(),
        bytemuck::zeroed_box::<WirePlanResponse>(),
    );
    let (mut rank_rq, mut rank_rs) = (
        bytemuck::zeroed_box::<WireRankRequest>(),
        bytemuck::zeroed_box::<WireRankResponse>(),
    );
    let (mut cls_rq, mut cls_rs) = (
        bytemuck::zeroed_box::<WireClassifyRequest>(),
        bytemuck::zeroed_box::<WireClassifyResponse>(),
    );
    // The same candidates the shared-memory client sends, made before the loop.
    let wire = |n: usize| -> Vec<WireCandidate> { candidates(n).iter().map(WireCandidate::from).collect() };
    let (w16, w64) = (wire(16), wire(64));
    let mut failed = false;
    let hist = measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        let header = RequestHeader::new(i);
        let status = match query {
            "plan" | "replan" | "alternatives" => {
                *plan_rq = WirePlanRequest {
                    header,
                    object: object.0,
                    from: u32::from(from.get()),
                    to: u32::from(to.get()),
                    ..WirePlanRequest::default()
                };
                if query == "replan" {
                    plan_rq.excluded_count = 1;
                    plan_rq.excluded[0] = [6, 22];
                }
                if query == "alternatives" {
                    plan_rq.alternatives = 3;
                }
                let ok = stream
                    .write_all(&[UDS_PLAN])
                    .and_then(|_| stream.write_all(bytemuck::bytes_of(&*plan_rq)))
                    .and_then(|_| stream.read_exact(bytemuck::bytes_of_mut(&mut *plan_rs)));
                ok.map(|_| plan_rs.header.status)
            }
            "rank16" | "rank64" => {
                let n = if query == "rank16" { 16 } else { 64 };
                *rank_rq = WireRankRequest {
                    header,
                    object: object.0,
                    task: u32::from(to.get()),
                    candidate_count: n as u32,
                    ..WireRankRequest::default()
                };
                let source = if n == 16 { &w16 } else { &w64 };
                rank_rq.candidates[..n].copy_from_slice(source);
                let ok = stream
                    .write_all(&[UDS_RANK])
                    .and_then(|_| stream.write_all(bytemuck::bytes_of(&*rank_rq)))
                    .and_then(|_| stream.read_exact(bytemuck::bytes_of_mut(&mut *rank_rs)));
                ok.map(|_| rank_rs.header.status)
            }
            _ => {
                *cls_rq = WireClassifyRequest {
                    header,
                    diameter_mm: 10.0 + (i % 100) as f64,
                    length_mm: 50.0 + (i % 150) as f64,
                };
                let ok = stream
                    .write_all(&[UDS_CLASSIFY])
                    .and_then(|_| stream.write_all(bytemuck::bytes_of(&*cls_rq)))
                    .and_then(|_| stream.read_exact(bytemuck::bytes_of_mut(&mut *cls_rs)));
                ok.map(|_| cls_rs.header.status)
            }
        };
        failed |= !matches!(status, Ok(status::OK));
    });
    if failed {
        return Err(Failure::other(format!("{query} over the Unix socket failed")));
    }
    Ok(hist)
}
