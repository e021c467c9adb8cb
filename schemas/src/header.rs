//! The headers every request and response start with, and the traits that give
//! generic code access to them.

use crate::codes::{SCHEMA_VERSION, field, status};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Starts every request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.RequestHeader.v1")]
#[repr(C)]
pub struct RequestHeader {
    /// [`SCHEMA_VERSION`].
    pub version: u32,
    /// Must be 0.
    pub _reserved: u32,
    /// Chosen by the client; echoed in the response.
    pub sequence: u64,
}

impl RequestHeader {
    /// A header of this schema version.
    pub fn new(sequence: u64) -> RequestHeader {
        RequestHeader {
            version: SCHEMA_VERSION,
            _reserved: 0,
            sequence,
        }
    }
}

/// Starts every response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.ResponseHeader.v1")]
#[repr(C)]
pub struct ResponseHeader {
    /// The request's sequence number.
    pub sequence: u64,
    /// The model generation the answer was computed on (for an event: the first
    /// generation that includes it).
    pub generation: u64,
    /// A [`status`] code.
    pub status: u32,
    /// A [`field`] code when the status is about a field.
    pub bad_field: u32,
    /// For list fields, the position of the bad entry.
    pub bad_index: u32,
    /// 0.
    pub _reserved: u32,
}

impl ResponseHeader {
    /// A header for `sequence` at `generation`, status OK.
    pub fn ok(sequence: u64, generation: u64) -> ResponseHeader {
        ResponseHeader {
            sequence,
            generation,
            status: status::OK,
            bad_field: field::NONE,
            bad_index: 0,
            _reserved: 0,
        }
    }
}

/// A request payload: plain data that starts with a [`RequestHeader`].
pub trait WireRequest: Pod + core::fmt::Debug + ZeroCopySend + 'static {
    /// The header.
    fn header(&self) -> &RequestHeader;
    /// The header, to write.
    fn header_mut(&mut self) -> &mut RequestHeader;
}

/// A response payload: plain data that starts with a [`ResponseHeader`].
pub trait WireResponse: Pod + core::fmt::Debug + ZeroCopySend + 'static {
    /// The header.
    fn header(&self) -> &ResponseHeader;
    /// The header, to write.
    fn header_mut(&mut self) -> &mut ResponseHeader;
}

/// Implements [`WireRequest`] or [`WireResponse`] for payloads whose first field is
/// `header`.
macro_rules! headed {
    ($trait:ident, $header:ty: $($t:ty),* $(,)?) => { $(
        impl $crate::header::$trait for $t {
            fn header(&self) -> &$header { &self.header }
            fn header_mut(&mut self) -> &mut $header { &mut self.header }
        }
    )* };
}
pub(crate) use headed;

/// The iceoryx2 type name of a payload (what `#[type_name(...)]` gave it), which
/// iceoryx2 compares, with size and alignment, when a service is opened.
pub fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: `type_name` only returns the name the derive wrote; nothing is sent.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// The layouts of this module's payloads ([`crate::layout`]).
pub fn layouts() -> Vec<crate::layout::TypeLayout> {
    vec![
        crate::wire_layout!(RequestHeader {
            version,
            _reserved,
            sequence
        }),
        crate::wire_layout!(ResponseHeader {
            sequence,
            generation,
            status,
            bad_field,
            bad_index,
            _reserved
        }),
    ]
}
