//! The Feix grasp taxonomy (33 canonical grasp types) and the failure state.

use crate::names::{GraspKey, grasp_key, slugify};
use serde::Deserialize;
use std::fmt;

/// Text of the shipped taxonomy (Appendix A of the seed thesis).
pub const SHIPPED_TAXONOMY: &str = include_str!("../data/taxonomy.toml");

/// A grasp type id, 1-based as in the Feix taxonomy (1 = Large Diameter ... 33 =
/// Inferior Pincer).
///
/// Only ids 1 to [`GraspId::MAX`] can be made ([`GraspId::new`], [`grasp_id!`](crate::grasp_id),
/// or resolving a name with [`Taxonomy::parse_grasp`]), so an id out of that range cannot
/// reach a planner or a daemon. Whether a smaller taxonomy has the grasp is
/// [`Taxonomy::grasp`]'s to say.
///
/// ```
/// use inhand_policies::{GraspId, grasp_id};
/// assert_eq!(GraspId::new(8).unwrap(), grasp_id!(8));
/// assert!(GraspId::new(0).is_err());
/// assert!(GraspId::new(34).is_err());
/// assert_eq!(grasp_id!(24).get(), 24);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct GraspId(u8);

/// A number that is not a grasp id (1 to [`GraspId::MAX`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{0} is not a grasp id: ids are 1 to {max}", max = GraspId::MAX)]
pub struct GraspIdError(pub u64);

impl GraspId {
    /// The largest id: the Feix taxonomy's 33 grasp types.
    pub const MAX: u8 = 33;

    /// The grasp with this 1-based id, if it is one of the taxonomy's.
    pub const fn new(id: u8) -> Result<GraspId, GraspIdError> {
        if id >= 1 && id <= GraspId::MAX {
            Ok(GraspId(id))
        } else {
            Err(GraspIdError(id as u64))
        }
    }

    /// The 1-based id.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// The 0-based state index the solver uses for this grasp.
    ///
    /// ```
    /// assert_eq!(inhand_policies::grasp_id!(1).index(), 0);
    /// ```
    pub const fn index(self) -> usize {
        self.0 as usize - 1
    }

    /// The grasp of a 0-based state index, if there is one.
    ///
    /// ```
    /// use inhand_policies::{GraspId, grasp_id};
    /// assert_eq!(GraspId::from_index(32), Some(grasp_id!(33)));
    /// assert_eq!(GraspId::from_index(33), None);
    /// ```
    pub const fn from_index(index: usize) -> Option<GraspId> {
        if index < GraspId::MAX as usize {
            Some(GraspId(index as u8 + 1))
        } else {
            None
        }
    }

    /// Every grasp id, 1 to [`GraspId::MAX`], in order.
    pub fn all() -> impl Iterator<Item = GraspId> {
        (1..=GraspId::MAX).map(GraspId)
    }
}

impl TryFrom<u8> for GraspId {
    type Error = GraspIdError;
    fn try_from(id: u8) -> Result<GraspId, GraspIdError> {
        GraspId::new(id)
    }
}

impl TryFrom<u32> for GraspId {
    type Error = GraspIdError;
    fn try_from(id: u32) -> Result<GraspId, GraspIdError> {
        u8::try_from(id)
            .map_err(|_| GraspIdError(u64::from(id)))
            .and_then(GraspId::new)
    }
}

impl From<GraspId> for u8 {
    fn from(g: GraspId) -> u8 {
        g.0
    }
}

impl fmt::Display for GraspId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A state of the MDP: a grasp type, or the absorbing failure state (phi in the thesis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// The hand holds the object in this grasp type.
    Grasp(GraspId),
    /// A transition failed: the object fell, the grasp is unstable or not the one aimed
    /// at. Absorbing: no action leaves it (eq. 4.7-4.8).
    Failure,
}

/// Power, intermediate or precision grasp (Feix's "type").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GraspKind {
    /// The object is held against the palm or the fingers' inner surfaces.
    Power,
    /// Between power and precision (most side-opposition grasps).
    Intermediate,
    /// The object is held by the finger tips or pads.
    Precision,
}

/// The opposition type: which hand surfaces press against each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Opposition {
    /// Palm against fingers.
    Palm,
    /// Finger pads against thumb pad.
    Pad,
    /// Thumb against the side of a finger.
    Side,
}

impl fmt::Display for GraspKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            GraspKind::Power => "power",
            GraspKind::Intermediate => "intermediate",
            GraspKind::Precision => "precision",
        })
    }
}

impl fmt::Display for Opposition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Opposition::Palm => "palm",
            Opposition::Pad => "pad",
            Opposition::Side => "side",
        })
    }
}

/// The thumb position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Thumb {
    /// Thumb rotated away from the palm, opposing the fingers.
    Abducted,
    /// Thumb alongside the index.
    Adducted,
}

/// A virtual finger: a set of hand parts acting together (bit 0 = palm, bits 1-5 =
/// thumb ... little finger), possibly marked optional as "(1)" in the taxonomy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VirtualFinger {
    /// Bit 0 = palm, bit d = digit d (1 = thumb ... 5 = little finger).
    pub parts: u8,
    /// Written in parentheses in the taxonomy: the part may or may not take part.
    pub optional: bool,
}

/// Why a virtual finger's notation was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum VirtualFingerError {
    /// Not the palm or a digit 1-5.
    #[error("'{0}' is not a hand part (P or digit 1-5)")]
    Part(String),
    /// A range that is not one of digits, low to high.
    #[error("'{0}' is not a digit range such as 2-5")]
    Range(String),
}

impl VirtualFinger {
    /// Parses the taxonomy notation: `P`, `1`, `2-5`, `(1)`.
    ///
    /// ```
    /// use inhand_policies::VirtualFinger;
    /// let vf = VirtualFinger::parse("2-4").unwrap();
    /// assert_eq!(vf.digit_count(), 3);
    /// assert!(VirtualFinger::parse("2-9").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<VirtualFinger, VirtualFingerError> {
        let text = text.trim();
        let (inner, optional) = match text.strip_prefix('(').and_then(|t| t.strip_suffix(')')) {
            Some(inner) => (inner.trim(), true),
            None => (text, false),
        };
        let digit = |s: &str| -> Result<u8, VirtualFingerError> {
            match s.trim() {
                "P" | "p" => Ok(0),
                d => match d.parse::<u8>() {
                    Ok(n @ 1..=5) => Ok(n),
                    _ => Err(VirtualFingerError::Part(d.to_string())),
                },
            }
        };
        let parts = match inner.split_once('-') {
            Some((lo, hi)) => {
                let (lo, hi) = (digit(lo)?, digit(hi)?);
                if lo == 0 || lo > hi {
                    return Err(VirtualFingerError::Range(inner.to_string()));
                }
                (lo..=hi).fold(0u8, |acc, d| acc | (1 << d))
            }
            None => 1 << digit(inner)?,
        };
        Ok(VirtualFinger { parts, optional })
    }

    /// Number of digits (not counting the palm) in this virtual finger.
    pub fn digit_count(self) -> u32 {
        (self.parts & !1).count_ones()
    }

    /// True when every part of `self` is also in `other`.
    pub fn is_subset_of(self, other: VirtualFinger) -> bool {
        self.parts & !other.parts == 0
    }
}

impl fmt::Display for VirtualFinger {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<u8> = (0..=5).filter(|d| self.parts & (1 << d) != 0).collect();
        let name = |d: u8| if d == 0 { "P".to_string() } else { d.to_string() };
        let body = match parts.as_slice() {
            [] => String::new(),
            [one] => name(*one),
            [first, .., last] if *first != 0 && usize::from(last - first) + 1 == parts.len() => {
                format!("{first}-{last}")
            }
            many => many.iter().map(|d| name(*d)).collect::<Vec<_>>().join(","),
        };
        if self.optional {
            write!(f, "({body})")
        } else {
            write!(f, "{body}")
        }
    }
}

/// One canonical grasp type with the taxonomy's attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// 1-based id.
    pub id: GraspId,
    /// Name as in the taxonomy, e.g. "Tip Pinch".
    pub name: String,
    /// Lowercase, hyphenated name accepted on the command line, e.g. "tip-pinch".
    pub slug: String,
    /// Power, intermediate or precision.
    pub kind: GraspKind,
    /// Palm, pad or side opposition.
    pub opposition: Opposition,
    /// Thumb abducted or adducted.
    pub thumb: Thumb,
    /// Virtual finger 1.
    pub vf1: VirtualFinger,
    /// Virtual finger 2.
    pub vf2: VirtualFinger,
    /// Virtual finger 3 (opposes a task force), where the taxonomy has one.
    pub vf3: Option<VirtualFinger>,
}

/// Why a taxonomy file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaxonomyError {
    /// Not valid TOML of the expected shape.
    #[error("taxonomy: {0}")]
    Syntax(String),
    /// A field is out of range or the ids are not 1..=N in order.
    #[error("taxonomy: grasp {id}: {message}")]
    Invalid {
        /// The offending grasp's id as written.
        id: u32,
        /// What is wrong.
        message: String,
    },
}

/// Why a grasp given as text was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown grasp '{text}': expected an id 1-{count} or a name such as tip-pinch")]
pub struct UnknownGrasp {
    /// What was given.
    pub text: String,
    /// How many grasps the taxonomy has.
    pub count: usize,
}

/// The grasp taxonomy: the states of the MDP, apart from the failure state.
#[derive(Clone, Debug, PartialEq)]
pub struct Taxonomy {
    grasps: Vec<Grasp>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaxonomyFile {
    grasp: Vec<GraspRecord>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspRecord {
    id: u32,
    name: String,
    #[serde(rename = "type")]
    kind: GraspKind,
    opposition: Opposition,
    thumb: Thumb,
    vf1: String,
    vf2: String,
    vf3: Option<String>,
}

impl Taxonomy {
    /// The shipped 33-grasp Feix taxonomy.
    ///
    /// ```
    /// let taxonomy = inhand_policies::Taxonomy::shipped();
    /// assert_eq!(taxonomy.len(), 33);
    /// assert_eq!(taxonomy.grasp(inhand_policies::grasp_id!(24)).unwrap().slug, "tip-pinch");
    /// ```
    pub fn shipped() -> Taxonomy {
        Taxonomy::parse(SHIPPED_TAXONOMY).expect("the shipped taxonomy is valid")
    }

    /// Parses a taxonomy in the TOML shape of `policies/data/taxonomy.toml`.
    ///
    /// Ids must run 1, 2, ... N in order, N at most [`GraspId::MAX`].
    pub fn parse(text: &str) -> Result<Taxonomy, TaxonomyError> {
        let file: TaxonomyFile = toml::from_str(text).map_err(|e| TaxonomyError::Syntax(e.to_string()))?;
        let mut grasps = Vec::with_capacity(file.grasp.len());
        for (position, record) in file.grasp.into_iter().enumerate() {
            let invalid = |message: String| TaxonomyError::Invalid {
                id: record.id,
                message,
            };
            if record.id as usize != position + 1 || record.id > u32::from(GraspId::MAX) {
                return Err(invalid(format!(
                    "ids must run 1, 2, ... in order up to {}; expected {}",
                    GraspId::MAX,
                    position + 1
                )));
            }
            let vf = |field: &str, text: &str| {
                VirtualFinger::parse(text).map_err(|m| invalid(format!("{field}: {m}")))
            };
            let slug = slugify(&record.name);
            if slug.is_empty() || slug.chars().all(|c| c.is_ascii_digit()) {
                return Err(invalid(format!("name '{}' gives no usable slug", record.name)));
            }
            if grasps.iter().any(|g: &Grasp| g.slug == slug) {
                return Err(invalid(format!("name '{}' is used twice", record.name)));
            }
            grasps.push(Grasp {
                id: GraspId(record.id as u8), // checked against MAX above
                vf1: vf("vf1", &record.vf1)?,
                vf2: vf("vf2", &record.vf2)?,
                vf3: record.vf3.as_deref().map(|t| vf("vf3", t)).transpose()?,
                name: record.name,
                slug,
                kind: record.kind,
                opposition: record.opposition,
                thumb: record.thumb,
            });
        }
        if grasps.is_empty() {
            return Err(TaxonomyError::Syntax("no [[grasp]] entries".into()));
        }
        Ok(Taxonomy { grasps })
    }

    /// Number of grasp types (33 for the shipped taxonomy).
    pub fn len(&self) -> usize {
        self.grasps.len()
    }

    /// Always false: a taxonomy has at least one grasp.
    pub fn is_empty(&self) -> bool {
        self.grasps.is_empty()
    }

    /// All grasps in id order.
    pub fn grasps(&self) -> &[Grasp] {
        &self.grasps
    }

    /// The grasp with this id, or `None` if the id is beyond this taxonomy's.
    pub fn grasp(&self, id: GraspId) -> Option<&Grasp> {
        self.grasps.get(id.index())
    }

    /// Accepts a grasp as its id (`"24"`) or its slug (`"tip-pinch"`, case-insensitive;
    /// spaces work as hyphens, so `"Tip Pinch"` too).
    ///
    /// ```
    /// let t = inhand_policies::Taxonomy::shipped();
    /// assert_eq!(t.parse_grasp("tip-pinch").unwrap().get(), 24);
    /// assert_eq!(t.parse_grasp(" 9 ").unwrap().get(), 9);
    /// assert!(t.parse_grasp("34").is_err());
    /// assert!(t.parse_grasp("0").is_err());
    /// ```
    pub fn parse_grasp(&self, text: &str) -> Result<GraspId, UnknownGrasp> {
        let found = match grasp_key(text) {
            Some(GraspKey::Id(n)) => u8::try_from(n)
                .ok()
                .and_then(|id| GraspId::new(id).ok())
                .filter(|&g| self.grasp(g).is_some()),
            Some(GraspKey::Slug(slug)) => self.grasps.iter().find(|g| g.slug == slug).map(|g| g.id),
            None => None,
        };
        found.ok_or_else(|| UnknownGrasp {
            text: text.to_string(),
            count: self.len(),
        })
    }
}
