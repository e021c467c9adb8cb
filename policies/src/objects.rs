//! The objects and their 9 classes: each object's class and cylinder, each class's
//! compatible grasps and the naive Bayes classifier over cylinder dimensions (section
//! 4.2 of the seed).
//!
//! The object is the unit of the model (the thesis's p_ijm): an [`ObjectId`] names
//! one object; its class ([`ClassId`]) gives its feasible grasps, its prior and its
//! pool. Ids are stable: class k's first object is object k (so a state directory
//! from when classes were the unit keeps its meaning, each class's counts its first
//! object's, which the shipped catalog names as the class), the others follow in
//! file order.

use crate::names::{object_key, slugify};
use crate::taxonomy::{GraspId, Taxonomy};
use serde::Deserialize;
use std::fmt;

/// Text of the shipped object classes (Tables 4.1, 4.3, 4.4 and Fig. 4.6).
pub const SHIPPED_OBJECTS: &str = include_str!("../data/objects.toml");

/// An object's stable id (0-based): the unit of the model, what the wire carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct ObjectId(pub u32);

impl ObjectId {
    /// The 0-based index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Index of an object class in its [`ObjectCatalog`] (0-based, in file order).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(transparent)]
pub struct ClassId(pub u8);

impl ClassId {
    /// The 0-based index.
    pub fn index(self) -> usize {
        usize::from(self.0)
    }
}

impl fmt::Display for ClassId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A Gaussian over one cylinder dimension, in millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gaussian {
    /// Mean, mm.
    pub mean: f64,
    /// Variance, mm squared.
    pub variance: f64,
}

impl Gaussian {
    /// Natural log of the density at `x`.
    fn ln_pdf(self, x: f64) -> f64 {
        let d = x - self.mean;
        -0.5 * (2.0 * std::f64::consts::PI * self.variance).ln() - d * d / (2.0 * self.variance)
    }
}

/// One object class: objects manipulated the same way.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectClass {
    /// Short name used on the command line and in JSON, e.g. "bottle".
    pub slug: String,
    /// Human name listing the representative objects, e.g. "Bottle, Can, Spray".
    pub name: String,
    /// Member object names (lowercase), e.g. ["bottle", "can", "spray"].
    pub members: Vec<String>,
    /// Bit `g.index()` set when grasp `g` is feasible on this class.
    compatible: u64,
    /// Classifier Gaussian over the diameter.
    pub diameter_mm: Gaussian,
    /// Classifier Gaussian over the length.
    pub length_mm: Gaussian,
}

impl ObjectClass {
    /// True when the grasp type is feasible on this class (Fig. 4.6).
    pub fn is_compatible(&self, grasp: GraspId) -> bool {
        self.compatible & (1u64 << grasp.index()) != 0
    }

    /// The compatible grasp ids, ascending.
    pub fn compatible_grasps(&self) -> Vec<GraspId> {
        GraspId::all().filter(|g| self.is_compatible(*g)).collect()
    }
}

/// Why an object catalog file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CatalogError {
    /// Not valid TOML of the expected shape.
    #[error("objects: {0}")]
    Syntax(String),
    /// A class is inconsistent.
    #[error("objects: class '{class}': {message}")]
    Invalid {
        /// The class slug.
        class: String,
        /// What is wrong.
        message: String,
    },
}

/// Why an object name was not resolved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnknownObject {
    /// No object has this name.
    #[error(
        "unknown object '{text}': expected an object's name such as can or test tube (`inhand objects` lists them)"
    )]
    Name {
        /// What was given.
        text: String,
    },
    /// The name is a class's, and no object of the class has it.
    #[error("'{text}' is a class, not an object: name one of its objects ({objects})")]
    Class {
        /// What was given.
        text: String,
        /// The class's objects, comma separated.
        objects: String,
    },
}

/// Why a classification was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ClassifyError {
    /// Diameter not a finite number in (0, 10000] mm.
    #[error("diameter {0} mm is not a finite length in (0, 10000] mm")]
    Diameter(f64),
    /// Length not a finite number in (0, 10000] mm.
    #[error("length {0} mm is not a finite length in (0, 10000] mm")]
    Length(f64),
}

/// The result of classifying a cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classification {
    /// The most probable class.
    pub class: ClassId,
    /// Posterior probability of each class (uniform class prior), summing to 1.
    /// Only the first `count` entries are meaningful.
    pub posterior: [f64; MAX_OBJECT_CLASSES],
    /// Number of classes.
    pub count: usize,
}

/// Most object classes a catalog may hold (the classifier's posterior is a fixed array).
pub const MAX_OBJECT_CLASSES: usize = 32;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectRecord {
    name: String,
    class: String,
    diameter_mm: f64,
    length_mm: f64,
}

/// An object the catalog knows: its name, its class and its cylinder (Tables 4.2 and
/// 4.3 for the shipped ones).
#[derive(Clone, Debug, PartialEq)]
pub struct KnownObject {
    /// Its name (lowercase), e.g. "test tube".
    pub name: String,
    /// Its class.
    pub class: ClassId,
    /// Cylinder diameter, mm.
    pub diameter_mm: f64,
    /// Cylinder length, mm.
    pub length_mm: f64,
    /// Retired ([`ObjectCatalog::retire`]): its history kept, it learns no more.
    pub retired: bool,
    /// Retired with its name given up: no longer found by it, free for another.
    pub name_freed: bool,
}

impl KnownObject {
    /// True when its name still names it (not retired with the name given up).
    fn holds_name(&self) -> bool {
        !self.name_freed
    }
}

/// Longest object name, in bytes (a wire name slot).
pub const MAX_OBJECT_NAME: usize = 32;

/// Why a registration, rename or retirement was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectChangeError {
    /// Empty, over-long, or without a letter or digit.
    #[error(
        "object name '{0}' is not a name: 1 to 32 bytes of letters, digits, spaces, '-', '_' or \"'\", with a letter or a digit"
    )]
    Name(String),
    /// The name is another object's.
    #[error("the name '{name}' is object {id}'s already")]
    Taken {
        /// The name given.
        name: String,
        /// The object that has it.
        id: ObjectId,
    },
    /// The name is a class's slug of another class than the object's.
    #[error("the name '{name}' is class '{class}''s: name the object otherwise")]
    ClassName {
        /// The name given.
        name: String,
        /// The class.
        class: String,
    },
    /// NaN, negative or absurd dimensions.
    #[error(transparent)]
    Cylinder(#[from] ClassifyError),
    /// No class of this name.
    #[error("unknown class '{text}': expected one of {classes}")]
    Class {
        /// What was given.
        text: String,
        /// The class slugs, comma separated.
        classes: String,
    },
    /// No object of this name or id.
    #[error("{0}")]
    Unknown(UnknownObject),
    /// Retired already.
    #[error("object {0} is retired already")]
    Retired(ObjectId),
    /// The catalog holds as many objects as it can.
    #[error("the catalog holds {0} objects, as many as it can")]
    Full(usize),
}

/// What a registration made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Registered {
    /// The new object's id.
    pub id: ObjectId,
    /// Its class.
    pub class: ClassId,
    /// The classification that chose the class, when none was given.
    pub classification: Option<Classification>,
}

/// The object classes, and the objects of each.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectCatalog {
    classes: Vec<ObjectClass>,
    /// In file order; each class's members are its objects' names, in this order.
    objects: Vec<KnownObject>,
    /// The hand whose grasps the classes were restricted to (`None`: the Shadow
    /// hand's, every grasp).
    hand: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogFile {
    class: Vec<ClassRecord>,
    #[serde(default)]
    object: Vec<ObjectRecord>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClassRecord {
    slug: String,
    name: String,
    compatible: Vec<u32>,
    diameter_mm: Gaussian,
    length_mm: Gaussian,
}

impl ObjectCatalog {
    /// The shipped 9 classes.
    ///
    /// ```
    /// let taxonomy = inhand_policies::Taxonomy::shipped();
    /// let objects = inhand_policies::ObjectCatalog::shipped(&taxonomy);
    /// assert_eq!(objects.class_count(), 9);
    /// assert_eq!(objects.object_count(), 19);
    /// ```
    pub fn shipped(taxonomy: &Taxonomy) -> ObjectCatalog {
        ObjectCatalog::parse(SHIPPED_OBJECTS, taxonomy).expect("the shipped objects are valid")
    }

    /// These classes as `hand` can hold them: each class keeps the compatible grasps
    /// the hand can hold (the planner then treats the others as Fig. 4.6's
    /// incompatible grasps: every transition from or to them is impossible).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let objects = ObjectCatalog::shipped(&t);
    /// let shadow = objects.for_hand(&HandProfile::shipped("shadow", &t).unwrap());
    /// assert_eq!(shadow.classes(), objects.classes());
    /// assert_eq!((objects.hand(), shadow.hand()), ("shadow", "shadow"));
    /// let allegro = objects.for_hand(&HandProfile::shipped("allegro", &t).unwrap());
    /// let pen = objects.resolve("pen").unwrap();
    /// assert!(!allegro.class_of(pen).unwrap().is_compatible(grasp_id!(6)));
    /// ```
    pub fn for_hand(&self, hand: &crate::HandProfile) -> ObjectCatalog {
        let mut out = self.clone();
        for class in &mut out.classes {
            class.compatible &= hand.holdable_mask();
        }
        out.hand = Some(hand.name().to_string());
        out
    }

    /// The name of the hand these classes are for ([`ObjectCatalog::for_hand`]):
    /// `shadow`, the default, unless restricted to another.
    pub fn hand(&self) -> &str {
        self.hand.as_deref().unwrap_or("shadow")
    }

    /// Parses classes in the TOML shape of `policies/data/objects.toml`, checking grasp
    /// ids against `taxonomy`, that names resolve to one class only, and that the
    /// classifier parameters are finite with positive variances.
    pub fn parse(text: &str, taxonomy: &Taxonomy) -> Result<ObjectCatalog, CatalogError> {
        let file: CatalogFile = toml::from_str(text).map_err(|e| CatalogError::Syntax(e.to_string()))?;
        if file.class.is_empty() || file.class.len() > MAX_OBJECT_CLASSES {
            return Err(CatalogError::Syntax(format!(
                "expected 1 to {MAX_OBJECT_CLASSES} [[class]] entries, found {}",
                file.class.len()
            )));
        }
        let mut classes: Vec<ObjectClass> = Vec::with_capacity(file.class.len());
        for record in file.class {
            let invalid = |message: String| CatalogError::Invalid {
                class: record.slug.clone(),
                message,
            };
            if slugify(&record.slug) != record.slug || record.slug.is_empty() {
                return Err(invalid("slug must be lowercase words joined by '-'".into()));
            }
            let mut compatible = 0u64;
            for &g in &record.compatible {
                if g == 0 || g as usize > taxonomy.len() {
                    return Err(invalid(format!("compatible grasp {g} is not in the taxonomy")));
                }
                compatible |= 1 << (g - 1);
            }
            for (field, gaussian) in [
                ("diameter_mm", record.diameter_mm),
                ("length_mm", record.length_mm),
            ] {
                // Written so that NaN fails.
                if !(gaussian.mean.is_finite() && gaussian.variance > 0.0 && gaussian.variance.is_finite()) {
                    return Err(invalid(format!(
                        "{field} needs a finite mean and a finite positive variance"
                    )));
                }
            }
            let class = ObjectClass {
                slug: record.slug.clone(),
                name: record.name,
                members: Vec::new(),
                compatible,
                diameter_mm: record.diameter_mm,
                length_mm: record.length_mm,
            };
            if classes.iter().any(|c| c.resolves(&class.slug)) {
                return Err(invalid(format!(
                    "name '{}' already names another class",
                    class.slug
                )));
            }
            classes.push(class);
        }
        let objects = Self::parse_objects(file.object, &mut classes)?;
        Ok(ObjectCatalog {
            classes,
            objects,
            hand: None,
        })
    }

    /// The `[[object]]` entries: a known class, a name no other class or object has,
    /// and a cylinder [`check_cylinder`] takes; each becomes a member of its class.
    fn parse_objects(
        records: Vec<ObjectRecord>,
        classes: &mut [ObjectClass],
    ) -> Result<Vec<KnownObject>, CatalogError> {
        let mut objects: Vec<KnownObject> = Vec::with_capacity(records.len());
        for record in records {
            let name = record.name.trim().to_lowercase();
            let invalid = |message: String| CatalogError::Invalid {
                class: record.class.clone(),
                message: format!("object '{name}': {message}"),
            };
            let Some(class) = classes.iter().position(|c| c.slug == record.class) else {
                return Err(invalid(format!("no class '{}'", record.class)));
            };
            let key = slugify(&name);
            if key.is_empty() {
                return Err(invalid("a name needs a letter or a digit".into()));
            }
            if let Some(other) = classes.iter().position(|c| c.resolves(&key))
                && other != class
            {
                return Err(invalid(format!(
                    "the name already names class '{}'",
                    classes[other].slug
                )));
            }
            if objects.iter().any(|o| slugify(&o.name) == key) {
                return Err(invalid("two objects have this name".into()));
            }
            check_cylinder(record.diameter_mm, record.length_mm).map_err(|e| invalid(e.to_string()))?;
            classes[class].members.push(name.clone());
            objects.push(KnownObject {
                name,
                class: ClassId(class as u8),
                diameter_mm: record.diameter_mm,
                length_mm: record.length_mm,
                retired: false,
                name_freed: false,
            });
        }
        if let Some(empty) = classes.iter().find(|c| c.members.is_empty()) {
            return Err(CatalogError::Invalid {
                class: empty.slug.clone(),
                message: "no [[object]] of this class".into(),
            });
        }
        // Stable ids: class k's first object is object k, the others follow in file
        // order (see the module doc).
        let firsts: Vec<usize> = (0..classes.len())
            .map(|c| {
                objects
                    .iter()
                    .position(|o| o.class.index() == c)
                    .expect("every class has an object")
            })
            .collect();
        let rest = (0..objects.len()).filter(|i| !firsts.contains(i));
        let order: Vec<usize> = firsts.iter().copied().chain(rest).collect();
        Ok(order.into_iter().map(|i| objects[i].clone()).collect())
    }

    /// The objects in id order (the shipped: Table 4.3's 19, each class's first
    /// object first).
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// assert_eq!(objects.objects().len(), 19);
    /// let tube = objects.object("Test Tube").unwrap();
    /// assert_eq!((tube.diameter_mm, tube.length_mm), (20.0, 170.0));
    /// assert_eq!(objects.class(tube.class).unwrap().slug, "pen");
    /// ```
    pub fn objects(&self) -> &[KnownObject] {
        &self.objects
    }

    /// The object of this name (case, spaces and hyphens as [`ObjectCatalog::resolve`]).
    pub fn object(&self, name: &str) -> Option<&KnownObject> {
        let key = object_key(name)?;
        self.objects
            .iter()
            .find(|o| o.holds_name() && slugify(&o.name) == key)
    }

    /// The id of the object that holds this name's key, if any.
    fn holder(&self, key: &str) -> Option<ObjectId> {
        self.objects
            .iter()
            .position(|o| o.holds_name() && slugify(&o.name) == key)
            .map(|i| ObjectId(i as u32))
    }

    /// The name, checked: 1 to [`MAX_OBJECT_NAME`] bytes, with a letter or digit, no
    /// other characters than an object key takes; lowercase, trimmed.
    fn checked_name(name: &str) -> Result<(String, String), ObjectChangeError> {
        let trimmed = name.trim().to_lowercase();
        let key = object_key(&trimmed).filter(|k| !k.is_empty());
        match key {
            Some(key) if trimmed.len() <= MAX_OBJECT_NAME => Ok((trimmed, key)),
            _ => Err(ObjectChangeError::Name(name.to_string())),
        }
    }

    /// A name for `class`'s new or renamed object: free, and no other class's slug.
    fn free_name(&self, name: &str, class: ClassId) -> Result<String, ObjectChangeError> {
        let (name, key) = Self::checked_name(name)?;
        if let Some(id) = self.holder(&key) {
            return Err(ObjectChangeError::Taken { name, id });
        }
        if let Some(other) = self
            .classes
            .iter()
            .position(|c| c.slug == key)
            .filter(|&c| c != class.index())
        {
            return Err(ObjectChangeError::ClassName {
                name,
                class: self.classes[other].slug.clone(),
            });
        }
        Ok(name)
    }

    /// The refusal of a class this catalog does not have, listing the ones it has.
    fn unknown_class(&self, text: &str) -> ObjectChangeError {
        ObjectChangeError::Class {
            text: text.to_string(),
            classes: self
                .classes
                .iter()
                .map(|c| c.slug.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// A class given by its slug (`"mug-body"`, `"Mug body"`).
    pub fn class_by_slug(&self, text: &str) -> Result<ClassId, ObjectChangeError> {
        let key = object_key(text).unwrap_or_default();
        self.classes
            .iter()
            .position(|c| c.slug == key)
            .map(|i| ClassId(i as u8))
            .ok_or_else(|| self.unknown_class(text))
    }

    /// Registers a robot's own object: a free name, its cylinder, and its class (by
    /// default the naive Bayes classifier's on the cylinder, as the thesis does for a
    /// new object). The new object takes the next id, for ever. Refused, changing
    /// nothing: a name that is not one or is taken, NaN, negative or absurd
    /// dimensions, an unknown class, a catalog of `max_objects` already.
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let mut objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let mug = objects.register("Red mug", 80.0, 95.0, None, 64).unwrap();
    /// assert_eq!(mug.id.0, 19);
    /// assert_eq!(objects.class(mug.class).unwrap().slug, "mug-body");
    /// assert!(mug.classification.unwrap().posterior[mug.class.index()] > 0.5);
    /// assert_eq!(objects.resolve("red mug"), Ok(mug.id));
    /// assert!(objects.register("red-mug", 80.0, 95.0, None, 64).is_err()); // taken
    /// assert!(objects.register("jar", f64::NAN, 95.0, None, 64).is_err());
    /// ```
    pub fn register(
        &mut self,
        name: &str,
        diameter_mm: f64,
        length_mm: f64,
        class: Option<ClassId>,
        max_objects: usize,
    ) -> Result<Registered, ObjectChangeError> {
        if self.objects.len() >= max_objects.min(u32::MAX as usize) {
            return Err(ObjectChangeError::Full(self.objects.len()));
        }
        let classification = match class {
            Some(_) => {
                check_cylinder(diameter_mm, length_mm)?;
                None
            }
            None => Some(self.classify(diameter_mm, length_mm)?),
        };
        let class = class.or(classification.map(|c| c.class)).unwrap_or_default();
        if class.index() >= self.classes.len() {
            return Err(self.unknown_class(&class.to_string()));
        }
        let name = self.free_name(name, class)?;
        let id = ObjectId(self.objects.len() as u32);
        self.classes[class.index()].members.push(name.clone());
        self.objects.push(KnownObject {
            name,
            class,
            diameter_mm,
            length_mm,
            retired: false,
            name_freed: false,
        });
        Ok(Registered {
            id,
            class,
            classification,
        })
    }

    /// Renames an object (a retired one too); its id, class and history stay.
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let mut objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let can = objects.resolve("can").unwrap();
    /// objects.rename(can, "coke can").unwrap();
    /// assert_eq!(objects.resolve("Coke can"), Ok(can));
    /// assert!(objects.resolve("can").is_err());
    /// assert!(objects.rename(can, "bottle").is_err()); // another object's
    /// ```
    pub fn rename(&mut self, id: ObjectId, name: &str) -> Result<(), ObjectChangeError> {
        let Some(object) = self.objects.get(id.index()) else {
            return Err(ObjectChangeError::Unknown(UnknownObject::Name {
                text: id.to_string(),
            }));
        };
        let class = object.class;
        let (_, key) = Self::checked_name(name)?;
        if self.holder(&key) == Some(id) {
            // The same name respelled.
            let (name, _) = Self::checked_name(name)?;
            self.set_name(id, name);
            return Ok(());
        }
        let name = self.free_name(name, class)?;
        self.objects[id.index()].name_freed = false;
        self.set_name(id, name);
        Ok(())
    }

    fn set_name(&mut self, id: ObjectId, name: String) {
        let object = &mut self.objects[id.index()];
        let members = &mut self.classes[object.class.index()].members;
        if let Some(slot) = members.iter_mut().find(|m| **m == object.name) {
            *slot = name.clone();
        }
        object.name = name;
    }

    /// Retires an object: its id and history are kept, it learns no more; with
    /// `free_name` its name is given up (found no more, free for another object).
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let mut objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let spray = objects.resolve("spray").unwrap();
    /// objects.retire(spray, false).unwrap();
    /// assert!(objects.known(spray).unwrap().retired);
    /// assert_eq!(objects.resolve("spray"), Ok(spray)); // still its name
    /// assert!(objects.retire(spray, true).is_err()); // retired already
    /// ```
    pub fn retire(&mut self, id: ObjectId, free_name: bool) -> Result<(), ObjectChangeError> {
        let Some(object) = self.objects.get_mut(id.index()) else {
            return Err(ObjectChangeError::Unknown(UnknownObject::Name {
                text: id.to_string(),
            }));
        };
        if object.retired {
            return Err(ObjectChangeError::Retired(id));
        }
        object.retired = true;
        object.name_freed = free_name;
        Ok(())
    }

    /// The object with this id.
    pub fn known(&self, id: ObjectId) -> Option<&KnownObject> {
        self.objects.get(id.index())
    }

    /// Number of objects: the model's unit.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// Number of classes.
    pub fn class_count(&self) -> usize {
        self.classes.len()
    }

    /// All classes, in id order.
    pub fn classes(&self) -> &[ObjectClass] {
        &self.classes
    }

    /// The class with this id.
    pub fn class(&self, id: ClassId) -> Option<&ObjectClass> {
        self.classes.get(id.index())
    }

    /// The class of an object.
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let spoon = objects.resolve("spoon").unwrap();
    /// assert_eq!(objects.class_of(spoon).unwrap().slug, "pen");
    /// ```
    pub fn class_of(&self, id: ObjectId) -> Option<&ObjectClass> {
        self.class(self.known(id)?.class)
    }

    /// Each object's class index, in object id order (the model's pools).
    pub fn pool_of(&self) -> Vec<usize> {
        self.objects.iter().map(|o| o.class.index()).collect()
    }

    /// Resolves an object's name (`"can"`, `"Test Tube"`, `"rubik's cube"`),
    /// case-insensitively; spaces and hyphens are alike. A class slug that is no
    /// object's name is refused with the class's objects.
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let can = objects.resolve("Can").unwrap();
    /// assert_eq!(objects.class_of(can).unwrap().slug, "bottle");
    /// assert_ne!(can, objects.resolve("bottle").unwrap());
    /// assert!(objects.resolve("anvil").is_err());
    /// ```
    pub fn resolve(&self, text: &str) -> Result<ObjectId, UnknownObject> {
        let key = object_key(text);
        if let Some(id) = key.as_deref().and_then(|key| self.holder(key)) {
            return Ok(id);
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

    /// Naive Bayes classification of a cylinder (Table 4.4): the product of the
    /// diameter and length Gaussians per class, a uniform class prior, normalised to
    /// a posterior. Computed in log space so far-away inputs do not underflow to 0/0.
    ///
    /// # Arguments
    /// * `diameter_mm`, `length_mm` - the cylinder, finite and in (0, 10000] mm.
    ///
    /// # Real-time
    /// No allocation, no locks: a fixed-size posterior array.
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// let objects = inhand_policies::ObjectCatalog::shipped(&t);
    /// let c = objects.classify(15.0, 130.0).unwrap();
    /// assert_eq!(objects.class(c.class).unwrap().slug, "pen");
    /// assert!(objects.classify(f64::NAN, 1.0).is_err());
    /// ```
    pub fn classify(&self, diameter_mm: f64, length_mm: f64) -> Result<Classification, ClassifyError> {
        check_cylinder(diameter_mm, length_mm)?;
        let mut posterior = [0.0; MAX_OBJECT_CLASSES];
        let mut best = 0;
        for (i, class) in self.classes.iter().enumerate() {
            posterior[i] = class.diameter_mm.ln_pdf(diameter_mm) + class.length_mm.ln_pdf(length_mm);
            if posterior[i] > posterior[best] {
                best = i;
            }
        }
        let max = posterior[best];
        let mut sum = 0.0;
        for p in posterior.iter_mut().take(self.classes.len()) {
            *p = (*p - max).exp();
            sum += *p;
        }
        for p in posterior.iter_mut().take(self.classes.len()) {
            *p /= sum;
        }
        Ok(Classification {
            class: ClassId(best as u8),
            posterior,
            count: self.classes.len(),
        })
    }
}

/// Checks a cylinder's dimensions: what [`ObjectCatalog::classify`] refuses.
///
/// ```
/// use inhand_policies::{ClassifyError, check_cylinder};
/// assert_eq!(check_cylinder(15.0, 130.0), Ok(()));
/// assert_eq!(check_cylinder(15.0, -1.0), Err(ClassifyError::Length(-1.0)));
/// assert!(check_cylinder(f64::NAN, 1.0).is_err());
/// ```
pub fn check_cylinder(diameter_mm: f64, length_mm: f64) -> Result<(), ClassifyError> {
    // Written so that NaN fails.
    let valid = |x: f64| x > 0.0 && x <= 10_000.0;
    if !valid(diameter_mm) {
        return Err(ClassifyError::Diameter(diameter_mm));
    }
    if !valid(length_mm) {
        return Err(ClassifyError::Length(length_mm));
    }
    Ok(())
}

impl ObjectClass {
    fn resolves(&self, key: &str) -> bool {
        self.slug == key || self.members.iter().any(|m| slugify(m) == key)
    }
}
