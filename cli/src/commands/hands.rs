//! `inhand hands`: the shipped hand profiles, what each holds and why not the rest.

use crate::args::taxonomy;
use crate::output::Failure;
use inhand_policies::{ActionLibrary, GraspId, HandPrior, HandProfile, SHIPPED_HANDS};
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// The hand `--hand` names: a shipped profile's name, or a profile file (a path
/// with a `/` or ending in `.toml`).
pub fn resolve(hand: &str) -> Result<HandProfile, Failure> {
    let refused = |e: &dyn fmt::Display| Failure::input(format!("--hand {hand}: {e}")).about("hand");
    if HandProfile::names_a_file(hand) {
        let text = std::fs::read_to_string(Path::new(hand)).map_err(|e| refused(&e))?;
        HandProfile::parse(&text, taxonomy()).map_err(|e| refused(&e))
    } else {
        HandProfile::shipped(hand, taxonomy()).map_err(|e| refused(&e))
    }
}

/// The shipped hands.
#[derive(Debug, Clone)]
pub struct Hands {
    hands: Vec<HandProfile>,
}

impl Hands {
    /// Every shipped profile, the default first.
    pub fn shipped() -> Hands {
        let hands = SHIPPED_HANDS
            .iter()
            .map(|(name, _)| HandProfile::shipped(name, taxonomy()).expect("the shipped hands parse"))
            .collect();
        Hands { hands }
    }
}

#[derive(Serialize)]
struct NotHeld {
    grasp: GraspId,
    slug: String,
    why: String,
}

#[derive(Serialize)]
struct HandEntry<'a> {
    name: &'a str,
    description: &'a str,
    default: bool,
    parts: Vec<&'static str>,
    holds: Vec<GraspId>,
    does_not_hold: Vec<NotHeld>,
    /// The atomic actions its low level offers.
    actions: Vec<String>,
    /// The most actions in one transition.
    max_actions: usize,
    /// `shipped` or `derived`.
    prior: &'static str,
}

#[derive(Serialize)]
struct ActionEntry<'a> {
    code: u8,
    name: &'a str,
    node: &'a str,
    description: &'a str,
}

fn entry(hand: &HandProfile, default: bool) -> HandEntry<'_> {
    let does_not_hold = taxonomy()
        .grasps()
        .iter()
        .filter(|g| !hand.can_hold(g.id))
        .map(|g| NotHeld {
            grasp: g.id,
            slug: g.slug.clone(),
            // Removed by the profile itself when the rule would allow it.
            why: HandProfile::rule(g, hand.parts_mask())
                .err()
                .map_or_else(|| "the profile removes it".into(), |e| e.to_string()),
        })
        .collect();
    HandEntry {
        name: hand.name(),
        description: hand.description(),
        default,
        parts: hand.parts().collect(),
        holds: hand.grasps().collect(),
        does_not_hold,
        actions: ActionLibrary::shipped()
            .actions()
            .iter()
            .filter(|a| hand.offers(a.code))
            .map(|a| a.name.clone())
            .collect(),
        max_actions: hand.max_actions(),
        prior: match hand.prior() {
            HandPrior::Shipped => "shipped",
            HandPrior::Derived => "derived",
        },
    }
}

impl Serialize for Hands {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Document<'a> {
            hands: Vec<HandEntry<'a>>,
            actions: Vec<ActionEntry<'a>>,
        }
        let library = ActionLibrary::shipped();
        Document {
            hands: self
                .hands
                .iter()
                .enumerate()
                .map(|(i, h)| entry(h, i == 0))
                .collect(),
            actions: library
                .actions()
                .iter()
                .map(|a| ActionEntry {
                    code: a.code,
                    name: &a.name,
                    node: &a.node,
                    description: &a.description,
                })
                .collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for Hands {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, hand) in self.hands.iter().enumerate() {
            let e = entry(hand, i == 0);
            let default = if e.default { " (default)" } else { "" };
            writeln!(f, "{}{default}: {}", e.name, e.description)?;
            writeln!(f, "  parts: {}", e.parts.join(", "))?;
            writeln!(f, "  holds {} of {} grasps", e.holds.len(), taxonomy().len())?;
            for not in &e.does_not_hold {
                writeln!(f, "  not {:>2} {:<24} {}", not.grasp, not.slug, not.why)?;
            }
            writeln!(
                f,
                "  prior: {}; at most {} actions per transition; actions: {}",
                e.prior,
                e.max_actions,
                e.actions.join(", ")
            )?;
        }
        writeln!(f, "atomic actions (policies/data/actions.toml):")?;
        for a in ActionLibrary::shipped().actions() {
            writeln!(
                f,
                "  {:>2} {:<20} {:<12} {}",
                a.code, a.name, a.node, a.description
            )?;
        }
        writeln!(
            f,
            "use one with --hand NAME (or --hand FILE for a profile of your own) and --offline"
        )
    }
}
