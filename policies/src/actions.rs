//! Atomic in-hand actions behind transitions (thesis 4.1.3 and 5.1.2): the action
//! library, the action sequences a hand offers for each transition, and the prior
//! they imply.
//!
//! A transition a_ij "represents the atomic in-hand action or the combination of
//! atomic in-hand actions that drive the hand configuration from g_i to g_j"; the
//! thesis's platform hard-coded that mapping in a database. Here it is derived by one
//! documented rule ([`derive_sequences`], `policies/data/PRIOR.md` "Action
//! sequences") from the same attribute differences the shipped prior counts, so each
//! counted action has a name the low level runs. Where the library offers two ways
//! (a group of fingers placed by one synergy gait, or finger by finger), a transition
//! has several candidate sequences, shortest first; the model learns each one's
//! success ([`crate::TransitionModel::fold_sequence_outcome`]).

use crate::prior::{Category, EXCLUDED_GRASPS, ExpertTable, HOOK_GRASPS, is_transfer_grasp};
use crate::taxonomy::{Grasp, GraspId, GraspKind, Opposition, Taxonomy};

/// The hand parts a profile may list, in the taxonomy's digit order (bit 0 the palm,
/// bit d digit d: 1 the thumb ... 5 the little finger): the parts a single-digit
/// action moves.
pub const HAND_PARTS: [&str; 6] = ["palm", "thumb", "index", "middle", "ring", "little"];
use serde::Deserialize;

/// Text of the shipped action library (`policies/data/actions.toml`).
pub const SHIPPED_ACTIONS: &str = include_str!("../data/actions.toml");

/// The most actions one sequence may have (the wire holds this many per step).
pub const MAX_SEQUENCE_ACTIONS: usize = 4;

/// The most candidate sequences kept for one transition.
pub const MAX_CANDIDATE_SEQUENCES: usize = 8;

/// One atomic action of the library.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Action {
    /// Its code: its 1-based position in the library (what the wire carries).
    pub code: u8,
    /// What plans and reports call it, e.g. `rotate-z`.
    pub name: String,
    /// The low-level node that runs it (`synergy`, `geometry`, `gravity`,
    /// `finger-gait`), or `human` for a movement the thesis cites that its platform
    /// did not run.
    pub node: String,
    /// For a single-digit action, the hand part it moves (bit of [`HAND_PARTS`]).
    pub digit: Option<u8>,
    /// What it does.
    pub description: String,
}

/// The atomic actions hands may offer, in code order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ActionLibrary {
    actions: Vec<Action>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLibrary {
    action: Vec<RawAction>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    name: String,
    node: String,
    #[serde(default)]
    digit: Option<String>,
    description: String,
}

/// Why an action library was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ActionLibraryError {
    /// Not TOML of the documented shape.
    #[error("action library: {0}")]
    Syntax(String),
    /// More actions than a code can name.
    #[error("action library: {0} actions, at most 63")]
    TooMany(usize),
    /// An action listed twice.
    #[error("action library: '{0}' is listed twice")]
    Twice(String),
    /// A digit that is no hand part.
    #[error("action library: '{action}': digit '{part}' is not a hand part")]
    Digit {
        /// The action.
        action: String,
        /// The part it names.
        part: String,
    },
}

/// Why an action sequence was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ActionSequenceError {
    /// An empty name between commas.
    #[error("action sequence '{0}': an action name is empty")]
    EmptyName(String),
    /// A name no library entry has.
    #[error(transparent)]
    Unknown(#[from] UnknownAction),
    /// More actions than a sequence holds.
    #[error("action sequence '{text}' has {count} actions, at most {MAX_SEQUENCE_ACTIONS}")]
    TooLong {
        /// The sequence as given.
        text: String,
        /// Its actions.
        count: usize,
    },
}

/// Why two grasps have no direct action sequence (PRIOR.md, "Action sequences").
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
enum NoDirectSequence {
    /// R1: the grasp takes part in no transition.
    #[error("grasp {0} takes part in no transition (R1)")]
    Excluded(GraspId),
    /// R2: the oppositions differ and neither grasp transfers between them.
    #[error("{0} <-> {1} opposition needs an intermediate grasp (R2)")]
    Opposition(Opposition, Opposition),
}

/// An action name no library entry has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown action '{0}': `inhand hands` lists the action library")]
pub struct UnknownAction(pub String);

impl ActionLibrary {
    /// The shipped library.
    ///
    /// ```
    /// let library = inhand_policies::ActionLibrary::shipped();
    /// assert_eq!(library.code("rotate-z").unwrap(), 6);
    /// assert_eq!(library.name(6), Some("rotate-z"));
    /// assert!(library.code("juggle").is_err());
    /// ```
    pub fn shipped() -> ActionLibrary {
        ActionLibrary::parse(SHIPPED_ACTIONS).expect("the shipped action library parses")
    }

    /// Parses a library (TOML, `[[action]]` tables of name, node, digit, description).
    pub fn parse(text: &str) -> Result<ActionLibrary, ActionLibraryError> {
        let raw: RawLibrary = toml::from_str(text).map_err(|e| ActionLibraryError::Syntax(e.to_string()))?;
        if raw.action.len() > 63 {
            return Err(ActionLibraryError::TooMany(raw.action.len()));
        }
        let mut actions: Vec<Action> = Vec::with_capacity(raw.action.len());
        for (k, a) in raw.action.into_iter().enumerate() {
            if actions.iter().any(|b| b.name == a.name) {
                return Err(ActionLibraryError::Twice(a.name));
            }
            let digit = match a.digit {
                None => None,
                Some(part) => match HAND_PARTS.iter().position(|p| *p == part) {
                    Some(bit) => Some(bit as u8),
                    None => {
                        return Err(ActionLibraryError::Digit { action: a.name, part });
                    }
                },
            };
            actions.push(Action {
                code: k as u8 + 1,
                name: a.name,
                node: a.node,
                digit,
                description: a.description,
            });
        }
        Ok(ActionLibrary { actions })
    }

    /// Every action, in code order.
    pub fn actions(&self) -> &[Action] {
        &self.actions
    }

    /// The code of the action called `name`.
    pub fn code(&self, name: &str) -> Result<u8, UnknownAction> {
        self.actions
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.code)
            .ok_or_else(|| UnknownAction(name.to_string()))
    }

    /// The name of the action with `code` (`None` outside the library).
    pub fn name(&self, code: u8) -> Option<&str> {
        self.get(code).map(|a| a.name.as_str())
    }

    /// The action with `code`.
    pub fn get(&self, code: u8) -> Option<&Action> {
        usize::from(code).checked_sub(1).and_then(|k| self.actions.get(k))
    }

    /// Parses a comma-separated sequence of action names (`rotate-z,finger-gait-index`).
    ///
    /// ```
    /// let library = inhand_policies::ActionLibrary::shipped();
    /// let s = library.parse_sequence("rotate-z, finger-gait-index").unwrap();
    /// assert_eq!(library.describe(&s), "rotate-z,finger-gait-index");
    /// assert!(library.parse_sequence("").is_err());
    /// ```
    pub fn parse_sequence(&self, text: &str) -> Result<ActionSequence, ActionSequenceError> {
        let mut codes = Vec::new();
        for name in text.split(',').map(str::trim) {
            if name.is_empty() {
                return Err(ActionSequenceError::EmptyName(text.to_string()));
            }
            codes.push(self.code(name)?);
        }
        ActionSequence::new(&codes).ok_or_else(|| ActionSequenceError::TooLong {
            text: text.to_string(),
            count: codes.len(),
        })
    }

    /// A sequence as comma-separated names (codes outside the library as `#code`).
    pub fn describe(&self, sequence: &ActionSequence) -> String {
        self.names(sequence).collect::<Vec<_>>().join(",")
    }

    /// A sequence's action names.
    pub fn names<'a>(&'a self, sequence: &'a ActionSequence) -> impl Iterator<Item = String> + 'a {
        sequence
            .codes()
            .iter()
            .map(|&c| self.name(c).map_or_else(|| format!("#{c}"), str::to_string))
    }
}

/// A sequence of action codes, at most [`MAX_SEQUENCE_ACTIONS`]; `Copy`, no heap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct ActionSequence {
    len: u8,
    codes: [u8; MAX_SEQUENCE_ACTIONS],
}

impl ActionSequence {
    /// The empty sequence (what a step the hand offers no sequence for carries).
    pub const EMPTY: ActionSequence = ActionSequence {
        len: 0,
        codes: [0; MAX_SEQUENCE_ACTIONS],
    };

    /// A sequence of these codes, `None` when there are too many or a code is 0.
    pub fn new(codes: &[u8]) -> Option<ActionSequence> {
        if codes.len() > MAX_SEQUENCE_ACTIONS || codes.contains(&0) {
            return None;
        }
        let mut s = ActionSequence::EMPTY;
        s.codes[..codes.len()].copy_from_slice(codes);
        s.len = codes.len() as u8;
        Some(s)
    }

    /// Its action codes, in order.
    pub fn codes(&self) -> &[u8] {
        &self.codes[..usize::from(self.len)]
    }

    /// Number of actions.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// True for no action.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The codes padded with zeros, as the wire carries them.
    pub fn padded(&self) -> [u8; MAX_SEQUENCE_ACTIONS] {
        self.codes
    }
}

/// The category a transition's shortest sequence gives it: one action is simple, two
/// or more complex, none (the hand offers no direct sequence) impossible.
pub fn category_of_shortest(shortest: Option<usize>) -> Category {
    match shortest {
        Some(1) => Category::Simple,
        Some(_) => Category::Complex,
        None => Category::Impossible,
    }
}

/// A hand part's name by bit (the digits of [`HAND_PARTS`]).
fn gait_name(digit: u8) -> String {
    format!("finger-gait-{}", HAND_PARTS[usize::from(digit)])
}

/// One attribute difference: the alternative runs of action names that perform it.
type Difference = Vec<Vec<String>>;

/// The ways to place or lift the digits `digits` (bits 1-5): one digit's own gait;
/// a group by one synergy gait, or digit by digit.
fn place_or_lift(digits: u8) -> Difference {
    let each: Vec<String> = (1..6).filter(|d| digits & (1 << d) != 0).map(gait_name).collect();
    match each.len() {
        0 => vec![vec!["synergy-gait".into()]],
        1 => vec![each],
        _ => vec![vec!["synergy-gait".into()], each],
    }
}

/// The attribute differences from `a` to `b` as actions, or why there is no direct
/// sequence (PRIOR.md, "Action sequences": R1 and R2 as the prior counts them, each
/// counted action named).
fn differences(a: &Grasp, b: &Grasp) -> Result<Vec<Difference>, NoDirectSequence> {
    if let Some(g) = [a, b].into_iter().find(|g| EXCLUDED_GRASPS.contains(&g.id.get())) {
        return Err(NoDirectSequence::Excluded(g.id));
    }
    let one = |name: &str| vec![vec![name.to_string()]];
    let mut out = Vec::new();
    if a.opposition != b.opposition {
        let pad = [a, b].into_iter().find(|g| g.opposition == Opposition::Pad);
        match pad {
            Some(pad) if is_transfer_grasp(pad) => {
                let palm = [a, b].iter().any(|g| g.opposition == Opposition::Palm);
                // Into or out of the palm the hand closes or opens around the object;
                // between pad and side the object rolls onto a finger's side.
                out.push(one(if palm { "open-close" } else { "roll" }));
            }
            _ => return Err(NoDirectSequence::Opposition(a.opposition, b.opposition)),
        }
    } else {
        if a.thumb != b.thumb {
            out.push(one("finger-gait-thumb"));
        }
        if a.kind != b.kind {
            let precision = [a, b].iter().any(|g| g.kind == GraspKind::Precision);
            out.push(one(if precision { "translate-y" } else { "slide" }));
        }
    }
    if a.vf2 != b.vf2 {
        let (from, to) = (a.vf2.parts & !1, b.vf2.parts & !1);
        if a.vf2.is_subset_of(b.vf2) || b.vf2.is_subset_of(a.vf2) {
            out.push(place_or_lift(from ^ to));
        } else {
            // Lift what only `a` uses, then place what only `b` uses.
            out.push(place_or_lift(from & !to));
            out.push(place_or_lift(to & !from));
        }
    }
    if a.vf3 != b.vf3 {
        let parts = |g: &Grasp| g.vf3.map_or(0, |v| v.parts & !1);
        let changed = parts(a) ^ parts(b);
        out.push(place_or_lift(if changed == 0 {
            parts(a) | parts(b)
        } else {
            changed
        }));
    }
    if out.is_empty() {
        out.push(one("open-close"));
    }
    let hook = |g: &Grasp| HOOK_GRASPS.contains(&g.id.get());
    if (hook(b) && a.opposition != Opposition::Palm) || (hook(a) && b.opposition != Opposition::Palm) {
        // The object comes to rest on (or leaves) the hooked fingers by sliding.
        out.push(one("slide"));
    }
    Ok(out)
}

/// The candidate action sequences from grasp `a` to grasp `b` for a hand that offers
/// the actions in `offered` (bit c for code c) and runs at most `max_actions` in one
/// transition: every combination of the ways to perform each attribute difference,
/// in the order the differences are listed, shortest first (ties in generation
/// order), at most [`MAX_CANDIDATE_SEQUENCES`]. Empty when the transition needs an
/// intermediate grasp or an action the hand lacks.
///
/// ```
/// use inhand_policies::*;
/// let t = Taxonomy::shipped();
/// let library = ActionLibrary::shipped();
/// let all = u64::MAX;
/// let g = |id| t.grasp(GraspId::new(id).unwrap()).unwrap();
/// // The coke-can plan 9 -> 8: the thumb-and-index pinch becomes a prismatic
/// // 2-finger grasp by placing the middle finger.
/// let s = derive_sequences(g(9), g(8), &library, all, 3);
/// assert_eq!(library.describe(&s[0]), "finger-gait-middle");
/// // A palm grasp cannot reach a side grasp directly.
/// assert!(derive_sequences(g(2), g(16), &library, all, 3).is_empty());
/// ```
pub fn derive_sequences(
    a: &Grasp,
    b: &Grasp,
    library: &ActionLibrary,
    offered: u64,
    max_actions: usize,
) -> Vec<ActionSequence> {
    let Ok(diffs) = differences(a, b) else {
        return Vec::new();
    };
    let mut partial: Vec<Vec<u8>> = vec![Vec::new()];
    for diff in &diffs {
        let mut next = Vec::new();
        for prefix in &partial {
            for run in diff {
                let codes: Option<Vec<u8>> = run.iter().map(|name| library.code(name).ok()).collect();
                let Some(codes) = codes else { continue };
                if codes.iter().any(|&c| offered & (1u64 << c) == 0) {
                    continue;
                }
                let mut s = prefix.clone();
                s.extend(codes);
                if s.len() <= max_actions.min(MAX_SEQUENCE_ACTIONS) {
                    next.push(s);
                }
            }
        }
        partial = next;
    }
    let mut out: Vec<ActionSequence> = partial
        .iter()
        .filter_map(|codes| ActionSequence::new(codes))
        .filter(|s| !s.is_empty())
        .collect();
    out.sort_by_key(ActionSequence::len);
    let mut unique: Vec<ActionSequence> = Vec::new();
    for s in out {
        if !unique.contains(&s) {
            unique.push(s);
        }
    }
    unique.truncate(MAX_CANDIDATE_SEQUENCES);
    unique
}

/// For every ordered pair of grasps, the candidate sequences a hand offers, shortest
/// first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TransitionActions {
    n: usize,
    /// Cell i * n + j: `sequences[offsets[k]..offsets[k + 1]]`.
    offsets: Vec<u32>,
    sequences: Vec<ActionSequence>,
}

impl TransitionActions {
    /// Derives every transition's candidates with [`derive_sequences`].
    pub fn derive(
        taxonomy: &Taxonomy,
        library: &ActionLibrary,
        offered: u64,
        max_actions: usize,
    ) -> TransitionActions {
        let n = taxonomy.len();
        let mut offsets = Vec::with_capacity(n * n + 1);
        let mut sequences = Vec::new();
        offsets.push(0);
        for a in taxonomy.grasps() {
            for b in taxonomy.grasps() {
                if a.id != b.id {
                    sequences.extend(derive_sequences(a, b, library, offered, max_actions));
                }
                offsets.push(sequences.len() as u32);
            }
        }
        TransitionActions {
            n,
            offsets,
            sequences,
        }
    }

    /// No sequence for any transition of `n` states (synthetic models).
    pub fn none(n: usize) -> TransitionActions {
        TransitionActions {
            n,
            offsets: vec![0; n * n + 1],
            sequences: Vec::new(),
        }
    }

    /// Explicit candidates per cell (`cells[i * n + j]`), for synthetic models in tests.
    pub fn from_cells(n: usize, cells: &[Vec<ActionSequence>]) -> TransitionActions {
        let mut offsets = vec![0u32];
        let mut sequences = Vec::new();
        for k in 0..n * n {
            if let Some(c) = cells.get(k) {
                sequences.extend(c.iter().take(MAX_CANDIDATE_SEQUENCES));
            }
            offsets.push(sequences.len() as u32);
        }
        TransitionActions {
            n,
            offsets,
            sequences,
        }
    }

    /// Drops every candidate of a transition from or to a state `keep` refuses (a
    /// grasp the hand cannot hold).
    pub fn restrict(&mut self, keep: impl Fn(usize) -> bool) {
        let n = self.n;
        let cells: Vec<Vec<ActionSequence>> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                if keep(i) && keep(j) {
                    self.candidates(i, j).to_vec()
                } else {
                    Vec::new()
                }
            })
            .collect();
        *self = TransitionActions::from_cells(n, &cells);
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// The candidates of the 0-based transition `i -> j` (empty outside the table).
    pub fn candidates(&self, i: usize, j: usize) -> &[ActionSequence] {
        if i >= self.n || j >= self.n {
            return &[];
        }
        let k = i * self.n + j;
        &self.sequences[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// Which candidate of `i -> j` `sequence` is.
    pub fn find(&self, i: usize, j: usize, sequence: &ActionSequence) -> Option<usize> {
        self.candidates(i, j).iter().position(|s| s == sequence)
    }

    /// Every candidate over all transitions (the model's learning slots).
    pub fn total(&self) -> usize {
        self.sequences.len()
    }

    /// Where cell `k = i * n + j`'s candidates start among all of them.
    pub(crate) fn offset(&self, k: usize) -> usize {
        self.offsets[k] as usize
    }

    /// The prior these sequences imply ([`category_of_shortest`] of each pair's
    /// shortest candidate); symmetric because each direction's shortest is as long.
    pub fn derived_table(&self) -> ExpertTable {
        let mut table = ExpertTable::all_impossible(self.n);
        for i in 0..self.n {
            for j in 0..i {
                let shortest = self.candidates(i, j).first().map(ActionSequence::len);
                table.set_at(i, j, category_of_shortest(shortest));
            }
        }
        table
    }
}
