//! How a payload is laid out, read from the Rust type itself (`size_of`, `align_of`,
//! `offset_of!`, its iceoryx2 type name): what PROTOCOL.md's layout table and
//! `schemas/layout.json` (and through it other languages' clients) are written from.
//! Each module lists its own payloads' fields beside the types ([`wire_layout!`]), so a
//! new endpoint's layout lives in its own module; a test checks that the fields tile
//! each type exactly, so a field added and not listed fails.

use iceoryx2::prelude::ZeroCopySend;

/// One field of a payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldLayout {
    /// Its name.
    pub name: &'static str,
    /// Its Rust type, paths shortened (`[u32; 16]`, `WirePlan`).
    pub rust_type: String,
    /// Its offset, bytes.
    pub offset: usize,
    /// Its size, bytes.
    pub size: usize,
}

impl FieldLayout {
    /// The field `name` at `offset` whose type `read` says.
    pub fn of<T, F>(name: &'static str, offset: usize, read: fn(&T) -> &F) -> FieldLayout {
        let _ = read;
        FieldLayout {
            name,
            rust_type: short(core::any::type_name::<F>()),
            offset,
            size: core::mem::size_of::<F>(),
        }
    }
}

/// A payload's layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeLayout {
    /// Its iceoryx2 type name (`inhand.PlanRequest.v1`).
    pub type_name: &'static str,
    /// Its Rust name (`WirePlanRequest`).
    pub rust: &'static str,
    /// Its size, bytes.
    pub size: usize,
    /// Its alignment, bytes.
    pub align: usize,
    /// Its fields, in order.
    pub fields: Vec<FieldLayout>,
}

impl TypeLayout {
    /// The layout of `T`, called `rust`, with `fields`.
    pub fn of<T: ZeroCopySend>(rust: &'static str, fields: Vec<FieldLayout>) -> TypeLayout {
        TypeLayout {
            // SAFETY: `type_name` only returns the name the derive wrote.
            type_name: unsafe { <T as ZeroCopySend>::type_name() },
            rust,
            size: core::mem::size_of::<T>(),
            align: core::mem::align_of::<T>(),
            fields,
        }
    }
}

/// The layout of a payload type and the fields it lists, in order:
/// `wire_layout!(WireInfoRequest { header })`.
#[macro_export]
macro_rules! wire_layout {
    ($t:ty { $($f:ident),* $(,)? }) => {
        $crate::layout::TypeLayout::of::<$t>(
            stringify!($t),
            vec![$($crate::layout::FieldLayout::of(
                stringify!($f),
                ::core::mem::offset_of!($t, $f),
                |s: &$t| &s.$f,
            )),*],
        )
    };
}

/// `a::b::C` to `C`, inside array types too.
fn short(path: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c == ':' && chars.peek() == Some(&':') {
            chars.next();
            word.clear();
        } else if c.is_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            out.push_str(&word);
            word.clear();
            out.push(c);
        }
    }
    out + &word
}
