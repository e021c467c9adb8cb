//! The one unsafe step of the transport: a loaned, uninitialised iceoryx2 sample (a
//! client's request, a server's response, a published slice) made whole and sent.
//! Every program of the workspace that writes shared memory goes through [`whole`]
//! or its senders ([`respond`], [`send_request`], [`publish_slice`]); no other
//! module calls iceoryx2's `assume_init`.
//!
//! Why it is sound, once for every site: a payload here is `bytemuck::Zeroable`, so
//! all-zero bytes are one of its values. [`whole`] first zeroes the whole loaned slot
//! in place (no stack copy of a 768 KiB cloud request), then hands the caller a
//! `&mut` to it, through which only values of the type can be written (for the
//! contract's `Pod` payloads, any bytes are one). So when iceoryx2's `assume_init`
//! runs, every byte of the payload is initialised. The trait that reaches
//! `assume_init` is sealed: no type outside this module can claim the step.
//!
//! What it costs: zeroing the slot, once per sample (the response writers relied on a
//! zeroed slot before too).

use crate::settings::Ipc;
use bytemuck::Zeroable;
use core::fmt::Debug;
use core::mem::MaybeUninit;
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ZeroCopySend;
use iceoryx2::request_mut::RequestMut;
use iceoryx2::request_mut_uninit::RequestMutUninit;
use iceoryx2::response_mut::ResponseMut;
use iceoryx2::response_mut_uninit::ResponseMutUninit;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::sample_mut_uninit::SampleMutUninit;

mod sealed {
    pub trait Sealed {}
}

/// A loaned iceoryx2 sample whose payload is not initialised yet.
pub trait Uninit: sealed::Sealed + Sized {
    /// The payload, once initialised.
    type Payload: ?Sized;
    /// The sample, once initialised.
    type Whole;
    /// Zeroes the payload in place and returns it.
    fn zeroed_payload(&mut self) -> &mut Self::Payload;
    /// The sample, initialised.
    ///
    /// # Safety
    /// Only after [`Uninit::zeroed_payload`]: every byte of the payload initialised.
    #[doc(hidden)]
    unsafe fn assume_whole(self) -> Self::Whole;
}

/// Zeroes one value's slot in place and returns it.
///
/// ```
/// let mut slot = core::mem::MaybeUninit::<inhand_schemas::WireModelResponse>::uninit();
/// let model = inhand_schemas::sample::zeroed(&mut slot);
/// assert_eq!(model.object_count, 0);
/// ```
pub fn zeroed<T: Zeroable>(slot: &mut MaybeUninit<T>) -> &mut T {
    // SAFETY: `Zeroable` promises that all-zero bytes are a valid `T`; the pointer is
    // the slot's own, valid for one `T`.
    unsafe {
        slot.as_mut_ptr().write_bytes(0, 1);
        &mut *slot.as_mut_ptr()
    }
}

/// Zeroes a slice's slots in place and returns them.
fn zeroed_all<T: Zeroable>(slots: &mut [MaybeUninit<T>]) -> &mut [T] {
    let (len, start) = (slots.len(), slots.as_mut_ptr().cast::<T>());
    // SAFETY: as `zeroed`, for each of the `len` slots the slice owns.
    unsafe {
        start.write_bytes(0, len);
        core::slice::from_raw_parts_mut(start, len)
    }
}

/// The sample types of the contract: one `impl` each, one `assume_init` for all.
macro_rules! uninit {
    ($([$($g:tt)*] $uninit:ty => $whole:ty, $payload:ty, $zero:ident;)*) => { $(
        impl<$($g)*> sealed::Sealed for $uninit {}
        impl<$($g)*> Uninit for $uninit {
            type Payload = $payload;
            type Whole = $whole;
            fn zeroed_payload(&mut self) -> &mut $payload {
                $zero(self.payload_mut())
            }
            unsafe fn assume_whole(self) -> $whole {
                // SAFETY: the caller zeroed the payload first (the module's argument).
                unsafe { self.assume_init() }
            }
        }
    )* };
}

uninit! {
    [Req: Debug + ZeroCopySend + Zeroable, Resp: Debug + ZeroCopySend]
        RequestMutUninit<Ipc, MaybeUninit<Req>, u128, Resp, ()> => RequestMut<Ipc, Req, u128, Resp, ()>, Req, zeroed;
    [Resp: Debug + ZeroCopySend + Zeroable]
        ResponseMutUninit<Ipc, MaybeUninit<Resp>, ()> => ResponseMut<Ipc, Resp, ()>, Resp, zeroed;
    [T: Debug + ZeroCopySend + Zeroable, H: Debug + ZeroCopySend]
        SampleMutUninit<Ipc, [MaybeUninit<T>], H> => SampleMut<Ipc, [T], H>, [T], zeroed_all;
}

/// Makes a loaned sample whole: zeroes its payload, lets `fill` write it, and returns
/// the initialised sample to send.
///
/// # Real-time
/// No allocation: the slot is zeroed in place.
pub fn whole<U: Uninit>(mut sample: U, fill: impl FnOnce(&mut U::Payload)) -> U::Whole {
    fill(sample.zeroed_payload());
    // SAFETY: `zeroed_payload` initialised every byte and `fill` could write only
    // values of the payload's type through its `&mut`.
    unsafe { sample.assume_whole() }
}

/// Why a sample was not sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SampleError {
    /// No sample could be loaned (the pool is used up, or the peer is gone).
    #[error("cannot loan a sample")]
    Loan,
    /// The sample could not be delivered.
    #[error("cannot send the sample")]
    Send,
}

/// Answers `active`: loans its response, zeroes it, lets `fill` write it, sends it.
///
/// # Real-time
/// No allocation of ours (iceoryx2's loan and send are its own).
pub fn respond<Req, Resp>(
    active: &ActiveRequest<Ipc, Req, u128, Resp, ()>,
    fill: impl FnOnce(&mut Resp),
) -> Result<(), SampleError>
where
    Req: Debug + ZeroCopySend,
    Resp: Debug + ZeroCopySend + Zeroable,
{
    let response = active.loan_uninit().map_err(|_| SampleError::Loan)?;
    whole(response, fill).send().map_err(|_| SampleError::Send)
}

/// Answers `active` as [`respond`] does when `fill` returns true; when it returns
/// false (the answer is not ready), the loaned response is given back unsent.
///
/// # Real-time
/// No allocation of ours.
pub fn respond_if<Req, Resp>(
    active: &ActiveRequest<Ipc, Req, u128, Resp, ()>,
    fill: impl FnOnce(&mut Resp) -> bool,
) -> Result<bool, SampleError>
where
    Req: Debug + ZeroCopySend,
    Resp: Debug + ZeroCopySend + Zeroable,
{
    let response = active.loan_uninit().map_err(|_| SampleError::Loan)?;
    let mut send = false;
    let response = whole(response, |out| send = fill(out));
    if send {
        response.send().map_err(|_| SampleError::Send)?;
    }
    Ok(send)
}

/// Sends a request on `client` with `user_header` (the client's listener id, 0 when it
/// polls): loans it, zeroes it, lets `fill` write it.
///
/// # Real-time
/// No allocation of ours.
pub fn send_request<Req, Resp>(
    client: &Client<Ipc, Req, u128, Resp, ()>,
    user_header: u128,
    fill: impl FnOnce(&mut Req),
) -> Result<PendingResponse<Ipc, Req, u128, Resp, ()>, SampleError>
where
    Req: Debug + ZeroCopySend + Zeroable,
    Resp: Debug + ZeroCopySend,
{
    let mut request = client.loan_uninit().map_err(|_| SampleError::Loan)?;
    *request.user_header_mut() = user_header;
    whole(request, fill).send().map_err(|_| SampleError::Send)
}

/// Publishes a slice of `len` elements with `header` on `publisher`: loans it, zeroes
/// it, lets `fill` write it.
pub fn publish_slice<T, H>(
    publisher: &Publisher<Ipc, [T], H>,
    len: usize,
    header: H,
    fill: impl FnOnce(&mut [T]),
) -> Result<(), SampleError>
where
    T: Debug + ZeroCopySend + Zeroable,
    H: Debug + ZeroCopySend + Default,
{
    let mut sample = publisher.loan_slice_uninit(len).map_err(|_| SampleError::Loan)?;
    *sample.user_header_mut() = header;
    whole(sample, fill)
        .send()
        .map(|_| ())
        .map_err(|_| SampleError::Send)
}
