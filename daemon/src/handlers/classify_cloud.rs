//! `P/classify-cloud`: the cylinder fit of up to 65,536 points, read in place in
//! shared memory, and the class of its dimensions, on the maintenance thread (the fit
//! allocates its working copy and takes milliseconds).

use crate::answer::{LaneSetup, Reply, Work};
use crate::generation::Generation;
use inhand_schemas::endpoint::classify_cloud;
use inhand_schemas::{ClassifyCloudEndpoint, Endpoint};
use std::convert::Infallible;

impl Work for ClassifyCloudEndpoint {
    type Space = inhand_cloud::FitOptions;
    type Waiting = Infallible;

    fn space(_: &LaneSetup) -> inhand_cloud::FitOptions {
        inhand_cloud::FitOptions::default()
    }

    fn work(
        request: &Self::Request,
        generation: &Generation,
        options: &mut inhand_cloud::FitOptions,
        out: &mut Self::Response,
    ) -> Reply<Infallible> {
        let answer = classify_cloud::decode(request).and_then(|points| {
            let (fit, class) = inhand_cloud::classify_cloud(generation.planner.objects(), points, options)?;
            classify_cloud::write_cloud_answer(&fit, &class, out);
            Ok(())
        });
        if let Err(r) = answer {
            r.write(&mut out.header);
        }
        Reply::Answered(Self::KIND)
    }
}
