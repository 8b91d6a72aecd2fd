//! glTF animations sampled at one time: per-node translation, rotation, scale and morph-target weight
//! overrides that the loader uses where it builds node transforms and vertices.
//!
//! Interpolation follows the glTF 2.0 specification (§3.11 and its Appendix C): STEP holds a key's
//! value until the next key; LINEAR interpolates linearly, rotations by slerp along the shorter arc
//! (the second quaternion negated when the dot product is negative), normalised; CUBICSPLINE is the
//! Hermite spline through each key's value with its in- and out-tangents scaled by the key interval.
//! Before the first key the first value holds, after the last key the last.

use super::accessors::check;
use super::conventions::label;
use super::files::Buffers;
use glam::{DMat3, DMat4, DQuat, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::util::ReadOutputs;
use gltf::animation::{Interpolation, Property};
use gltf::json::validation::Checked;
use serde::{Deserialize, Serialize};

/// Which of a file's animations are sampled.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnimationSelection {
    /// Every animation at once, as viewers play them (where two target the same property of the
    /// same node, the later one in the file wins).
    #[default]
    All,
    Index(usize),
    Name(String),
}

impl AnimationSelection {
    /// An index ("0") or else a name, as `--animation` takes it.
    pub fn parse(key: &str) -> Self {
        key.parse().map_or_else(|_| AnimationSelection::Name(key.to_owned()), AnimationSelection::Index)
    }
}

/// When the scene is drawn.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneTime {
    /// Seconds on the animations' clock. None: the rest pose, as glTF viewers draw a file when
    /// nothing animates: every node at its own transform, skins applied with their joints there,
    /// morph weights from `node.weights`, else `mesh.weights` (glTF 2.0 §3.7.3, §3.7.2.2).
    #[serde(default)]
    pub time: Option<f64>,
    #[serde(default)]
    pub animation: AnimationSelection,
}

impl SceneTime {
    /// The time, when it is one the animations can be sampled at: finite and ≥ 0.
    pub fn check(&self) -> Result<Option<f64>, String> {
        match self.time {
            Some(t) if !(t.is_finite() && t >= 0.0) => {
                Err(format!("time {} must be a finite number of seconds >= 0", crate::error::number(t)))
            }
            time => Ok(time),
        }
    }
}

/// What the animations set on one node at the sampled time (None: the node's own value).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct NodePose {
    pub translation: Option<DVec3>,
    pub rotation: Option<DQuat>,
    pub scale: Option<DVec3>,
    pub weights: Option<Vec<f64>>,
}

/// A node's local matrix T × R × S, the quaternion normalised (writers round it to f32); None if it
/// has zero length.
pub(crate) fn trs(translation: DVec3, rotation: DQuat, scale: DVec3) -> Option<DMat4> {
    let len = rotation.length();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    Some(DMat4::from_scale_rotation_translation(scale, rotation / len, translation))
}

/// The poses of every node of `document` at `time` under `selection` (index = node index).
pub(crate) fn sample(
    document: &gltf::Document,
    buffers: &Buffers,
    selection: &AnimationSelection,
    time: f64,
) -> Result<Vec<NodePose>, String> {
    let mut poses = vec![NodePose::default(); document.nodes().len()];
    let root = document.as_json();
    for animation in selected(document, selection)? {
        let json = &root.animations[animation.index()];
        for channel in animation.channels() {
            // A path or interpolation glTF does not define is tolerated by the schema check (as
            // glTF-Validator does) and animates nothing: gltf's accessors for them unwrap.
            let c = &json.channels[channel.index()];
            let interpolation = json.samplers.get(c.sampler.value()).map(|s| &s.interpolation);
            if matches!(c.target.path, Checked::Invalid) || !matches!(interpolation, Some(Checked::Valid(_))) {
                continue;
            }
            let owner = format!("{} channel {}", label("animation", animation.index(), animation.name()), channel.index());
            let (times, values, width) = read_channel(&channel, buffers, &owner)?;
            let interpolation = channel.sampler().interpolation();
            let v = interpolate(&times, &values, width, interpolation, channel.target().property(), time);
            let pose = &mut poses[channel.target().node().index()];
            match channel.target().property() {
                Property::Translation => pose.translation = Some(DVec3::new(v[0], v[1], v[2])),
                Property::Scale => pose.scale = Some(DVec3::new(v[0], v[1], v[2])),
                Property::Rotation => pose.rotation = Some(DQuat::from_xyzw(v[0], v[1], v[2], v[3])),
                Property::MorphTargetWeights => pose.weights = Some(v),
            }
        }
    }
    Ok(poses)
}

/// The node's local matrix under `pose`, or None when no animation moves it.
pub(crate) fn posed_local(node: &gltf::Node<'_>, pose: &NodePose) -> Option<Result<DMat4, String>> {
    if pose.translation.is_none() && pose.rotation.is_none() && pose.scale.is_none() {
        return None;
    }
    let owner = label("node", node.index(), node.name());
    let gltf::scene::Transform::Decomposed { translation, rotation, scale } = node.transform() else {
        return Some(Err(format!("{owner} is animated but has a matrix (glTF allows only translation, rotation, scale there)")));
    };
    let t = pose.translation.unwrap_or(DVec3::from(translation.map(f64::from)));
    let r = pose.rotation.unwrap_or(DQuat::from_array(rotation.map(f64::from)));
    let s = pose.scale.unwrap_or(DVec3::from(scale.map(f64::from)));
    Some(trs(t, r, s).ok_or_else(|| format!("{owner}: animated rotation quaternion has zero length")))
}

/// The scene at one time, or at rest: every node's pose, and (when a mesh is skinned) every node's
/// posed world matrix, which the joints need before the loader's walk reaches them. The rest pose
/// is a pose like any other (no node overridden), so skins and morph targets take one code path.
pub(crate) struct Pose {
    nodes: Vec<NodePose>,
    worlds: Option<Vec<Option<DMat4>>>,
}

/// How one mesh instance's vertices move: morph first, then the skin (the spec's order).
pub(crate) struct Deformation {
    weights: Vec<f64>,
    joints: Option<Vec<DMat4>>,
}

impl Pose {
    /// The pose of `scene` at `time`; without a time the rest pose (no animation is read).
    pub(crate) fn new(
        document: &gltf::Document,
        scene: &gltf::Scene<'_>,
        buffers: &Buffers,
        time: &SceneTime,
    ) -> Result<Pose, String> {
        let nodes = match time.check()? {
            Some(t) => sample(document, buffers, &time.animation, t)?,
            None => vec![NodePose::default(); document.nodes().len()],
        };
        let skinned = document.nodes().any(|n| n.skin().is_some() && n.mesh().is_some());
        let worlds = if skinned { Some(super::skin::node_worlds(document, scene, &nodes)?) } else { None };
        Ok(Pose { nodes, worlds })
    }

    /// The node's posed local matrix, or None when no animation moves it.
    pub(crate) fn local(&self, node: &gltf::Node<'_>) -> Option<Result<DMat4, String>> {
        posed_local(node, &self.nodes[node.index()])
    }

    /// How the mesh on `node` (world matrix `world`) is deformed.
    pub(crate) fn deformation(
        &self,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
        world: &DMat4,
        buffers: &Buffers,
    ) -> Result<Deformation, String> {
        let weights = super::morph::weights(node, mesh, self.nodes[node.index()].weights.as_deref());
        let joints = match (node.skin(), &self.worlds) {
            (Some(skin), Some(worlds)) => Some(super::skin::joint_matrices(&skin, world, worlds, buffers)?),
            _ => None,
        };
        Ok(Deformation { weights, joints })
    }
}

impl Deformation {
    /// Morphs and skins one primitive's mesh-space positions and normals in place. Returns, for a
    /// skinned primitive, each vertex's mesh-space linear map for its tangents.
    pub(crate) fn apply(
        &self,
        primitive: &gltf::Primitive<'_>,
        buffers: &Buffers,
        owner: &str,
        positions: &mut [[f32; 3]],
        mut normals: Option<&mut Vec<[f32; 3]>>,
    ) -> Result<Option<Vec<DMat3>>, String> {
        if let Some(n) = &normals {
            if n.len() != positions.len() {
                return Err(format!("{owner}: NORMAL has {} elements but POSITION has {}", n.len(), positions.len()));
            }
        }
        super::morph::apply(primitive, &self.weights, buffers, owner, positions, normals.as_deref_mut())?;
        match &self.joints {
            Some(joints) => super::skin::apply(primitive, joints, buffers, owner, positions, normals),
            None => Ok(None),
        }
    }
}

/// The animations `selection` names; an unknown one is an error naming those the file has.
fn selected<'d>(document: &'d gltf::Document, selection: &AnimationSelection) -> Result<Vec<gltf::Animation<'d>>, String> {
    let found = match selection {
        AnimationSelection::All => return Ok(document.animations().collect()),
        AnimationSelection::Index(i) => document.animations().nth(*i),
        AnimationSelection::Name(name) => document.animations().find(|a| a.name() == Some(name.as_str())),
    };
    found.map(|a| vec![a]).ok_or_else(|| {
        let wanted = match selection {
            AnimationSelection::Name(name) => format!("'{}'", super::printable(name)),
            AnimationSelection::Index(i) => i.to_string(),
            AnimationSelection::All => "(all)".into(),
        };
        let names: Vec<String> = document
            .animations()
            .map(|a| format!("{} {}", a.index(), a.name().map_or("(unnamed)".into(), |n| format!("'{}'", super::printable(n)))))
            .collect();
        match names.len() {
            0 => format!("animation {wanted} does not exist: the file has no animations"),
            _ => format!("animation {wanted} does not exist; the file has: {}", names.join(", ")),
        }
    })
}

/// A channel's key times, its output values flattened (`width` numbers per element; CUBICSPLINE's
/// elements are in-tangent, value, out-tangent per key) and the width, all checked.
fn read_channel(
    channel: &gltf::animation::Channel<'_>,
    buffers: &Buffers,
    owner: &str,
) -> Result<(Vec<f64>, Vec<f64>, usize), String> {
    use DataType::{F32, I16, I8, U16, U8};
    use Dimensions::{Scalar, Vec3, Vec4};
    let sampler = channel.sampler();
    let property = channel.target().property();
    check(&sampler.input(), &[(F32, Scalar)], buffers, &format!("input of {owner}"))?;
    let outputs: &[_] = match property {
        Property::Translation | Property::Scale => &[(F32, Vec3)],
        Property::Rotation => &[(F32, Vec4), (I8, Vec4), (U8, Vec4), (I16, Vec4), (U16, Vec4)],
        Property::MorphTargetWeights => &[(F32, Scalar), (I8, Scalar), (U8, Scalar), (I16, Scalar), (U16, Scalar)],
    };
    check(&sampler.output(), outputs, buffers, &format!("output of {owner}"))?;
    let reader = channel.reader(|b| buffers.get(b.index()).ok());
    let missing = || format!("{owner}: its data cannot be read");
    let times: Vec<f64> = reader.read_inputs().ok_or_else(missing)?.map(f64::from).collect();
    let values: Vec<f64> = match reader.read_outputs().ok_or_else(missing)? {
        ReadOutputs::Translations(t) | ReadOutputs::Scales(t) => t.flatten().map(f64::from).collect(),
        ReadOutputs::Rotations(r) => r.into_f32().flatten().map(f64::from).collect(),
        ReadOutputs::MorphTargetWeights(w) => w.into_f32().map(f64::from).collect(),
    };
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(format!("{owner}: key time {k} is not finite"));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!("{owner}: key times must increase strictly (key {} is not after key {k})", k + 1));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(format!("{owner}: an output value is not finite"));
    }
    let per_key = match sampler.interpolation() {
        Interpolation::CubicSpline => 3,
        Interpolation::Linear | Interpolation::Step => 1,
    };
    let components = match property {
        Property::Translation | Property::Scale => 3,
        Property::Rotation => 4,
        Property::MorphTargetWeights => 1,
    };
    let elements = values.len() / components;
    // Weights have one element per morph target per key; every other property one per key.
    let per_element = property == Property::MorphTargetWeights;
    if elements == 0 || !elements.is_multiple_of(per_key * times.len()) || (!per_element && elements != per_key * times.len()) {
        return Err(format!(
            "{owner}: {elements} output elements do not match {} keys{}",
            times.len(),
            if per_key == 3 { " × 3 (CUBICSPLINE)" } else { "" }
        ));
    }
    let width = components * elements / (per_key * times.len());
    Ok((times, values, width))
}

/// Where `t` falls among the key times.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Segment {
    /// At or clamped to key k.
    Key(usize),
    /// Between keys k and k + 1, at the fraction s ∈ (0, 1) of the interval.
    Between(usize, f64),
}

fn segment(times: &[f64], t: f64) -> Segment {
    let last = times.len() - 1;
    if t <= times[0] {
        return Segment::Key(0);
    }
    if t >= times[last] {
        return Segment::Key(last);
    }
    // The last key at or before t: times[k] <= t < times[k + 1].
    let k = times.partition_point(|&x| x <= t) - 1;
    if t == times[k] {
        Segment::Key(k)
    } else {
        Segment::Between(k, (t - times[k]) / (times[k + 1] - times[k]))
    }
}

/// The channel's value at `t`: `width` numbers (a rotation is normalised).
fn interpolate(
    times: &[f64],
    values: &[f64],
    width: usize,
    interpolation: Interpolation,
    property: Property,
    t: f64,
) -> Vec<f64> {
    let cubic = interpolation == Interpolation::CubicSpline;
    // Element e of key k: CUBICSPLINE stores (in-tangent, value, out-tangent) per key.
    let element = |k: usize, e: usize| {
        let i = if cubic { 3 * k + e } else { k };
        &values[i * width..(i + 1) * width]
    };
    let value = |k: usize| element(k, if cubic { 1 } else { 0 });
    let rotation = property == Property::Rotation;
    let out: Vec<f64> = match (segment(times, t), interpolation) {
        (Segment::Key(k), _) | (Segment::Between(k, _), Interpolation::Step) => value(k).to_vec(),
        (Segment::Between(k, s), Interpolation::Linear) if rotation => {
            let q = |v: &[f64]| DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
            slerp(q(value(k)), q(value(k + 1)), s).to_array().to_vec()
        }
        (Segment::Between(k, s), Interpolation::Linear) => {
            value(k).iter().zip(value(k + 1)).map(|(a, b)| a + s * (b - a)).collect()
        }
        (Segment::Between(k, s), Interpolation::CubicSpline) => {
            let td = times[k + 1] - times[k];
            let (s2, s3) = (s * s, s * s * s);
            let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
            // v_k, its out-tangent b_k, v_{k+1} and its in-tangent a_{k+1}.
            let (v0, b0, v1, a1) = (value(k), element(k, 2), value(k + 1), element(k + 1, 0));
            (0..width).map(|c| h00 * v0[c] + h10 * td * b0[c] + h01 * v1[c] + h11 * td * a1[c]).collect()
        }
    };
    if rotation {
        let q = DQuat::from_xyzw(out[0], out[1], out[2], out[3]);
        let len = q.length();
        if len > 0.0 {
            return (q / len).to_array().to_vec();
        }
    }
    out
}

/// glTF's slerp: along the shorter arc, normalised; a linear blend where the arc is too short for
/// sin θ to be divided by.
fn slerp(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let (a, b) = (a.normalize(), b.normalize());
    let d = a.dot(b);
    let (b, d) = if d < 0.0 { (-b, -d) } else { (b, d) };
    if d > 1.0 - 1e-12 {
        return (a * (1.0 - s) + b * s).normalize();
    }
    let theta = d.acos();
    let sin = theta.sin();
    (a * (((1.0 - s) * theta).sin() / sin) + b * ((s * theta).sin() / sin)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const TIMES: [f64; 3] = [1.0, 2.0, 4.0];

    fn sample1(values: &[f64], interpolation: Interpolation, t: f64) -> f64 {
        interpolate(&TIMES, values, 1, interpolation, Property::MorphTargetWeights, t)[0]
    }

    #[test]
    fn step_and_linear_between_at_and_outside_the_keys() {
        let v = [10.0, 20.0, 0.0];
        for (t, step, linear) in [
            (0.0, 10.0, 10.0),
            (1.0, 10.0, 10.0),
            (1.25, 10.0, 12.5),
            (2.0, 20.0, 20.0),
            (3.0, 20.0, 10.0),
            (4.0, 0.0, 0.0),
            (9.0, 0.0, 0.0),
        ] {
            assert_eq!(sample1(&v, Interpolation::Step, t), step, "step at {t}");
            assert!((sample1(&v, Interpolation::Linear, t) - linear).abs() < 1e-12, "linear at {t}");
        }
    }

    #[test]
    fn cubic_spline_is_the_hermite_form_with_tangents_scaled_by_the_interval() {
        // (in, value, out) per key. Between keys 1 and 2 (td = 2) at s = 0.5:
        // h00 = 0.5, h10 = 0.125, h01 = 0.5, h11 = −0.125 →
        // 0.5·20 + 0.125·2·3 + 0.5·0 − 0.125·2·(−4) = 10 + 0.75 + 1 = 11.75.
        let v = [0.0, 10.0, 1.0, 5.0, 20.0, 3.0, -4.0, 0.0, 7.0];
        assert!((sample1(&v, Interpolation::CubicSpline, 3.0) - 11.75).abs() < 1e-12);
        // At keys and outside: the values, never the tangents.
        assert_eq!(sample1(&v, Interpolation::CubicSpline, 0.5), 10.0);
        assert_eq!(sample1(&v, Interpolation::CubicSpline, 2.0), 20.0);
        assert_eq!(sample1(&v, Interpolation::CubicSpline, 5.0), 0.0);
    }

    #[test]
    fn rotations_slerp_along_the_shorter_arc_and_are_normalised() {
        let q0 = DQuat::IDENTITY;
        // 90° about z, written negated (same rotation, the long way round if not flipped).
        let q1 = -DQuat::from_rotation_z(FRAC_PI_2);
        let values: Vec<f64> = [q0, q1, q1].iter().flat_map(|q| q.to_array()).collect();
        let got = interpolate(&TIMES, &values, 4, Interpolation::Linear, Property::Rotation, 1.5);
        let got = DQuat::from_slice(&got);
        let expected = DQuat::from_rotation_z(FRAC_PI_2 / 2.0);
        assert!(got.dot(expected).abs() > 1.0 - 1e-12, "{got:?} vs {expected:?}");
        assert!((got.length() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn selection_errors_name_what_the_file_has() {
        let json = br#"{"asset":{"version":"2.0"},"animations":[{"name":"Walk","channels":[],"samplers":[]},{"channels":[],"samplers":[]}]}"#;
        let document = gltf::Gltf::from_slice_without_validation(json).unwrap().document;
        let err = selected(&document, &AnimationSelection::Name("Run".into())).unwrap_err();
        assert_eq!(err, "animation 'Run' does not exist; the file has: 0 'Walk', 1 (unnamed)");
        let err = selected(&document, &AnimationSelection::Index(2)).unwrap_err();
        assert_eq!(err, "animation 2 does not exist; the file has: 0 'Walk', 1 (unnamed)");
        assert_eq!(selected(&document, &AnimationSelection::parse("1")).unwrap()[0].index(), 1);
    }

    #[test]
    fn the_batch_form_reads_as_documented() {
        let t: SceneTime = serde_json::from_str(r#"{"time": 1.5, "animation": {"name": "Walk"}}"#).unwrap();
        assert_eq!(t, SceneTime { time: Some(1.5), animation: AnimationSelection::Name("Walk".into()) });
        let t: SceneTime = serde_json::from_str(r#"{"time": 2, "animation": {"index": 1}}"#).unwrap();
        assert_eq!(t.animation, AnimationSelection::Index(1));
        let t: SceneTime = serde_json::from_str(r#"{"animation": "all"}"#).unwrap();
        assert_eq!(t, SceneTime::default());
    }

    #[test]
    fn times_that_cannot_be_sampled_are_refused() {
        for t in [f64::NAN, -1.0, f64::INFINITY] {
            let err = SceneTime { time: Some(t), ..SceneTime::default() }.check().unwrap_err();
            assert!(err.starts_with(&format!("time {t} must be")), "{err}");
        }
        assert_eq!(SceneTime::default().check(), Ok(None));
    }
}
