//! The Monte Carlo campaign (sim-host/src/campaign): dispersions against their
//! definitions, scenario keys, slices, and the merge of four shards against the unsharded
//! campaign byte for byte; a replay against its row.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use rand::rngs::StdRng;
use rand::SeedableRng;
use sim_core::scenario::keys::KeyError;
use sim_core::scenario::Scenario;
use sim_host::campaign::config::{get, set, tree, Campaign, Distribution1};
use sim_host::campaign::{merge, replay, run, Options, Shard};
use sim_host::error::CampaignError;

fn stats(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

fn draws(d: &Distribution1, base: f64, n: usize) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(9);
    (0..n).map(|_| d.draw(&mut rng, base).unwrap()).collect()
}

#[test]
fn dispersions_draw_from_their_distributions() {
    let n = 40_000;
    let key = String::from("k");
    // Normal around the base value.
    let v = draws(
        &Distribution1::Normal {
            key: key.clone(),
            mean: None,
            sigma: 2.0,
            min: None,
            max: None,
        },
        10.0,
        n,
    );
    let (m, s) = stats(&v);
    assert!((m - 10.0).abs() < 4.0 * 2.0 / (n as f64).sqrt() && (s / 2.0 - 1.0).abs() < 0.02);
    // Truncated: inside, and the mean of a normal truncated at [mu, inf) is mu + sigma sqrt(2/pi).
    let v = draws(
        &Distribution1::Normal {
            key: key.clone(),
            mean: Some(0.0),
            sigma: 1.0,
            min: Some(0.0),
            max: Some(f64::INFINITY),
        },
        5.0,
        n,
    );
    assert!(v.iter().all(|x| *x >= 0.0));
    let (m, _) = stats(&v);
    assert!(
        (m - (2.0 / std::f64::consts::PI).sqrt()).abs() < 0.02,
        "{m}"
    );
    // Uniform.
    let v = draws(
        &Distribution1::Uniform {
            key: key.clone(),
            min: -1.0,
            max: 3.0,
        },
        0.0,
        n,
    );
    let (m, s) = stats(&v);
    assert!(v.iter().all(|x| (-1.0..3.0).contains(x)));
    assert!((m - 1.0).abs() < 0.03 && (s - 4.0 / 12f64.sqrt()).abs() < 0.02);
    // Log-uniform: uniform in the logarithm.
    let v = draws(
        &Distribution1::LogUniform {
            key: key.clone(),
            min: 1e-5,
            max: 1e-3,
        },
        0.0,
        n,
    );
    let logs: Vec<f64> = v.iter().map(|x| x.log10()).collect();
    let (m, s) = stats(&logs);
    assert!((m + 4.0).abs() < 0.02 && (s - 2.0 / 12f64.sqrt()).abs() < 0.02);
    // Discrete with weights.
    let v = draws(
        &Distribution1::Discrete {
            key,
            values: vec![1.0, 2.0, 5.0],
            weights: Some(vec![1.0, 0.0, 3.0]),
        },
        0.0,
        n,
    );
    let fives = v.iter().filter(|x| **x == 5.0).count() as f64 / n as f64;
    assert!(v.iter().all(|x| *x == 1.0 || *x == 5.0));
    assert!((fives - 0.75).abs() < 0.01, "{fives}");
}

#[test]
fn scenario_keys_are_addressed_by_path_and_refused_by_name() {
    let mut t = tree(&Scenario::default()).unwrap();
    assert_eq!(get(&mut t, "plant.params.target_mass").unwrap(), 75.0);
    set(&mut t, "actuators.joints[*].bandwidth", 30.0).unwrap();
    set(&mut t, "timing.delay_steps", 3.4).unwrap();
    set(&mut t, "sensors.bias[4]", 1e-4).unwrap();
    let s: Scenario = t.clone().try_into().unwrap();
    assert!(s.actuators.joints.iter().all(|m| m.bandwidth == 30.0));
    assert_eq!(s.timing.delay_steps, 3);
    assert_eq!(s.sensors.bias[4], 1e-4);
    for bad in ["plant.params.nope", "sensors.bias[9]", "name", "timing[0]"] {
        let e = get(&mut t, bad).unwrap_err();
        assert!(
            matches!(&e, CampaignError::Key(
                KeyError::Missing { key, .. }
                | KeyError::Index { key, .. }
                | KeyError::NotNumber { key }
                | KeyError::NotArray { key, .. }
            ) if key == bad),
            "{e:?}"
        );
    }
    let e = Campaign::from_text(
        "name = \"x\"\nruns = 2\nseed = 1\n[[dispersion]]\nkind = \"uniform\"\nkey = \"plant.params.target_mas\"\nmin = 1.0\nmax = 2.0\n",
        Path::new("."),
    )
    .unwrap_err();
    assert!(
        matches!(&e, CampaignError::Key(KeyError::Missing { key, .. }) if key == "plant.params.target_mas"),
        "{e:?}"
    );
}

#[test]
fn shards_partition_the_runs_and_slurm_variables_select_one() {
    let n = 4;
    for i in 0..100u64 {
        let owners: Vec<u64> = (0..n)
            .filter(|k| Shard::new(*k, n).unwrap().has(i))
            .collect();
        assert_eq!(owners.len(), 1);
    }
    let env = |id: &'static str, count: &'static str, min: Option<&'static str>| {
        move |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some(id.to_owned()),
            "SLURM_ARRAY_TASK_COUNT" => Some(count.to_owned()),
            "SLURM_ARRAY_TASK_MIN" => min.map(str::to_owned),
            _ => None,
        }
    };
    assert_eq!(
        Shard::from_slurm(env("2", "4", None)).unwrap(),
        Some(Shard { k: 2, n: 4 })
    );
    assert_eq!(
        Shard::from_slurm(env("5", "4", Some("3"))).unwrap(),
        Some(Shard { k: 2, n: 4 })
    );
    assert!(Shard::from_slurm(env("4", "4", None)).is_err());
    assert!(Shard::from_slurm(env("x", "4", None)).is_err());
    assert_eq!(Shard::from_slurm(|_| None).unwrap(), None);
    assert!("3/2".parse::<Shard>().is_err() && "1/0".parse::<Shard>().is_err());
}

const SMALL: &str = r#"
name = "small"
runs = 8
seed = 11
controllers = ["ppc", "pd"]
duration = 2.5
worst = 2

[[dispersion]]
kind = "normal"
key = "plant.params.target_mass"
sigma = 5.0
min = 60.0
max = 90.0

[[dispersion]]
kind = "log-uniform"
key = "noise.angle"
min = 1e-6
max = 1e-3

[[dispersion]]
kind = "discrete"
key = "timing.delay_steps"
values = [0, 2, 4]
"#;

#[test]
fn four_shards_merge_into_the_unsharded_campaign_byte_for_byte_and_a_replay_matches_its_row() {
    let c = Campaign::from_text(SMALL, Path::new(".")).unwrap();
    let root = std::env::temp_dir().join(format!("campaign-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let opts = |out: &str, shard| Options {
        jobs: Some(2),
        shard,
        out: root.join(out),
        quiet: true,
    };
    let whole = run(&c, &opts("whole", None), &[]).unwrap();
    assert_eq!(whole.rows.len(), 16);
    let mut dirs = Vec::new();
    for k in 0..4 {
        let o = opts(&format!("shard{k}"), Some(Shard::new(k, 4).unwrap()));
        let part = run(&c, &o, &[]).unwrap();
        assert_eq!(part.rows.len(), 4);
        assert!(part.summary.is_none());
        dirs.push(o.out);
    }
    // Shards in any order.
    dirs.reverse();
    let (_, merged) = merge(&dirs, &root.join("merged")).unwrap();
    assert_eq!(Some(&merged), whole.summary.as_ref());
    for f in ["summary.json", "runs.csv", "campaign.toml", "base.toml"] {
        let a = std::fs::read(root.join("whole").join(f)).unwrap();
        let b = std::fs::read(root.join("merged").join(f)).unwrap();
        assert!(a == b, "{f} differs");
    }
    // A missing shard is refused, naming what is missing.
    let e = merge(&dirs[..3], &root.join("bad")).unwrap_err();
    assert!(
        matches!(&e, CampaignError::Missing { first, .. } if !first.is_empty()),
        "{e:?}"
    );
    // Replay the worst PPC run from the written campaign file: its row, bit for bit.
    let written = Campaign::load(&root.join("whole").join("campaign.toml")).unwrap();
    let worst = &whole.summary.as_ref().unwrap().laws[0].worst[0];
    let row = replay(&written, worst.run, "ppc", &root.join("replay"), &[]).unwrap();
    let recorded = whole
        .rows
        .iter()
        .find(|r| r.run == worst.run && r.controller == "ppc")
        .unwrap();
    assert_eq!(row.seed, recorded.seed);
    assert_eq!(row.values, recorded.values);
    for (a, b) in row.figures.iter().zip(&recorded.figures) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert!(root.join("replay").join("trace.csv").exists());
    for f in [
        "ppc_claims.png",
        "ppc_worst_vs_parameters.png",
        "ppc_worst_trajectories.png",
        "pd_claims.png",
    ] {
        assert!(root.join("whole").join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_correlated_group_draws_the_stated_sigmas_and_correlation_and_is_checked() {
    use sim_host::campaign::config::Correlated;
    let group = |rho: f64| Correlated {
        keys: vec!["a".into(), "b".into()],
        mean: Some(vec![75.0, 10.0]),
        sigma: vec![3.75, 0.5],
        correlation: vec![vec![1.0, rho], vec![rho, 1.0]],
        min: None,
        max: None,
    };
    let n = 40_000;
    let mut rng = StdRng::seed_from_u64(3);
    let g = group(0.8);
    let xs: Vec<Vec<f64>> = (0..n)
        .map(|_| g.draw(&mut rng, &[0.0, 0.0]).unwrap())
        .collect();
    let a: Vec<f64> = xs.iter().map(|x| x[0]).collect();
    let b: Vec<f64> = xs.iter().map(|x| x[1]).collect();
    let ((ma, sa), (mb, sb)) = (stats(&a), stats(&b));
    let r = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / (n as f64 * sa * sb);
    assert!(
        (ma - 75.0).abs() < 4.0 * 3.75 / (n as f64).sqrt(),
        "mean {ma}"
    );
    assert!(
        (sa / 3.75 - 1.0).abs() < 0.02 && (sb / 0.5 - 1.0).abs() < 0.02,
        "{sa} {sb}"
    );
    // The standard error of r near 0.8 is (1 - r^2)/sqrt(n) = 0.0018.
    assert!((r - 0.8).abs() < 0.01, "correlation {r}");
    // Truncation rejects the whole vector: inside the box.
    let boxed = Correlated {
        min: Some(vec![72.0, 9.5]),
        max: Some(vec![78.0, 10.5]),
        ..group(0.8)
    };
    assert!((0..2000).all(|_| {
        let x = boxed.draw(&mut rng, &[0.0, 0.0]).unwrap();
        (72.0..=78.0).contains(&x[0]) && (9.5..=10.5).contains(&x[1])
    }));
    // Not positive definite, not symmetric, no unit diagonal: refused, naming the group.
    for bad in [group(1.0), group(1.5)] {
        let e = bad.draw(&mut rng, &[0.0, 0.0]).unwrap_err();
        assert!(
            matches!(&e, CampaignError::Group { keys, .. } if keys == &["a", "b"]),
            "{e:?}"
        );
    }
    let mut asym = group(0.5);
    asym.correlation[0][1] = 0.4;
    assert!(matches!(
        asym.draw(&mut rng, &[0.0, 0.0]),
        Err(CampaignError::Group { problem, .. }) if problem.contains("symmetric")
    ));
}

#[test]
fn a_campaign_with_a_correlated_group_sets_its_keys_and_refuses_a_key_dispersed_twice() {
    let text = r#"
name = "t"
runs = 4
seed = 1
duration = 0.01
[[correlated]]
keys = ["plant.params.target_mass", "plant.params.target_inertia"]
sigma = [3.75, 0.5]
correlation = [[1.0, 0.8], [0.8, 1.0]]
"#;
    let c = Campaign::from_text(text, Path::new(".")).unwrap();
    assert_eq!(
        c.keys(),
        ["plant.params.target_mass", "plant.params.target_inertia"]
    );
    let (_, values, s) = c.scenario(2).unwrap();
    assert_eq!(
        values,
        [s.plant.params.target_mass, s.plant.params.target_inertia]
    );
    assert!(values[0] != 75.0 && values[1] != 10.0);
    let twice = format!(
        "{text}[[dispersion]]\nkind = \"uniform\"\nkey = \"plant.params.target_mass\"\nmin = 70.0\nmax = 80.0\n"
    );
    let e = Campaign::from_text(&twice, Path::new(".")).unwrap_err();
    assert!(
        matches!(&e, CampaignError::Twice { key, .. } if key == "plant.params.target_mass"),
        "{e:?}"
    );
}

#[test]
fn every_shipped_campaign_loads_and_draws_valid_scenarios() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // `*-base.toml` are the campaigns' base scenarios, loaded through them.
        if !name.ends_with(".toml") || name.ends_with("-base.toml") {
            continue;
        }
        let c = Campaign::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        for i in 0..3 {
            let (_, values, s) = c
                .scenario(i)
                .unwrap_or_else(|e| panic!("{name} run {i}: {e}"));
            assert!(!values.is_empty(), "{name}: nothing dispersed");
            s.validate()
                .unwrap_or_else(|e| panic!("{name} run {i}: {e}"));
            if name.contains("flight") {
                // Only the campaigns over the full-state sensors leave the suite off.
                let full_state = name.contains("actuators") || name.contains("ratings");
                assert!(s.flight.enabled || full_state, "{name}");
            }
        }
        n += 1;
    }
    assert!(n >= 4, "{n} campaigns");
}

#[test]
fn paper_dispersions_on_the_suite_map_the_sensor_draws_onto_it() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let c = Campaign::load(&dir.join("paper-dispersions-flight.toml")).unwrap();
    for i in 0..20 {
        let (_, _, s) = c.scenario(i).unwrap();
        assert!(s.flight.enabled && s.controller.actuators.shaped_start);
        // One white-noise draw on every angle sensor, as `noise.angle` was.
        assert_eq!(s.flight.encoders.noise, s.flight.star_tracker.noise);
        assert!((1e-5..=1e-3).contains(&s.flight.star_tracker.noise));
        assert!((3.16e-6..=3.16e-4).contains(&s.flight.gyro.arw));
        // The left arm's offsets drawn, the right arm's none, no seeded draw beside them.
        assert_eq!(s.flight.encoders.offset_sigma, 0.0);
        assert!(s.flight.encoders.offset[..3].iter().all(|d| *d != 0.0));
        assert!(s.flight.encoders.offset[3..].iter().all(|d| *d == 0.0));
    }
}

#[test]
fn dispersions_from_draws_the_named_files_lists_first_and_refuses_cycles_and_bad_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let load = |name: &str| Campaign::load(&dir.join(name)).unwrap();
    let (paper, ratings) = (load("paper-dispersions.toml"), load("flight-ratings.toml"));
    // flight-actuators.toml: the paper's dispersions, then the ratings, then its own (none);
    // the ratings' ties, then its own (the rates' and the angles' noise told to the tracker).
    let fa = load("flight-actuators.toml");
    let mut want = paper.config.dispersion.clone();
    want.extend(ratings.config.dispersion.iter().cloned());
    assert_eq!(fa.config.dispersion, want);
    assert_eq!(fa.config.correlated, paper.config.correlated);
    let n = ratings.config.tie.len();
    assert_eq!(fa.config.tie[..n], ratings.config.tie[..]);
    assert_eq!(fa.config.tie.len(), n + 2);
    for i in 0..3 {
        let (_, _, s) = fa.scenario(i).unwrap();
        assert!(s.noise.rate > 0.0 && s.noise.angle > 0.0);
        assert_eq!(s.controller.filter.rate_noise, s.noise.rate);
        assert_eq!(s.controller.filter.angle_noise, s.noise.angle);
    }
    assert!(fa.config.dispersions_from.is_empty());
    // Its own settings, not the named files'.
    assert_eq!(fa.config.name, "flight actuators");
    assert_eq!(fa.config.controllers, ["ppc", "pd"]);
    assert!(fa.base.controller.torque_limit[0].is_finite());
    // Its base: the flight profile (the carrier's slope) with the full state's tracker
    // figure, not the navigation's (docs/CONTROLLER.md "Measurement noise").
    assert_eq!(fa.base.controller.nav.model_accel_noise, 0.1);
    assert_eq!(fa.base.controller.ppc.slope, [2.0, 5.0, 5.0, 5.0]);
    // The effective campaign an output holds is whole: it names no other file.
    let written = toml::to_string_pretty(&fa.config).unwrap();
    assert!(!written.contains("dispersions_from"));
    let again = Campaign::from_text(&written, &dir).unwrap();
    assert_eq!(again.config.dispersion, fa.config.dispersion);
    // flight.toml: the suite's dispersions and the ratings over the suite's base.
    let flight = load("flight.toml");
    // The suite keeps its navigation's figure (spacecraft.toml); the profile's slope.
    assert_eq!(flight.base.controller.nav.model_accel_noise, 0.5);
    assert_eq!(flight.base.controller.ppc.slope, [2.0, 5.0, 5.0, 5.0]);
    let sensors = load("flight-sensors.toml");
    assert_eq!(
        flight.config.dispersion.len(),
        sensors.config.dispersion.len() + ratings.config.dispersion.len()
    );
    for i in 0..5 {
        let (_, _, s) = flight.scenario(i).unwrap();
        assert!(s.flight.enabled);
        assert_eq!(
            s.controller.torque_limit[0],
            s.actuators.carrier.motor.torque_limit
        );
        assert!((5.0..=20.0).contains(&s.controller.torque_limit[0]));
    }

    // Refusals, each naming the file.
    let tmp = std::env::temp_dir().join(format!("dispersions-from-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let head = "name = \"t\"\nruns = 2\nseed = 1\nduration = 0.01\n";
    let write = |name: &str, from: &str| {
        std::fs::write(
            tmp.join(name),
            format!("{head}dispersions_from = [{from}]\n"),
        )
        .unwrap();
    };
    write("a.toml", "\"b.toml\"");
    write("b.toml", "\"a.toml\"");
    let e = Campaign::load(&tmp.join("a.toml")).unwrap_err();
    assert!(
        matches!(&e, CampaignError::FromCycle(p) if p.ends_with("a.toml")),
        "{e:?}"
    );
    write("missing.toml", "\"nowhere.toml\"");
    let e = Campaign::load(&tmp.join("missing.toml")).unwrap_err();
    assert!(
        matches!(&e, CampaignError::From { path, source }
            if path.ends_with("nowhere.toml") && matches!(**source, CampaignError::Read { .. })),
        "{e:?}"
    );
    std::fs::write(tmp.join("bad.toml"), "name = 3\n").unwrap();
    write("parse.toml", "\"bad.toml\"");
    let e = Campaign::load(&tmp.join("parse.toml")).unwrap_err();
    assert!(
        matches!(&e, CampaignError::From { path, source }
            if path.ends_with("bad.toml") && matches!(**source, CampaignError::Parse(_))),
        "{e:?}"
    );
    assert!(e.is_input() && e.to_string().contains("bad.toml"), "{e}");
    // A chain deeper than the bound: c0 -> c1 -> ... -> c9.
    for i in 0..10 {
        write(&format!("c{i}.toml"), &format!("\"c{}.toml\"", i + 1));
    }
    std::fs::write(tmp.join("c10.toml"), head).unwrap();
    let e = Campaign::load(&tmp.join("c0.toml")).unwrap_err();
    assert!(matches!(&e, CampaignError::FromDepth(_)), "{e:?}");
    // Within the bound it loads (c3 -> ... -> c10: 7 files below c3).
    Campaign::load(&tmp.join("c3.toml")).unwrap();
    // The same key from two files is refused as any key dispersed twice.
    let e = Campaign::from_text(
        &format!(
            "{head}dispersions_from = [\"paper-dispersions.toml\", \"flight-actuators.toml\"]\n"
        ),
        &dir,
    )
    .unwrap_err();
    assert!(matches!(&e, CampaignError::Twice { .. }), "{e:?}");
    std::fs::remove_dir_all(&tmp).unwrap();
}
