//! `P/import`: another robot's learned counts, merged into this daemon's model while it
//! runs (the runtime form of `inhandd --import`), as a fleet bridge hands them over.
//!
//! The request is large (every cell of every object, twice) and rare, so the daemon
//! serves it on its own import thread, never on the request thread. Counts are the
//! exporting robot's own, cumulative up to `last`; the daemon adds what they add to
//! what it imported from that origin before, and nothing for an export it already has
//! (`last` not beyond the one imported), so a message delivered twice, late, or again
//! after a restart adds nothing.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header};
use crate::codes::{GRASPS, MAX_OBJECTS, MODEL_CELLS, field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, ImportFault, Refusal, Rejection};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, GraspId, ObjectId, grasp_id};

/// Another robot's own counts, every cell ([`CatalogSize::transition_cell`] order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ImportRequest.v1")]
#[repr(C)]
pub struct WireImportRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// The exporting robot's origin id, high 64 bits.
    pub origin_hi: u64,
    /// Its low 64 bits.
    pub origin_lo: u64,
    /// The first sequence number of that robot's log the counts cover.
    pub first: u64,
    /// The last (the counts are cumulative up to it).
    pub last: u64,
    /// The catalog the counts index: the importing daemon's `catalog_fingerprint`
    /// (stats, model) must equal it.
    pub catalog_fingerprint: u64,
    /// Object classes the counts cover; the rest of the arrays is 0.
    pub object_count: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// Attempts per cell.
    pub attempts: [u64; MODEL_CELLS],
    /// Successes per cell.
    pub successes: [u64; MODEL_CELLS],
}

/// What the import did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ImportResponse.v1")]
#[repr(C)]
pub struct WireImportResponse {
    /// Sequence, generation (the first that includes it), status.
    pub header: ResponseHeader,
    /// 1: counts were added; 0: this export (or a newer one) was already in.
    pub added: u32,
    /// Transitions whose counts grew.
    pub transitions: u32,
    /// The last sequence number of that robot now imported.
    pub imported_last: u64,
}

headed!(WireRequest, RequestHeader: WireImportRequest);
headed!(WireResponse, ResponseHeader: WireImportResponse);

/// Runtime imports, served by the daemon's import thread.
#[derive(Debug, Clone, Copy)]
pub struct ImportEndpoint;

impl Endpoint for ImportEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireImportRequest { header, origin_hi, origin_lo, first, last, catalog_fingerprint, object_count, grasp_count, attempts, successes }),
            crate::wire_layout!(WireImportResponse { header, added, transitions, imported_last }),
        ]
    }
    type Request = WireImportRequest;
    type Response = WireImportResponse;
    const SUFFIX: &'static str = "import";
    const KIND: u32 = 9;
    const NAME: &'static str = "import";
    fn active_requests(_: ServiceSettings) -> usize {
        1
    }
    /// Bridges and operators' commands only; each client port maps a 272 KiB request.
    fn max_clients(_: ServiceSettings) -> usize {
        4
    }
}

/// One cell of an import: a transition and its counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImportCell {
    /// The object class.
    pub object: ObjectId,
    /// Grasp before.
    pub from: GraspId,
    /// Grasp aimed at.
    pub to: GraspId,
    /// Attempts.
    pub attempts: u64,
    /// Successes.
    pub successes: u64,
}

/// An import as decoded: who, which range, and the cells with counts.
#[derive(Debug, Clone, Copy)]
pub struct DecodedImport<'a> {
    /// The exporting robot.
    pub origin: u128,
    /// First sequence number covered.
    pub first: u64,
    /// Last sequence number covered.
    pub last: u64,
    request: &'a WireImportRequest,
}

impl DecodedImport<'_> {
    /// The cells with attempts, in cell order.
    pub fn cells(&self) -> impl Iterator<Item = ImportCell> + '_ {
        let size = CatalogSize {
            grasps: GRASPS,
            objects: self.request.object_count as usize,
        };
        (0..size.objects * GRASPS * GRASPS).filter_map(move |cell| {
            let attempts = self.request.attempts[cell];
            (attempts > 0).then(|| {
                let (object, from, to) = cell_of(cell);
                ImportCell {
                    object,
                    from,
                    to,
                    attempts,
                    successes: self.request.successes[cell],
                }
            })
        })
    }
}

/// A robot's own counts, from its daemon's model answer, as another robot's daemon
/// imports them (cumulative from sequence 1 to the log's last).
pub fn import_request(model: &crate::ModelExport) -> Box<WireImportRequest> {
    let mut r: Box<WireImportRequest> = bytemuck::zeroed_box();
    r.origin_hi = (model.source.origin >> 64) as u64;
    r.origin_lo = model.source.origin as u64;
    r.first = 1;
    r.last = model.source.last_sequence;
    r.catalog_fingerprint = model.source.catalog_fingerprint;
    r.object_count = model.size().objects as u32;
    r.grasp_count = GRASPS as u32;
    for (cell, (&a, &s)) in model
        .own_attempts
        .iter()
        .zip(&model.own_successes)
        .enumerate()
        .take(MODEL_CELLS)
    {
        r.attempts[cell] = u64::from(a);
        r.successes[cell] = u64::from(s);
    }
    r
}

/// The transition of a cell index.
pub fn cell_of(cell: usize) -> (ObjectId, GraspId, GraspId) {
    let object = cell / (GRASPS * GRASPS);
    let from = (cell / GRASPS) % GRASPS;
    let to = cell % GRASPS;
    // Below GRASPS by construction, so always a grasp id.
    let grasp = |i: usize| GraspId::from_index(i).unwrap_or(grasp_id!(1));
    (ObjectId(object as u32), grasp(from), grasp(to))
}

/// Decodes an import: the header, the origin, the range, the catalog against this
/// daemon's (`catalog_fingerprint`, `size`) and every cell. Whether it adds anything is
/// the learner's to say, against what it imported before.
pub fn decode(
    request: &WireImportRequest,
    own_origin: u128,
    catalog_fingerprint: u64,
    size: CatalogSize,
) -> Result<DecodedImport<'_>, Rejection> {
    check_header(&request.header)?;
    check_import(request, own_origin, catalog_fingerprint, size).map_err(Rejection::from)?;
    Ok(DecodedImport {
        origin: origin(request),
        first: request.first,
        last: request.last,
        request,
    })
}

fn origin(request: &WireImportRequest) -> u128 {
    (u128::from(request.origin_hi) << 64) | u128::from(request.origin_lo)
}

/// The checks of [`decode`] after the header, in order, as a client repeats them.
pub fn check_import(
    request: &WireImportRequest,
    own_origin: u128,
    catalog_fingerprint: u64,
    size: CatalogSize,
) -> Result<(), ImportFault> {
    let origin = origin(request);
    if origin == 0 {
        return Err(ImportFault::NoOrigin);
    }
    if origin == own_origin {
        return Err(ImportFault::Own(origin));
    }
    if request.first > request.last.max(1) {
        return Err(ImportFault::Sequence {
            first: request.first,
            last: request.last,
        });
    }
    if request.catalog_fingerprint != catalog_fingerprint
        || request.object_count as usize != size.objects
        || request.grasp_count as usize != size.grasps
        || size.objects > MAX_OBJECTS
    {
        return Err(ImportFault::Catalog {
            objects: request.object_count,
            grasps: request.grasp_count,
            fingerprint: request.catalog_fingerprint,
        });
    }
    let used = size.objects * GRASPS * GRASPS;
    for cell in 0..MODEL_CELLS {
        let (attempts, successes) = (request.attempts[cell], request.successes[cell]);
        if attempts == 0 && successes == 0 {
            continue;
        }
        let (object, from, to) = cell_of(cell);
        if cell >= used || from == to || successes > attempts {
            return Err(ImportFault::Cell {
                cell,
                object,
                from,
                to,
                attempts,
                successes,
            });
        }
    }
    Ok(())
}

impl Call for ImportEndpoint {
    /// The request, filled by the caller (a 272 KiB value: build it in a `Box`).
    type Args<'a> = &'a WireImportRequest;
    type Output = WireImportResponse;
    const AFTER_THE_LOG: bool = true;

    fn fill(args: &&WireImportRequest, r: &mut WireImportRequest) {
        let header = r.header;
        *r = **args;
        r.header = header;
    }

    fn read(_: &&WireImportRequest, r: &WireImportResponse) -> Result<WireImportResponse, BadResponse> {
        if r.added > 1 {
            return Err(BadResponse("import answer's added flag is not 0 or 1"));
        }
        Ok(*r)
    }

    fn refusal(args: &&WireImportRequest, rejection: Rejection, size: CatalogSize) -> Refusal {
        // The client does not know the daemon's origin or fingerprint: the daemon's
        // field says which check failed, and the request says with what.
        let own = if rejection.field == field::ORIGIN {
            origin(args)
        } else {
            0
        };
        let fingerprint = if rejection.field == field::CATALOG {
            !args.catalog_fingerprint
        } else {
            args.catalog_fingerprint
        };
        let core = check_import(args, own, fingerprint, size).err().or_else(|| {
            (rejection.field == field::COUNTS).then(|| {
                let (object, from, to) = cell_of(rejection.index as usize);
                ImportFault::Fewer { object, from, to }
            })
        });
        Refusal::matching(rejection, core)
    }
}
