//! `P/imports`: the robots this model imported counts from.

use crate::answer::{Answer, Asked, Reply};
use inhand_schemas::endpoint::{imports, stats};
use inhand_schemas::{Endpoint, ImportsEndpoint};
use std::convert::Infallible;

impl Answer for ImportsEndpoint {
    type Later = Infallible;
    /// # Real-time
    /// No allocation: the generation's list, copied.
    fn answer(r: &Self::Request, cx: &mut Asked<'_>, out: &mut Self::Response) -> Reply<Infallible> {
        match stats::decode(r) {
            Ok(()) => imports::write_imports(&cx.generation.imports, out),
            Err(rejection) => rejection.write(&mut out.header),
        }
        Reply::Answered(Self::KIND)
    }
}
