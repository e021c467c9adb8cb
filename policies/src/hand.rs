//! Hand profiles: which hand the planner plans for, and so which of the taxonomy's
//! grasps it can hold. The thesis ties everything to the Shadow hand; a robot with
//! another hand has other feasible grasps (and, later, other atomic actions).
//!
//! A profile (TOML, embedded defaults in `policies/data/hands/`) names the hand, its
//! parts (`palm`, `thumb`, `index`, `middle`, `ring`, `little`), optionally grasps to
//! add to or remove from what the digit rule derives ([`HandProfile::rule`]), the
//! atomic actions of `policies/data/actions.toml` its low level lacks, and the
//! longest sequence it runs in one transition:
//!
//! ```toml
//! name = "allegro"
//! description = "four-fingered hand"
//! parts = ["palm", "thumb", "index", "middle", "ring"]
//! prior = "derived"   # or "shipped": the Shadow hand's expert table
//! [grasps]
//! add = []        # grasp ids or names the rule refuses but the hand holds
//! remove = [22]   # grasps the rule allows but the hand does not hold
//! [actions]
//! remove = ["gravity-rotate"]   # default: every action whose digit the hand has
//! max = 2                       # actions in one transition (default 2, at most 4)
//! ```
//!
//! The planner treats a grasp the hand cannot hold as it treats one an object class
//! cannot take (Fig. 4.6): every transition from or to it has probability 0.

pub use crate::actions::HAND_PARTS;
use crate::actions::{ActionLibrary, MAX_SEQUENCE_ACTIONS, TransitionActions};
use crate::taxonomy::{Grasp, GraspId, Opposition, Taxonomy, VirtualFinger};
use serde::Deserialize;

/// The shipped profiles, by name: the default first.
pub const SHIPPED_HANDS: [(&str, &str); 2] = [
    ("shadow", include_str!("../data/hands/shadow.toml")),
    ("allegro", include_str!("../data/hands/allegro.toml")),
];

/// A hand: its name, its parts, the grasps it can hold and the atomic actions its
/// low level runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HandProfile {
    name: String,
    description: String,
    /// Bit 0 the palm, bit d digit d.
    parts: u8,
    /// Bit g - 1: grasp g can be held.
    holdable: u64,
    /// Bit c: the action of code c is offered.
    offered: u64,
    /// The most actions one transition's sequence may have.
    max_actions: u8,
    /// Which expert prior the hand plans with.
    prior: HandPrior,
}

/// Which expert prior a hand plans with when no `--prior` file is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandPrior {
    /// The shipped table (`expert_prior.txt`), the Shadow hand's.
    Shipped,
    /// The table its action sequences imply
    /// ([`crate::TransitionActions::derived_table`]).
    Derived,
}

/// Why a hand profile was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HandError {
    /// Not TOML of the profile's shape.
    #[error("hand profile: {0}")]
    Syntax(String),
    /// A field's value is wrong.
    #[error("hand profile '{name}': {message}")]
    Invalid {
        /// The profile's name as written.
        name: String,
        /// What is wrong, naming the value.
        message: String,
    },
    /// No shipped profile of that name.
    #[error("unknown hand '{0}': the shipped hands are shadow and allegro, or give a profile file")]
    Unknown(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHand {
    name: String,
    #[serde(default)]
    description: String,
    parts: Vec<String>,
    #[serde(default)]
    prior: Option<String>,
    #[serde(default)]
    grasps: RawOverrides,
    #[serde(default)]
    actions: RawActions,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawActions {
    #[serde(default)]
    max: Option<i64>,
    #[serde(default)]
    remove: Vec<String>,
}

/// The longest direct sequence a hand runs unless its profile says otherwise: by the
/// prior's R3, a transition of three or more actions goes through an intermediate
/// grasp.
pub const DEFAULT_MAX_ACTIONS: u8 = 2;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOverrides {
    #[serde(default)]
    add: Vec<toml::Value>,
    #[serde(default)]
    remove: Vec<toml::Value>,
}

/// Why a hand cannot hold a grasp ([`HandProfile::rule`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MissingParts {
    /// The palm or the thumb is missing.
    #[error("it needs the {part} (virtual finger {vf})")]
    Part {
        /// The part.
        part: &'static str,
        /// The virtual finger that needs it.
        vf: VirtualFinger,
    },
    /// Too few of the fingers a virtual finger needs.
    #[error("it needs {needed} of the fingers of virtual finger {vf} and the hand has no {absent}")]
    Fingers {
        /// How many it needs.
        needed: u32,
        /// The virtual finger.
        vf: VirtualFinger,
        /// The fingers the hand lacks, "ring or little".
        absent: String,
    },
}

impl HandProfile {
    /// The shipped profile called `name` (`shadow`, the default, or `allegro`).
    ///
    /// ```
    /// use inhand_policies::{HandProfile, Taxonomy};
    /// let t = Taxonomy::shipped();
    /// let shadow = HandProfile::shipped("shadow", &t).unwrap();
    /// assert_eq!(shadow.grasps().count(), 33);
    /// assert!(HandProfile::shipped("barrett", &t).is_err());
    /// ```
    pub fn shipped(name: &str, taxonomy: &Taxonomy) -> Result<HandProfile, HandError> {
        let (_, text) = SHIPPED_HANDS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| HandError::Unknown(name.to_string()))?;
        HandProfile::parse(text, taxonomy)
    }

    /// Whether `arg` (of `--hand` or `planner.hand`) names a profile file rather than
    /// a shipped profile: it has a `/` or ends in `.toml`.
    ///
    /// ```
    /// use inhand_policies::HandProfile;
    /// assert!(HandProfile::names_a_file("hands/mine.toml") && !HandProfile::names_a_file("allegro"));
    /// ```
    pub fn names_a_file(arg: &str) -> bool {
        arg.contains('/') || arg.ends_with(".toml")
    }

    /// The default hand, the thesis's Shadow hand: it holds every grasp.
    pub fn default_hand(taxonomy: &Taxonomy) -> HandProfile {
        HandProfile::shipped("shadow", taxonomy).expect("the shipped shadow profile parses")
    }

    /// Parses a profile (TOML) against `taxonomy`.
    ///
    /// ```
    /// use inhand_policies::{HandProfile, Taxonomy};
    /// let t = Taxonomy::shipped();
    /// let text = "name = \"pincher\"\nparts = [\"thumb\", \"index\"]\n";
    /// let hand = HandProfile::parse(text, &t).unwrap();
    /// // A thumb and one finger: the pinches (9 palmar, 24 tip) but no wrap.
    /// assert!(hand.can_hold(inhand_policies::grasp_id!(24)));
    /// assert!(!hand.can_hold(inhand_policies::grasp_id!(1)));
    /// let bad = HandProfile::parse("name = \"x\"\nparts = [\"tail\"]\n", &t).unwrap_err();
    /// assert!(bad.to_string().contains("'tail'"));
    /// ```
    pub fn parse(text: &str, taxonomy: &Taxonomy) -> Result<HandProfile, HandError> {
        let raw: RawHand = toml::from_str(text).map_err(|e| HandError::Syntax(e.to_string()))?;
        let invalid = |message: String| HandError::Invalid {
            name: raw.name.clone(),
            message,
        };
        if raw.name.trim().is_empty() {
            return Err(invalid("the name is empty".into()));
        }
        let mut parts = 0u8;
        for part in &raw.parts {
            let bit = HAND_PARTS
                .iter()
                .position(|p| p == part)
                .ok_or_else(|| invalid(format!("part '{part}' is not one of {}", HAND_PARTS.join(", "))))?;
            if parts & (1 << bit) != 0 {
                return Err(invalid(format!("part '{part}' is listed twice")));
            }
            parts |= 1 << bit;
        }
        if parts & !1 == 0 {
            return Err(invalid(
                "a hand needs at least one digit (thumb or finger)".into(),
            ));
        }
        let grasp = |value: &toml::Value, list: &str| -> Result<GraspId, HandError> {
            let text = match value {
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::String(s) => s.clone(),
                other => return Err(invalid(format!("{list} entry {other} is not a grasp id or name"))),
            };
            taxonomy
                .parse_grasp(&text)
                .map_err(|e| invalid(format!("{list}: {e}")))
        };
        let mut holdable = 0u64;
        for g in taxonomy.grasps() {
            if HandProfile::rule(g, parts).is_ok() {
                holdable |= 1 << g.id.index();
            }
        }
        for value in &raw.grasps.add {
            holdable |= 1 << grasp(value, "grasps.add")?.index();
        }
        for value in &raw.grasps.remove {
            holdable &= !(1 << grasp(value, "grasps.remove")?.index());
        }
        let library = ActionLibrary::shipped();
        let mut offered = 0u64;
        for action in library.actions() {
            if action.digit.is_none_or(|d| parts & (1 << d) != 0) {
                offered |= 1 << action.code;
            }
        }
        for name in &raw.actions.remove {
            let code = library
                .code(name)
                .map_err(|e| invalid(format!("actions.remove: {e}")))?;
            offered &= !(1 << code);
        }
        let max_actions = match raw.actions.max {
            None => DEFAULT_MAX_ACTIONS,
            Some(m @ 1..=4) => m as u8,
            Some(m) => {
                return Err(invalid(format!(
                    "actions.max {m} is not in 1..={MAX_SEQUENCE_ACTIONS}"
                )));
            }
        };
        let prior = match raw.prior.as_deref() {
            None | Some("derived") => HandPrior::Derived,
            Some("shipped") => HandPrior::Shipped,
            Some(other) => {
                return Err(invalid(format!("prior '{other}' is not 'shipped' or 'derived'")));
            }
        };
        Ok(HandProfile {
            name: raw.name.trim().to_string(),
            description: raw.description,
            parts,
            holdable,
            offered,
            max_actions,
            prior,
        })
    }

    /// The digit rule: whether a hand with `parts` (bit 0 the palm, bit d digit d)
    /// can hold `grasp`, or why not. Each virtual finger the grasp needs (optional
    /// ones, in parentheses in the taxonomy, are not needed) must be played by the
    /// hand:
    /// - the palm and the thumb, where named, must be there;
    /// - in a **pad or side** grasp the fingers are placed one by one, and their
    ///   number is what the grasp is (prismatic 4, 3 or 2 finger, quadpod, tripod):
    ///   every finger named must be there;
    /// - in a **palm** grasp the fingers close as a group against the palm or the
    ///   thumb: a group of k fingers needs min(k, 3) of them (a wrap of four fingers
    ///   holds with three; one of three cannot lose a finger).
    ///
    /// ```
    /// use inhand_policies::{HandProfile, Taxonomy, grasp_id};
    /// let t = Taxonomy::shipped();
    /// let four = 0b0001_1111; // palm, thumb, index, middle, ring
    /// // Large diameter (palm, fingers 2-5): three of the four fingers wrap.
    /// assert!(HandProfile::rule(t.grasp(grasp_id!(1)).unwrap(), four).is_ok());
    /// // Prismatic 4 finger (pad, thumb against 2-5): the little finger is missing.
    /// let why = HandProfile::rule(t.grasp(grasp_id!(6)).unwrap(), four).unwrap_err();
    /// assert!(why.to_string().contains("little"), "{why}");
    /// ```
    pub fn rule(grasp: &Grasp, parts: u8) -> Result<(), MissingParts> {
        let fingers_placed_one_by_one = grasp.opposition != Opposition::Palm;
        for vf in [Some(grasp.vf1), Some(grasp.vf2), grasp.vf3]
            .into_iter()
            .flatten()
        {
            if vf.optional {
                continue;
            }
            let missing = vf.parts & !parts;
            for (bit, part) in HAND_PARTS.iter().enumerate().take(2) {
                if missing & (1 << bit) != 0 {
                    return Err(MissingParts::Part { part, vf });
                }
            }
            let wanted = vf.parts & 0b11_1100;
            let have = (wanted & parts).count_ones();
            let needed = if fingers_placed_one_by_one {
                wanted.count_ones()
            } else {
                wanted.count_ones().min(3)
            };
            if have < needed {
                let absent: Vec<&str> = (2..6)
                    .filter(|d| missing & (1 << d) != 0)
                    .map(|d| HAND_PARTS[d])
                    .collect();
                return Err(MissingParts::Fingers {
                    needed,
                    vf,
                    absent: absent.join(" or "),
                });
            }
        }
        Ok(())
    }

    /// Whether the hand can hold `grasp`.
    pub fn can_hold(&self, grasp: GraspId) -> bool {
        self.holdable & (1 << grasp.index()) != 0
    }

    /// The grasps the hand can hold, in id order.
    pub fn grasps(&self) -> impl Iterator<Item = GraspId> + '_ {
        GraspId::all().filter(|g| self.can_hold(*g))
    }

    /// Its parts as a bit set (bit 0 the palm, bit d digit d), as [`HandProfile::rule`]
    /// takes them.
    pub fn parts_mask(&self) -> u8 {
        self.parts
    }

    /// The holdable grasps as a bit set (bit g - 1 for grasp g).
    pub fn holdable_mask(&self) -> u64 {
        self.holdable
    }

    /// The profile's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the profile says of itself.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The actions its low level offers, as a bit set (bit c for code c).
    pub fn offered_mask(&self) -> u64 {
        self.offered
    }

    /// Whether it offers the action of `code`.
    pub fn offers(&self, code: u8) -> bool {
        code < 64 && self.offered & (1 << code) != 0
    }

    /// The most actions one transition's sequence may have.
    pub fn max_actions(&self) -> usize {
        usize::from(self.max_actions)
    }

    /// Which prior it plans with when no `--prior` file is given.
    pub fn prior(&self) -> HandPrior {
        self.prior
    }

    /// The candidate action sequences of every transition for this hand: those of
    /// [`derive_sequences`](crate::derive_sequences) using only offered actions, at
    /// most [`HandProfile::max_actions`] long, between grasps it can hold.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let allegro = HandProfile::shipped("allegro", &t).unwrap();
    /// let actions = allegro.transition_actions(&t, &ActionLibrary::shipped());
    /// // 9 -> 8 (place the middle finger) is one action on either hand.
    /// assert_eq!(actions.candidates(8, 7)[0].len(), 1);
    /// // Grasp 6 needs the little finger: nothing leads to it.
    /// assert!(actions.candidates(7, 5).is_empty());
    /// ```
    pub fn transition_actions(&self, taxonomy: &Taxonomy, library: &ActionLibrary) -> TransitionActions {
        let mut actions = TransitionActions::derive(taxonomy, library, self.offered, self.max_actions());
        actions.restrict(|i| i < 64 && self.holdable & (1 << i) != 0);
        actions
    }

    /// The expert table the hand plans with when no `--prior` file is given: the
    /// shipped one, or the one its action sequences imply ([`HandPrior`]).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let t = Taxonomy::shipped();
    /// let shadow = HandProfile::default_hand(&t);
    /// assert_eq!(shadow.default_table(&t), ExpertTable::shipped());
    /// let allegro = HandProfile::shipped("allegro", &t).unwrap().default_table(&t);
    /// // Its pinches cannot hand an object to the hook in two actions (PRIOR.md).
    /// assert_eq!(allegro.get(grasp_id!(9), grasp_id!(15)), Category::Impossible);
    /// assert_eq!(allegro.get(grasp_id!(9), grasp_id!(8)), Category::Simple);
    /// ```
    pub fn default_table(&self, taxonomy: &Taxonomy) -> crate::ExpertTable {
        match self.prior {
            HandPrior::Shipped => crate::ExpertTable::shipped(),
            HandPrior::Derived => self
                .transition_actions(taxonomy, &ActionLibrary::shipped())
                .derived_table(),
        }
    }

    /// Its parts, by the names of [`HAND_PARTS`].
    pub fn parts(&self) -> impl Iterator<Item = &'static str> + '_ {
        HAND_PARTS
            .iter()
            .enumerate()
            .filter(|(bit, _)| self.parts & (1 << bit) != 0)
            .map(|(_, name)| *name)
    }
}
