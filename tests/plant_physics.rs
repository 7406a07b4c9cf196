//! Verification of the true plant: conservation laws in free drift and through the capture
//! impact and contact, lock residuals, and agreement with the controller's reduced model
//! (two independent formulations of the same constrained dynamics).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

// The seeded states and comparisons of the controller's own tests (they need only the
// controller).
#[path = "../controller/tests/common/mod.rs"]
mod common;

use common::{random_closed_state, rel_err, rng, uniform};
use controller::model::{reduced_model, RobotVector, Torques};
use sim_core::plant::{
    default_target_velocity, paper_capture_configuration, Environment, Invariants, Plant,
    PlantConfig, PlantError,
};

fn captured(config: PlantConfig) -> Plant {
    Plant::capture(
        config,
        &paper_capture_configuration(),
        &RobotVector::zeros(),
        &default_target_velocity(),
    )
    .unwrap()
    .0
}

fn momentum_scale(i: &Invariants) -> (f64, f64) {
    (i.linear[0].hypot(i.linear[1]), i.angular.abs())
}

#[test]
fn free_drift_conserves_momentum_and_energy_and_holds_the_locks_for_10_s() {
    let mut plant = captured(PlantConfig::default());
    let start = plant.invariants();
    let (p_scale, l_scale) = momentum_scale(&start);
    let e0 = start.kinetic + start.potential;
    assert!(
        p_scale > 1.0 && l_scale > 1.0,
        "post-capture state must move: {start:?}"
    );
    let mut worst = [0.0f64; 4];
    for _ in 0..10_000 {
        plant.step(&[0.0; 7]).unwrap();
        let inv = plant.invariants();
        let dp = (inv.linear[0] - start.linear[0]).hypot(inv.linear[1] - start.linear[1]) / p_scale;
        let dl = (inv.angular - start.angular).abs() / l_scale;
        let de = ((inv.kinetic + inv.potential) - e0).abs() / e0;
        let g = plant.lock_residual();
        worst = [
            worst[0].max(dp),
            worst[1].max(dl),
            worst[2].max(de),
            worst[3].max(g.amax()),
        ];
        assert!(dp < 1e-9, "linear momentum drift {dp}");
        assert!(dl < 1e-9, "angular momentum drift {dl}");
        assert!(de < 1e-6, "energy drift {de}");
        assert!(
            g.fixed_rows::<2>(0).amax() < 1e-9 && g.fixed_rows::<2>(3).amax() < 1e-9,
            "lock position {g}"
        );
        assert!(g[2].abs() < 1e-9 && g[5].abs() < 1e-9, "lock angle {g}");
    }
    assert!((plant.time() - 10.0).abs() < 1e-9);
    println!(
        "worst relative drift: linear {:.2e}, angular {:.2e}, energy {:.2e}; lock {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
}

#[test]
fn capture_impact_conserves_momentum_and_does_not_add_energy() {
    let (plant, report) = Plant::capture(
        PlantConfig::default(),
        &paper_capture_configuration(),
        &RobotVector::zeros(),
        &default_target_velocity(),
    )
    .unwrap();
    let (b, a) = (report.before, report.after);
    let (p_scale, l_scale) = momentum_scale(&b);
    assert!((a.linear[0] - b.linear[0]).hypot(a.linear[1] - b.linear[1]) <= 1e-12 * p_scale);
    assert!((a.angular - b.angular).abs() <= 1e-12 * l_scale);
    assert!(
        a.kinetic <= b.kinetic,
        "impact added energy: {} -> {}",
        b.kinetic,
        a.kinetic
    );
    assert!(a.kinetic < 0.9 * b.kinetic, "a plastic impact dissipates");
    // After the impact the velocities satisfy the locks.
    assert!(plant.lock_velocity_residual().amax() < 1e-12);
    // The paper's rounded mount angles: the right arm moves by under 0.1 degree.
    let corr = report
        .right_arm_correction
        .iter()
        .fold(0.0f64, |m, c| m.max(c.abs()));
    assert!(corr > 0.0 && corr < 0.1f64.to_radians());
    assert!(
        report.residual_before[3..5].iter().any(|r| r.abs() > 1e-3),
        "paper geometry is ~1.8 mm off"
    );
}

#[test]
fn reduced_model_predicts_the_plant_accelerations() {
    let config = PlantConfig::default();
    let p = config.params;
    let mut r = rng(11);
    for _ in 0..200 {
        let (z, zd) = random_closed_state(&mut r, 0.4);
        let plant = Plant::from_state(config, z, zd).unwrap();
        let mut tau = [0.0; 7];
        for t in &mut tau {
            *t = uniform(&mut r, -30.0, 30.0);
        }
        let acc = plant.acceleration(plant.z(), plant.zd(), &tau).unwrap();
        let red = reduced_model(&p, &plant.q(), &plant.qd()).unwrap();
        let qcdd = red.reduced_acceleration(&Torques::from(tau)).unwrap();
        let plant_qcdd = acc.zdd.fixed_rows::<4>(2).into_owned();
        let e = rel_err(&qcdd, &plant_qcdd, 1.0);
        assert!(e < 1e-8, "qc'' reduced {qcdd} vs plant {plant_qcdd}: {e}");
        // And the cyclic coordinates from the full reduced model.
        let qldd = red.independent_acceleration(&Torques::from(tau)).unwrap();
        assert!(rel_err(&qldd, &acc.zdd.fixed_rows::<6>(0), 1.0) < 1e-8);
    }
}

#[test]
fn contact_is_an_internal_force_and_an_undamped_jack_stores_energy_losslessly() {
    // Put the jack mouth above the tip so the plug starts 10 cm inside an undamped jack.
    let config = PlantConfig {
        environment: Environment {
            stiffness: 80.0,
            damping: 0.0,
            mouth: 3.03,
            ..Environment::default()
        },
        ..PlantConfig::default()
    };
    let mut plant = captured(config);
    let start = plant.invariants();
    let (p_scale, l_scale) = momentum_scale(&start);
    let e0 = start.kinetic + start.potential;
    let mut max_force: f64 = 0.0;
    for _ in 0..3000 {
        plant.step(&[0.0; 7]).unwrap();
        let inv = plant.invariants();
        max_force = max_force.max(plant.last().unwrap().contact.force);
        assert!(
            (inv.linear[0] - start.linear[0]).hypot(inv.linear[1] - start.linear[1])
                < 1e-9 * p_scale
        );
        assert!((inv.angular - start.angular).abs() < 1e-9 * l_scale);
        assert!(
            ((inv.kinetic + inv.potential) - e0).abs() < 1e-6 * e0,
            "energy {inv:?}"
        );
    }
    assert!(
        max_force > 5.0,
        "the contact must have acted: {max_force} N"
    );
}

#[test]
fn plant_refuses_non_finite_torques_and_states() {
    let mut plant = captured(PlantConfig::default());
    let before = *plant.z();
    assert_eq!(
        plant.step(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
        Err(PlantError::NonFinite)
    );
    assert_eq!(
        *plant.z(),
        before,
        "a refused step must not change the state"
    );
    let mut q = paper_capture_configuration();
    q[0] = f64::INFINITY;
    assert!(Plant::capture(
        PlantConfig::default(),
        &q,
        &RobotVector::zeros(),
        &default_target_velocity()
    )
    .is_err());
}

/// The grasp's net wrench against the target's own Newton-Euler equations: `mt a_t` and
/// `It alpha_t` less the jack's force on the plug tip, from the plant's accelerations
/// (an independent path: rigid-body mechanics of the target alone, the contact force
/// recomputed here from its magnitude and the carrier's axis).
#[test]
fn grasp_net_wrench_balances_the_targets_newton_euler_equations() {
    let config = PlantConfig {
        // The mouth well above the tip: the plug is inside the jack in every draw.
        environment: Environment {
            mouth: 4.5,
            ..Environment::default()
        },
        ..PlantConfig::default()
    };
    let p = config.params;
    let mut r = rng(19);
    let mut worst: f64 = 0.0;
    let mut in_contact = 0;
    for _ in 0..200 {
        let (z, zd) = random_closed_state(&mut r, 0.4);
        let mut plant = Plant::from_state(config, z, zd).unwrap();
        let tau: [f64; 7] = core::array::from_fn(|_| uniform(&mut r, -50.0, 50.0));
        let acc = plant.acceleration(plant.z(), plant.zd(), &tau).unwrap();
        let g = plant.grasp_loads(&tau).unwrap();
        let (z, zdd) = (plant.z(), acc.zdd);
        let (th0, tht) = (z[2], z[11]);
        let f = nalgebra::Vector2::new(-th0.sin(), th0.cos()) * acc.contact.force;
        let (ct, st) = (tht.cos(), tht.sin());
        let tip = nalgebra::Vector2::new(p.plug_length * st, -p.plug_length * ct);
        let expected = [
            p.target_mass * zdd[9] - f.x,
            p.target_mass * zdd[10] - f.y,
            p.target_inertia * zdd[11] - (tip.x * f.y - tip.y * f.x),
        ];
        in_contact += usize::from(acc.contact.force.abs() > 1.0);
        let scale = expected
            .iter()
            .chain(&g.net)
            .fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..3 {
            let e = (g.net[i] - expected[i]).abs() / scale;
            worst = worst.max(e);
            assert!(
                e < 1e-9,
                "net wrench {:?} vs Newton-Euler {expected:?}",
                g.net
            );
        }
        // The loads as the grippers carry them: left + right = net about the centre.
        assert_eq!(g.net[0], g.left[0] + g.right[0]);
    }
    assert!(
        in_contact > 100,
        "the contact must act in most draws: {in_contact}"
    );
    eprintln!("worst relative Newton-Euler residual {worst:e}");
}

/// Torques in the null space of the actuation map move nothing: the plant's
/// accelerations and the net wrench on the target stay, only the internal load changes
/// (what a squeeze regulator commands through `tau_pref`).
#[test]
fn null_space_torques_change_the_internal_load_only() {
    let config = PlantConfig::default();
    let p = config.params;
    let mut r = rng(23);
    for _ in 0..50 {
        let (z, zd) = random_closed_state(&mut r, 0.4);
        let mut plant = Plant::from_state(config, z, zd).unwrap();
        let red = reduced_model(&p, &plant.q(), &plant.qd()).unwrap();
        let tau_c = nalgebra::Vector4::from_fn(|_, _| uniform(&mut r, -20.0, 20.0));
        let pref = nalgebra::SVector::<f64, 7>::from_fn(|_, _| uniform(&mut r, -20.0, 20.0));
        let (lo, hi) = ([f64::NEG_INFINITY; 7], [f64::INFINITY; 7]);
        let dist = |pref| {
            controller::distribution::distribute(&red.actuation, &tau_c, pref, &lo, &hi, None)
                .unwrap()
                .torques
        };
        let (base, moved): ([f64; 7], [f64; 7]) = (dist(None).into(), dist(Some(&pref)).into());
        let a0 = plant.acceleration(plant.z(), plant.zd(), &base).unwrap();
        let a1 = plant.acceleration(plant.z(), plant.zd(), &moved).unwrap();
        assert!(rel_err(&a0.zdd, &a1.zdd, 1.0) < 1e-9);
        let (g0, g1) = (
            plant.grasp_loads(&base).unwrap(),
            plant.grasp_loads(&moved).unwrap(),
        );
        for i in 0..3 {
            assert!((g0.net[i] - g1.net[i]).abs() < 1e-8 * (1.0 + g0.net[i].abs()));
        }
        let change = (0..3).map(|i| (g0.internal[i] - g1.internal[i]).abs());
        assert!(change.fold(0.0, f64::max) > 1e-3, "{g0:?} {g1:?}");
    }
}

/// The distribution's relief of a weak carrier (controller/src/distribution.rs), on the
/// plant's own dynamics (an independent formulation: the KKT system of the closed chain):
/// the relieved torques give the left arm's joints, and so the plug's pose in the carrier
/// frame, the accelerations the unbounded torques give; only the carrier's attitude
/// acceleration changes, by the reported `relief`.
#[test]
fn relief_changes_the_plants_carrier_acceleration_only() {
    let config = PlantConfig::default();
    let p = config.params;
    let mut r = rng(29);
    for case in 0..50 {
        let (z, zd) = random_closed_state(&mut r, 0.4);
        let plant = Plant::from_state(config, z, zd).unwrap();
        let (q, qd) = (plant.q(), plant.qd());
        let red = reduced_model(&p, &q, &qd).unwrap();
        let task = controller::model::task::task_model(&p, &q, &qd, &red).unwrap();
        let tau_x = nalgebra::Vector4::new(
            uniform(&mut r, 40.0, 90.0) * if case % 2 == 0 { 1.0 } else { -1.0 },
            uniform(&mut r, -5.0, 5.0),
            uniform(&mut r, -5.0, 5.0),
            uniform(&mut r, -3.0, 3.0),
        );
        let tau_c = task.generalized_force(&tau_x);
        let relief = task.carrier_relief();
        let dist = |lo: &[f64; 7], hi: &[f64; 7]| {
            controller::distribution::distribute(
                &red.actuation,
                &tau_c,
                None,
                lo,
                hi,
                Some(&relief),
            )
            .unwrap()
        };
        let free = dist(&[f64::NEG_INFINITY; 7], &[f64::INFINITY; 7]);
        let mut hi = [1e3; 7];
        hi[0] = 20.0;
        let lo = hi.map(|l| -l);
        let bounded = dist(&lo, &hi);
        assert_eq!(
            (bounded.scale, bounded.torques[0].abs()),
            (1.0, 20.0),
            "case {case}"
        );
        let (t0, t1): ([f64; 7], [f64; 7]) = (free.torques.into(), bounded.torques.into());
        let a0 = plant.acceleration(plant.z(), plant.zd(), &t0).unwrap();
        let a1 = plant.acceleration(plant.z(), plant.zd(), &t1).unwrap();
        // q = [x0, y0, th0, th1..th6]: the left arm's joints are 3, 4, 5.
        for i in 3..6 {
            assert!(
                (a0.zdd[i] - a1.zdd[i]).abs() < 1e-8 * (1.0 + a0.zdd[i].abs()),
                "case {case}: joint {i}: {} vs {}",
                a0.zdd[i],
                a1.zdd[i]
            );
        }
        let given_up = a1.zdd[2] - a0.zdd[2];
        assert!(
            (given_up - bounded.relief).abs() < 1e-8 * (1.0 + bounded.relief.abs()),
            "case {case}: {given_up} vs {}",
            bounded.relief
        );
    }
}

/// The squeeze regulator's estimate (controller::squeeze::estimate: the controller's
/// reduced model, the target's and the right arm's equations) against the plant's lock
/// multipliers (KKT system) at random moving states and torques, the model exact: the same
/// internal load and net wrench.
#[test]
fn the_controllers_squeeze_estimate_is_the_plants_internal_load() {
    // The plug inside the jack in most draws: the contact force enters both.
    let config = PlantConfig {
        environment: Environment {
            mouth: 4.5,
            ..Environment::default()
        },
        ..PlantConfig::default()
    };
    let p = config.params;
    let mut r = rng(29);
    for _ in 0..100 {
        let (z, zd) = random_closed_state(&mut r, 0.4);
        let mut plant = Plant::from_state(config, z, zd).unwrap();
        let red = reduced_model(&p, &plant.q(), &plant.qd()).unwrap();
        let tau = nalgebra::SVector::<f64, 7>::from_fn(|_, _| uniform(&mut r, -30.0, 30.0));
        let truth = plant.grasp_loads(&tau.into()).unwrap();
        let fe = plant.contact(plant.z(), plant.zd()).force;
        let est = controller::squeeze::estimate(&p, &red, &tau, fe).unwrap();
        for i in 0..3 {
            let scale = 1.0 + truth.internal[i].abs();
            assert!(
                (est.internal[i] - truth.internal[i]).abs() < 1e-8 * scale,
                "estimate {:?} vs plant {:?}",
                est.internal,
                truth.internal
            );
            let scale = 1.0 + truth.net[i].abs();
            assert!((est.net[i] - truth.net[i]).abs() < 1e-8 * scale);
        }
    }
}
