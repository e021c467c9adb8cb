//! `P/model`: the learned model (p and the observed counts of every transition, the
//! expert table, whose counts they are) and the daemon's catalog of names, so a client
//! resolves "test tube" or "tip-pinch" against the daemon it talks to.

use crate::endpoint::stats::WireInfoRequest;
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::codes::{GRASPS, MAX_OBJECTS, MODEL_CELLS, category};
use crate::header::{ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, Category, GraspId, GraspKey, ObjectId, Planner, UnknownGrasp, UnknownObject, grasp_key,
    object_key, slugify,
};

/// Bytes of one name slot (UTF-8, padded with zero bytes).
pub const NAME_BYTES: usize = 32;
/// Member objects the catalog can name, over all classes.
pub const MAX_MEMBERS: usize = 64;

/// A name as the wire carries it.
pub type WireName = [u8; NAME_BYTES];

/// The learned model and the names of its grasps and objects.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ModelResponse.v2")]
#[repr(C)]
pub struct WireModelResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Object classes used (the rest of the arrays is 0).
    pub object_count: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// The default horizon.
    pub horizon: u32,
    /// 0.
    pub _reserved: u32,
    /// The prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// Fingerprint of the taxonomy and object classes.
    pub catalog_fingerprint: u64,
    /// Fingerprint of the learned model.
    pub model_fingerprint: u64,
    /// The prior's p of a simple ("a") transition.
    pub simple_p: f64,
    /// The prior's p of a complex ("h") transition.
    pub complex_p: f64,
    /// The object-independent expert table: [`category`] codes, from * GRASPS + to.
    pub prior: [u32; GRASPS * GRASPS],
    /// 0.
    pub _reserved2: u32,
    /// p[(object * GRASPS + from) * GRASPS + to], 0-based grasp indices
    /// ([`CatalogSize::transition_cell`]).
    pub p: [f64; MODEL_CELLS],
    /// Observed attempts, same indexing (saturating at u32::MAX): this robot's own
    /// and imported ones.
    pub attempts: [u32; MODEL_CELLS],
    /// Observed successes, same indexing (saturating at u32::MAX).
    pub successes: [u32; MODEL_CELLS],
    /// This robot's own attempts only (what an export carries), same indexing.
    pub own_attempts: [u32; MODEL_CELLS],
    /// This robot's own successes only.
    pub own_successes: [u32; MODEL_CELLS],
    /// This robot's origin id, high 64 bits.
    pub origin_hi: u64,
    /// This robot's origin id, low 64 bits.
    pub origin_lo: u64,
    /// The last sequence number of its log.
    pub last_sequence: u64,
    /// Entries used in `members` and `member_class`.
    pub member_count: u32,
    /// 0.
    pub _reserved3: u32,
    /// The class index of each member object.
    pub member_class: [u32; MAX_MEMBERS],
    /// Grasp slugs by id - 1, e.g. "tip-pinch".
    pub grasp_slugs: [WireName; GRASPS],
    /// Grasp names by id - 1, e.g. "Tip Pinch".
    pub grasp_names: [WireName; GRASPS],
    /// Object class slugs by index, e.g. "bottle".
    pub object_slugs: [WireName; MAX_OBJECTS],
    /// Member objects, e.g. "can", "test tube".
    pub members: [WireName; MAX_MEMBERS],
}

headed!(WireResponse, ResponseHeader: WireModelResponse);

/// The learned model (large and rare: one in flight).
#[derive(Debug, Clone, Copy)]
pub struct ModelEndpoint;

impl Endpoint for ModelEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireModelResponse { header, object_count, grasp_count, horizon, _reserved, prior_weight, catalog_fingerprint, model_fingerprint, simple_p, complex_p, prior, _reserved2, p, attempts, successes, own_attempts, own_successes, origin_hi, origin_lo, last_sequence, member_count, _reserved3, member_class, grasp_slugs, grasp_names, object_slugs, members }),
        ]
    }
    type Request = WireInfoRequest;
    type Response = WireModelResponse;
    const SUFFIX: &'static str = "model";
    const KIND: u32 = 6;
    const NAME: &'static str = "model";
    fn active_requests(_: ServiceSettings) -> usize {
        1
    }
}

/// Why a planner's catalog does not fit the contract (checked once, at start).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ContractError {
    /// Another number of grasp types than the contract's.
    #[error("the wire contract carries {GRASPS} grasp types; this taxonomy has {0}")]
    Grasps(usize),
    /// More object classes than the contract carries.
    #[error("the wire contract carries at most {MAX_OBJECTS} object classes; this catalog has {0}")]
    Objects(usize),
    /// More member objects than the contract names.
    #[error("the wire contract names at most {MAX_MEMBERS} member objects; this catalog has {0}")]
    Members(usize),
    /// A name longer than its slot.
    #[error("name '{0}' is longer than the contract's {NAME_BYTES} bytes")]
    Name(String),
}

/// Checks that a planner's catalog fits the contract: its grasps, objects and names.
pub fn check_catalog(planner: &Planner) -> Result<(), ContractError> {
    let size = planner.catalog_size();
    if size.grasps != GRASPS {
        return Err(ContractError::Grasps(size.grasps));
    }
    if size.objects > MAX_OBJECTS {
        return Err(ContractError::Objects(size.objects));
    }
    let classes = planner.objects().classes();
    let members: usize = classes.iter().map(|c| c.members.len()).sum();
    if members > MAX_MEMBERS {
        return Err(ContractError::Members(members));
    }
    let grasps = planner.taxonomy().grasps();
    let names = grasps
        .iter()
        .flat_map(|g| [g.slug.as_str(), g.name.as_str()])
        .chain(classes.iter().map(|c| c.slug.as_str()))
        .chain(classes.iter().flat_map(|c| c.members.iter().map(String::as_str)));
    for name in names {
        if name.len() > NAME_BYTES {
            return Err(ContractError::Name(name.to_string()));
        }
    }
    Ok(())
}

fn write_name(slot: &mut WireName, name: &str) {
    let bytes = name.as_bytes();
    let n = bytes.len().min(NAME_BYTES);
    slot[..n].copy_from_slice(&bytes[..n]);
}

pub(crate) fn read_name(slot: &WireName) -> Result<String, BadResponse> {
    let end = slot.iter().position(|&b| b == 0).unwrap_or(NAME_BYTES);
    if slot[end..].iter().any(|&b| b != 0) {
        return Err(BadResponse("a name is not padded with zero bytes"));
    }
    std::str::from_utf8(&slot[..end])
        .map(str::to_string)
        .map_err(|_| BadResponse("a name is not UTF-8"))
}

/// What the model answer says about the robot besides its planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelSource {
    /// Fingerprint of the taxonomy and object classes.
    pub catalog_fingerprint: u64,
    /// Fingerprint of the learned model.
    pub model_fingerprint: u64,
    /// This robot's origin id.
    pub origin: u128,
    /// The last sequence number of its log.
    pub last_sequence: u64,
}

/// One count of this robot's own trials: object, from, to, attempts, successes.
pub type OwnCount = (ObjectId, GraspId, GraspId, u64, u64);

/// Writes the model answer: the planner's model, prior and catalog names, and this
/// robot's own counts. The planner's catalog fits the contract ([`check_catalog`]).
///
/// # Real-time
/// No allocation: the model's tables are walked in place.
pub fn write_model(
    planner: &Planner,
    own: impl Iterator<Item = OwnCount>,
    source: ModelSource,
    out: &mut WireModelResponse,
) {
    let size = CatalogSize {
        grasps: GRASPS,
        objects: MAX_OBJECTS,
    };
    let model = planner.model();
    let objects = planner.objects().classes();
    out.object_count = objects.len().min(MAX_OBJECTS) as u32;
    out.grasp_count = GRASPS as u32;
    out.horizon = planner.horizon() as u32;
    out.prior_weight = model.prior_weight();
    out.catalog_fingerprint = source.catalog_fingerprint;
    out.model_fingerprint = source.model_fingerprint;
    out.origin_hi = (source.origin >> 64) as u64;
    out.origin_lo = source.origin as u64;
    out.last_sequence = source.last_sequence;
    let probabilities = planner.config().probabilities;
    out.simple_p = probabilities.simple;
    out.complex_p = probabilities.complex;
    for a in GraspId::all() {
        for b in GraspId::all() {
            out.prior[a.index() * GRASPS + b.index()] = match planner.prior_table().get(a, b) {
                Category::Impossible => category::IMPOSSIBLE,
                Category::Complex => category::COMPLEX,
                Category::Simple => category::SIMPLE,
            };
        }
    }
    for object in (0..objects.len()).map(|m| ObjectId(m as u8)) {
        for a in GraspId::all() {
            for b in GraspId::all() {
                let Some(cell) = size.transition_cell(object, a, b) else {
                    continue;
                };
                out.p[cell] = model.probability(object, a, b);
                let (attempts, successes) = model.observed(object, a, b);
                out.attempts[cell] = u32::try_from(attempts).unwrap_or(u32::MAX);
                out.successes[cell] = u32::try_from(successes).unwrap_or(u32::MAX);
            }
        }
    }
    for (object, from, to, attempts, successes) in own {
        if let Some(cell) = size.transition_cell(object, from, to) {
            out.own_attempts[cell] = u32::try_from(attempts).unwrap_or(u32::MAX);
            out.own_successes[cell] = u32::try_from(successes).unwrap_or(u32::MAX);
        }
    }
    for (g, (slug, name)) in planner
        .taxonomy()
        .grasps()
        .iter()
        .zip(out.grasp_slugs.iter_mut().zip(out.grasp_names.iter_mut()))
    {
        write_name(slug, &g.slug);
        write_name(name, &g.name);
    }
    let mut members = 0;
    for (m, class) in objects.iter().enumerate().take(MAX_OBJECTS) {
        write_name(&mut out.object_slugs[m], &class.slug);
        for member in &class.members {
            if members < MAX_MEMBERS {
                write_name(&mut out.members[members], member);
                out.member_class[members] = m as u32;
                members += 1;
            }
        }
    }
    out.member_count = members as u32;
}

/// A grasp of the daemon's catalog.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CatalogGrasp {
    /// Its id.
    pub id: GraspId,
    /// The name a person types, e.g. "tip-pinch".
    pub slug: String,
    /// Its name, e.g. "Tip Pinch".
    pub name: String,
}

/// An object class of the daemon's catalog.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CatalogObject {
    /// Its index.
    pub id: ObjectId,
    /// Its slug, e.g. "bottle".
    pub slug: String,
    /// Its member objects, e.g. "can".
    pub members: Vec<String>,
}

/// The names of a daemon's grasps and object classes, resolved by the same rule as
/// the planner's own ([`inhand_policies::Taxonomy::parse_grasp`],
/// [`inhand_policies::ObjectCatalog::resolve`]).
///
/// ```
/// use inhand_policies::{Planner, grasp_id};
/// use inhand_schemas::Catalog;
/// let catalog = Catalog::of(&Planner::shipped());
/// assert_eq!(catalog.grasp("Tip Pinch").unwrap(), grasp_id!(24));
/// assert_eq!(catalog.object("test tube").unwrap(), catalog.object("pen").unwrap());
/// assert!(catalog.object("anvil").is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Catalog {
    /// The grasps, in id order.
    pub grasps: Vec<CatalogGrasp>,
    /// The object classes, in index order.
    pub objects: Vec<CatalogObject>,
}

impl Catalog {
    /// The catalog of a planner.
    pub fn of(planner: &Planner) -> Catalog {
        Catalog {
            grasps: planner
                .taxonomy()
                .grasps()
                .iter()
                .map(|g| CatalogGrasp {
                    id: g.id,
                    slug: g.slug.clone(),
                    name: g.name.clone(),
                })
                .collect(),
            objects: planner
                .objects()
                .classes()
                .iter()
                .enumerate()
                .map(|(m, c)| CatalogObject {
                    id: ObjectId(m as u8),
                    slug: c.slug.clone(),
                    members: c.members.clone(),
                })
                .collect(),
        }
    }

    /// A grasp given as its id (`"24"`) or its name (`"tip-pinch"`, `"Tip Pinch"`).
    pub fn grasp(&self, text: &str) -> Result<GraspId, UnknownGrasp> {
        let found = match grasp_key(text) {
            Some(GraspKey::Id(n)) => self.grasps.iter().find(|g| u64::from(g.id.get()) == n),
            Some(GraspKey::Slug(slug)) => self.grasps.iter().find(|g| g.slug == slug),
            None => None,
        };
        found.map(|g| g.id).ok_or_else(|| UnknownGrasp {
            text: text.to_string(),
            count: self.grasps.len(),
        })
    }

    /// An object class given as its slug (`"bottle"`) or a member (`"can"`,
    /// `"Test Tube"`, `"rubik's cube"`).
    pub fn object(&self, text: &str) -> Result<ObjectId, UnknownObject> {
        object_key(text)
            .and_then(|key| {
                self.objects
                    .iter()
                    .find(|o| o.slug == key || o.members.iter().any(|m| slugify(m) == key))
            })
            .map(|o| o.id)
            .ok_or_else(|| UnknownObject {
                text: text.to_string(),
                classes: self
                    .objects
                    .iter()
                    .map(|o| o.slug.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}

/// The learned model as the daemon exported it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelExport {
    /// The default horizon.
    pub horizon: usize,
    /// ha.
    pub prior_weight: f64,
    /// p of simple prior transitions.
    pub simple_p: f64,
    /// p of complex prior transitions.
    pub complex_p: f64,
    /// The expert table as [`category`] codes, from * 33 + to.
    pub prior: Vec<u32>,
    /// p in the transition layout ([`CatalogSize::transition_cell`]).
    pub p: Vec<f64>,
    /// Observed attempts, same layout.
    pub attempts: Vec<u32>,
    /// Observed successes, same layout.
    pub successes: Vec<u32>,
    /// This robot's own attempts (what an export carries), same layout.
    pub own_attempts: Vec<u32>,
    /// This robot's own successes.
    pub own_successes: Vec<u32>,
    /// The model's fingerprint, the catalog's, the daemon's origin and its log's last
    /// sequence number.
    pub source: ModelSource,
    /// The daemon's grasp and object names.
    pub catalog: Catalog,
}

impl ModelExport {
    /// The catalog's size (the layout of the per-transition arrays).
    pub fn size(&self) -> CatalogSize {
        CatalogSize {
            grasps: GRASPS,
            objects: self.catalog.objects.len(),
        }
    }
}

/// Reads a model answer, checking every field.
pub fn read_model(r: &WireModelResponse) -> Result<ModelExport, BadResponse> {
    let objects = r.object_count as usize;
    if objects > MAX_OBJECTS || r.grasp_count as usize != GRASPS {
        return Err(BadResponse("model size out of range"));
    }
    let cells = objects * GRASPS * GRASPS;
    if !r.p[..cells].iter().all(|p| probability(*p)) || r.prior.iter().any(|c| *c > category::SIMPLE) {
        return Err(BadResponse("model values out of range"));
    }
    let member_count = r.member_count as usize;
    if member_count > MAX_MEMBERS
        || r.member_class[..member_count]
            .iter()
            .any(|&m| m as usize >= objects)
    {
        return Err(BadResponse("catalog members out of range"));
    }
    let mut catalog = Catalog {
        grasps: Vec::with_capacity(GRASPS),
        objects: Vec::with_capacity(objects),
    };
    for (id, (slug, name)) in GraspId::all().zip(r.grasp_slugs.iter().zip(&r.grasp_names)) {
        catalog.grasps.push(CatalogGrasp {
            id,
            slug: read_name(slug)?,
            name: read_name(name)?,
        });
    }
    for (m, slug) in r.object_slugs[..objects].iter().enumerate() {
        catalog.objects.push(CatalogObject {
            id: ObjectId(m as u8),
            slug: read_name(slug)?,
            members: Vec::new(),
        });
    }
    for (name, &class) in r.members[..member_count].iter().zip(&r.member_class) {
        catalog.objects[class as usize].members.push(read_name(name)?);
    }
    Ok(ModelExport {
        horizon: r.horizon as usize,
        prior_weight: r.prior_weight,
        simple_p: r.simple_p,
        complex_p: r.complex_p,
        prior: r.prior.to_vec(),
        p: r.p[..cells].to_vec(),
        attempts: r.attempts[..cells].to_vec(),
        successes: r.successes[..cells].to_vec(),
        own_attempts: r.own_attempts[..cells].to_vec(),
        own_successes: r.own_successes[..cells].to_vec(),
        source: ModelSource {
            catalog_fingerprint: r.catalog_fingerprint,
            model_fingerprint: r.model_fingerprint,
            origin: (u128::from(r.origin_hi) << 64) | u128::from(r.origin_lo),
            last_sequence: r.last_sequence,
        },
        catalog,
    })
}

impl Call for ModelEndpoint {
    type Args<'a> = ();
    type Output = ModelExport;

    fn fill(_: &(), _: &mut WireInfoRequest) {}

    fn read(_: &(), r: &WireModelResponse) -> Result<ModelExport, BadResponse> {
        read_model(r)
    }

    fn refusal(_: &(), rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::Contract(rejection)
    }
}
