//! `P/demonstrations`: an object's demonstration counts and policy (a 140 KiB
//! answer), on the maintenance thread.

use crate::answer::{LaneSetup, Reply, Work};
use crate::generation::Generation;
use inhand_schemas::endpoint::demonstrations;
use inhand_schemas::{DemonstrationsEndpoint, Endpoint};
use std::convert::Infallible;

impl Work for DemonstrationsEndpoint {
    type Space = ();
    type Waiting = Infallible;

    fn space(_: &LaneSetup) {}

    fn work(r: &Self::Request, g: &Generation, _: &mut (), out: &mut Self::Response) -> Reply<Infallible> {
        let planner = &g.planner;
        let answer = demonstrations::decode(r).and_then(|object| {
            planner
                .demonstrations(object)
                .map(|counts| (object, counts))
                .ok_or_else(|| inhand_policies::DemonstrationError::Object(object).into())
        });
        match answer {
            Ok((object, counts)) => {
                demonstrations::write_counts(object, counts, planner.config().policy_prior_weight, out)
            }
            Err(rejection) => rejection.write(&mut out.header),
        }
        Reply::Answered(Self::KIND)
    }
}
