//! Issue 19's acceptance within the actuators, on the plant's true state, PPC with PD
//! beside it. Each mission is flown from its shipped scenario file under
//! `sim-host/scenarios/flight/`, once per law, and every assertion on it shares that run.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::{Controller, Faults, LawKind, Sensors};
use sim_core::closed_loop::{fly, RunRecord};
use sim_core::endpoint::{Endpoint, InProcess, Reply};
use sim_core::error::LinkError;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, Summary};

fn load(name: &str) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim-host/scenarios/flight");
    Scenario::load(&dir.join(format!("{name}.toml"))).unwrap()
}

/// The in-process controller, recording the largest command per actuator.
struct Recording {
    inner: InProcess,
    peak: [f64; 7],
}

impl Endpoint for Recording {
    fn exchange(&mut self, k: u64, sensors: &Sensors<f64>) -> Result<Reply, LinkError> {
        let reply = self.inner.exchange(k, sensors)?;
        for (p, t) in self.peak.iter_mut().zip(&reply.output.torques) {
            *p = p.max(t.abs());
        }
        Ok(reply)
    }

    fn take_events(&mut self, log: &mut sim_core::endpoint::EventLog) {
        self.inner.take_events(log);
    }
}

/// Flies the scenario to its end (a plant failure or an early stop fails the test).
fn run(name: &str, law: LawKind) -> (Scenario, RunRecord, Summary, [f64; 7]) {
    let mut scenario = load(name);
    scenario.controller.law = law;
    let mut ep = Recording {
        inner: InProcess(Controller::new(scenario.controller).unwrap()),
        peak: [0.0; 7],
    };
    let record = fly(&scenario, &mut ep, |_, _| {})
        .unwrap_or_else(|e| panic!("{name} {law:?}: the flight did not complete: {e}"));
    let summary = summarize(&scenario, "test", &record);
    (scenario, record, summary, ep.peak)
}

fn claim<'a>(s: &'a Summary, prefix: &str) -> &'a sim_core::summary::Claim {
    s.claims
        .iter()
        .find(|c| c.claim.starts_with(prefix))
        .unwrap()
}

fn within_configured(sc: &Scenario, peak: &[f64; 7]) {
    for (i, (p, l)) in peak.iter().zip(&sc.controller.torque_limit).enumerate() {
        assert!(
            p <= l,
            "{}: tau{i} commanded {p} beyond its limit {l}",
            sc.name
        );
    }
}

#[test]
fn carrier_10_joints_50_known_and_enforced_ppc_meets_every_claim() {
    let (sc, _, s, peak) = run("limited-10-50", LawKind::Ppc);
    for c in &s.claims {
        assert_eq!(
            c.pass,
            Some(true),
            "{}: {} = {}",
            sc.name,
            c.claim,
            c.achieved
        );
    }
    within_configured(&sc, &peak);
    // Commanded within the limits the plant enforces: the plant never clipped.
    assert_eq!(s.actuators.plant_saturated_steps, 0);
    // The start was shaped: no step at enable, and the stage-1 window starts after it.
    let joined = s.actuators.transition_until.unwrap();
    assert!(joined > 1.6 && joined < 5.0, "joined the plan at {joined}");
    let first = s.stages[0].converged.as_ref().unwrap();
    assert!(first.from > joined);
    assert_eq!(s.funnel_violations, 0);
}

#[test]
fn carrier_10_joints_50_pd_flies_within_the_limits() {
    let (sc, _, s, peak) = run("limited-10-50", LawKind::Pd);
    within_configured(&sc, &peak);
    assert_eq!(s.actuators.plant_saturated_steps, 0);
    // The PD baseline: attitude, force and insertion as unlimited (its position error of
    // 4.5 mm is the paper's baseline's, limits or not).
    for prefix in ["attitude accuracy", "force", "plug inserted", "errors"] {
        assert_eq!(claim(&s, prefix).pass, Some(true), "{prefix}");
    }
}

#[test]
fn carrier_2_with_a_10_nms_wheel_completes_on_a_re_timed_start() {
    let (sc, rec, s, peak) = run("wheel-2nm-10nms", LawKind::Ppc);
    within_configured(&sc, &peak);
    assert_eq!(s.actuators.plant_saturated_steps, 0);
    // The transition the 2 N m allow runs into stage 2: the claims are evaluated from
    // where the reference joined the plan, and every one holds there.
    let joined = s.actuators.transition_until.unwrap();
    assert!(joined > 5.0 && joined < 15.0, "joined at {joined}");
    assert!(s.stages[0].converged.is_none());
    assert!(s.stages[1].converged.as_ref().unwrap().from > joined);
    for c in &s.claims {
        assert_eq!(
            c.pass,
            Some(true),
            "{}: {} = {}",
            sc.name,
            c.claim,
            c.achieved
        );
    }
    assert!(rec
        .rows
        .iter()
        .all(|r| r.faults & Faults::START_REFUSED.0 == 0));
    let (sc, _, s, peak) = run("wheel-2nm-10nms", LawKind::Pd);
    within_configured(&sc, &peak);
    assert!(s.actuators.transition_until.is_some());
}

#[test]
fn a_wheel_too_small_for_the_chains_momentum_refuses_the_start_with_the_bound_stated() {
    for law in [LawKind::Ppc, LawKind::Pd] {
        let mut sc = load("wheel-2nm-10nms");
        sc.controller.law = law;
        // The chain arrives with about 2 N m s about its centre of mass.
        sc.controller.actuators.wheel_momentum = 1.0;
        sc.actuators.carrier.momentum_limit = 1.0;
        let mut ep = Recording {
            inner: InProcess(Controller::new(sc.controller).unwrap()),
            peak: [0.0; 7],
        };
        let rec = fly(&sc, &mut ep, |_, _| {}).expect("no plant failure");
        let s = summarize(&sc, "test", &rec);
        assert_eq!(
            s.actuators.start_refused_at,
            Some(sc.controller.motor_start)
        );
        let note = s
            .notes
            .iter()
            .find(|n| n.starts_with("START_REFUSED"))
            .expect("the refusal is reported");
        assert!(
            note.contains("momentum to absorb 2.") && note.contains("wheel 1.00 N m s"),
            "{note}"
        );
        // Motors off: nothing commanded, no mission claim evaluated as a pass. The grasp
        // claim (a hardware bound, not a mission goal) is judged on what the grippers
        // carried while the chain drifted: within the rating.
        assert_eq!(ep.peak, [0.0; 7]);
        assert!(rec.rows.iter().all(|r| r.mode == 0));
        let (grasp, mission): (Vec<_>, Vec<_>) = s
            .claims
            .iter()
            .partition(|c| c.claim.contains("gripper rating"));
        assert!(mission.iter().all(|c| c.pass != Some(true)), "{mission:?}");
        assert!(grasp.iter().all(|c| c.pass == Some(true)), "{grasp:?}");
    }
}

#[test]
fn carrier_20_in_the_plant_alone_is_flagged_and_the_flight_goes_on() {
    let (sc, _, s, peak) = run("plant-only-20nm", LawKind::Ppc);
    within_configured(&sc, &peak);
    assert!(s.actuators.mismatch_steps > 0, "the mismatch is flagged");
    assert!(s.actuators.plant_saturated_by[0] > 0);
    // Shaped again, slower: PPC still meets every claim.
    for c in &s.claims {
        assert_eq!(
            c.pass,
            Some(true),
            "{}: {} = {}",
            sc.name,
            c.claim,
            c.achieved
        );
    }
    // PD completes within its limits; its demand is mostly scaled by its own limits (the
    // observer then re-synchronizes), so the flag is not asserted for it: the plant's
    // clipping is reported.
    let (sc, _, s, peak) = run("plant-only-20nm", LawKind::Pd);
    within_configured(&sc, &peak);
    assert!(s.actuators.plant_saturated_by[0] > 0);
}

#[test]
fn carrier_20_in_the_plant_under_the_papers_controller_no_longer_diverges() {
    let (sc, _, s, peak) = run("plant-only-20nm-paper", LawKind::Ppc);
    assert!(s.actuators.mismatch_steps > 0, "{}", sc.name);
    // Issue 19 measured commands of 2.7e7 N m and a singular plant at 4.2 s: bounded here.
    assert!(peak.iter().all(|t| *t < 1e4), "commanded {peak:?}");
}

/// As a spacecraft flies it (`scenarios/flight/spacecraft.toml`): the flight sensor suite
/// within the flight actuators, nothing measuring the full state. PPC meets every claim on
/// the plant's truth within the ratings the plant enforces; PD misses only its position.
#[test]
fn the_suite_within_the_flight_actuators_meets_every_claim() {
    for law in [LawKind::Ppc, LawKind::Pd] {
        let mut sc = load("spacecraft");
        assert!(sc.flight.enabled && sc.controller.torque_limit.iter().all(|l| l.is_finite()));
        sc.controller.law = law;
        let mut ep = InProcess(Controller::new(sc.controller).unwrap());
        let record = fly(&sc, &mut ep, |_, _| {}).unwrap();
        let s = summarize(&sc, "test", &record);
        assert_eq!(s.actuators.plant_saturated_steps, 0, "{law:?}");
        for (p, l) in s.peak_torques.iter().zip(&sc.controller.torque_limit) {
            assert!(*p <= *l + 1e-9, "{law:?}: {p} > {l}");
        }
        for c in &s.claims {
            let position = c.claim.starts_with("plug position");
            let want = law == LawKind::Ppc || !position;
            assert_eq!(c.pass, Some(want), "{law:?}: {} = {}", c.claim, c.achieved);
        }
    }
}
