//! CDR bytes of a message as they travel on the wire and sit in recordings: the little-endian
//! encapsulation header, then the body.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// The encapsulation header of little-endian plain CDR (XCDR1).
const LITTLE_ENDIAN_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CdrError {
    #[error("cannot encode as CDR")]
    Encode(#[source] cdr_encoding::Error),
    #[error("shorter than its CDR encapsulation header")]
    NoHeader,
    #[error("not a valid CDR body of this type")]
    Decode(#[source] cdr_encoding::Error),
}

/// The wire bytes of `message`.
pub(crate) fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, CdrError> {
    let body =
        cdr_encoding::to_vec::<T, byteorder::LittleEndian>(message).map_err(CdrError::Encode)?;
    let mut bytes = Vec::with_capacity(body.len() + LITTLE_ENDIAN_HEADER.len());
    bytes.extend_from_slice(&LITTLE_ENDIAN_HEADER);
    bytes.extend_from_slice(&body);
    Ok(bytes)
}

/// The message in wire bytes written by `encode` (or any little-endian XCDR1 writer).
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    let body = bytes
        .get(LITTLE_ENDIAN_HEADER.len()..)
        .ok_or(CdrError::NoHeader)?;
    cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
        .map(|(message, _)| message)
        .map_err(CdrError::Decode)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::messages::{ClusterReport, Point};

    #[test]
    fn round_trip_with_the_little_endian_encapsulation() {
        let report = ClusterReport {
            cluster_id: 7,
            position: Point {
                x: 1.0,
                y: 2.0,
                z: 0.0,
            },
            node_count: 5,
            ..ClusterReport::default()
        };
        let bytes = encode(&report).unwrap();
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        assert_eq!(decode::<ClusterReport>(&bytes).unwrap(), report);
        assert!(matches!(
            decode::<ClusterReport>(&bytes[..2]),
            Err(CdrError::NoHeader)
        ));
    }
}
