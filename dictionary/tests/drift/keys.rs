//! The configuration keys: the controller's and the node's tables, and what `validated` accepts.

use super::*;

fn kind(ty: &str, values: Option<&Vec<String>>) -> String {
    match values {
        Some(v) => format!(
            "enum: {}",
            v.iter()
                .enumerate()
                .map(|(i, n)| format!("{i} {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => ty.to_owned(),
    }
}

fn rust_kind(k: KeyKind) -> String {
    match k {
        KeyKind::Real => "real".to_owned(),
        KeyKind::Limit => "limit".to_owned(),
        KeyKind::Bool => "bool".to_owned(),
        KeyKind::Count => "u32".to_owned(),
        // "enum: 0 ppc, 1 pd" and the like.
        enumeration => enumeration.name().to_owned(),
    }
}

#[test]
fn config_keys_are_the_controllers_table() {
    let d = dict();
    let paper = Config::<f64>::paper();
    let rust: Vec<(u16, &str, String, f64)> = config_keys::KEYS
        .iter()
        .zip(config_keys::NAMES)
        .zip(config_keys::KINDS)
        .map(|((&k, n), kind)| {
            let v = config_keys::get(&paper, k).expect("every key has a value");
            (k, n, rust_kind(kind), v)
        })
        .collect();
    let ours: Vec<(u16, &str, String, f64)> = d
        .config_keys
        .iter()
        .map(|k| {
            (
                k.id,
                k.name.as_str(),
                kind(&k.ty, k.values.as_ref()),
                k.default,
            )
        })
        .collect();
    assert_eq!(ours.len(), rust.len(), "number of keys");
    for (o, r) in ours.iter().zip(&rust) {
        assert_eq!(
            o, r,
            "key 0x{:04X}: dictionary vs controller::config_keys",
            r.0
        );
    }
}

/// Values just outside each finite bound of a key's range are refused by
/// `Config::validated` naming that key; values just inside are never refused for the key
/// alone (only `Inconsistent`, a rule over several keys).
#[test]
fn config_key_ranges_are_what_the_controller_validates() {
    let d = dict();
    let outside = |x: f64, up: bool| {
        let step = (x.abs() * 1e-9).max(1e-12);
        if up {
            x + step
        } else {
            x - step
        }
    };
    let mut checked = 0;
    for k in &d.config_keys {
        let range = Range::parse(&k.range).expect("range notation");
        let mut probes = Vec::new();
        for i in &range.0 {
            if i.lo.is_finite() {
                probes.push((
                    if i.lo_closed {
                        outside(i.lo, false)
                    } else {
                        i.lo
                    },
                    false,
                ));
                probes.push((
                    if i.lo_closed {
                        i.lo
                    } else {
                        outside(i.lo, true)
                    },
                    true,
                ));
            }
            if i.hi.is_finite() {
                probes.push((
                    if i.hi_closed {
                        outside(i.hi, true)
                    } else {
                        i.hi
                    },
                    false,
                ));
                probes.push((
                    if i.hi_closed {
                        i.hi
                    } else {
                        outside(i.hi, false)
                    },
                    true,
                ));
            }
            if i.hi == f64::INFINITY {
                probes.push((f64::INFINITY, i.hi_closed));
            }
        }
        if k.ty == "bool" || k.ty == "enum" || k.ty == "u32" {
            // Carried as integers: the key table refuses a non-integer or out-of-range
            // value at set(); the bound itself is checked by the probes below.
            probes.retain(|(v, _)| v.fract() == 0.0);
        }
        for (v, accepted) in probes {
            let mut cfg = Config::<f64>::paper();
            let set = config_keys::set(&mut cfg, k.id, v);
            let verdict = set
                .map_err(|_| None)
                .and_then(|()| cfg.validated().map(|_| ()).map_err(Some));
            let refused_for_key = match &verdict {
                Ok(()) => false,
                Err(None) => true,
                Err(Some(e)) => {
                    e.field == k.name
                        && e.reason != controller::config::ConfigErrorReason::Inconsistent
                }
            };
            assert_eq!(
                !refused_for_key,
                accepted,
                "{} = {v:e}: range {} says {}, the controller says {verdict:?}",
                k.name,
                k.range,
                if accepted { "accepted" } else { "refused" }
            );
            checked += 1;
        }
    }
    assert!(checked > 300, "only {checked} probes");
}

#[test]
fn node_keys_are_the_nodes_table() {
    let d = dict();
    let built_in = NodeConfig::default();
    assert_eq!(d.node_keys.len(), node_keys::KEYS.len());
    for ((k, &id), name) in d
        .node_keys
        .iter()
        .zip(&node_keys::KEYS)
        .zip(node_keys::NAMES)
    {
        assert_eq!((k.id, k.name.as_str()), (id, name));
        assert_eq!(
            Some(k.default),
            node_keys::get(&built_in, id),
            "{name} default"
        );
        let range = Range::parse(&k.range).expect("range");
        let mut probes = vec![
            -1.0, 0.0, 1e-4, 5e-4, 0.001, 0.0099, 0.01, 0.5, 1.0, 9.99, 10.0,
        ];
        probes.extend([10.001, 3600.0, 3600.5, 4294967295.0, 4294967296.0, 1.5]);
        for v in probes {
            let mut cfg = NodeConfig::default();
            let ok = node_keys::set(&mut cfg, id, v).is_ok();
            let integral = k.ty != "u32" || v.fract() == 0.0;
            assert_eq!(
                ok,
                range.contains(v) && integral,
                "{name} = {v}: range {}",
                k.range
            );
        }
    }
}
