//! `P/outcome-stream`: a batch of a stream's outcomes, each judged as `P/outcome`
//! judges one, all taken or the batch refused naming the first bad one; the batch is
//! answered once the learner has logged and folded its last outcome.

use crate::answer::Judge;
use crate::events::EventKind;
use crate::generation::Generation;
use inhand_schemas::endpoint::outcome_stream;
use inhand_schemas::{OutcomeEndpoint, OutcomeStreamEndpoint, Rejection};

impl Judge for OutcomeStreamEndpoint {
    /// A stream's answer is a watermark: logged and counted. While more is queued
    /// the learner publishes at most `learner.max_unpublished_ms` later.
    const PUBLISH_LATER: bool = true;

    /// The first outcome of the batch (what a batch of one carries); the request
    /// thread judges batches with [`Judge::judge_all`].
    fn judge(r: &Self::Request, g: &Generation) -> Result<EventKind, Rejection> {
        let outcomes = outcome_stream::decode_batch(r)?;
        <OutcomeEndpoint as Judge>::judge(&outcomes[0].as_request(), g)
    }

    fn judge_all(r: &Self::Request, g: &Generation, out: &mut Vec<EventKind>) -> Result<(), Rejection> {
        out.clear();
        let outcomes = outcome_stream::decode_batch(r)?;
        for (k, outcome) in outcomes.iter().enumerate() {
            match <OutcomeEndpoint as Judge>::judge(&outcome.as_request(), g) {
                Ok(event) => out.push(event),
                Err(rejection) => {
                    out.clear();
                    return Err(Rejection {
                        index: k as u32,
                        ..rejection
                    });
                }
            }
        }
        Ok(())
    }

    fn write_response(queue_depth: u32, taken: Option<&Self::Request>, out: &mut Self::Response) {
        outcome_stream::write_response(queue_depth, taken, out);
    }
}
