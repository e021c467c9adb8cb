//! Runtime imports (`P/import`, what a fleet bridge sends): counted once whatever the
//! order or repetition, durable across restarts, listed by `P/imports`, and refused
//! with the field and the sentence when they are not another robot's newer export.

use inhand_client::prelude::{CallError, Client, Refusal, WireImportRequest, import_request};
use inhand_policies::{ObjectId, Outcome, grasp_id};
use inhand_tests::harness::Daemon;

fn report(client: &mut Client, n: u64, object: u32) {
    for k in 0..n {
        let (from, to) = if object == 8 {
            (grasp_id!(9), grasp_id!(8))
        } else {
            (grasp_id!(8), grasp_id!(6))
        };
        client
            .report(Outcome {
                object: ObjectId(object),
                from,
                to,
                success: k % 3 != 0,
            })
            .unwrap();
    }
}

fn cell(object: usize, from: usize, to: usize) -> usize {
    (object * 33 + from - 1) * 33 + to - 1
}

fn counts(client: &mut Client, c: usize) -> (u32, u32) {
    let m = client.model().unwrap().value;
    (m.attempts[c], m.successes[c])
}

#[test]
fn imports_add_once_survive_restarts_and_are_listed() {
    let a = Daemon::start("rt-import-a", "spin", "");
    let mut b = Daemon::start("rt-import-b", "spin", "");
    let mut client_a = Client::connect(&a.prefix).unwrap();
    let mut client_b = Client::connect(&b.prefix).unwrap();
    report(&mut client_a, 6, 8);
    let early = import_request(&client_a.model().unwrap().value);
    report(&mut client_a, 4, 8);
    report(&mut client_a, 5, 2);
    let model_a = client_a.model().unwrap().value;
    let late = import_request(&model_a);
    let origin_a = model_a.source.origin;
    report(&mut client_b, 3, 8);

    // The newer export first, then the older one, then the newer one again.
    let added = client_b.import(&late).unwrap();
    assert_eq!(
        (
            added.value.added,
            added.value.transitions,
            added.value.imported_last
        ),
        (1, 2, 15)
    );
    let stale = client_b.import(&early).unwrap();
    assert_eq!((stale.value.added, stale.value.imported_last), (0, 15));
    let again = client_b.import(&late).unwrap();
    assert_eq!(again.value.added, 0);
    assert_eq!(
        again.generation, added.generation,
        "nothing added, no new generation"
    );
    let can = cell(8, 9, 8);
    let expected = (model_a.own_attempts[can] + 3, model_a.own_successes[can] + 2);
    assert_eq!(counts(&mut client_b, can), expected);
    let pen = cell(2, 8, 6);
    assert_eq!(counts(&mut client_b, pen), (5, 3));

    let imports = client_b.imports().unwrap().value;
    assert_eq!(imports.origins().len(), 1);
    let listed = imports.origins()[0];
    assert_eq!(
        (listed.origin, listed.last, listed.attempts, listed.transitions),
        (origin_a, 15, 15, 2)
    );
    assert!(listed.imported_unix_ns.is_some(), "imported during this run");

    // Durable: after kill -9 and a restart the counts are there once, and the same
    // import again adds nothing.
    drop(client_b);
    b.kill9();
    b.restart("spin");
    let mut client_b = Client::connect(&b.prefix).unwrap();
    assert_eq!(counts(&mut client_b, can), expected);
    assert_eq!(client_b.import(&late).unwrap().value.added, 0);
    assert_eq!(counts(&mut client_b, can), expected);
    let listed = client_b.imports().unwrap().value.origins()[0];
    assert_eq!(
        (listed.last, listed.imported_unix_ns),
        (15, None),
        "recovered: time unknown"
    );
    // B's own export still carries only B's counts.
    let model_b = client_b.model().unwrap().value;
    assert_eq!((model_b.own_attempts[can], model_b.own_attempts[pen]), (3, 0));
}

#[test]
fn bad_imports_are_refused_with_the_field_and_the_reason() {
    let a = Daemon::start("rt-import-bad-a", "spin", "");
    let b = Daemon::start("rt-import-bad-b", "spin", "");
    let mut client_a = Client::connect(&a.prefix).unwrap();
    let mut client_b = Client::connect(&b.prefix).unwrap();
    report(&mut client_a, 4, 8);
    let good = import_request(&client_a.model().unwrap().value);
    let refused = |client: &mut Client, request: &WireImportRequest| match client.import(request) {
        Err(CallError::Refused(r)) => r,
        other => panic!("expected a refusal, got {other:?}"),
    };

    let own = import_request(&client_b.model().unwrap().value);
    let r = refused(&mut client_b, &own);
    assert!(matches!(r, Refusal::Import(_)), "{r:?}");
    assert!(r.to_string().contains("is this robot's own"), "{r}");
    assert_eq!(r.rejection().field_name(), Some("origin"));

    let mut other_catalog = good.clone();
    other_catalog.catalog_fingerprint ^= 1;
    let r = refused(&mut client_b, &other_catalog);
    assert!(
        r.to_string()
            .starts_with("the counts index a catalog of 19 objects and 33 grasps"),
        "{r}"
    );

    let mut bad_cell = good.clone();
    let c = cell(8, 9, 8);
    bad_cell.successes[c] = bad_cell.attempts[c] + 1;
    let r = refused(&mut client_b, &bad_cell);
    assert_eq!(r.rejection().field_name(), Some("counts"));
    assert_eq!(r.rejection().index as usize, c);
    assert!(r.to_string().contains("(object 8 9->8)"), "{r}");

    let mut stay = good.clone();
    stay.attempts[cell(8, 9, 9)] = 1;
    assert!(refused(&mut client_b, &stay).to_string().contains("9->9"));

    // A newer export with fewer counts than one imported before is not that robot's.
    assert_eq!(client_b.import(&good).unwrap().value.added, 1);
    let mut fewer = good.clone();
    fewer.last += 1;
    fewer.attempts[c] -= 1;
    fewer.successes[c] = fewer.successes[c].min(fewer.attempts[c]);
    let r = refused(&mut client_b, &fewer);
    assert_eq!(
        r.to_string(),
        "object 8 9->8: fewer counts than imported from this robot before, so not a newer export of it"
    );
    let mut no_origin = good.clone();
    no_origin.origin_hi = 0;
    no_origin.origin_lo = 0;
    assert_eq!(
        refused(&mut client_b, &no_origin).to_string(),
        "origin 0 is not a robot's origin id"
    );
    assert_eq!(client_b.imports().unwrap().value.origins().len(), 1);
}
