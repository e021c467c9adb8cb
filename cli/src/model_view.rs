//! A learned model as either backend has it (the planner in this process, or what the
//! daemon exported), and the portable document `export-model` writes from it.

use indexmap::IndexMap;
use inhand_policies::{
    CatalogSize, Category, CategoryProbabilities, DemonstrationCounts, ExpertTable, GraspId, ObjectCatalog,
    ObjectId, Planner, PlannerConfig, Taxonomy,
};
use inhand_schemas::{GRASPS, ModelExport, category};
use inhand_state::{
    ChoiceEntry, Counts, GraspName, ModelDocument, ObservedEntry, Origin, SequenceRange, Tally, Transition,
};

/// A model as either backend has it: the prior it started from and its current p.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelView {
    /// The default horizon.
    pub horizon: usize,
    /// ha.
    pub prior_weight: f64,
    /// The expert table.
    pub table: ExpertTable,
    /// p of the table's categories.
    pub probabilities: CategoryProbabilities,
    /// Per object, row-major n x n.
    pub p: Vec<Vec<f64>>,
    /// Every observed count (own and imported).
    pub observed: Counts,
    /// The model's fingerprint.
    pub fingerprint: u64,
    /// Where the counts come from, when the model has a state directory behind it.
    pub learned: Option<Learned>,
    /// h of eq. 4.23: the weight of the policy demonstrations update.
    pub policy_prior_weight: f64,
    /// k: the strength of an object's class pool.
    pub pool_strength: f64,
    /// Per object, the demonstrated choices.
    pub demonstrations: Vec<DemonstrationCounts>,
}

/// A robot's identity and its own counts, for portable exports.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// The robot's origin id.
    pub origin: Origin,
    /// The last sequence number of its log.
    pub last_sequence: u64,
    /// Its own trial counts.
    pub own: Counts,
    /// Its own rotation trials (pose classes by name): what an export carries.
    pub rotations: inhand_state::RotationCounts,
    /// Its own and imported rotation trials: what its posed models hold.
    pub all_rotations: inhand_state::RotationCounts,
    /// Its trials of action sequences other than a transition's first candidate.
    pub sequences: inhand_state::SequenceCounts,
}

/// Why a model read from the daemon does not make a planner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelViewError {
    /// Its catalog or settings do not make a planner.
    #[error(transparent)]
    Planner(#[from] inhand_policies::PlannerBuildError),
    /// An observed count the planner refuses.
    #[error("observed entry {index}: {error}")]
    Observed {
        /// Its position.
        index: usize,
        /// Why.
        error: inhand_policies::FoldError,
    },
    /// A demonstration count the planner refuses.
    #[error("demonstration entry {index}: {error}")]
    Demonstrated {
        /// Its position.
        index: usize,
        /// Why.
        error: inhand_policies::DemonstrationError,
    },
}

impl ModelView {
    /// The model a daemon exported, with its demonstrations.
    pub fn of_export(
        m: &ModelExport,
        demonstrations: Vec<DemonstrationCounts>,
        policy_prior_weight: f64,
    ) -> ModelView {
        let size = m.size();
        let mut table = ExpertTable::all_impossible(GRASPS);
        for a in GraspId::all() {
            for b in GraspId::all().filter(|b| b < &a) {
                let c = match m.prior[a.index() * GRASPS + b.index()] {
                    category::SIMPLE => Category::Simple,
                    category::COMPLEX => Category::Complex,
                    _ => Category::Impossible,
                };
                table.set(a, b, c);
            }
        }
        let cells = GRASPS * GRASPS;
        ModelView {
            policy_prior_weight,
            pool_strength: m.pool_strength,
            demonstrations,
            horizon: m.horizon,
            prior_weight: m.prior_weight,
            table,
            probabilities: CategoryProbabilities {
                simple: m.simple_p,
                complex: m.complex_p,
            },
            p: m.p.chunks(cells).map(<[f64]>::to_vec).collect(),
            observed: counts_of(size, &m.attempts, &m.successes),
            fingerprint: m.source.model_fingerprint,
            learned: Some(Learned {
                origin: Origin(m.source.origin),
                last_sequence: m.source.last_sequence,
                own: counts_of(size, &m.own_attempts, &m.own_successes),
                // The model endpoint carries transition totals only.
                rotations: Default::default(),
                all_rotations: Default::default(),
                sequences: Default::default(),
            }),
        }
    }

    /// The model of an in-process planner.
    pub fn of(planner: &inhand_policies::Planner) -> ModelView {
        let n = planner.taxonomy().len();
        let model = planner.model();
        let objects = planner.objects().object_count();
        ModelView {
            horizon: planner.horizon(),
            prior_weight: model.prior_weight(),
            table: planner.prior_table().clone(),
            probabilities: planner.config().probabilities,
            p: (0..objects)
                .map(|m| model.matrix(ObjectId(m as u32)).unwrap_or(&[]).to_vec())
                .collect(),
            observed: observed_counts(planner),
            fingerprint: model.fingerprint(),
            learned: None,
            policy_prior_weight: planner.config().policy_prior_weight,
            pool_strength: planner.config().pool_strength,
            demonstrations: (0..objects)
                .map(|m| {
                    planner
                        .demonstrations(ObjectId(m as u32))
                        .cloned()
                        .unwrap_or_else(|| DemonstrationCounts::new(n))
                })
                .collect(),
        }
    }

    /// A planner with this model: the prior, every observed count and every
    /// demonstration (for posteriors, entropies and walks computed client-side).
    pub fn planner(&self, taxonomy: &Taxonomy, objects: &ObjectCatalog) -> Result<Planner, ModelViewError> {
        let mut planner = Planner::new(
            taxonomy.clone(),
            objects.clone(),
            self.table.clone(),
            PlannerConfig {
                horizon: self.horizon,
                prior_weight: self.prior_weight,
                probabilities: self.probabilities,
                policy_prior_weight: self.policy_prior_weight,
                pool_strength: self.pool_strength,
            },
        )?;
        let mut demonstrated = Vec::new();
        for (m, demos) in self.demonstrations.iter().enumerate() {
            demonstrated.extend(demos.counted(ObjectId(m as u32)));
        }
        planner
            .add_observed(&self.observed.observed())
            .map_err(|(index, error)| ModelViewError::Observed { index, error })?;
        planner
            .add_demonstrated(&demonstrated)
            .map_err(|(index, error)| ModelViewError::Demonstrated { index, error })?;
        Ok(planner)
    }

    /// The object-independent prior as a row-major matrix (diagonal 1).
    pub fn prior_matrix(&self) -> Vec<f64> {
        let n = self.table.len();
        let grasps: Vec<GraspId> = GraspId::all().take(n).collect();
        let mut p = vec![0.0; n * n];
        for &a in &grasps {
            for &b in &grasps {
                p[a.index() * n + b.index()] = if a == b {
                    1.0
                } else {
                    self.probabilities.of(self.table.get(a, b))
                };
            }
        }
        p
    }
}

/// Attempts and successes in the wire's transition layout, as counts.
fn counts_of(size: CatalogSize, attempts: &[u32], successes: &[u32]) -> Counts {
    let mut counts = Counts::default();
    for (cell, (&a, &s)) in attempts
        .iter()
        .zip(successes)
        .enumerate()
        .filter(|(_, (a, _))| **a > 0)
    {
        if let Some((object, from, to)) = size.transition_at(cell) {
            let tally = Tally {
                attempts: u64::from(a),
                successes: u64::from(s),
            };
            counts.add(Transition { object, from, to }, tally);
        }
    }
    counts
}

/// Every count a planner's model holds, own and imported.
fn observed_counts(planner: &Planner) -> Counts {
    let mut counts = Counts::default();
    let model = planner.model();
    for object in (0..planner.objects().object_count()).map(|m| ObjectId(m as u32)) {
        for from in planner.taxonomy().grasps().iter().map(|g| g.id) {
            for to in planner.taxonomy().grasps().iter().map(|g| g.id) {
                let (attempts, successes) = model.observed(object, from, to);
                if attempts > 0 {
                    let transition = Transition { object, from, to };
                    counts.add(transition, Tally { attempts, successes });
                }
            }
        }
    }
    counts
}

/// The `export-model` document: row i / column j = p(grasp i+1 -> grasp j+1), diagonal 1.
pub fn document(taxonomy: &Taxonomy, objects: &ObjectCatalog, model: &ModelView) -> ModelDocument {
    let n = taxonomy.len();
    let slug = |object: ObjectId| objects.known(object).map(|o| o.name.clone()).unwrap_or_default();
    let mut observed: IndexMap<String, Vec<ObservedEntry>> = IndexMap::new();
    if let Some(learned) = &model.learned {
        for (t, tally) in learned.own.iter().filter(|(_, c)| c.attempts > 0) {
            observed.entry(slug(t.object)).or_default().push(ObservedEntry {
                from: u64::from(t.from.get()),
                to: u64::from(t.to.get()),
                attempts: tally.attempts,
                successes: tally.successes,
            });
        }
        // Object order, as the objects are listed.
        observed.sort_by_cached_key(|name, _| objects.objects().iter().position(|o| &o.name == name));
    }
    let (mut sequences, mut rotations) = (IndexMap::new(), IndexMap::new());
    if let Some(learned) = &model.learned {
        let library = inhand_policies::ActionLibrary::shipped();
        for (t, actions, tally) in learned.sequences.iter() {
            let entries: &mut Vec<inhand_state::ObservedSequenceEntry> =
                sequences.entry(slug(t.object)).or_default();
            entries.push(inhand_state::ObservedSequenceEntry {
                from: u64::from(t.from.get()),
                to: u64::from(t.to.get()),
                actions: library.names(&actions).collect(),
                attempts: tally.attempts,
                successes: tally.successes,
            });
        }
        for (r, tally) in learned.rotations.iter() {
            let entries: &mut Vec<inhand_state::ObservedRotationEntry> =
                rotations.entry(slug(r.object)).or_default();
            entries.push(inhand_state::ObservedRotationEntry {
                grasp: u64::from(r.grasp.get()),
                from: r.from.clone(),
                to: r.to.clone(),
                attempts: tally.attempts,
                successes: tally.successes,
            });
        }
    }
    let mut demonstrations: IndexMap<String, Vec<ChoiceEntry>> = IndexMap::new();
    for (object, counts) in objects.objects().iter().zip(&model.demonstrations) {
        let entries: Vec<ChoiceEntry> = counts
            .entries()
            .map(|(state, task, action, count)| ChoiceEntry {
                state: state as u64 + 1,
                task: task as u64 + 1,
                action: action as u64 + 1,
                count,
            })
            .collect();
        if !entries.is_empty() {
            demonstrations.insert(object.name.clone(), entries);
        }
    }
    ModelDocument {
        hand: Some(objects.hand().to_string()),
        horizon: model.horizon,
        grasps: taxonomy
            .grasps()
            .iter()
            .map(|g| GraspName {
                id: u64::from(g.id.get()),
                name: g.name.clone(),
            })
            .collect(),
        objects: inhand_state::catalog_entries(objects).0,
        classes: inhand_state::catalog_entries(objects).1,
        p: objects
            .objects()
            .iter()
            .zip(&model.p)
            .map(|(object, matrix)| {
                (
                    object.name.clone(),
                    matrix.chunks(n).map(<[f64]>::to_vec).collect(),
                )
            })
            .collect(),
        prior_weight: model.prior_weight,
        origin: model.learned.as_ref().map(|l| l.origin.to_string()),
        sequence: model.learned.as_ref().map(|l| SequenceRange {
            first: 1,
            last: l.last_sequence,
        }),
        observed,
        demonstrations,
        policy_prior_weight: model.policy_prior_weight,
        sequences,
        rotations,
    }
}
