//! What the planner learns from: robot trials folded into the model (each fold
//! re-solves the object's policies) and human demonstrations counted for the
//! demonstrated policy, with the checks an event passes before it is learned from.

use super::Planner;
use crate::actions::{ActionLibrary, ActionSequence};
use crate::demonstrations::{DemonstratedCount, Demonstration, DemonstrationCounts, DemonstrationError};
use crate::model::{FoldError, Observed, Outcome};
use crate::objects::ObjectId;
use crate::taxonomy::GraspId;
use std::sync::Arc;

impl Planner {
    /// Counts a demonstrated sequence (its last grasp is the task): every transition
    /// in it is one choice N_ij(g_i, g_f, o_m) of eq. 4.23. Returns the transitions
    /// counted. Nothing is counted if any grasp is bad.
    ///
    /// # Arguments
    /// * `object` - the object class handled.
    /// * `sequence` - the grasps the human went through, first to last (2 to
    ///   [`MAX_PLAN_LEN`]), no grasp repeating the one before it, the last one not
    ///   appearing earlier.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// assert_eq!(planner.demonstrate(pen, &[grasp_id!(8), grasp_id!(6), grasp_id!(15)]).unwrap(), 2);
    /// let counts = planner.demonstrations(pen).unwrap();
    /// assert_eq!(counts.count(grasp_id!(6).index(), grasp_id!(15).index(), grasp_id!(15).index()), 1);
    /// assert!(planner.demonstrate(pen, &[grasp_id!(8), grasp_id!(8)]).is_err());
    /// ```
    pub fn demonstrate(
        &mut self,
        object: ObjectId,
        sequence: &[GraspId],
    ) -> Result<usize, DemonstrationError> {
        self.check_demonstration(object, sequence)?;
        let task = sequence[sequence.len() - 1].index();
        let counts = Arc::make_mut(&mut self.demonstrations[object.index()]);
        for pair in sequence.windows(2) {
            counts.add(pair[0].index(), task, pair[1].index(), 1);
        }
        Ok(sequence.len() - 1)
    }

    /// Checks a demonstrated sequence without counting it (what [`Planner::demonstrate`]
    /// refuses), and returns it as a [`Demonstration`] when it is good.
    ///
    /// # Real-time
    /// No allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let error = planner.check_demonstration(pen, &[grasp_id!(8), grasp_id!(15), grasp_id!(6), grasp_id!(15)]);
    /// assert_eq!(error, Err(DemonstrationError::TaskBeforeEnd { index: 1, grasp: grasp_id!(15) }));
    /// ```
    pub fn check_demonstration(
        &self,
        object: ObjectId,
        sequence: &[GraspId],
    ) -> Result<Demonstration, DemonstrationError> {
        let demonstration = Demonstration::new(object, sequence)?;
        demonstration.check(self.catalog_size())?;
        let class = self
            .objects()
            .class_of(object)
            .expect("checked against the catalog size");
        if let Some((index, &grasp)) = sequence
            .iter()
            .enumerate()
            .find(|(_, g)| !class.is_compatible(**g))
        {
            return Err(DemonstrationError::NotHeld { index, grasp });
        }
        Ok(demonstration)
    }

    /// Checks a trial the robot reports before it is learned from: ids in the catalog,
    /// a real transition, and both grasps ones the object's class can be held in (a
    /// typo naming another grasp would otherwise teach the model a transition the
    /// hand never made).
    ///
    /// # Real-time
    /// No allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// assert!(planner.check_outcome(Outcome { object: can, from: grasp_id!(9), to: grasp_id!(8), success: true }).is_ok());
    /// let typo = Outcome { object: can, from: grasp_id!(9), to: grasp_id!(30), success: true };
    /// assert!(matches!(planner.check_outcome(typo), Err(FoldError::ToNotHeld { .. })));
    /// ```
    pub fn check_outcome(&self, outcome: Outcome) -> Result<(), FoldError> {
        outcome.check(self.catalog_size())?;
        if self.objects().known(outcome.object).is_some_and(|o| o.retired) {
            return Err(FoldError::Retired(outcome.object));
        }
        let class = self
            .objects()
            .class_of(outcome.object)
            .expect("checked against the catalog size");
        if !class.is_compatible(outcome.from) {
            return Err(FoldError::FromNotHeld {
                object: outcome.object,
                grasp: outcome.from,
            });
        }
        if !class.is_compatible(outcome.to) {
            return Err(FoldError::ToNotHeld {
                object: outcome.object,
                grasp: outcome.to,
            });
        }
        Ok(())
    }

    /// Adds demonstrated counts (a snapshot being restored). Stops at the first bad
    /// entry, returning its position; the entries before it stay added.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let choice = DemonstratedCount { object: pen, state: grasp_id!(8), task: grasp_id!(15), action: grasp_id!(6), count: 3 };
    /// planner.add_demonstrated(&[choice]).unwrap();
    /// assert_eq!(planner.demonstrations(pen).unwrap().count(7, 14, 5), 3);
    /// ```
    pub fn add_demonstrated(
        &mut self,
        counts: &[DemonstratedCount],
    ) -> Result<(), (usize, DemonstrationError)> {
        for (index, c) in counts.iter().enumerate() {
            if c.object.index() >= self.demonstrations.len() {
                return Err((index, DemonstrationError::Object(c.object)));
            }
            if [c.state, c.task, c.action]
                .iter()
                .any(|&g| self.taxonomy.grasp(g).is_none())
                || c.state == c.task
                || c.state == c.action
            {
                return Err((index, DemonstrationError::Count));
            }
            Arc::make_mut(&mut self.demonstrations[c.object.index()]).add(
                c.state.index(),
                c.task.index(),
                c.action.index(),
                c.count,
            );
        }
        Ok(())
    }

    /// The demonstrated choices of an object.
    pub fn demonstrations(&self, object: ObjectId) -> Option<&DemonstrationCounts> {
        self.demonstrations.get(object.index()).map(|c| &**c)
    }

    /// Folds one trial into the model and re-solves that object's tasks.
    pub fn fold_outcome(&mut self, outcome: Outcome) -> Result<(), FoldError> {
        self.fold_sequence_outcome(outcome, 0)
    }

    /// Folds one trial of candidate action sequence `candidate` of its transition
    /// ([`TransitionModel::fold_sequence_outcome`]) and re-solves that object's tasks.
    pub fn fold_sequence_outcome(&mut self, outcome: Outcome, candidate: usize) -> Result<(), FoldError> {
        self.model.fold_sequence_outcome(outcome, candidate)?;
        // Its row, for every object of its pool; no allocation (the hot-path test
        // folds one outcome).
        let row = [outcome.from.index()];
        for k in 0..self.model.pool_members(outcome.object).len().max(1) {
            let object = match self.model.pool_members(outcome.object) {
                [] => outcome.object,
                members => ObjectId(members[k]),
            };
            let (policies, model) = self.policies_mut();
            policies.resolve_rows(model, object, &row);
        }
        Ok(())
    }

    /// Which candidate a report without actions counts for: the one the model names
    /// now, which is what a plan of the current generation named.
    pub fn named_candidate(&self, outcome: Outcome) -> usize {
        self.model
            .named_candidate(outcome.object, outcome.from, outcome.to)
    }

    /// The candidate of `outcome`'s transition that is `sequence`, or why none is:
    /// the sentence names the transition, the sequence and what the hand offers.
    pub fn find_candidate(
        &self,
        outcome: Outcome,
        sequence: &ActionSequence,
    ) -> Result<usize, NoSuchSequence> {
        let (i, j) = (outcome.from.index(), outcome.to.index());
        self.model.actions().find(i, j, sequence).ok_or_else(|| {
            let library = ActionLibrary::shipped();
            let offered: Vec<String> = self
                .model
                .actions()
                .candidates(i, j)
                .iter()
                .map(|s| library.describe(s))
                .collect();
            NoSuchSequence {
                sequence: library.describe(sequence),
                from: outcome.from,
                to: outcome.to,
                offered: if offered.is_empty() {
                    "none".to_string()
                } else {
                    offered.join(" or ")
                },
            }
        })
    }

    /// Folds a batch of trials (a replayed log, say), then re-solves each object that
    /// changed once. Stops at the first bad outcome, returning its position; the
    /// outcomes before it stay folded and their objects are re-solved.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let trial = Outcome { object: can, from: grasp_id!(9), to: grasp_id!(8), success: true };
    /// planner.fold_outcomes(&[trial, trial]).unwrap();
    /// assert_eq!(planner.model().observed(can, grasp_id!(9), grasp_id!(8)), (2, 2));
    /// ```
    pub fn fold_outcomes(&mut self, outcomes: &[Outcome]) -> Result<(), (usize, FoldError)> {
        self.fold_batch(outcomes, |_| 0)
    }

    /// Folds trials of named candidates, `(trial, candidate)`, into the model only:
    /// the policies are not solved again until [`Planner::resolve_outcomes`] is given
    /// them. For a thread that counts (the daemon's learner names each trial's
    /// candidate and logs it) apart from the one that solves. Stops at the first bad
    /// trial, returning its position; the trials before it stay folded.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let can = planner.objects().resolve("can").unwrap();
    /// let trial = Outcome { object: can, from: grasp_id!(9), to: grasp_id!(8), success: false };
    /// let before = planner.clone();
    /// planner.fold_counted(&[(trial, 0)]).unwrap();
    /// assert_eq!(planner.model().observed(can, grasp_id!(9), grasp_id!(8)), (1, 0));
    /// // Solved only once told which trials to re-solve for.
    /// let mut solved = before.clone();
    /// solved.fold_outcomes(&[trial]).unwrap();
    /// planner.resolve_outcomes([trial].into_iter());
    /// let plan = |p: &Planner| p.policies().plan(p.model(), can, 8, 16);
    /// assert_eq!(plan(&planner), plan(&solved));
    /// ```
    pub fn fold_counted(&mut self, outcomes: &[(Outcome, usize)]) -> Result<(), (usize, FoldError)> {
        for (index, &(outcome, candidate)) in outcomes.iter().enumerate() {
            self.model
                .fold_sequence_outcome(outcome, candidate)
                .map_err(|e| (index, e))?;
        }
        Ok(())
    }

    /// [`Planner::fold_outcomes`] for trials of named candidates: `(trial, candidate)`.
    pub fn fold_sequence_outcomes(
        &mut self,
        outcomes: &[(Outcome, usize)],
    ) -> Result<(), (usize, FoldError)> {
        self.fold_batch(outcomes, |k| outcomes[k].1)
    }

    fn fold_batch<T: AsOutcome>(
        &mut self,
        outcomes: &[T],
        candidate: impl Fn(usize) -> usize,
    ) -> Result<(), (usize, FoldError)> {
        let mut result = Ok(());
        let mut folded = outcomes.len();
        for (index, outcome) in outcomes.iter().map(AsOutcome::outcome).enumerate() {
            if let Err(e) = self.model.fold_sequence_outcome(outcome, candidate(index)) {
                result = Err((index, e));
                folded = index;
                break;
            }
        }
        // Per object, the states whose outgoing probabilities changed: only tasks
        // whose tables those rows can change are solved again.
        self.resolve_outcomes(outcomes[..folded].iter().map(AsOutcome::outcome));
        result
    }

    /// Adds observed counts by action sequence (a snapshot being restored): each entry
    /// counts for the candidate whose actions it names, or for the first candidate
    /// (`None`). Stops at the first bad entry, returning its position.
    pub fn add_observed_sequences(
        &mut self,
        observed: &[(Observed, Option<ActionSequence>)],
    ) -> Result<(), (usize, FoldError)> {
        let mut touched = Vec::new();
        let mut result = Ok(());
        for (index, (o, actions)) in observed.iter().enumerate() {
            let candidate =
                match actions {
                    None => Ok(0),
                    Some(s) => self.model.actions().find(o.from.index(), o.to.index(), s).ok_or(
                        FoldError::Sequence {
                            from: o.from,
                            to: o.to,
                        },
                    ),
                };
            if let Err(e) = candidate.and_then(|c| self.model.add_observed_sequence(*o, c)) {
                result = Err((index, e));
                break;
            }
            touched.push(o.object.0);
        }
        self.resolve_touched(&touched);
        result
    }

    /// Folds reported trials into the model in order, each for the candidate whose
    /// actions it names or, without actions, for the one the model names at that
    /// moment (what a plan of the current model named), and writes which candidate
    /// each went to into `candidates`. The policies are not re-solved:
    /// [`Planner::resolve_outcomes`] does that (the daemon's learner folds, logs, then
    /// re-solves while the disk syncs). Stops at the first bad trial.
    pub fn fold_reported(
        &mut self,
        reported: &[(Outcome, Option<ActionSequence>)],
        candidates: &mut Vec<usize>,
    ) -> Result<(), (usize, FoldError)> {
        candidates.clear();
        for (index, (o, actions)) in reported.iter().enumerate() {
            let candidate =
                match actions {
                    None => Ok(self.named_candidate(*o)),
                    Some(s) => self.model.actions().find(o.from.index(), o.to.index(), s).ok_or(
                        FoldError::Sequence {
                            from: o.from,
                            to: o.to,
                        },
                    ),
                };
            candidate
                .and_then(|c| self.model.fold_sequence_outcome(*o, c).map(|()| c))
                .map(|c| candidates.push(c))
                .map_err(|e| (index, e))?;
        }
        Ok(())
    }

    /// Re-solves, once per object, the tasks trials of `outcomes` can change (after
    /// [`Planner::fold_reported`]).
    pub fn resolve_outcomes(&mut self, outcomes: impl Iterator<Item = Outcome>) {
        // (object, row) pairs, sorted: one pass however many objects there are. A
        // trial moves its row for every object of its pool.
        let mut tried: Vec<(usize, usize)> = Vec::new();
        for o in outcomes {
            let row = o.from.index();
            match self.model.pool_members(o.object) {
                [] | [_] => tried.push((o.object.index(), row)),
                members => tried.extend(members.iter().map(|&m| (m as usize, row))),
            }
        }
        tried.sort_unstable();
        tried.dedup();
        let mut rows: Vec<usize> = Vec::new();
        for run in tried.chunk_by(|a, b| a.0 == b.0) {
            rows.clear();
            rows.extend(run.iter().map(|&(_, row)| row));
            let (policies, model) = self.policies_mut();
            policies.resolve_rows(model, ObjectId(run[0].0 as u32), &rows);
        }
    }

    /// Adds observed counts (an import, or a snapshot being restored), then re-solves
    /// each object that changed once. Stops at the first bad entry, returning its
    /// position; the entries before it stay added.
    pub fn add_observed(&mut self, observed: &[Observed]) -> Result<(), (usize, FoldError)> {
        let mut touched = Vec::new();
        let mut result = Ok(());
        for (index, o) in observed.iter().enumerate() {
            if let Err(e) = self.model.add_observed(*o) {
                result = Err((index, e));
                break;
            }
            touched.push(o.object.0);
        }
        self.resolve_touched(&touched);
        result
    }
}

/// A batch entry that is, or carries, a trial.
trait AsOutcome {
    fn outcome(&self) -> Outcome;
}

impl AsOutcome for Outcome {
    fn outcome(&self) -> Outcome {
        *self
    }
}

impl AsOutcome for (Outcome, usize) {
    fn outcome(&self) -> Outcome {
        self.0
    }
}

/// A transition's action sequence the hand does not offer.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the hand offers no action sequence '{sequence}' for {from}->{to}: it offers {offered}")]
pub struct NoSuchSequence {
    /// The sequence asked for, by name.
    pub sequence: String,
    /// The transition's start grasp.
    pub from: GraspId,
    /// Its end grasp.
    pub to: GraspId,
    /// What the hand offers for it ("none", or names joined by " or ").
    pub offered: String,
}
