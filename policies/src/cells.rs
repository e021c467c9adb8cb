//! Where a transition or a demonstrated choice sits in a flat array: the one place
//! these layouts are written, used by the demonstration counts here, by the wire
//! contract's model and demonstration exports and by their readers.

use crate::model::CatalogSize;
use crate::objects::ObjectId;
use crate::taxonomy::GraspId;

impl CatalogSize {
    /// Cells of a per-transition array: objects x grasps x grasps.
    pub fn transition_cells(&self) -> usize {
        self.objects * self.grasps * self.grasps
    }

    /// The cell of transition `from -> to` of `object` in a per-transition array
    /// (object, then from, then to), or `None` outside the catalog.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let cell = size.transition_cell(ObjectId(8), grasp_id!(9), grasp_id!(8)).unwrap();
    /// assert_eq!(cell, (8 * 33 + 8) * 33 + 7);
    /// assert_eq!(size.transition_at(cell), Some((ObjectId(8), grasp_id!(9), grasp_id!(8))));
    /// ```
    pub fn transition_cell(&self, object: ObjectId, from: GraspId, to: GraspId) -> Option<usize> {
        let (o, f, t, n) = (object.index(), from.index(), to.index(), self.grasps);
        (o < self.objects && f < n && t < n).then(|| (o * n + f) * n + t)
    }

    /// The transition of a cell of a per-transition array.
    pub fn transition_at(&self, cell: usize) -> Option<(ObjectId, GraspId, GraspId)> {
        let n = self.grasps;
        if cell >= self.transition_cells() {
            return None;
        }
        let object = ObjectId(u32::try_from(cell / (n * n)).ok()?);
        Some((
            object,
            GraspId::from_index((cell / n) % n)?,
            GraspId::from_index(cell % n)?,
        ))
    }

    /// Cells of one object's per-choice array: tasks x states x actions.
    pub fn choice_cells(&self) -> usize {
        self.grasps * self.grasps * self.grasps
    }

    /// The cell of the choice of `action` in `state` on the way to `task` (0-based
    /// states) in one object's per-choice array (task, then state, then action), or
    /// `None` outside the taxonomy.
    ///
    /// ```
    /// use inhand_policies::CatalogSize;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let cell = size.choice_cell(7, 14, 5).unwrap();
    /// assert_eq!(cell, (14 * 33 + 7) * 33 + 5);
    /// assert_eq!(size.choice_at(cell), Some((7, 14, 5)));
    /// ```
    pub fn choice_cell(&self, state: usize, task: usize, action: usize) -> Option<usize> {
        let n = self.grasps;
        (state < n && task < n && action < n).then(|| (task * n + state) * n + action)
    }

    /// (state, task, action) of a cell of a per-choice array.
    pub fn choice_at(&self, cell: usize) -> Option<(usize, usize, usize)> {
        let n = self.grasps;
        (cell < self.choice_cells()).then(|| ((cell / n) % n, cell / (n * n), cell % n))
    }
}
