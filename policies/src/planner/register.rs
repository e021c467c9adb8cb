//! The robot's own objects, registered, renamed and retired at run time: the catalog
//! changes, and the model and the policies grow with it (a new object starts from its
//! class's prior and pools with its class).

use super::Planner;
use crate::objects::{ClassId, ObjectChangeError, ObjectId, Registered};
use std::sync::Arc;

impl Planner {
    /// Registers an object ([`crate::ObjectCatalog::register`]): its model starts from
    /// its class's prior, pooled with its class's evidence, and its tasks are solved
    /// (about 30 us each object; allocates). Refused, changing nothing, as the catalog
    /// refuses; `max_objects` bounds the catalog (the wire contract's capacity).
    ///
    /// ```
    /// use inhand_policies::*;
    /// let mut planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let fail = Outcome { object: pen, from: grasp_id!(8), to: grasp_id!(6), success: false };
    /// planner.fold_outcomes(&[fail; 40]).unwrap();
    /// let stylus = planner.register_object("stylus", 9.0, 140.0, Some(ClassId(2)), 64).unwrap();
    /// // Never tried, it plans from its class's evidence: the pen's failures.
    /// let gait = |p: &Planner, o| p.model().sequence_probability(o, grasp_id!(8), grasp_id!(6), 0);
    /// assert_eq!(gait(&planner, stylus.id), gait(&planner, planner.objects().resolve("spoon").unwrap()));
    /// let plan = planner.plan(&PlanRequest::new(stylus.id, grasp_id!(8), grasp_id!(15)), &mut planner.scratch());
    /// assert!(plan.is_ok());
    /// ```
    pub fn register_object(
        &mut self,
        name: &str,
        diameter_mm: f64,
        length_mm: f64,
        class: Option<ClassId>,
        max_objects: usize,
    ) -> Result<Registered, ObjectChangeError> {
        let registered =
            Arc::make_mut(&mut self.objects).register(name, diameter_mm, length_mm, class, max_objects)?;
        // Every object of a class has its class's prior: the class's first object's.
        let first = self
            .objects
            .objects()
            .iter()
            .position(|o| o.class == registered.class)
            .map(|i| ObjectId(i as u32))
            .expect("the class has the object just registered");
        let initial = self
            .model
            .initial_matrix(first)
            .map(<[f64]>::to_vec)
            .unwrap_or_default();
        let moved = self.model.add_object(initial, registered.class.index());
        let n = self.taxonomy.len();
        self.demonstrations
            .push(Arc::new(crate::demonstrations::DemonstrationCounts::new(n)));
        let (policies, model) = self.policies_mut();
        policies.add_objects(model);
        for m in moved.into_iter().filter(|&m| m != registered.id.0) {
            policies.resolve_object(model, ObjectId(m));
        }
        Ok(registered)
    }

    /// Renames an object ([`crate::ObjectCatalog::rename`]); its model is unchanged.
    pub fn rename_object(&mut self, object: ObjectId, name: &str) -> Result<(), ObjectChangeError> {
        Arc::make_mut(&mut self.objects).rename(object, name)
    }

    /// Retires an object ([`crate::ObjectCatalog::retire`]): its model is kept (it
    /// still plans and pools), its outcomes are refused from now on.
    pub fn retire_object(&mut self, object: ObjectId, free_name: bool) -> Result<(), ObjectChangeError> {
        Arc::make_mut(&mut self.objects).retire(object, free_name)
    }
}
