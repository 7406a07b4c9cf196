//! The distribution's relief of a weak carrier on the robot's own model
//! (controller/src/distribution.rs "Relief of the carrier"): no joint torque reaches the
//! carrier's generalized force, so without relief a carrier beyond its bound scales the
//! whole demand; with the laws' direction `JBt^T MX e0` the carrier's torque lands on its
//! bound and the plug's task acceleration is still the one commanded.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{random_closed_state, rng};
use controller::distribution::distribute;
use controller::model::reduced::reduced_model;
use controller::model::task::task_model;
use controller::model::{Params, RobotVector};
use nalgebra::{SVector, Vector4};

#[test]
fn a_carrier_beyond_its_bound_gives_up_only_its_attitude_acceleration() {
    let p = Params::<f64>::paper();
    let mut r = rng(11);
    for case in 0..50 {
        let (z, zd) = random_closed_state(&mut r, 0.3);
        let q: RobotVector<f64> = z.fixed_rows::<9>(0).into_owned();
        let qd: RobotVector<f64> = zd.fixed_rows::<9>(0).into_owned();
        let red = reduced_model(&p, &q, &qd).unwrap();
        let task = task_model(&p, &q, &qd, &red).unwrap();
        let b = red.actuation;
        // The carrier's generalized force is its own torque alone.
        assert_eq!(b[(0, 0)], 1.0, "case {case}");
        assert!(b.row(0).columns(1, 6).norm() < 1e-12, "case {case}");

        // A task command asking the carrier for 40 to 90 N m, the plug for a few N.
        let tau_x = Vector4::new(
            40.0 + case as f64,
            3.0 * (case as f64).sin(),
            -2.0,
            1.5 * (case as f64).cos(),
        );
        let tau_c = task.generalized_force(&tau_x);
        let (lo, hi) = (
            [-20.0, -1e3, -1e3, -1e3, -1e3, -1e3, -1e3],
            [20.0, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3],
        );
        let relief = task.carrier_relief();
        let free = distribute(
            &b,
            &tau_c,
            None,
            &[f64::NEG_INFINITY; 7],
            &[f64::INFINITY; 7],
            None,
        )
        .unwrap();
        assert!(
            free.torques[0] > 20.0,
            "case {case}: the demand is beyond the bound"
        );

        // Without relief: the whole demand is scaled, the plug's acceleration too.
        let scaled = distribute(&b, &tau_c, None, &lo, &hi, None).unwrap();
        assert!(scaled.scale < 1.0, "case {case}");

        // With relief: met exactly but for the carrier's attitude acceleration.
        let d = distribute(&b, &tau_c, None, &lo, &hi, Some(&relief)).unwrap();
        assert_eq!(d.scale, 1.0, "case {case}");
        assert_eq!(d.torques[0], 20.0, "case {case}");
        assert!(d.relief < 0.0, "case {case}: {}", d.relief);
        let demand = tau_c + relief * d.relief;
        assert!(
            (b * d.torques - demand).norm() < 1e-9 * demand.norm(),
            "case {case}"
        );
        let accel = |tau: &SVector<f64, 7>| {
            task.jacobian * red.reduced_acceleration(tau).unwrap() + task.jacobian_bias
        };
        let (want, got) = (accel(&free.torques), accel(&d.torques));
        for i in 1..4 {
            assert!(
                (got[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()),
                "case {case}: plug coordinate {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
        // The carrier's attitude acceleration is what was given up, exactly `relief`.
        assert!(
            (got[0] - (want[0] + d.relief)).abs() < 1e-9 * (1.0 + want[0].abs()),
            "case {case}: {} vs {} + {}",
            got[0],
            want[0],
            d.relief
        );
        // Within the carrier's bound, relief changes nothing.
        let small = task.generalized_force(&Vector4::new(5.0, 1.0, -1.0, 0.5));
        let a = distribute(&b, &small, None, &lo, &hi, Some(&relief)).unwrap();
        let n = distribute(&b, &small, None, &lo, &hi, None).unwrap();
        assert_eq!((a.torques, a.relief), (n.torques, 0.0));
    }
}
