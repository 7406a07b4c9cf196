//! The paper's mission in closed loop against the true plant: the claims of Section 4
//! asserted at their printed bounds, the funnel, the literal profile's kinks, the PD
//! baseline and the network's contribution as measured, and determinism.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::{Controller, LawKind, Profile};
use sim_core::closed_loop::{fly, RunRecord};
use sim_core::endpoint::InProcess;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, Summary};
use sim_core::trace::write_csv;

fn run(scenario: &Scenario) -> (RunRecord, Summary) {
    let mut ep = InProcess(Controller::new(scenario.controller).unwrap());
    let record = fly(scenario, &mut ep, |_, _| {}).unwrap();
    let summary = summarize(scenario, "test", &record);
    (record, summary)
}

fn with(f: impl FnOnce(&mut Scenario)) -> Scenario {
    let mut s = Scenario::default();
    f(&mut s);
    s
}

fn claim(s: &Summary, prefix: &str) -> f64 {
    s.claims
        .iter()
        .find(|c| c.claim.starts_with(prefix))
        .unwrap()
        .achieved
}

#[test]
fn ppc_meets_every_paper_claim_on_the_default_mission() {
    let (record, s) = run(&Scenario::default());
    println!("{}", s.table());
    // The paper's bounds, as printed.
    assert!(
        claim(&s, "attitude") < 0.5,
        "attitude {} deg",
        claim(&s, "attitude")
    );
    assert!(
        claim(&s, "plug position") < 1e-3,
        "position {} m",
        claim(&s, "plug position")
    );
    let force = s.force_error_above_30n.unwrap();
    assert!(
        s.force_samples_above_30n > 100,
        "the force must exceed 30 N for a while"
    );
    assert!(force < 0.5, "force error {force} N");
    assert_eq!(s.funnel_violations, 0);
    assert!(s.inserted, "insertion depth {}", s.insertion_depth);
    assert!(s.all_pass());
    // Motors start at 1.5 s, not before.
    assert!((s.enabled_at.unwrap() - 1.5).abs() < 1e-9);
    assert!(record
        .rows
        .iter()
        .filter(|r| r.t < 1.5 - 1e-9)
        .all(|r| r.tau.iter().all(|t| *t == 0.0)));
    assert_eq!(s.fault_steps, 0);
}

#[test]
fn errors_stay_inside_the_funnel_at_every_step_after_enable() {
    let scenario = Scenario::default();
    let (record, s) = run(&scenario);
    let f = &scenario.controller.funnel;
    let mut active = 0;
    for r in record.rows.iter().filter(|r| r.enabled()) {
        active += 1;
        for i in 0..4 {
            assert!(
                -f.kappa_lo[i] * r.mu < r.e[i] && r.e[i] < f.kappa_hi[i] * r.mu,
                "t = {}: e{} = {} outside +-{}",
                r.t,
                i + 1,
                r.e[i],
                r.mu
            );
        }
    }
    assert_eq!(active, 23_501, "every step from 1.5 s to 25 s");
    assert!(s.funnel_peak_ratio < 1.0);
}

#[test]
fn the_literal_profile_kinks_cost_millimetres_where_the_smoothed_profile_does_not() {
    let (_, literal) = run(&with(|s| s.controller.mission.profile = Profile::Literal));
    let (_, smoothed) = run(&Scenario::default());
    println!(
        "literal:\n{}\nsmoothed:\n{}",
        literal.table(),
        smoothed.table()
    );
    // At 1 ms the literal kinks are absorbed inside the funnel, but not within 1 mm.
    assert_eq!(literal.funnel_violations, 0);
    let lit_pos = claim(&literal, "plug position");
    assert!(lit_pos > 1e-3, "literal profile position error {lit_pos}");
    assert!(claim(&smoothed, "plug position") < lit_pos / 4.0);
    // Both meet the claims once the kink transients have died out (steady windows).
    for st in &literal.stages {
        let a = st.steady.unwrap();
        assert!(
            a.vs_plan[1] < 1e-3 && a.vs_plan[2] < 1e-3,
            "stage {} steady {:?}",
            st.stage,
            a
        );
    }
    assert!(literal.inserted && literal.force_error_above_30n.unwrap() < 0.5);
}

#[test]
fn pd_baseline_is_reported_as_measured_and_ppc_beats_it() {
    let (_, ppc) = run(&Scenario::default());
    let (_, pd) = run(&with(|s| s.controller.law = LawKind::Pd));
    println!("PD:\n{}", pd.table());
    // Measured, not assumed: PD with gains matched to PPC's small-error dynamics
    // stabilizes the chain but is less accurate on every task component.
    let (pa, pp) = (claim(&pd, "attitude"), claim(&pd, "plug position"));
    assert!(pa > 10.0 * claim(&ppc, "attitude"), "PD attitude {pa}");
    assert!(pp > 5.0 * claim(&ppc, "plug position"), "PD position {pp}");
}

#[test]
fn the_rbf_network_reduces_the_error_with_and_without_model_error() {
    let err_rbf = run(&Scenario::default()).1;
    let err_none = run(&with(|s| s.controller.rbf.enabled = false)).1;
    let exact_rbf = run(&with(|s| s.controller.model = s.plant.params)).1;
    let exact_none = run(&with(|s| {
        s.controller.model = s.plant.params;
        s.controller.rbf.enabled = false;
    }))
    .1;
    let pos = |s: &Summary| claim(s, "plug position");
    let att = |s: &Summary| claim(s, "attitude");
    println!(
        "position [m]: model error rbf {:.3e} / none {:.3e}; exact rbf {:.3e} / none {:.3e}",
        pos(&err_rbf),
        pos(&err_none),
        pos(&exact_rbf),
        pos(&exact_none)
    );
    println!(
        "attitude [deg]: model error rbf {:.3e} / none {:.3e}; exact rbf {:.3e} / none {:.3e}",
        att(&err_rbf),
        att(&err_none),
        att(&exact_rbf),
        att(&exact_none)
    );
    assert!(pos(&err_rbf) < pos(&err_none) && att(&err_rbf) < att(&err_none));
    assert!(pos(&exact_rbf) < pos(&exact_none) && att(&exact_rbf) < att(&exact_none));
    // The 10 % target model error dominates the position error.
    assert!(pos(&exact_none) < pos(&err_none) / 3.0);
    for s in [&err_rbf, &err_none, &exact_rbf, &exact_none] {
        assert!(s.all_pass(), "{}", s.table());
    }
}

#[test]
fn two_runs_of_a_scenario_give_bit_identical_traces() {
    let scenario = with(|s| {
        s.duration = 8.0;
        s.noise.seed = 42;
        s.noise.angle = 1e-6;
        s.noise.rate = 1e-5;
        s.noise.force = 0.01;
    });
    let csv = || {
        let (record, _) = run(&scenario);
        let mut buf = Vec::new();
        write_csv(&record.rows, &mut buf).unwrap();
        buf
    };
    let (a, b) = (csv(), csv());
    assert_eq!(a.len(), b.len());
    assert!(a == b, "traces differ");
    // And the noise really was applied: a different seed changes the trace.
    let mut other = scenario.clone();
    other.noise.seed = 43;
    let (r, _) = run(&other);
    let mut c = Vec::new();
    write_csv(&r.rows, &mut c).unwrap();
    assert!(a != c);
}

#[test]
fn trace_has_the_documented_columns() {
    let (record, _) = run(&with(|s| s.duration = 0.01));
    let mut buf = Vec::new();
    write_csv(&record.rows, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let header = text.lines().next().unwrap();
    let expected = "t,x0,y0,th0,th1,th2,th3,th4,th5,th6,dx0,dy0,dth0,dth1,dth2,dth3,dth4,dth5,dth6,xt,yt,tht,X1,X2,X3,X4,Xd1,Xd2,Xd3,Xd4,Xc1,Xc2,Xc3,Xc4,mu,Fe,Fd,tau0,tau1,tau2,tau3,tau4,tau5,tau6,stage,faults";
    assert!(header.starts_with(expected), "{header}");
    assert_eq!(text.lines().count(), 1 + 11);
    let cols = header.split(',').count();
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == cols));
}

#[test]
fn shipped_scenario_files_parse_and_the_default_file_is_the_built_in_default() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim-host/scenarios");
    let default = Scenario::load(&dir.join("paper-default.toml")).unwrap();
    assert_eq!(
        default,
        Scenario::default(),
        "regenerate with `sim-host scenario --print-default`"
    );
    let limited = Scenario::load(&dir.join("torque-limited-100nm.toml")).unwrap();
    assert_eq!(limited.controller.torque_limit, [100.0; 7]);
    // PPC under 100 N m limits still meets every claim (docs/RESULTS.md).
    let (_, s) = run(&limited);
    assert!(s.all_pass(), "{}", s.table());
    assert!(s.saturated_steps > 0 && s.peak_torques.iter().all(|t| *t <= 100.0 + 1e-9));
}

#[test]
fn a_bad_scenario_file_is_refused_naming_the_key_and_the_line() {
    let text = Scenario::default()
        .to_toml()
        .unwrap()
        .replace("mu0 = 0.5", "mu0 = 0.5\nmu_zero = 3");
    let e = Scenario::from_toml(&text).unwrap_err().to_string();
    assert!(e.contains("mu_zero") && e.contains("line"), "{e}");
    let text = Scenario::default()
        .to_toml()
        .unwrap()
        .replace("mu0 = 0.5", "mu0 = 0.001");
    let e = Scenario::from_toml(&text).unwrap_err().to_string();
    assert!(e.contains("funnel.mu0"), "{e}");
    let text = Scenario::default()
        .to_toml()
        .unwrap()
        .replace("carrier_mass = 200.0", "carrier_mass = \"heavy\"");
    let e = Scenario::from_toml(&text).unwrap_err().to_string();
    assert!(e.contains("carrier_mass") && e.contains("line"), "{e}");
}

#[test]
fn the_single_precision_controller_meets_every_claim_too() {
    // IEEE single precision: the arithmetic of the Cortex-M4F's FPU.
    let scenario = Scenario::default();
    let mut ep = sim_core::endpoint::InProcessF32::new(&scenario.controller).unwrap();
    let record = fly(&scenario, &mut ep, |_, _| {}).unwrap();
    let s = summarize(&scenario, "ppc-f32", &record);
    assert!(s.all_pass(), "{}", s.table());
    let (_, f64_run) = run(&scenario);
    // Same mission to well within the claims; the f32 rounding floor (~1e-7 m) shows.
    assert!((claim(&s, "plug position") - claim(&f64_run, "plug position")).abs() < 1e-5);
    assert!(record
        .rows
        .iter()
        .zip(&run(&scenario).0.rows)
        .any(|(a, b)| a.tau != b.tau));
}

/// Issue 19, grasp loads: the minimum-norm distribution and the squeeze-regulated one side
/// by side on the default mission. Regulated, the true internal force stays within 2 N and
/// the internal moment within 2 N m of the setpoint (0) at every step after the start
/// transient (enable + 0.1 s), the start transient's peak is bounded by the rating, and
/// every claim holds; the minimum-norm one twists the target by 18.4 N m in stage 3.
#[test]
fn squeeze_regulation_holds_the_internal_load_near_its_setpoint() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim-host/scenarios");
    let regulated = Scenario::load(&dir.join("squeeze/regulated.toml")).unwrap();
    assert!(regulated.controller.squeeze.enabled);
    let (_, base) = run(&Scenario::default());
    let (record, reg) = run(&regulated);
    println!("{}\n{}", base.table(), reg.table());
    assert!(reg.all_pass(), "{}", reg.table());
    let enabled = reg.enabled_at.unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for r in record.rows.iter().filter(|r| r.t >= enabled + 0.1) {
        worst.0 = worst.0.max(r.grasp.internal_force());
        worst.1 = worst.1.max(r.grasp.internal_moment());
    }
    assert!(worst.0 <= 2.0 && worst.1 <= 2.0, "{worst:?}");
    let t = reg.grasp.start_transient.unwrap();
    let g = &reg.grasp;
    assert!(t.peak_force <= g.force_rating && t.peak_moment <= g.moment_rating);
    // The baseline as measured: the twist in stage 3, the transient far larger.
    let stage3 = base.grasp.stages_settled[2].unwrap();
    assert!(stage3.peak_moment > 18.0, "{stage3:?}");
    let bt = base.grasp.start_transient.unwrap();
    assert!(bt.peak_force > 10.0 * t.peak_force && bt.peak_moment > 10.0 * t.peak_moment);
}
