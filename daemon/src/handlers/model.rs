//! `P/model`: the learned model, its counts and the catalog's names (a 427 KB
//! answer), on the maintenance thread.

use crate::answer::{LaneSetup, Reply, Work};
use crate::generation::Generation;
use inhand_schemas::endpoint::{model, stats};
use inhand_schemas::{Endpoint, ModelEndpoint};
use inhand_state::Origin;
use std::convert::Infallible;

/// What a model export names besides the generation.
#[derive(Debug, Clone, Copy)]
pub struct ModelSource {
    catalog_fingerprint: u64,
    origin: Origin,
}

impl Work for ModelEndpoint {
    type Space = ModelSource;
    type Waiting = Infallible;

    fn space(setup: &LaneSetup) -> ModelSource {
        ModelSource {
            catalog_fingerprint: setup.catalog_fingerprint,
            origin: setup.own_origin,
        }
    }

    fn work(r: &Self::Request, g: &Generation, source: &mut ModelSource, out: &mut Self::Response) -> Reply<Infallible> {
        match stats::decode(r) {
            Err(rejection) => rejection.write(&mut out.header),
            Ok(()) => {
                let own = g
                    .own
                    .iter()
                    .map(|(t, c)| (t.object, t.from, t.to, c.attempts, c.successes));
                let named = model::ModelSource {
                    catalog_fingerprint: source.catalog_fingerprint,
                    model_fingerprint: g.fingerprint(),
                    origin: source.origin.0,
                    last_sequence: g.last_seq,
                };
                model::write_model(&g.planner, own, named, out);
            }
        }
        Reply::Answered(Self::KIND)
    }
}
