//! `P/rank`: candidate initial grasps ranked for a task.

use crate::answer::{Answer, Asked, Reply, Workspace};
use crate::generation::Generation;
use inhand_schemas::endpoint::rank;
use inhand_schemas::{RankEndpoint, Rejection, WireRankRequest, WireRankResponse, kind};
use std::convert::Infallible;

/// Answers a ranking request (see [`super::answer_plan`]).
///
/// # Real-time
/// No allocation: candidates and results in fixed arrays.
pub fn answer_rank(
    request: &WireRankRequest,
    generation: &Generation,
    work: &mut Workspace,
    out: &mut WireRankResponse,
) -> u32 {
    match rank::decode(request) {
        Err(r) => r.write(&mut out.header),
        Ok(q) => match generation.planner.rank(&q.request(), &mut work.ranked) {
            Ok(count) => rank::write_ranking(
                &work.ranked[..count],
                |r| generation.planner.ranked_plan(&q.request(), r),
                out,
            ),
            Err(e) => Rejection::from(e).write(&mut out.header),
        },
    }
    kind::RANK
}

impl Answer for RankEndpoint {
    type Later = Infallible;
    fn answer(r: &WireRankRequest, cx: &mut Asked<'_>, out: &mut WireRankResponse) -> Reply<Infallible> {
        Reply::Answered(answer_rank(r, cx.generation, cx.work, out))
    }
}
