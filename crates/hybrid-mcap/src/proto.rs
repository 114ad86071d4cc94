//! The protobuf form of the log's messages: the types prost-build generates from `proto/`
//! at build time, the descriptor set each schema record stores, and the conversion of every
//! message of [`crate::messages`] to its protobuf type (the same fields, the same values;
//! a timestamp becomes a `google.protobuf.Timestamp`).

use crate::messages::{
    Attitude, Axes, Command, Discrete, FoxgloveQuaternion, FrameTransform, Jump, Logic, Pose,
    PoseInFrame, Quat, Rates, Time, Vec3, Vehicle,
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
    "hybrid_attitude.Attitude",
    "hybrid_attitude.Rates",
    "hybrid_attitude.Command",
    "hybrid_attitude.Logic",
    "hybrid_attitude.Jump",
    "hybrid_attitude.Vehicle",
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

impl LogMessage for Attitude {
    type Proto = hybrid_attitude::Attitude;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Attitude {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            q: quat(self.q),
            q_meas: quat(self.q_meas),
            q_d: quat(self.q_d),
            q_e: quat(self.q_e),
            q_e_meas: quat(self.q_e_meas),
            euler_deg: axes(self.euler_deg),
            euler_d_deg: axes(self.euler_d_deg),
            att_err_deg: single(self.att_err_deg),
        }
    }
}

impl LogMessage for Rates {
    type Proto = hybrid_attitude::Rates;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Rates {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            omega: vec3(self.omega),
            omega_meas: vec3(self.omega_meas),
            omega_d: vec3(self.omega_d),
            rate_sp: vec3(self.rate_sp),
        }
    }
}

impl LogMessage for Command {
    type Proto = hybrid_attitude::Command;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Command {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            kind: self.kind.to_string(),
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
            eta_meas: single(self.eta_meas),
            eta: single(self.eta),
            h_eta_meas: single(self.h_eta_meas),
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

impl LogMessage for Vehicle {
    type Proto = hybrid_attitude::Vehicle;
    fn to_proto(&self) -> Self::Proto {
        hybrid_attitude::Vehicle {
            timestamp: timestamp(self.timestamp),
            t: self.t,
            position: vec3(self.position),
            position_sp: vec3(self.position_sp),
            velocity: vec3(self.velocity),
            pos_err_m: single(self.pos_err_m),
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

#[cfg(test)]
mod tests {
    use super::single;

    #[test]
    fn signals_beyond_single_precision_saturate_instead_of_becoming_infinite() {
        assert_eq!(single(1e39), f32::MAX);
        assert_eq!(single(-1e300), -f32::MAX);
        assert_eq!(single(0.1), 0.1_f32);
    }
}
