//! The hysteresis of (2.13): flow while `h eta >= -delta`, exactly one jump below, and a
//! jump leaves the jump set. delta = 0 and delta >= 1 are just values of one mechanism.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_core::nalgebra::Quaternion;
use hybrid_core::{LogicState, LogicVar, SignRule};
use proptest::prelude::*;

fn any_q() -> Quaternion<f64> {
    Quaternion::identity()
}

#[test]
fn no_jump_while_in_flow_set_then_exactly_one() {
    // GIVEN h = +1, delta = 0.11, eta sweeping down from 1 to -1 in 0.001 steps
    let rule = SignRule::Hysteresis { delta: 0.11 };
    let mut logic = LogicState::new(LogicVar::Pos);
    let mut jumped_at = Vec::new();
    for k in 0..=2000 {
        let eta = 1.0 - f64::from(k) * 0.001;
        if logic.update(&rule, eta, &any_q()) {
            jumped_at.push(eta);
        }
    }
    // THEN one jump, at the first eta below -delta, and h = -1 after it
    assert_eq!(jumped_at.len(), 1);
    assert!(
        jumped_at[0] < -0.11 && jumped_at[0] > -0.11 - 0.0011,
        "{jumped_at:?}"
    );
    assert_eq!(logic.h, LogicVar::Neg);
    assert_eq!(logic.jumps, 1);
}

#[test]
fn boundary_belongs_to_the_flow_set() {
    // eta = -delta exactly: h eta = -delta is in C (>=), no jump.
    let rule = SignRule::Hysteresis { delta: 0.25 };
    let mut logic = LogicState::new(LogicVar::Pos);
    assert!(!logic.update(&rule, -0.25, &any_q()));
    assert!(logic.update(&rule, -0.250_000_001, &any_q()));
    assert_eq!(logic.h, LogicVar::Neg);
}

#[test]
fn delta_one_and_above_never_jump_even_at_eta_minus_one() {
    for delta in [1.0, 1.2, 5.0] {
        let rule = SignRule::Hysteresis { delta };
        let mut logic = LogicState::new(LogicVar::Pos);
        // -1 - 1e-15: a rounding error past -1 must not make the continuous law jump.
        for eta in [-1.0, -1.0 - 1e-15, -0.999, 0.0, 1.0] {
            assert!(
                !logic.update(&rule, eta, &any_q()),
                "delta {delta} eta {eta}"
            );
        }
        assert_eq!(logic.jumps, 0);
    }
}

#[test]
fn delta_zero_is_the_sign_of_eta() {
    let rule = SignRule::discontinuous();
    let mut logic = LogicState::new(LogicVar::Pos);
    for (eta, h) in [
        (0.3, LogicVar::Pos),
        (-0.01, LogicVar::Neg),
        (-0.5, LogicVar::Neg),
        (1e-9, LogicVar::Pos),
        (-1e-9, LogicVar::Neg),
        // at eta = 0 exactly, h keeps its value (measure-zero difference from sgn(0) = +1)
        (0.0, LogicVar::Neg),
    ] {
        logic.update(&rule, eta, &any_q());
        assert_eq!(logic.h, h, "eta {eta}");
    }
    assert_eq!(logic.jumps, 3);
}

#[test]
fn nan_eta_never_jumps() {
    let rule = SignRule::Hysteresis { delta: 0.0 };
    let mut logic = LogicState::new(LogicVar::Pos);
    assert!(!logic.update(&rule, f64::NAN, &any_q()));
    assert_eq!(logic.h, LogicVar::Pos);
}

#[test]
fn px4_canonical_follows_canonical_sign_and_counts_switches() {
    let rule = SignRule::<f64>::Px4Canonical;
    let mut logic = LogicState::new(LogicVar::Pos);
    assert!(!logic.update(&rule, 0.0, &Quaternion::new(0.2, 0.0, 0.0, 0.9)));
    assert!(logic.update(&rule, 0.0, &Quaternion::new(-0.2, 0.0, 0.0, 0.9)));
    assert_eq!(logic.h, LogicVar::Neg);
    // w within FLT_EPSILON: the sign of z decides (w, x, y are all tiny)
    assert!(logic.update(&rule, 0.0, &Quaternion::new(-1e-8, 0.0, 0.0, 0.9)));
    assert_eq!(logic.h, LogicVar::Pos);
    assert_eq!(logic.jumps, 2);
}

#[test]
fn negative_or_nan_delta_is_rejected() {
    assert!(
        SignRule::Hysteresis { delta: -0.1 }
            .validate("delta")
            .is_err()
    );
    assert!(
        SignRule::Hysteresis { delta: f64::NAN }
            .validate("delta")
            .is_err()
    );
    let e = SignRule::Hysteresis { delta: -0.1 }
        .validate("attitude.sign_rule.delta")
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "attitude.sign_rule.delta: must be >= 0 (got -0.1)"
    );
}

proptest! {
    #[test]
    fn jump_iff_in_jump_set_and_jump_leaves_it(
        eta in -1.0f64..=1.0, delta in 0.0f64..1.5, neg in any::<bool>()
    ) {
        let h = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let rule = SignRule::Hysteresis { delta };
        let mut logic = LogicState::new(h);
        let in_d = h.sign::<f64>() * eta < -delta;
        prop_assert_eq!(logic.in_jump_set(&rule, eta), in_d);
        let jumped = logic.update(&rule, eta, &any_q());
        prop_assert_eq!(jumped, in_d);
        // After the tick the state is in the flow set: at most one jump per tick.
        prop_assert!(!logic.in_jump_set(&rule, eta));
        prop_assert!(!logic.update(&rule, eta, &any_q()));
        prop_assert_eq!(logic.jumps, u32::from(in_d));
    }

    #[test]
    fn lyapunov_drops_by_at_least_4_delta_at_a_jump(
        eta in -1.0f64..=1.0, delta in 0.0f64..1.0, neg in any::<bool>()
    ) {
        // V = 2 (1 - h eta) (2.17); V(g(x)) - V(x) = 4 h eta <= -4 delta on D (2.19).
        let h = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let rule = SignRule::Hysteresis { delta };
        let mut logic = LogicState::new(h);
        let v = |h: LogicVar| 2.0 * (1.0 - h.sign::<f64>() * eta);
        let before = v(logic.h);
        if logic.update(&rule, eta, &any_q()) {
            prop_assert!(v(logic.h) - before <= -4.0 * delta + 1e-12);
        } else {
            prop_assert_eq!(v(logic.h), before);
        }
    }
}
