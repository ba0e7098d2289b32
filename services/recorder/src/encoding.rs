//! CDR passthrough encoding and ros2msg schema text.

use aviary_interfaces::msgs::{CloudHeader, Point};
use aviary_interfaces::schema::{ros2_dependency_text, Schema};
use aviary_interfaces::zero_copy::{
    as_bytes, from_bytes, slice_as_bytes, PlainOldDataWithoutPadding,
};

/// Plain CDR, little endian, options 0.
pub const CDR_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// CDR bytes of a padding-free message: header + raw struct. XCDR1 aligns each
/// primitive to its size counted from byte 4, which is exactly `#[repr(C)]` layout
/// when the struct has no padding (checked at compile time by the message derive).
pub fn encode_cdr<T: PlainOldDataWithoutPadding>(msg: &T, out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(&CDR_HEADER);
    out.extend_from_slice(as_bytes(msg));
}

/// Decodes what [`encode_cdr`] wrote; `None` on a wrong header or length.
pub fn decode_cdr<T: PlainOldDataWithoutPadding>(bytes: &[u8]) -> Option<T> {
    if bytes.len() < 4 || bytes[..4] != CDR_HEADER {
        return None;
    }
    from_bytes(&bytes[4..])
}

/// Padding after the `u32` count of a slice of `E` (CDR aligns the first element's
/// first field, which is its most-aligned one: the slice element rule of
/// `aviary_interfaces::msgs::SwarmHeader`), counted from the end of the 4-byte
/// encapsulation header.
pub fn slice_padding<E, H>() -> usize {
    let at = size_of::<H>() + 4;
    at.next_multiple_of(align_of::<E>()) - at
}

/// CDR bytes of a slice message: header + `H` + `u32` count + padding to the
/// element alignment + the elements (for `[Point]` clouds, 4-byte fields only, no
/// padding).
pub fn encode_slice_cdr<E: PlainOldDataWithoutPadding, H: PlainOldDataWithoutPadding>(
    header: &H,
    elements: &[E],
    out: &mut Vec<u8>,
) {
    out.clear();
    let pad = slice_padding::<E, H>();
    out.reserve(4 + size_of::<H>() + 4 + pad + size_of_val(elements));
    out.extend_from_slice(&CDR_HEADER);
    out.extend_from_slice(as_bytes(header));
    out.extend_from_slice(&(elements.len() as u32).to_le_bytes());
    out.extend(std::iter::repeat_n(0u8, pad));
    out.extend_from_slice(slice_as_bytes(elements));
}

/// Splits what [`encode_slice_cdr`] wrote into the header and the element bytes
/// (`count` elements of `size_of::<E>()` each); `None` when malformed.
pub fn decode_slice_cdr<E: PlainOldDataWithoutPadding, H: PlainOldDataWithoutPadding>(
    bytes: &[u8],
) -> Option<(H, &[u8], usize)> {
    if bytes.len() < 4 || bytes[..4] != CDR_HEADER {
        return None;
    }
    let body = &bytes[4..];
    let hsize = size_of::<H>();
    let header: H = from_bytes(body.get(..hsize)?)?;
    let n = u32::from_le_bytes(body.get(hsize..hsize + 4)?.try_into().ok()?) as usize;
    let start = hsize + 4 + slice_padding::<E, H>();
    let raw = body.get(start..start.checked_add(n.checked_mul(size_of::<E>())?)?)?;
    Some((header, raw, n))
}

/// CDR bytes of a cloud: header + `CloudHeader` + `u32` count + points. `Point` has
/// only 4-byte fields, so no alignment padding follows the count.
pub fn encode_cloud_cdr(header: &CloudHeader, points: &[Point], out: &mut Vec<u8>) {
    encode_slice_cdr(header, points, out)
}

/// ros2msg schema text of a slice message of elements `E` (row `slice`): the header's
/// fields followed by `E[] <field>`.
pub fn slice_schema_text(
    element: &'static aviary_interfaces::schema::MessageSchema,
    slice: &aviary_interfaces::topics::SliceSpec,
) -> String {
    let h = (slice.header)();
    let mut out = h.ros2_fields();
    let pkg = element.ros2_schema_name().replace("/msg/", "/");
    out.push_str(&format!("{pkg}[] {}  # {}\n", slice.field, slice.comment));
    let mut deps = h.dependencies();
    deps.push(element);
    ros2_dependency_text(&mut out, &deps);
    out
}

/// ros2msg schema text of the cloud message (`aviary_msgs/msg/PointCloud`): the
/// `CloudHeader` fields followed by `Point[] points`.
pub fn cloud_schema_text() -> String {
    let spec = aviary_interfaces::topics::TopicKind::Cloud.spec();
    match &spec.slice {
        Some(slice) => slice_schema_text(Point::schema(), slice),
        None => String::new(),
    }
}

/// Layout hash of the cloud message (header and element layouts).
pub fn cloud_layout_hash() -> u64 {
    aviary_interfaces::topics::TopicKind::Cloud
        .spec()
        .layout_hash()
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::msgs::{Header, State};

    #[test]
    fn cdr_round_trip_is_lossless() {
        let mut s = State {
            header: Header::new(3, 42, 420_000_000, 0),
            position: [1.0, -2.5, 3.25],
            clearance: f64::INFINITY,
            status: 2,
            ..Default::default()
        };
        s.header.seq = 7;
        let mut buf = Vec::new();
        encode_cdr(&s, &mut buf);
        assert_eq!(buf.len(), 4 + size_of::<State>());
        assert_eq!(decode_cdr::<State>(&buf), Some(s));
        assert_eq!(decode_cdr::<State>(&buf[..buf.len() - 1]), None);
    }

    #[test]
    fn cloud_layout_is_header_count_points() {
        let h = CloudHeader {
            width: 2,
            height: 1,
            ..Default::default()
        };
        let pts = [
            Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            Point {
                x: 4.0,
                y: 5.0,
                z: 6.0,
            },
        ];
        let mut buf = Vec::new();
        encode_cloud_cdr(&h, &pts, &mut buf);
        let off = 4 + size_of::<CloudHeader>();
        assert_eq!(&buf[off..off + 4], &2u32.to_le_bytes());
        assert_eq!(&buf[off + 4..off + 8], &1.0f32.to_le_bytes());
        assert_eq!(buf.len(), off + 4 + 24);
        assert!(cloud_schema_text().contains("aviary_msgs/Point[] points"));
        assert!(cloud_schema_text().contains("MSG: aviary_msgs/Header"));
    }
}
