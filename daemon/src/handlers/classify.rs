//! `P/classify`: an object's class from its cylinder's dimensions.

use crate::answer::{Answer, Asked, Reply};
use crate::generation::Generation;
use inhand_schemas::endpoint::classify;
use inhand_schemas::{ClassifyEndpoint, Rejection, WireClassifyRequest, WireClassifyResponse, kind};
use std::convert::Infallible;

/// Answers a classification request (see [`super::answer_plan`]).
///
/// # Real-time
/// No allocation: a fixed posterior array.
pub fn answer_classify(
    request: &WireClassifyRequest,
    generation: &Generation,
    out: &mut WireClassifyResponse,
) -> u32 {
    let answer = classify::decode(request).and_then(|(d, l)| {
        generation
            .planner
            .objects()
            .classify(d, l)
            .map_err(Rejection::from)
    });
    match answer {
        Ok(c) => classify::write_classification(&c, out),
        Err(r) => r.write(&mut out.header),
    }
    kind::CLASSIFY
}

impl Answer for ClassifyEndpoint {
    type Later = Infallible;
    fn answer(r: &WireClassifyRequest, cx: &mut Asked<'_>, out: &mut WireClassifyResponse) -> Reply<Infallible> {
        Reply::Answered(answer_classify(r, cx.generation, out))
    }
}
