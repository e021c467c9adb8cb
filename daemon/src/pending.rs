//! The requests the request thread holds while another thread works on them (an
//! event at the learner, a query at the worker): a table of fixed capacity, made at
//! set-up, whose tickets find their entry at once and never match a later entry of
//! the same slot.

use std::time::Instant;

/// A request waiting for another thread.
pub(crate) struct Pending<T> {
    /// The request (its active iceoryx2 request, to answer it by).
    pub(crate) request: T,
    /// The client's listener to wake (0: it polls).
    pub(crate) listener: u128,
    /// When it was taken, for its latency.
    pub(crate) started: Instant,
    /// The kind to count it as.
    pub(crate) kind: u32,
}

/// Up to `capacity` waiting requests.
pub(crate) struct PendingTable<T> {
    slots: Vec<Option<(u64, Pending<T>)>>,
    free: Vec<u32>,
    serial: u64,
}

impl<T> PendingTable<T> {
    /// Room for `capacity` requests (allocates: set-up only).
    pub(crate) fn with_capacity(capacity: usize) -> PendingTable<T> {
        PendingTable {
            slots: (0..capacity).map(|_| None).collect(),
            free: (0..capacity as u32).rev().collect(),
            serial: 0,
        }
    }

    /// Keeps `pending` and returns its ticket, or gives it back when the table is full.
    ///
    /// # Real-time
    /// No allocation: the free list only shrinks here.
    pub(crate) fn insert(&mut self, pending: Pending<T>) -> Result<u64, Pending<T>> {
        let Some(index) = self.free.pop() else {
            return Err(pending);
        };
        self.serial += 1;
        let ticket = (self.serial << 32) | u64::from(index);
        self.slots[index as usize] = Some((ticket, pending));
        Ok(ticket)
    }

    /// Whether a request could be kept now.
    pub(crate) fn has_room(&self) -> bool {
        !self.free.is_empty()
    }

    /// The request of `ticket`, taken out of the table.
    ///
    /// # Real-time
    /// No allocation: the free list has room for every slot.
    pub(crate) fn take(&mut self, ticket: u64) -> Option<Pending<T>> {
        let index = (ticket & u64::from(u32::MAX)) as usize;
        let slot = self.slots.get_mut(index)?;
        if slot.as_ref().is_none_or(|(t, _)| *t != ticket) {
            return None;
        }
        self.free.push(index as u32);
        slot.take().map(|(_, pending)| pending)
    }

    /// Requests waiting.
    pub(crate) fn len(&self) -> usize {
        self.slots.len() - self.free.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pending(n: u32) -> Pending<u32> {
        Pending {
            request: n,
            listener: 0,
            started: Instant::now(),
            kind: 0,
        }
    }

    #[test]
    fn tickets_find_their_entry_once_and_a_full_table_gives_the_request_back() {
        let mut table = PendingTable::with_capacity(2);
        let a = table.insert(pending(1)).ok().unwrap();
        let b = table.insert(pending(2)).ok().unwrap();
        assert_eq!(table.insert(pending(3)).err().map(|p| p.request), Some(3));
        assert!(!table.has_room());
        assert_eq!(table.take(b).map(|p| p.request), Some(2));
        assert!(table.take(b).is_none(), "a ticket is answered once");
        let c = table.insert(pending(4)).ok().unwrap();
        assert_ne!(b, c, "a slot's next entry has another ticket");
        assert!(table.take(b).is_none());
        assert_eq!((table.take(a).map(|p| p.request), table.len()), (Some(1), 1));
        assert!(table.take(u64::MAX).is_none());
    }
}
