//! The protobuf form of the log's messages: the types prost-build generates from `proto/`
//! at build time, the descriptor set each schema record stores, and the conversion of every
//! message of [`crate::messages`] to its protobuf type (the same fields, the same values;
//! a timestamp becomes a `google.protobuf.Timestamp`).

use crate::messages::{
    AttitudeSample, Axes, Control, Discrete, FoxgloveQuaternion, FrameTransform, Jump, Logic, Pose,
    PoseInFrame, Quat, Time, Truth, Vec3,
};

/// Package `hybrid_attitude` (`proto/hybrid_attitude/`).
#[allow(missing_docs, clippy::all, clippy::pedantic, unused_qualifications)]
pub mod hybrid_attitude {
    include!(concat!(env!("OUT_DIR"), "/hybrid_attitude.rs"));
}

/// Package `foxglove` (`proto/foxglove/`): Foxglove's well-known schemas.
#[allow(missing_docs, clippy::all, clippy::pedantic, unused_qualifications)]
pub mod foxglove {
    include!(concat!(env!("OUT_DIR"), "/foxglove.rs"));
}

macro_rules! descriptor_sets {
    ($($name:literal),* $(,)?) => {
        /// The serialized `google.protobuf.FileDescriptorSet` of schema `name` (its file and
        /// every file it imports, dependencies first), or `None` if the log has no such schema.
        pub fn descriptor_set(name: &str) -> Option<&'static [u8]> {
            match name {
                $($name => Some(include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".fds"))),)*
                _ => None,
            }
        }
    };
}

descriptor_sets!(
    "hybrid_attitude.Truth",
    "hybrid_attitude.AttitudeSample",
    "hybrid_attitude.Control",
    "hybrid_attitude.Logic",
    "hybrid_attitude.Jump",
    "foxglove.FrameTransform",
    "foxglove.PoseInFrame",
);

/// A message of the log: JSON through serde, protobuf through its generated type.
pub trait LogMessage: serde::Serialize {
    /// The generated protobuf type.
    type Proto: prost::Message;
    /// The same message as its protobuf type.
    fn to_proto(&self) -> Self::Proto;
}

fn timestamp(t: Time) -> Option<prost_types::Timestamp> {
    Some(prost_types::Timestamp {
        seconds: i64::from(t.sec),
        nanos: i32::try_from(t.nsec).unwrap_or(i32::MAX),
    })
}

/// A signal value as the protobuf messages store it: single precision (7 significant
/// digits), like PX4's own logs; `t` stays double. Beyond the `f32` range (a diverging run)
/// it saturates at `+-f32::MAX` rather than becoming infinite.
fn single(x: f64) -> f32 {
    (x as f32).clamp(-f32::MAX, f32::MAX)
}

fn quat(q: Quat) -> Option<hybrid_attitude::Quat> {
    Some(hybrid_attitude::Quat {
        w: single(q.w),
        x: single(q.x),
        y: single(q.y),
        z: single(q.z),
    })
}

fn vec3(v: Vec3) -> Option<hybrid_attitude::Vec3> {
    Some(hybrid_attitude::Vec3 {
        x: single(v.x),
        y: single(v.y),
        z: single(v.z),
    })
}

fn axes(a: Axes) -> Option<hybrid_attitude::Axes> {
    Some(hybrid_attitude::Axes {
        roll: single(a.roll),
        pitch: single(a.pitch),
        yaw: single(a.yaw),
    })
}

fn discrete(d: Discrete) -> Option<hybrid_attitude::Discrete> {
    Some(hybrid_attitude::Discrete {
        h: i32::from(d.h),
        j: d.j,
    })
}

fn foxglove_vector(v: Vec3) -> Option<foxglove::Vector3> {
    Some(foxglove::Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    })
}

fn foxglove_quaternion(q: FoxgloveQuaternion) -> Option<foxglove::Quaternion> {
    Some(foxglove::Quaternion {
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    })
}

impl LogMessage for Truth {
    type Proto = hybrid_attitude::Truth;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Truth {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            q: quat(self.q),
            euler_deg: axes(self.euler_deg),
            omega: vec3(self.omega),
            q_e: quat(self.q_e),
            att_err_deg: single(self.att_err_deg),
            position: self.position.and_then(vec3),
            velocity: self.velocity.and_then(vec3),
            position_sp: self.position_sp.and_then(vec3),
            pos_err_m: self.pos_err_m.map(single),
        }
    }
}

impl LogMessage for AttitudeSample {
    type Proto = hybrid_attitude::AttitudeSample;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::AttitudeSample {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            q_meas: quat(self.q_meas),
        }
    }
}

impl LogMessage for Control {
    type Proto = hybrid_attitude::Control;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Control {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            omega_meas: vec3(self.omega_meas),
            q_d: quat(self.q_d),
            euler_d_deg: axes(self.euler_d_deg),
            omega_d: vec3(self.omega_d),
            q_e_meas: quat(self.q_e_meas),
            h_eta_meas: single(self.h_eta_meas),
            rate_sp: vec3(self.rate_sp),
            u: axes(self.u),
            thrust_sp: self.thrust_sp.map(single),
            motor_thrust_n: self
                .motor_thrust_n
                .map(|m| m.map(single).to_vec())
                .unwrap_or_default(),
        }
    }
}

impl LogMessage for Logic {
    type Proto = hybrid_attitude::Logic;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Logic {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            h: i32::from(self.h),
            j: self.j,
        }
    }
}

impl LogMessage for Jump {
    type Proto = hybrid_attitude::Jump;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Jump {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            j: self.j,
            before: discrete(self.before),
            after: discrete(self.after),
            eta_meas: single(self.eta_meas),
            eta: single(self.eta),
            q: quat(self.q),
            omega: vec3(self.omega),
        }
    }
}

impl LogMessage for FrameTransform<'_> {
    type Proto = foxglove::FrameTransform;
    fn to_proto(&self) -> Self::Proto {
        foxglove::FrameTransform {
            timestamp: timestamp(self.timestamp),
            parent_frame_id: self.parent_frame_id.to_string(),
            child_frame_id: self.child_frame_id.to_string(),
            translation: foxglove_vector(self.translation),
            rotation: foxglove_quaternion(self.rotation),
        }
    }
}

fn pose(p: &Pose) -> Option<foxglove::Pose> {
    Some(foxglove::Pose {
        position: foxglove_vector(p.position),
        orientation: foxglove_quaternion(p.orientation),
    })
}

impl LogMessage for PoseInFrame<'_> {
    type Proto = foxglove::PoseInFrame;
    fn to_proto(&self) -> Self::Proto {
        foxglove::PoseInFrame {
            timestamp: timestamp(self.timestamp),
            frame_id: self.frame_id.to_string(),
            pose: pose(&self.pose),
        }
    }
}

/// The protobuf wire format, written directly: what prost writes for the generated types
/// (proto3: a scalar equal to 0 is left out, an optional or message field is written when
/// present, fields in number order, repeated floats packed), without building the
/// generated type first (no allocation) and without prost's per-field length passes.
/// Used for the three high-rate messages ([`FastEncode`]); a test holds it to prost's bytes
/// message by message.
struct Wire<'a>(&'a mut Vec<u8>);

impl Wire<'_> {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }
    fn key(&mut self, field: u32, wire_type: u32) {
        self.varint(u64::from(field << 3 | wire_type));
    }
    fn float(&mut self, field: u32, v: f32) {
        if v != 0.0 {
            self.optional_float(field, v);
        }
    }
    fn optional_float(&mut self, field: u32, v: f32) {
        self.key(field, 5);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn double(&mut self, field: u32, v: f64) {
        if v != 0.0 {
            self.key(field, 1);
            self.0.extend_from_slice(&v.to_le_bytes());
        }
    }
    /// A length-delimited field written by `body`: its length is known only after, so one
    /// byte is kept for it and the body moved if the length needs more.
    fn message(&mut self, field: u32, body: impl FnOnce(&mut Self)) {
        self.key(field, 2);
        let at = self.0.len();
        self.0.push(0);
        body(self);
        let len = self.0.len() - at - 1;
        if len < 0x80 {
            self.0[at] = len as u8;
        } else {
            let mut prefix = Vec::with_capacity(4);
            Wire(&mut prefix).varint(len as u64);
            self.0.splice(at..=at, prefix);
        }
    }
    fn timestamp(&mut self, field: u32, t: Time) {
        self.message(field, |w| {
            if t.sec != 0 {
                w.key(1, 0);
                w.varint(u64::from(t.sec));
            }
            if t.nsec != 0 {
                w.key(2, 0);
                w.varint(u64::from(t.nsec));
            }
        });
    }
    fn quat(&mut self, field: u32, q: Quat) {
        self.message(field, |w| {
            w.float(1, single(q.w));
            w.float(2, single(q.x));
            w.float(3, single(q.y));
            w.float(4, single(q.z));
        });
    }
    fn vec3(&mut self, field: u32, v: Vec3) {
        self.message(field, |w| {
            w.float(1, single(v.x));
            w.float(2, single(v.y));
            w.float(3, single(v.z));
        });
    }
    fn axes(&mut self, field: u32, a: Axes) {
        self.message(field, |w| {
            w.float(1, single(a.roll));
            w.float(2, single(a.pitch));
            w.float(3, single(a.yaw));
        });
    }
}

/// A high-rate message encoded straight to the wire: the bytes of
/// `self.to_proto().encode_raw(buf)`, faster.
pub(crate) trait FastEncode {
    /// Append the message's protobuf encoding to `buf`.
    fn encode_to(&self, buf: &mut Vec<u8>);
}

impl FastEncode for Control {
    fn encode_to(&self, buf: &mut Vec<u8>) {
        let mut w = Wire(buf);
        w.timestamp(1, self.timestamp);
        w.double(2, self.t);
        w.vec3(3, self.omega_meas);
        w.quat(4, self.q_d);
        w.axes(5, self.euler_d_deg);
        w.vec3(6, self.omega_d);
        w.quat(7, self.q_e_meas);
        w.float(8, single(self.h_eta_meas));
        w.vec3(9, self.rate_sp);
        w.axes(10, self.u);
        if let Some(thrust) = self.thrust_sp {
            w.optional_float(11, single(thrust));
        }
        if let Some(motors) = self.motor_thrust_n {
            w.key(12, 2);
            w.varint(4 * motors.len() as u64);
            for m in motors {
                w.0.extend_from_slice(&single(m).to_le_bytes());
            }
        }
    }
}

impl FastEncode for AttitudeSample {
    fn encode_to(&self, buf: &mut Vec<u8>) {
        let mut w = Wire(buf);
        w.timestamp(1, self.timestamp);
        w.double(2, self.t);
        w.quat(3, self.q_meas);
    }
}

impl FastEncode for Truth {
    fn encode_to(&self, buf: &mut Vec<u8>) {
        let mut w = Wire(buf);
        w.timestamp(1, self.timestamp);
        w.double(2, self.t);
        w.quat(3, self.q);
        w.axes(4, self.euler_deg);
        w.vec3(5, self.omega);
        w.quat(6, self.q_e);
        w.float(7, single(self.att_err_deg));
        for (field, v) in [
            (8, self.position),
            (9, self.velocity),
            (10, self.position_sp),
        ] {
            if let Some(v) = v {
                w.vec3(field, v);
            }
        }
        if let Some(e) = self.pos_err_m {
            w.optional_float(11, single(e));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use prost::Message;

    fn quat(w: f64, x: f64, y: f64, z: f64) -> Quat {
        Quat { w, x, y, z }
    }

    fn vec3(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3 { x, y, z }
    }

    /// The direct encoding of `m` and prost's, equal.
    fn same_bytes<T: FastEncode + LogMessage>(m: &T) {
        let mut fast = Vec::new();
        m.encode_to(&mut fast);
        let mut prost = Vec::new();
        m.to_proto().encode_raw(&mut prost);
        assert_eq!(fast, prost);
    }

    #[test]
    fn a_long_field_gets_a_longer_length_prefix() {
        let mut buf = Vec::new();
        Wire(&mut buf).message(3, |w| (1..=40).for_each(|i| w.float(1, i as f32)));
        // key (3 << 3 | 2), length 200 as a two-byte varint, then the 40 floats
        assert_eq!(&buf[..3], [0x1a, 0xc8, 0x01]);
        assert_eq!(buf.len(), 3 + 200);
        assert_eq!(&buf[3..8], [0x0d, 0x00, 0x00, 0x80, 0x3f]);
    }

    #[test]
    fn the_direct_encoding_is_prosts_byte_for_byte() {
        // GIVEN values with zeros (left out), negative zeros, huge, tiny and non-finite ones,
        // times at 0 and past a second, and messages with and without their optional fields
        let values = [
            0.0,
            -0.0,
            1.0,
            -0.25,
            1e-30,
            3e38,
            1e300,
            f64::NAN,
            f64::INFINITY,
        ];
        for (i, &x) in values.iter().enumerate() {
            let y = values[(i + 3) % values.len()];
            let time = Time::from_nanos(if i % 2 == 0 {
                0
            } else {
                1_234_567_891 * i as u64
            });
            let t = i as f64 * 0.001;
            let motors = (i % 2 == 0).then_some([x, y, 0.5, -x]);
            same_bytes(&Control {
                timestamp: time,
                t,
                omega_meas: vec3(x, y, 0.0),
                q_d: quat(1.0, 0.0, x, y),
                euler_d_deg: Axes::from_array([y, x, 180.0]),
                omega_d: vec3(0.0, 0.0, 0.0),
                q_e_meas: quat(x, -y, 0.5, 0.0),
                h_eta_meas: -x,
                rate_sp: vec3(y, 0.0, x),
                u: Axes::from_array([x, 0.0, y]),
                thrust_sp: motors.map(|_| y),
                motor_thrust_n: motors,
            });
            same_bytes(&AttitudeSample {
                timestamp: time,
                t,
                q_meas: quat(x, y, 0.0, 1.0),
            });
            let quad = i % 3 == 0;
            same_bytes(&Truth {
                timestamp: time,
                t,
                q: quat(y, x, 0.0, 0.0),
                euler_deg: Axes::from_array([x, y, x]),
                omega: vec3(0.0, x, y),
                q_e: quat(1.0, 0.0, 0.0, x),
                att_err_deg: y,
                position: quad.then(|| vec3(x, 0.0, -1.5)),
                velocity: quad.then(|| vec3(0.0, 0.0, 0.0)),
                position_sp: quad.then(|| vec3(1.0, y, -1.5)),
                pos_err_m: quad.then_some(0.0),
            });
        }
    }

    /// A signal: any double (NaN, infinities and both zeros included).
    fn signal() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            any::<f64>(),
            -10.0..10.0_f64,
        ]
    }

    /// Any time: 0, within the first second (sec 0, nsec not), or any later.
    fn time() -> impl Strategy<Value = Time> {
        prop_oneof![Just(0_u64), 1..1_000_000_000_u64, any::<u64>()].prop_map(Time::from_nanos)
    }

    proptest! {
        /// Every field drawn, each optional one present or not independently of the others.
        #[test]
        fn the_direct_encoding_is_prosts_for_any_message(
            timestamp in time(),
            x in proptest::collection::vec(signal(), 64),
            present in proptest::collection::vec(any::<bool>(), 6),
        ) {
            let q = |i: usize| quat(x[i], x[i + 1], x[i + 2], x[i + 3]);
            let v = |i: usize| vec3(x[i], x[i + 1], x[i + 2]);
            let a = |i: usize| Axes::from_array([x[i], x[i + 1], x[i + 2]]);
            same_bytes(&Control {
                timestamp,
                t: x[0],
                omega_meas: v(1),
                q_d: q(4),
                euler_d_deg: a(8),
                omega_d: v(11),
                q_e_meas: q(14),
                h_eta_meas: x[18],
                rate_sp: v(19),
                u: a(22),
                thrust_sp: present[0].then_some(x[25]),
                motor_thrust_n: present[1].then_some([x[26], x[27], x[28], x[29]]),
            });
            same_bytes(&AttitudeSample { timestamp, t: x[30], q_meas: q(31) });
            same_bytes(&Truth {
                timestamp,
                t: x[35],
                q: q(36),
                euler_deg: a(40),
                omega: v(43),
                q_e: q(46),
                att_err_deg: x[50],
                position: present[2].then(|| v(51)),
                velocity: present[3].then(|| v(54)),
                position_sp: present[4].then(|| v(57)),
                pos_err_m: present[5].then_some(x[60]),
            });
        }
    }

    #[test]
    fn signals_beyond_single_precision_saturate_instead_of_becoming_infinite() {
        assert_eq!(single(1e39), f32::MAX);
        assert_eq!(single(-1e300), -f32::MAX);
        assert_eq!(single(0.1), 0.1_f32);
    }
}
