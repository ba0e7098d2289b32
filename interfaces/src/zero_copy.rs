//! Re-exports of the iceoryx2 derive macros and marker traits every message uses, so
//! messages compile without the `bus` feature (no iceoryx2 runtime in algorithm crates).

pub use iceoryx2_bb_derive_macros::{PlainOldDataWithoutPadding, ZeroCopySend, Zeroable};
pub use iceoryx2_bb_elementary_traits::plain_old_data_without_padding::PlainOldDataWithoutPadding;
pub use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
pub use iceoryx2_bb_elementary_traits::zeroable::Zeroable;

/// The bytes of a padding-free plain-old-data value (its exact wire/CDR body).
pub fn as_bytes<T: PlainOldDataWithoutPadding>(value: &T) -> &[u8] {
    // SAFETY: T is plain old data without padding (checked at compile time by the
    // derive), so every byte of it is initialised.
    unsafe { core::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) }
}

/// The bytes of a slice of padding-free plain-old-data values.
pub fn slice_as_bytes<T: PlainOldDataWithoutPadding>(values: &[T]) -> &[u8] {
    // SAFETY: as in `as_bytes`, for each element; the slice is contiguous.
    unsafe { core::slice::from_raw_parts(values.as_ptr().cast::<u8>(), size_of_val(values)) }
}

/// Reads a value from exactly `size_of::<T>()` bytes (any alignment). `None` if the
/// length is wrong. Every bit pattern is a valid `T`.
pub fn from_bytes<T: PlainOldDataWithoutPadding>(bytes: &[u8]) -> Option<T> {
    if bytes.len() != size_of::<T>() {
        return None;
    }
    // SAFETY: length checked; T accepts any bit pattern (PlainOldDataWithoutPadding).
    Some(unsafe { core::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) })
}
