//! `P/model-updates`: one small sample each time the daemon publishes a new model
//! generation, so a dashboard, a logger or a fleet tool sees the model change as it
//! happens instead of polling the stats service and diffing exports.
//!
//! Why it is shaped this way: a fixed-size `Pod` sample (no slice, no header) that any
//! language maps as integers; which objects changed is a bit set over the catalog's
//! classes (at most [`MAX_OBJECTS`], so one `u64`); a sample may cover several
//! generations (`previous_generation` says since when), because the daemon publishes
//! from its own thread and coalesces what came while it was busy rather than make the
//! learner wait. History 1: a new subscriber gets the latest update at once.

use crate::codes::{MAX_OBJECTS, SCHEMA_VERSION};
use crate::rejection::BadResponse;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Appended to the prefix: `P/model-updates`.
pub const MODEL_UPDATES_SUFFIX: &str = "model-updates";

/// Samples a subscriber keeps before the oldest is overwritten.
pub const MODEL_UPDATES_BUFFER: usize = 16;

/// One announcement of a new model generation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ModelUpdate.v1")]
#[repr(C)]
pub struct WireModelUpdate {
    /// [`SCHEMA_VERSION`].
    pub version: u32,
    /// The catalog's object classes (1 to [`MAX_OBJECTS`]): the bits `changed` may use.
    pub objects: u32,
    /// The new generation, as answers name it.
    pub generation: u64,
    /// The generation announced before this one (for the first since the daemon
    /// started, the generation it started on): the update covers every generation
    /// after it, up to `generation`.
    pub previous_generation: u64,
    /// The new generation's model fingerprint (the stats service's).
    pub model_fingerprint: u64,
    /// Bit i set: object class i (0-based) changed in these generations.
    pub changed: u64,
    /// Events (outcomes, demonstrations, rotations) folded into these generations; 0
    /// for an import, whose counts are transitions, not events.
    pub events: u64,
    /// Events folded since the daemon started, this update's included.
    pub events_folded: u64,
    /// Imports merged into these generations.
    pub imports: u64,
    /// When the daemon published it, ns since the Unix epoch.
    pub published_unix_ns: u64,
}

impl WireModelUpdate {
    /// Checks what another process wrote: the version, the object count, bits only for
    /// the catalog's classes, generations that grow.
    ///
    /// ```
    /// use inhand_schemas::{SCHEMA_VERSION, WireModelUpdate};
    /// let update = WireModelUpdate { version: SCHEMA_VERSION, objects: 9, generation: 4,
    ///     previous_generation: 1, changed: 0b100, ..Default::default() };
    /// assert!(update.check().is_ok());
    /// assert!(WireModelUpdate { changed: 1 << 9, ..update }.check().is_err());
    /// ```
    pub fn check(&self) -> Result<(), BadResponse> {
        if self.version != SCHEMA_VERSION {
            return Err(BadResponse("a model update of another schema version"));
        }
        if self.objects == 0 || self.objects as usize > MAX_OBJECTS {
            return Err(BadResponse("a model update's object count is outside 1-32"));
        }
        if self.changed >> self.objects != 0 {
            return Err(BadResponse("a model update names an object past the catalog"));
        }
        if self.generation <= self.previous_generation {
            return Err(BadResponse("a model update's generation does not grow"));
        }
        Ok(())
    }

    /// The changed object classes' indices (0-based), in order.
    pub fn changed_objects(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.objects.min(MAX_OBJECTS as u32) as usize).filter(|i| self.changed >> i & 1 == 1)
    }
}

/// The layouts of this module's payloads ([`crate::layout`]).
pub fn layouts() -> Vec<crate::layout::TypeLayout> {
    vec![crate::wire_layout!(WireModelUpdate {
        version,
        objects,
        generation,
        previous_generation,
        model_fingerprint,
        changed,
        events,
        events_folded,
        imports,
        published_unix_ns
    })]
}
