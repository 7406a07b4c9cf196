//! The world models around the controller (sim-host/src/world): each against its
//! definition, the identity at zero values (today's loop, bit for bit), validation that
//! names the key, and the controller under the issue's noise case.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::field_reassign_with_default
)]

use controller::model::RobotVector;
use controller::{Controller, Sensors};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use sim_core::closed_loop::{fly, RunRecord};
use sim_core::endpoint::{InProcess, Reply};
use sim_core::plant::{default_target_velocity, paper_capture_configuration, Plant, PlantConfig};
use sim_core::scenario::Scenario;
use sim_core::summary::summarize;
use sim_core::trace::TraceRow;
use sim_core::world::actuators::{Friction, JointFriction};
use sim_core::world::sensors::{quantum, Noise, RateSource, SensorConfig, SensorModel};

fn run(s: &Scenario) -> RunRecord {
    let mut ep = InProcess(Controller::new(s.controller).unwrap());
    fly(s, &mut ep, |_, _| {}).unwrap()
}

/// The closed loop as it was before the world models: group white noise drawn in the
/// original order, the command applied at once and exactly.
fn reference_loop(s: &Scenario) -> Vec<TraceRow> {
    let config = s.plant_config();
    let (mut plant, _) = Plant::capture(
        config,
        &s.initial.q(),
        &RobotVector::zeros(),
        &s.initial.target_velocity(),
    )
    .unwrap();
    let mut ctl = Controller::new(s.controller).unwrap();
    let mut rng = StdRng::seed_from_u64(s.noise.seed);
    let mut draw = |sigma: f64| {
        if sigma > 0.0 {
            Normal::new(0.0, sigma).unwrap().sample(&mut rng)
        } else {
            0.0
        }
    };
    let n: Noise = s.noise;
    let steps = (s.duration / config.dt).round() as u64;
    let mut rows = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * config.dt;
        let contact = plant.contact(plant.z(), plant.zd());
        let mut f = Sensors {
            t,
            q: plant.q().into(),
            qd: plant.qd().into(),
            fe: contact.force,
        };
        for i in 0..9 {
            let (p, v) = if i < 2 {
                (n.position, n.speed)
            } else {
                (n.angle, n.rate)
            };
            f.q[i] += draw(p);
            f.qd[i] += draw(v);
        }
        f.fe += draw(n.force);
        let reply = Reply {
            output: ctl.step(&f),
            telemetry: *ctl.telemetry(),
        };
        let (out, tel) = (&reply.output, &reply.telemetry);
        let mut row = TraceRow::new(
            t,
            &plant,
            controller::model::task_vector(&config.params, &plant.q()).into(),
            &contact,
            f.fe,
            &reply,
        );
        let plan = controller::mission::reference(&s.controller.mission, t);
        row.contact.fd_plan = plan.force;
        row.xd = plan.x;
        row.fd = plan.force;
        // Docking (the default mode): the controller's re-planned force target.
        assert_eq!(s.controller.mission.mode, controller::MissionMode::Docking);
        if tel.fd.is_finite() {
            row.fd = tel.fd;
        }
        row.grasp = plant.grasp_loads(&out.torques).unwrap();
        rows.push(row);
        if k < steps {
            plant.step(&out.torques).unwrap();
        }
    }
    rows
}

#[test]
fn zero_valued_world_models_give_todays_traces_bit_for_bit() {
    // Every new section written out with its zero (ideal) values.
    let mut s = Scenario::default();
    s.duration = 3.0;
    s.noise = Noise {
        seed: 42,
        position: 1e-5,
        angle: 1e-6,
        speed: 1e-5,
        rate: 1e-5,
        force: 0.01,
    };
    let text = s.to_toml().unwrap();
    for section in [
        "[sensors]",
        "[timing]",
        "[actuators.carrier.motor]",
        "[actuators.friction]",
    ] {
        assert!(text.contains(section), "{section} missing from\n{text}");
    }
    let parsed = Scenario::from_toml(&text).unwrap();
    assert_eq!(parsed, s);
    let rows = run(&parsed).rows;
    let reference = reference_loop(&s);
    assert_eq!(rows.len(), reference.len());
    for (a, b) in rows.iter().zip(&reference) {
        assert!(a == b, "t = {}: rows differ\n{a:?}\n{b:?}", a.t);
    }
}

fn model(cfg: SensorConfig) -> SensorModel {
    SensorModel::new(
        Noise {
            seed: 7,
            ..Noise::default()
        },
        cfg,
        1e-3,
    )
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

#[test]
fn white_noise_and_bias_have_their_statistics() {
    let mut cfg = SensorConfig::default();
    cfg.noise[4] = 1e-3;
    cfg.bias[4] = 2e-3;
    cfg.rate_noise[6] = 1e-2;
    cfg.rate_bias[6] = -5e-3;
    let mut m = model(cfg);
    let n = 40_000;
    let (mut a, mut r) = (Vec::new(), Vec::new());
    for k in 0..n {
        let s = m.measure(k as f64 * 1e-3, [0.5; 9], [0.1; 9], 0.0);
        a.push(s.q[4] - 0.5);
        r.push(s.qd[6] - 0.1);
        // Channels without a model read the truth exactly.
        assert_eq!(s.q[5], 0.5);
        assert_eq!(s.qd[5], 0.1);
    }
    let (ma, sa) = mean_std(&a);
    let (mr, sr) = mean_std(&r);
    // Mean within 4 standard errors, standard deviation within 2 % (n = 40000: 0.35 % se).
    assert!((ma - 2e-3).abs() < 4.0 * 1e-3 / (n as f64).sqrt(), "{ma}");
    assert!((sa / 1e-3 - 1.0).abs() < 0.02, "{sa}");
    assert!((mr + 5e-3).abs() < 4.0 * 1e-2 / (n as f64).sqrt(), "{mr}");
    assert!((sr / 1e-2 - 1.0).abs() < 0.02, "{sr}");
}

#[test]
fn random_walk_drift_grows_with_the_square_root_of_time() {
    let mut cfg = SensorConfig::default();
    cfg.drift[3] = 1e-4; // rad / sqrt(s)
    cfg.rate_drift[2] = 1e-3;
    let mut m = model(cfg);
    let dt = 1e-3;
    let (mut inc, mut rinc) = (Vec::new(), Vec::new());
    let (mut last, mut rlast) = (0.0, 0.0);
    for k in 0..20_000 {
        let s = m.measure(k as f64 * dt, [0.0; 9], [0.0; 9], 0.0);
        if k == 0 {
            assert_eq!(s.q[3], 0.0, "the drift starts at zero");
        } else {
            inc.push(s.q[3] - last);
            rinc.push(s.qd[2] - rlast);
        }
        last = s.q[3];
        rlast = s.qd[2];
    }
    // Increments: independent, zero mean, sigma_d sqrt(dt).
    let (mi, si) = mean_std(&inc);
    assert!((si / (1e-4 * dt.sqrt()) - 1.0).abs() < 0.03, "{si}");
    assert!(mi.abs() < 4.0 * si / (inc.len() as f64).sqrt());
    let (_, sr) = mean_std(&rinc);
    assert!((sr / (1e-3 * dt.sqrt()) - 1.0).abs() < 0.03, "{sr}");
}

#[test]
fn encoders_quantize_to_their_resolution_and_differentiated_rates_follow() {
    let mut cfg = SensorConfig::default();
    cfg.encoder_bits = [12, 16, 0, 20, 12, 12];
    cfg.rates = RateSource::Differentiated;
    let mut m = model(cfg);
    let q12 = quantum(12).unwrap();
    assert_eq!(q12, std::f64::consts::TAU / 4096.0);
    let dt = 1e-3;
    let rate = 0.3; // rad/s on every joint
    let mut seen = std::collections::BTreeSet::new();
    for k in 0..1000 {
        let t = k as f64 * dt;
        let mut q = [0.0; 9];
        for j in 3..9 {
            q[j] = 1.0 + rate * t;
        }
        let s = m.measure(t, q, [rate; 9], 0.0);
        for (j, bits) in cfg.encoder_bits.iter().enumerate() {
            let y = s.q[3 + j];
            match quantum(*bits) {
                Some(dq) => {
                    let n = y / dq;
                    assert!((n - n.round()).abs() < 1e-9, "joint {j} not on a step");
                    assert!((y - q[3 + j]).abs() <= dq / 2.0 + 1e-15);
                }
                None => assert_eq!(y, q[3 + j]),
            }
        }
        seen.insert((s.q[3] / q12).round() as i64);
        if k > 0 {
            // Differentiated: a multiple of quantum / dt on the 12-bit joints.
            let r = s.qd[3] * dt / q12;
            assert!((r - r.round()).abs() < 1e-6);
            // The ideal joint (bits 0) differentiates exactly.
            assert!((s.qd[5] - rate).abs() < 1e-9);
        }
        // The carrier's rates stay measured.
        assert_eq!(s.qd[2], rate);
    }
    // 0.3 rad over 1 s at 1.53e-3 rad per step: about 196 distinct readings.
    let expect = (0.3 / q12).round() as usize;
    assert!(seen.len().abs_diff(expect) <= 2, "{} steps", seen.len());
}

#[test]
fn the_star_tracker_samples_at_its_rate_and_holds() {
    let mut cfg = SensorConfig::default();
    cfg.star_tracker.rate = 10.0;
    cfg.star_tracker.noise = 2e-5;
    let mut m = model(cfg);
    let mut values = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        let s = m.measure(
            t,
            [0.0, 0.0, 0.1 * t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0; 9],
            0.0,
        );
        values.push(s.q[2]);
    }
    // 10 Hz: the reading changes every 100 steps.
    let changes: Vec<usize> = (1..values.len())
        .filter(|&k| values[k] != values[k - 1])
        .collect();
    assert_eq!(changes, (1..10).map(|i| i * 100).collect::<Vec<_>>());
    // Each sample is the attitude at its instant plus the tracker noise.
    for i in 0..10 {
        let t = i as f64 * 0.1;
        assert!((values[i * 100] - 0.1 * t).abs() < 5.0 * 2e-5);
    }
}

#[test]
fn a_command_delay_of_n_periods_shows_in_the_applied_torques() {
    let mut s = Scenario::default();
    s.duration = 1.6;
    let ideal = run(&s).rows;
    let first = |rows: &[TraceRow]| {
        rows.iter()
            .position(|r| r.tau.iter().any(|t| *t != 0.0))
            .unwrap()
    };
    for n in [1u32, 5, 10] {
        s.timing.delay_steps = n;
        let rows = run(&s).rows;
        assert_eq!(first(&rows), first(&ideal) + n as usize, "delay {n}");
        // The first delayed command is the one the controller computed n steps earlier.
        let k = first(&ideal);
        assert_eq!(rows[k + n as usize].tau, ideal[k].tau);
    }
}

#[test]
fn joint_friction_acts_as_its_definition_and_dissipates_its_power() {
    let mut friction = JointFriction::default();
    friction.joints[1] = Friction {
        viscous: 4.0,
        coulomb: 0.5,
    };
    friction.joints[4] = Friction {
        viscous: 1.0,
        coulomb: 0.0,
    };
    friction.coulomb_velocity = 1e-2;
    let with = PlantConfig {
        friction,
        ..PlantConfig::default()
    };
    let mut qd = RobotVector::zeros();
    qd[4] = 0.05;
    qd[7] = -0.03;
    let capture = |cfg| {
        Plant::capture(
            cfg,
            &paper_capture_configuration(),
            &qd,
            &default_target_velocity(),
        )
        .unwrap()
        .0
    };
    let mut plant = capture(with);
    let bare = capture(PlantConfig::default());
    // Definition: the friction acts as a joint torque -b w - c tanh(w / v).
    let (z, zd) = (*plant.z(), *plant.zd());
    let mut tau = [0.0; 7];
    for j in 0..6 {
        tau[1 + j] = friction.torque(j, zd[3 + j]);
    }
    assert!(tau[2] != 0.0 && tau[5] != 0.0);
    let a = plant.acceleration(&z, &zd, &[0.0; 7]).unwrap();
    let b = bare.acceleration(&z, &zd, &tau).unwrap();
    assert!((a.zdd - b.zdd).amax() < 1e-12);
    // Power: over 1 s of free motion the energy falls by the integral of tau_f . w.
    let mut dissipated = 0.0;
    let e0 = plant.invariants().kinetic;
    for _ in 0..1000 {
        let w0 = *plant.zd();
        plant.step(&[0.0; 7]).unwrap();
        let w1 = *plant.zd();
        for j in 0..6 {
            let w = 0.5 * (w0[3 + j] + w1[3 + j]);
            dissipated -= friction.torque(j, w) * w * 1e-3;
        }
    }
    let lost = e0 - plant.invariants().kinetic;
    assert!(lost > 0.0);
    assert!(
        (lost - dissipated).abs() < 1e-3 * dissipated,
        "lost {lost} J, friction work {dissipated} J"
    );
}

#[test]
fn bad_world_values_are_refused_naming_the_key() {
    type Case = (fn(&mut Scenario), &'static str);
    let cases: [Case; 10] = [
        (
            |s| s.sensors.encoder_bits[2] = 99,
            "sensors.encoder_bits[2]",
        ),
        (|s| s.sensors.noise[3] = -1.0, "sensors.noise[3]"),
        (
            |s| s.sensors.rate_drift[8] = f64::NAN,
            "sensors.rate_drift[8]",
        ),
        (|s| s.sensors.bias[0] = f64::INFINITY, "sensors.bias[0]"),
        (
            |s| s.sensors.star_tracker.rate = -2.0,
            "sensors.star_tracker.rate",
        ),
        (|s| s.timing.delay_steps = 5000, "timing.delay_steps"),
        (|s| s.timing.jitter = 2e-3, "timing.jitter"),
        (
            |s| s.actuators.carrier.motor.bandwidth = -1.0,
            "actuators.carrier.motor.bandwidth",
        ),
        (
            |s| s.actuators.joints[4].torque_limit = 0.0,
            "actuators.joints[4].torque_limit",
        ),
        (
            |s| s.actuators.friction.coulomb_velocity = 0.0,
            "actuators.friction.coulomb_velocity",
        ),
    ];
    for (spoil, key) in cases {
        let mut s = Scenario::default();
        spoil(&mut s);
        let err = s.validate().unwrap_err().to_string();
        assert!(err.contains(&format!("`{key}`")), "{key}: {err}");
        // The same through a scenario file.
        let err = match Scenario::from_toml(&s.to_toml().unwrap()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{key} accepted from TOML"),
        };
        assert!(
            err.contains(key.split('[').next().unwrap().rsplit('.').next().unwrap()),
            "{key}: {err}"
        );
    }
    // Unknown keys in the new sections are refused by name.
    let text =
        Scenario::default()
            .to_toml()
            .unwrap()
            .replacen("[timing]\n", "[timing]\ndelay = 3\n", 1);
    let err = Scenario::from_toml(&text).unwrap_err().to_string();
    assert!(err.contains("delay"), "{err}");
}

#[test]
fn the_issue_noise_case_never_diverges_and_reports_noise_induced_funnel_exits() {
    // Joint-angle noise 1e-3 rad and rate noise 1e-2 rad/s (issue 9): before the gain
    // hold the run died at t = 8.8 s with torques of 3.9e8 N m.
    let mut s = Scenario::default();
    s.noise.seed = 1;
    s.noise.angle = 1e-3;
    s.noise.rate = 1e-2;
    let record = run(&s);
    assert_eq!(record.rows.len(), 25_001, "the trace reaches the end");
    let sum = summarize(&s, "ppc", &record);
    println!("{}", sum.table());
    let peak = sum.peak_torques.iter().fold(0.0f64, |a, b| a.max(*b));
    assert!(peak < 5e3, "peak torque {peak} N m");
    assert!(sum.inserted);
    // What the controller saw left the funnel; what the robot did stayed inside.
    assert!(sum.funnel_violations_measured > 0);
    assert_eq!(sum.funnel_violations, 0);
    assert_eq!(sum.funnel_violations_noise, sum.funnel_violations_measured);
    // With the paper's gain (no hold) the same run is lost, as the issue found.
    let mut paper = s.clone();
    paper.controller.funnel.gain_edge = 1.0;
    let mut ep = InProcess(Controller::new(paper.controller).unwrap());
    assert!(fly(&paper, &mut ep, |_, _| {}).is_err());
}
