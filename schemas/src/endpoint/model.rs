//! `P/model`: the learned model (p and the observed counts of every transition, the
//! expert table, whose counts they are) and the daemon's catalog of names, so a client
//! resolves "test tube" or "tip-pinch" against the daemon it talks to.

use crate::endpoint::stats::WireInfoRequest;
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::codes::{GRASPS, MAX_CLASSES, MAX_OBJECTS, MODEL_CELLS, category};
use crate::header::{ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    CatalogSize, Category, ClassId, GraspId, GraspKey, ObjectId, Planner, UnknownGrasp, UnknownObject, grasp_key,
    object_key, slugify,
};

/// Bytes of one name slot (UTF-8, padded with zero bytes).
pub const NAME_BYTES: usize = 32;

/// A name as the wire carries it.
pub type WireName = [u8; NAME_BYTES];

/// The learned model and the names of its grasps, objects and classes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ModelResponse.v3")]
#[repr(C)]
pub struct WireModelResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Objects (the rest of the per-object arrays is 0).
    pub object_count: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// The default horizon.
    pub horizon: u32,
    /// Object classes (the rest of `class_slugs` is 0).
    pub class_count: u32,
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
    /// The strength of an object's class pool, in imaginary trials.
    pub pool_strength: f64,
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
    /// Per object: its cylinder's diameter, mm.
    pub object_diameter_mm: [f64; MAX_OBJECTS],
    /// Per object: its cylinder's length, mm.
    pub object_length_mm: [f64; MAX_OBJECTS],
    /// Per object: its class index.
    pub object_class: [u32; MAX_OBJECTS],
    /// Grasp slugs by id - 1, e.g. "tip-pinch".
    pub grasp_slugs: [WireName; GRASPS],
    /// Grasp names by id - 1, e.g. "Tip Pinch".
    pub grasp_names: [WireName; GRASPS],
    /// Class slugs by index, e.g. "bottle".
    pub class_slugs: [WireName; MAX_CLASSES],
    /// Object names by id, e.g. "can", "test tube".
    pub object_names: [WireName; MAX_OBJECTS],
}

headed!(WireResponse, ResponseHeader: WireModelResponse);

/// The learned model (large and rare: one in flight).
#[derive(Debug, Clone, Copy)]
pub struct ModelEndpoint;

impl Endpoint for ModelEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireModelResponse { header, object_count, grasp_count, horizon, class_count, prior_weight, catalog_fingerprint, model_fingerprint, simple_p, complex_p, pool_strength, prior, _reserved2, p, attempts, successes, own_attempts, own_successes, origin_hi, origin_lo, last_sequence, object_diameter_mm, object_length_mm, object_class, grasp_slugs, grasp_names, class_slugs, object_names }),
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
    /// More objects than the contract carries.
    #[error("the wire contract carries at most {MAX_OBJECTS} objects; this catalog has {0}")]
    Objects(usize),
    /// More object classes than the contract carries.
    #[error("the wire contract carries at most {MAX_CLASSES} object classes; this catalog has {0}")]
    Classes(usize),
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
    if classes.len() > MAX_CLASSES {
        return Err(ContractError::Classes(classes.len()));
    }
    let grasps = planner.taxonomy().grasps();
    let names = grasps
        .iter()
        .flat_map(|g| [g.slug.as_str(), g.name.as_str()])
        .chain(classes.iter().map(|c| c.slug.as_str()))
        .chain(planner.objects().objects().iter().map(|o| o.name.as_str()));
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
    let objects = planner.objects().objects();
    let classes = planner.objects().classes();
    out.object_count = objects.len().min(MAX_OBJECTS) as u32;
    out.class_count = classes.len().min(MAX_CLASSES) as u32;
    out.pool_strength = planner.config().pool_strength;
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
    for object in (0..objects.len().min(MAX_OBJECTS)).map(|m| ObjectId(m as u32)) {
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
    for (slot, class) in out.class_slugs.iter_mut().zip(classes) {
        write_name(slot, &class.slug);
    }
    for (m, object) in objects.iter().enumerate().take(MAX_OBJECTS) {
        write_name(&mut out.object_names[m], &object.name);
        out.object_class[m] = u32::from(object.class.0);
        out.object_diameter_mm[m] = object.diameter_mm;
        out.object_length_mm[m] = object.length_mm;
    }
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

/// An object of the daemon's catalog.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogObject {
    /// Its id.
    pub id: ObjectId,
    /// Its name, e.g. "test tube".
    pub name: String,
    /// Its class.
    pub class: ClassId,
    /// Its cylinder's diameter, mm.
    pub diameter_mm: f64,
    /// Its cylinder's length, mm.
    pub length_mm: f64,
}

/// An object class of the daemon's catalog.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CatalogClass {
    /// Its index.
    pub id: ClassId,
    /// Its slug, e.g. "bottle".
    pub slug: String,
    /// The names of its objects, e.g. "bottle", "can", "spray".
    pub members: Vec<String>,
}

/// The names of a daemon's grasps, objects and classes, resolved by the same rule as
/// the planner's own ([`inhand_policies::Taxonomy::parse_grasp`],
/// [`inhand_policies::ObjectCatalog::resolve`]).
///
/// ```
/// use inhand_policies::{Planner, grasp_id};
/// use inhand_schemas::Catalog;
/// let catalog = Catalog::of(&Planner::shipped());
/// assert_eq!(catalog.grasp("Tip Pinch").unwrap(), grasp_id!(24));
/// let tube = catalog.object("test tube").unwrap();
/// assert_ne!(tube, catalog.object("pen").unwrap());
/// assert_eq!(catalog.class_of(tube).unwrap().slug, "pen");
/// assert!(catalog.object("anvil").is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Catalog {
    /// The grasps, in id order.
    pub grasps: Vec<CatalogGrasp>,
    /// The objects, in id order.
    pub objects: Vec<CatalogObject>,
    /// The object classes, in index order.
    pub classes: Vec<CatalogClass>,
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
                .objects()
                .iter()
                .enumerate()
                .map(|(m, o)| CatalogObject {
                    id: ObjectId(m as u32),
                    name: o.name.clone(),
                    class: o.class,
                    diameter_mm: o.diameter_mm,
                    length_mm: o.length_mm,
                })
                .collect(),
            classes: planner
                .objects()
                .classes()
                .iter()
                .enumerate()
                .map(|(m, c)| CatalogClass {
                    id: ClassId(m as u8),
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

    /// An object given as its name (`"can"`, `"Test Tube"`, `"rubik's cube"`); a
    /// class slug no object is named is refused with the class's objects.
    pub fn object(&self, text: &str) -> Result<ObjectId, UnknownObject> {
        let key = object_key(text);
        if let Some(o) = key
            .as_deref()
            .and_then(|key| self.objects.iter().find(|o| slugify(&o.name) == key))
        {
            return Ok(o.id);
        }
        if let Some(class) = key.and_then(|key| self.classes.iter().find(|c| c.slug == key)) {
            return Err(UnknownObject::Class {
                text: text.to_string(),
                objects: class.members.join(", "),
            });
        }
        Err(UnknownObject::Name {
            text: text.to_string(),
        })
    }

    /// The first object of a class (the one named as the class in the shipped
    /// catalog).
    pub fn first_of(&self, class: ClassId) -> Option<ObjectId> {
        self.objects.iter().find(|o| o.class == class).map(|o| o.id)
    }

    /// The class of an object.
    pub fn class_of(&self, object: ObjectId) -> Option<&CatalogClass> {
        let class = self.objects.get(object.index())?.class;
        self.classes.get(class.index())
    }
}

/// The learned model as the daemon exported it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelExport {
    /// The default horizon.
    pub horizon: usize,
    /// ha.
    pub prior_weight: f64,
    /// k: the strength of an object's class pool.
    pub pool_strength: f64,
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
    // Written so that NaN fails.
    if !(r.pool_strength > 0.0 && r.pool_strength <= 1e9) {
        return Err(BadResponse("pool strength out of range"));
    }
    if !r.p[..cells].iter().all(|p| probability(*p)) || r.prior.iter().any(|c| *c > category::SIMPLE) {
        return Err(BadResponse("model values out of range"));
    }
    let classes = r.class_count as usize;
    if classes == 0 || classes > MAX_CLASSES || r.object_class[..objects].iter().any(|&c| c as usize >= classes) {
        return Err(BadResponse("object classes out of range"));
    }
    let cylinder = |d: f64, l: f64| inhand_policies::check_cylinder(d, l).is_ok();
    if !(0..objects).all(|m| cylinder(r.object_diameter_mm[m], r.object_length_mm[m])) {
        return Err(BadResponse("an object's cylinder out of range"));
    }
    let mut catalog = Catalog {
        grasps: Vec::with_capacity(GRASPS),
        objects: Vec::with_capacity(objects),
        classes: Vec::with_capacity(classes),
    };
    for (id, (slug, name)) in GraspId::all().zip(r.grasp_slugs.iter().zip(&r.grasp_names)) {
        catalog.grasps.push(CatalogGrasp {
            id,
            slug: read_name(slug)?,
            name: read_name(name)?,
        });
    }
    for (m, slug) in r.class_slugs[..classes].iter().enumerate() {
        catalog.classes.push(CatalogClass {
            id: ClassId(m as u8),
            slug: read_name(slug)?,
            members: Vec::new(),
        });
    }
    for (m, name) in r.object_names[..objects].iter().enumerate() {
        let (name, class) = (read_name(name)?, r.object_class[m]);
        catalog.classes[class as usize].members.push(name.clone());
        catalog.objects.push(CatalogObject {
            id: ObjectId(m as u32),
            name,
            class: ClassId(class as u8),
            diameter_mm: r.object_diameter_mm[m],
            length_mm: r.object_length_mm[m],
        });
    }
    Ok(ModelExport {
        horizon: r.horizon as usize,
        prior_weight: r.prior_weight,
        pool_strength: r.pool_strength,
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
