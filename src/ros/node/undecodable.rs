//! What the node could not decode, and why: a sample of a topic, or a request to a service.
//! Each is counted per topic on `/diagnostics` and the first of each said on `/rosout`.

/// A sample of `topic` (a service request: `~/<service>`) that failed to decode as
/// `type_name`, and why. The reader has moved past it.
pub(super) struct Undecodable {
    pub(super) topic: String,
    pub(super) type_name: String,
    pub(super) reason: String,
}
