//! The messages RViz and Foxglove draw a plan with: `nav_msgs/Path` and
//! `visualization_msgs/MarkerArray` (in the layouts of Iron/Jazzy and of Humble) and the
//! geometry types they use.

use serde::{Deserialize, Serialize};

use super::*;

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation.
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `nav_msgs/Path`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub header: Header,
    pub poses: Vec<PoseStamped>,
}

/// `geometry_msgs/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `std_msgs/ColorRGBA`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRgba {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// `sensor_msgs/CompressedImage`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/MeshFile`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker` as of ROS 2 Iron/Jazzy (the distribution ros2-client targets).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    pub r#type: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRgba,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRgba>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UvCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub(crate) const LINE_STRIP: i32 = 4;
    pub(crate) const CYLINDER: i32 = 3;
    pub(crate) const SPHERE_LIST: i32 = 7;
    pub(crate) const ADD: i32 = 0;
    pub(crate) const DELETEALL: i32 = 3;
}

/// `visualization_msgs/MarkerArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// `visualization_msgs/Marker` as of ROS 2 Humble: without the texture, UV and mesh-file
/// fields that Iron added.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumbleMarker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    pub r#type: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRgba,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRgba>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_use_embedded_materials: bool,
}

impl From<Marker> for HumbleMarker {
    fn from(marker: Marker) -> Self {
        Self {
            header: marker.header,
            ns: marker.ns,
            id: marker.id,
            r#type: marker.r#type,
            action: marker.action,
            pose: marker.pose,
            scale: marker.scale,
            color: marker.color,
            lifetime: marker.lifetime,
            frame_locked: marker.frame_locked,
            points: marker.points,
            colors: marker.colors,
            text: marker.text,
            mesh_resource: marker.mesh_resource,
            mesh_use_embedded_materials: marker.mesh_use_embedded_materials,
        }
    }
}

/// `visualization_msgs/MarkerArray` as of ROS 2 Humble.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumbleMarkerArray {
    pub markers: Vec<HumbleMarker>,
}

/// `plan_markers` in the layout of the configured `ros_distro`; serialises as the array itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum DistroMarkerArray {
    Jazzy(MarkerArray),
    Humble(HumbleMarkerArray),
}

impl DistroMarkerArray {
    pub fn new(markers: MarkerArray, distro: RosDistro) -> Self {
        match distro {
            RosDistro::Jazzy => Self::Jazzy(markers),
            RosDistro::Humble => Self::Humble(HumbleMarkerArray {
                markers: markers
                    .markers
                    .into_iter()
                    .map(HumbleMarker::from)
                    .collect(),
            }),
        }
    }
}
